"""locosoil.models: data and model loading only: the robots (`robots`), the soils (`soils`), the
one error type of bad input (`errors`) and the YAML checks of user files (`yaml_files`). It imports
nothing else of locosoil.
"""
