"""Builders of diagrams and the runs of one case: the station (plant + soil), the standing loop,
the reach closed loop, the walking loop, fetch, push recovery, the realistic robot's wiring, the
station's linearization, the offline replay, and one BLAS thread while a run simulates. Imports `diagrams.scenario` and the layers below."""
