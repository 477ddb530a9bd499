"""The engine against the plain numpy reference (python/swarmscout/reference.py), the test
oracle: p_detect and p_notify_immediate agree within a two-sample 99% interval.

The two use different random streams, so they agree only statistically. A coarser time step
(0.5 s, a whole fraction of the 2 s period) keeps the slow reference within seconds; both
implement the same model at that step.
"""

from __future__ import annotations

import math

import pytest

from swarmscout import Scenario, simulate
from swarmscout.testing.reference import reference_simulate

from .conftest import Z99

POINTS = [
    ("coverage", 6, 1000.0),
    ("connectivity", 6, 1000.0),
    ("connectivity", 12, 500.0),
]
T_D = 600.0


def _proportions(df, t_d):
    det = df["t_detect"] <= t_d
    imm = det & df["immediate"].astype(bool)
    return det.sum(), len(df), imm.sum(), det.sum()


def _agree(k1, n1, k2, n2):
    p1, p2 = k1 / n1, k2 / n2
    pooled = (k1 + k2) / (n1 + n2)
    se = math.sqrt(max(pooled * (1 - pooled), 1e-12) * (1 / n1 + 1 / n2))
    return abs(p1 - p2) <= Z99 * se, (p1, p2, Z99 * se)


@pytest.mark.slow
@pytest.mark.parametrize("planner,drones,comm_range", POINTS)
def test_engine_agrees_with_the_reference(planner, drones, comm_range):
    sc = Scenario(planner=planner, drones=drones, comm_range=comm_range, mission_time=T_D, time_step=0.5)
    eng = simulate(sc, runs=4000, seed=21)
    ref = reference_simulate(sc, runs=200, seed=22)
    kd_e, n_e, ki_e, ni_e = _proportions(eng, T_D)
    kd_r, n_r, ki_r, ni_r = _proportions(ref, T_D)
    ok, info = _agree(kd_e, n_e, kd_r, n_r)
    assert ok, f"p_detect engine {info[0]:.3f} reference {info[1]:.3f} (tolerance {info[2]:.3f})"
    ok, info = _agree(ki_e, ni_e, ki_r, ni_r)
    assert ok, f"p_notify_immediate engine {info[0]:.3f} reference {info[1]:.3f} (tolerance {info[2]:.3f})"
