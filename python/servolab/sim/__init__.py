"""Simulation: the plant layer and the co-simulation master.

* :mod:`.plant` -- :class:`Plant`, the only code that opens and drives an FMU;
* :mod:`.cosim` -- :func:`cosimulate`, a sampled digital controller against a
  Co-Simulation FMU with exact timing (sampling, computation delay, ZOH).
"""

from .cosim import CosimResult, cosimulate
from .plant import Plant, RealVector, VariableInfo

__all__ = ["Plant", "VariableInfo", "RealVector", "cosimulate", "CosimResult"]
