"""The environments under the protocol network: each agent observes its own tables (its route
and hop count from its own routing table, its neighbour slots from what it heard), not the
truth; under the ideal network the observations are the ones they always were (a digest).

The views are checked against a [`swarmscout.Mission`][swarmscout.Mission] of the same run
stepped with the same headings: its [`views`][swarmscout.Mission.views] are what each drone's
planner reads at the decision that starts now.
"""

from __future__ import annotations

import hashlib
import math

import numpy as np
import pandas as pd
import pytest

import swarmscout
import swarmscout.env as senv
from swarmscout import Mission

K = 4
N_OWN, N_SLOT = len(senv.OWN_FEATURES), len(senv.NEIGHBOUR_FEATURES)
#: Slow hellos and lossy receptions: tables often lag the truth.
PROTOCOL = dict(drones=8, mission_time=900.0, comm_range=700.0, network="protocol", hello_interval=5.0,
                neighbor_hold_time=15.0, message_loss=0.2)


def _slots(table: np.ndarray, me: np.ndarray, rc: float, t: float, dead_reckoning: bool) -> list[tuple]:
    """The neighbour slots from a drone's table (rows id, x, y, heading, speed, t, knows): the
    drones it heard of within r_c of it, where it believes them, nearest first (ties by id)."""
    rows = []
    for j, x, y, hd, v, th, _ in table:
        d = v * (t - th) if dead_reckoning else 0.0
        bx, by = x + d * math.cos(hd), y + d * math.sin(hd)
        d2 = (bx - me[0]) ** 2 + (by - me[1]) ** 2
        if d2 <= rc * rc:
            rows.append((d2, int(j), bx, by, hd))
    return sorted(rows)[:K]


def _truth_slots(p: np.ndarray, active: np.ndarray, i: int, rc: float) -> list[int]:
    d = np.hypot(*(p - p[i]).T)
    d[i] = np.inf
    return [int(j) for j in np.lexsort((np.arange(len(p)), d)) if d[j] <= rc and active[j]][:K]


@pytest.mark.parametrize("planner, dead_reckoning", [("coverage", False), ("connectivity", True)])
def test_agents_observe_their_own_tables(planner: str, dead_reckoning: bool) -> None:
    sc = swarmscout.Scenario(planner=planner, dead_reckoning=dead_reckoning, **PROTOCOL)
    n, rc = sc.drones, sc.comm_range
    env = senv.parallel_env(sc, neighbours=K)
    obs, _ = env.reset(seed=3)
    m = Mission(sc, seed=3, run=0)
    checked = stale = route_differs = 0
    while env.agents:
        state, views = m.observe(), m.views()
        assert np.array_equal(state.positions, np.stack([env._m.v.snapshot(0)["x"], env._m.v.snapshot(0)["y"]], -1))
        for i in range(n):
            o = obs[f"drone_{i}"]
            # its own state is the truth, its route its own table's
            assert o[0] == np.float32(state.positions[i][0] / sc.area_side)
            assert o[7] == (views.hops[i] >= 0) and o[8] == np.float32(max(views.hops[i], 0) / n)
            route_differs += (views.hops[i] >= 0) != (state.hops[i] >= 0)
            slots = o[N_OWN:].reshape(K, N_SLOT)
            want = _slots(views.neighbours[i], state.positions[i], rc, m.time, dead_reckoning) if state.active[i] else []
            assert slots[:, 0].sum() == len(want), (m.time, i)
            for s, (_, _, bx, by, hd) in enumerate(want):
                f = slots[s]
                assert f[1] == np.float32(np.clip((bx - state.positions[i][0]) / rc, -1, 1))
                assert f[2] == np.float32(np.clip((by - state.positions[i][1]) / rc, -1, 1))
                assert f[3] == pytest.approx(math.cos(hd), abs=1e-6) and f[4] == pytest.approx(math.sin(hd), abs=1e-6)
                assert f[5] == f[6] == 0.0  # a table does not carry the others' routes
            assert np.all(slots[len(want):] == 0)
            # the truth's slots: whom it would see with perfect knowledge
            truth = _truth_slots(state.positions, state.active, i, rc) if state.active[i] else []
            stale += [j for _, j, *_ in want] != truth
            checked += len(want)
        m.step()  # its planner's headings, which the environment plays back
        obs, *_ = env.step(env.planner_actions())
    assert checked > 100 and stale > 10 and route_differs > 0
    # the mission stepped beside it is the environment's, record for record
    pd.testing.assert_frame_equal(env.record(), m.record(), check_exact=True)


def _digest(**fields: object) -> str:
    h = hashlib.sha256()
    env = senv.vector_env(3, swarmscout.Scenario(**fields), neighbours=4, threads=1)
    obs, _ = env.reset(seed=5)
    rng = np.random.default_rng(1)
    for k in range(150):
        h.update(np.ascontiguousarray(obs, np.float32).tobytes())
        a = env.planner_actions() if k % 2 else rng.uniform(-math.pi, math.pi, env.action_space.shape)
        obs, rew, *_ = env.step(a)
        h.update(np.asarray(rew, np.float64).tobytes())
    return h.hexdigest()


@pytest.mark.parametrize("fields, want", [
    (dict(drones=8, mission_time=900.0, comm_range=700.0),
     "7b84240b6209eebfc69d4bbb82acb5a0e9c34c1a3672f6048780732cb49b9d70"),
    (dict(drones=8, mission_time=900.0, comm_range=700.0, planner="connectivity", radio="probabilistic", link_width=80.0),
     "26dee9df92711e6c0e2abef9498a70f6d9f71da62e839d424d9110c6a1acb5ca"),
])
def test_ideal_observations_are_unchanged(fields: dict, want: str) -> None:
    """150 steps of three missions, random and planner actions in turn: the observations and
    rewards, bit for bit, of the environments before agents observed their own tables."""
    assert _digest(**fields) == want


def test_a_copy_observes_the_same_tables() -> None:
    """A copy made mid-episode under the protocol network (its missions replayed from the saved
    headings) observes what the original observes, step for step."""
    import copy

    env = senv.vector_env(2, swarmscout.Scenario(**PROTOCOL), neighbours=K, threads=1)
    env.reset(seed=9)
    for _ in range(15):
        env.step(env.planner_actions())
    twin = copy.deepcopy(env)
    for _ in range(15):
        a = env.planner_actions()
        assert np.array_equal(a, twin.planner_actions())
        mine, theirs = env.step(a), twin.step(a)
        assert np.array_equal(mine[0], theirs[0]) and np.array_equal(mine[1], theirs[1])
