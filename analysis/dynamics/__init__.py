"""Linear models of a handed-in system: its linearization about a Context and the modal and
closed-loop algebra of LTI models. Imports `locosoil.models` and `locosoil.systems`."""
