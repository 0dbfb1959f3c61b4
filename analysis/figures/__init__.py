"""Figures of logs and outcome rows (matplotlib, no display): one reach case, a reproduction's
summary, one walk. Imports `analysis.outcome` and the layers below `analysis`."""
