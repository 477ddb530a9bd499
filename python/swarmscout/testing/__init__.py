"""Test oracles shipped with swarmscout (as ``polars.testing`` ships with polars).

- [`reference_simulate`][swarmscout.testing.reference.reference_simulate] and [`reference_trajectory`][swarmscout.testing.reference.reference_trajectory] ([`swarmscout.testing.reference`][swarmscout.testing.reference]):
  a plain numpy implementation of the model, written to be read next to docs/model.md; the
  tests compare the engine's records with it.
- [`RandomDirection`][swarmscout.testing.planners.RandomDirection] and [`Lawnmower`][swarmscout.testing.planners.Lawnmower] ([`swarmscout.testing.planners`][swarmscout.testing.planners]): Python
  twins of built-in planners, compared with the Rust ones bit for bit; [`NumpyCoverage`][swarmscout.testing.planners.NumpyCoverage]
  and [`BatchCoverage`][swarmscout.testing.planners.BatchCoverage], the coverage planner per mission and batched;
  [`BatchRandomDirection`][swarmscout.testing.planners.BatchRandomDirection], [`RandomDirection`][swarmscout.testing.planners.RandomDirection] batched.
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
