"""Ground: the shape of the ground as a height map (`height_map`: a grid of heights, built from a
slope, step edges, band-limited roughness and a user's height grid, with its bilinear height and
surface normal) and the patches of different soils on it (`soil_patches`: rectangles, each naming
its soil). Imports nothing of locosoil but `models.errors`."""
