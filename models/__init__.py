"""locosoil.models: data and model loading only: the robots (`robots`), the soils (`soils`) and the
one error type of bad input (`errors`). It imports nothing else of locosoil.
"""
