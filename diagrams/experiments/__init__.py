"""Experiments that run many cases: Table III and the loco suite (`reproduce`), sweeps, margins,
the walking matrix, the realism report and the stability study, keyed by the code that made
them (`provenance`).
Imports `diagrams.builders`, `diagrams.scenario` and the layers below."""
