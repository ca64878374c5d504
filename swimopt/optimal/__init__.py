"""Optimal control on the sleigh surrogate: optimal gaits and optimal maneuvers.

* :func:`optimize_gait` -> :class:`Gait`: the periodic torque waveform that swims
  fastest, cheapest or with the least RMS torque under a motor's limits (direct
  collocation, IPOPT), reported against :func:`cosine_baseline`, the best pure cosine.
* :func:`simulate_gait`: the independent replay of a gait's waveform.
"""

from .gait import Gait, PlayedWaveform
from .optimize import cosine_baseline, optimize_gait, simulate_gait

__all__ = ["Gait", "PlayedWaveform", "cosine_baseline", "optimize_gait", "simulate_gait"]
