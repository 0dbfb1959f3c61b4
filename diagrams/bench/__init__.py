"""What a run costs on this machine (`locosoil bench`): the floors, the closed loops, MuJoCo's
peer floor, the profile, the walking rows and the solver comparison. Imports `diagrams.experiments` and the rooms below it."""
