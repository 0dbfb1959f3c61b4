"""Experiments that run many cases: Table III and the loco suite (`reproduce`), sweeps, margins,
the walking matrix, the realism report and the stability study, resumable (`results_store`).
Imports `diagrams.builders`, `diagrams.scenario` and the layers below."""
