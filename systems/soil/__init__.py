"""The soil: the paper's spring-damper law (eqs. 3-4) and the Bekker-Wong law as pure functions,
their compiled per-step kernels and plain-Python references, and the LeafSystems that apply them
to the plant. Imports `locosoil.models` and `systems.multibody`."""
