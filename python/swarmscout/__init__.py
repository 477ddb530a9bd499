"""swarmscout: fast, faithful simulation of drone swarms that search for a target and
report it to a base station over multi-hop radio links.

The names users reach for first are here: [`simulate`][swarmscout.simulate] (Monte Carlo runs),
[`summarize`][swarmscout.summarize] (metrics with intervals), [`record`][swarmscout.record] (one run frame by frame),
[`sweep`][swarmscout.sweep] (every combination of a sweep), [`Mission`][swarmscout.Mission] (one run, steppable),
[`Scenario`][swarmscout.Scenario] and its loaders, the error
classes and ``__version__``. The callables are loaded on first use, so that ``import
swarmscout`` (and the command line) stays quick.

>>> import swarmscout
>>> callable(swarmscout.simulate), callable(swarmscout.sweep)
(True, True)
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

from ._version import __version__
from .errors import EngineError, ResultsError, ScenarioError, SwarmscoutError
from .scenario import Scenario, load_scenario, make_scenario

if TYPE_CHECKING:  # pragma: no cover
    from .metrics import summarize
    from .mission import Mission
    from .recording import record
    from .simulation import simulate
    from .sweeps import sweep

#: The callables exported here, and the modules that define them (loaded on first access).
_LAZY = {
    "Mission": "swarmscout.mission",
    "record": "swarmscout.recording",
    "simulate": "swarmscout.simulation",
    "summarize": "swarmscout.metrics",
    "sweep": "swarmscout.sweeps.runner",
}

__all__ = [
    "EngineError",
    "Mission",
    "ResultsError",
    "Scenario",
    "ScenarioError",
    "SwarmscoutError",
    "__version__",
    "load_scenario",
    "make_scenario",
    "record",
    "simulate",
    "summarize",
    "sweep",
]


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        value = getattr(importlib.import_module(_LAZY[name]), name)
        globals()[name] = value  # later look-ups find it directly
        return value
    raise AttributeError(f"module 'swarmscout' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
