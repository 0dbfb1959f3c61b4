"""What a run costs on this machine (`locosoil bench`): the floors, the closed loops, MuJoCo's
peer floor and the profile. Imports `diagrams.experiments` and the rooms below it."""
