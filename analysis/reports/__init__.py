"""Tables and text of outcome rows: the Table III report, the loco suite's tables and index page,
the stability text. Imports `analysis.outcome` and the layers below `analysis`."""
