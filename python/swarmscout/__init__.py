"""swarmscout: fast, faithful simulation of drone swarms that search for a target and
report it to a base station over multi-hop radio links."""

from __future__ import annotations

__version__ = "0.1.0"

from .errors import EngineError, ResultsError, ScenarioError, SwarmscoutError  # noqa: E402
from .scenario import Scenario, load_scenario, make_scenario  # noqa: E402

__all__ = [
    "EngineError",
    "ResultsError",
    "Scenario",
    "ScenarioError",
    "SwarmscoutError",
    "__version__",
    "load_scenario",
    "make_scenario",
]
