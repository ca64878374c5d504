"""The application layer: problems, runners, reports, the command line and sweeps.

Only this layer imports Dask (:mod:`swimopt.app.sweeps`).
"""
