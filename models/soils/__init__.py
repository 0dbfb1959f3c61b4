"""Soils: Table I's spring-damper terrains, the Bekker-Wong catalogue, the paper's Table III
results, as CSV beside their loaders. Imports nothing of locosoil but `models.errors`."""
