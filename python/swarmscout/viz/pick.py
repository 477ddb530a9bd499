"""Which run to show when none is named: one that shows a whole mission.

Run 0 of seed 0 of the paper's scenario has its target inside a sensing disc at launch: it is
detected and the base station notified at t = 0, and there is nothing to watch. The default of
``swarmscout animate`` is instead the first run of the seed, in run order, whose target is
detected after it appears (not inside a sensing disc at that moment) and whose base station is
then notified: the search, the detection and the report are all on screen. For seed 0 of the
paper's scenario that is run 1 (detected at t = 379 s, notified over 5 hops at t = 625 s).
"""

from __future__ import annotations

from typing import Any

from ..scenario import Scenario

#: Runs looked at, in batches of [`BATCH`][swarmscout.viz.pick.BATCH], before falling back to run 0.
LIMIT = 1024
BATCH = 64


def whole_mission_run(scenario: Scenario, seed: int = 0, target_duration: float | None = None) -> int:
    """The first run of ``seed`` whose target is detected after it appears and then reported
    to the base station (run 0 if none of the first [`LIMIT`][swarmscout.viz.pick.LIMIT] runs is)."""
    import numpy as np

    from ..simulation import simulate_arrays

    td: Any = [target_duration] if target_duration is not None else None
    for first in range(0, LIMIT, BATCH):
        cols = simulate_arrays(scenario, BATCH, seed, first_run=first, target_durations=td)
        with np.errstate(invalid="ignore"):
            ok = (cols["t_detect"] > cols["t_start"]) & np.isfinite(cols["t_notify"])
        hits = np.flatnonzero(ok)
        if hits.size:
            return int(cols["run"][hits[0]])
    return 0
