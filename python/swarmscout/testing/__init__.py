"""Test oracles shipped with swarmscout (as ``polars.testing`` ships with polars).

- :func:`reference_simulate` and :func:`reference_trajectory` (:mod:`swarmscout.testing.reference`):
  a plain numpy implementation of the model, written to be read next to docs/model.md; the
  tests compare the engine's records with it.
- :class:`RandomDirection` and :class:`Lawnmower` (:mod:`swarmscout.testing.planners`): Python
  twins of built-in planners, compared with the Rust ones bit for bit; :class:`NumpyCoverage`
  and :class:`BatchCoverage`, the coverage planner per mission and batched;
  :class:`BatchRandomDirection`, :class:`RandomDirection` batched.
"""

from __future__ import annotations

from .planners import BatchCoverage, BatchRandomDirection, Lawnmower, NumpyCoverage, RandomDirection
from .reference import reference_simulate, reference_trajectory

__all__ = [
    "BatchCoverage",
    "BatchRandomDirection",
    "Lawnmower",
    "NumpyCoverage",
    "RandomDirection",
    "reference_simulate",
    "reference_trajectory",
]
