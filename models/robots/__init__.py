"""Robots: the paper's robot (Table II) generated as a URDF, its names and geometry, and the
function that adds it to a plant. Imports nothing of locosoil but `models.errors`."""
