"""The parts of a parameter sweep (the public entry points are in :mod:`swimopt.app.sweeps`):
the grid and its points' problems (:mod:`.spec`), one point on a worker (:mod:`.point`), the
store (:mod:`.store`), the Dask driver (:mod:`.driver`) and the problem kind ``sweep``
(:mod:`.kind`). None of them reads a problem file: the app's problems module does, so that
the registry of kinds (:mod:`swimopt.app.kinds`) can hold the sweep kind without a cycle."""
