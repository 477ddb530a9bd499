"""The scenario: every parameter of one simulated mission, validated.

Defaults are the paper's (Section IV). Every reading that the paper leaves open
is a named field here (see ``docs/model.md``); the defaults are the reference
readings. A scenario is built once in Python, checked here, then handed to the
Rust engine, which runs it for many seeds.

>>> s = Scenario(drones=6, comm_range=500)
>>> s.effective_bs_range
500.0
>>> Scenario.model_validate({"drones": 0})
Traceback (most recent call last):
...
pydantic_core._pydantic_core.ValidationError: 1 validation error for Scenario
...
"""

from __future__ import annotations

import math
import tomllib
from pathlib import Path
from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from .errors import ScenarioError

PlannerName = Literal[
    "coverage", "connectivity", "static", "hybrid", "detect_then_deliver", "random_direction", "lawnmower"
]

#: Planners implemented in the Rust engine. Later planners register here too (docs/planners.md).
PLANNERS: tuple[str, ...] = (
    "coverage",
    "connectivity",
    "static",
    "hybrid",
    "detect_then_deliver",
    "random_direction",
    "lawnmower",
)

#: The `planner` value of a scenario whose planner is written in Python: such a scenario runs
#: only as ``simulate(scenario, ..., planner=obj)`` (see :mod:`swarmscout.planners`).
PYTHON_PLANNER = "python"


class Scenario(BaseModel):
    """One mission: the world, the team, the planner and the model readings.

    Lengths are in metres, times in seconds, speeds in metres per second.
    """

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)

    # --- world and team [paper] -------------------------------------------------
    planner: str = Field(
        "coverage",
        description="Path planner run by every drone: `coverage` (paper Fig. 1), "
        "`connectivity` (paper Fig. 2), `static` (drones placed uniformly at random, not moving), "
        "`hybrid` (a weighted blend of the first two, see hybrid_weight), `detect_then_deliver` "
        "(coverage until the drone knows of the target, then toward the BS), `random_direction` "
        "(no interaction), `lawnmower` (a boustrophedon sweep of one strip per drone), or `python` "
        "(a planner written in Python, passed as simulate(..., planner=obj)). See docs/planners.md.",
    )
    drones: int = Field(26, ge=1, le=1_000_000, description="Number of drones N_m (count).")
    area_side: float = Field(4000.0, gt=0, description="Side L of the square search area (m).")
    mission_time: float = Field(2500.0, gt=0, description="Mission (travel) time T (s).")
    speed: float = Field(
        5.0,
        gt=0,
        description="Drone speed V (m/s); with a `uniform*` speed model, the maximum V_m.",
    )
    sensing_range: float = Field(500.0, gt=0, description="Sensing disc radius r (m).")
    comm_range: float = Field(1000.0, gt=0, description="Drone-to-drone transmission range r_c (m).")
    bs_range: float | None = Field(
        None,
        gt=0,
        description="Drone-to-base-station link range r_bs (m); unset means equal to comm_range. [chosen]",
    )
    decision_period: float = Field(2.0, gt=0, description="Decision (sensing) period t_s (s).")
    time_step: float = Field(
        0.1, gt=0, description="Time increment t_i (s); decision_period must be a whole number of them. [chosen]"
    )
    altitude: float = Field(
        0.0,
        ge=0,
        description="Flight altitude h (m). 0 ignores it (2-D distances); otherwise it shortens the "
        "ground footprint of the sensing disc and of the link to the ground base station. [chosen]",
    )

    # --- readings the paper leaves open [chosen] --------------------------------
    speed_model: Literal["fixed", "uniform", "uniform_per_decision"] = Field(
        "fixed",
        description="`fixed`: every drone flies at `speed`; `uniform`: each drone draws its speed once "
        "from U[0, speed]; `uniform_per_decision`: redrawn at every decision. [chosen]",
    )
    initial_heading: Literal["uniform", "spread"] = Field(
        "uniform",
        description="Launch headings: `uniform` i.i.d. in [0, 2pi), or `spread` evenly 2pi/N apart "
        "with one random offset. [chosen]",
    )
    launch: Literal["bs", "uniform"] = Field(
        "bs",
        description="Where the drones start: above the base station (`bs`, the paper), or spread "
        "uniformly at random over the area (`uniform`, a pre-deployed swarm). [chosen]",
    )
    boundary_rule: Literal["resample", "reflect"] = Field(
        "resample",
        description="When the next step would leave the area: `resample` a uniform heading that stays "
        "inside (paper: 'a random direction toward A'), or `reflect` specularly. [chosen]",
    )
    boundary_resets_timer: bool = Field(
        False, description="Whether a boundary turn restarts the drone's decision timer. [chosen]"
    )
    decision_every: Literal["period", "increment"] = Field(
        "period",
        description="Planner decisions every `period` (t_s) or at every `increment` (t_i). [chosen]",
    )
    coverage_neighbor_range: Literal["comm", "sensing"] = Field(
        "comm",
        description="Coverage planner: neighbours are the drones within comm_range (`comm`) or "
        "within sensing_range (`sensing`). [chosen]",
    )
    repulsion_gain: float = Field(
        1.0, ge=0, description="Coverage planner: constant of the 1/d repulsion between drones (1/m). [chosen]"
    )
    predict_moves: Literal["all", "neighbors"] = Field(
        "all",
        description="Connectivity planner: the routing tables R+ and R_next move `all` drones "
        "forward, or only the deciding drone and its current `neighbors` (Table I). [chosen]",
    )
    predict_boundary: Literal["straight", "clip"] = Field(
        "straight",
        description="Connectivity planner: predicted positions run on `straight` lines, or are "
        "`clip`ped to the area. [chosen]",
    )
    next_hop_tie: Literal["nearest", "lowest_index"] = Field(
        "nearest",
        description="Routing: among neighbours one hop closer to the BS, the next hop is the "
        "`nearest` one or the one with the `lowest_index`. [chosen]",
    )
    last_contact_point: Literal["link_break", "neighbor_position"] = Field(
        "link_break",
        description="Connectivity planner: the pull points to where neighbour j will be when the "
        "link breaks (`link_break`), or to j's current position (`neighbor_position`). [chosen]",
    )
    info: Literal["sensed", "component"] = Field(
        "sensed",
        description="Who knows of the target: only drones that `sensed` it, or also every drone "
        "connected to one that knows (`component`, store-carry-forward). [chosen]",
    )
    target_start: Literal["zero", "fixed", "uniform"] = Field(
        "zero",
        description="When the target appears: at t = 0 (`zero`), at `target_start_time` "
        "(`fixed`), or uniformly in [0, T - t_d] (`uniform`). Times are measured from it. [chosen]",
    )
    target_start_time: float = Field(
        0.0, ge=0, description="Appearance time of the target with target_start = `fixed` (s). [chosen]"
    )
    detection: Literal["exact", "increment_end"] = Field(
        "exact",
        description="Detection instant: `exact` first entry of the sensing disc within an increment, "
        "or rounded up to the `increment_end`. [chosen]",
    )
    immediate_check: Literal["instant", "increment_end"] = Field(
        "instant",
        description="Immediate notification: a route at the detection `instant` (positions "
        "interpolated), or at the end of the detection increment. [chosen]",
    )

    # --- parameters of the planners beyond the paper (docs/planners.md) ----------------
    hybrid_weight: float = Field(
        0.5,
        ge=0,
        le=1,
        description="`hybrid` planner: weight w in [0, 1] of the coverage heading against the "
        "connectivity heading (dimensionless); 1 is exactly `coverage`, 0 exactly `connectivity`.",
    )
    random_turn_probability: float = Field(
        0.0,
        ge=0,
        le=1,
        description="`random_direction` planner: probability (per drone and decision) of turning to "
        "a new uniform heading; 0 flies straight, turned only by the boundary rule.",
    )

    # --- derived values -----------------------------------------------------------
    @property
    def effective_bs_range(self) -> float:
        """r_bs as used: bs_range, or comm_range when unset (m)."""
        return float(self.comm_range if self.bs_range is None else self.bs_range)

    @property
    def steps_per_decision(self) -> int:
        """t_s / t_i, a whole number."""
        return int(round(self.decision_period / self.time_step))

    @property
    def diagonal(self) -> float:
        return self.area_side * math.sqrt(2.0)

    @property
    def mean_speed(self) -> float:
        """E[V] of the speed model (m/s), as in the paper's Eq. (1)."""
        return self.speed if self.speed_model == "fixed" else self.speed / 2.0

    @model_validator(mode="after")
    def _check_consistency(self) -> "Scenario":
        if self.planner not in PLANNERS and self.planner != PYTHON_PLANNER:
            raise ValueError(
                f"planner: unknown planner `{self.planner}`; known: {', '.join(PLANNERS)}, "
                f"or `{PYTHON_PLANNER}` with simulate(..., planner=obj)"
            )
        ratio = self.decision_period / self.time_step
        if abs(ratio - round(ratio)) > 1e-9 * max(1.0, ratio) or round(ratio) < 1:
            raise ValueError(
                f"decision_period: `{self.decision_period}` s is not a whole number of time_step "
                f"`{self.time_step}` s (ratio {ratio:.6g}); choose t_s = k * t_i with k >= 1"
            )
        if self.time_step > self.mission_time:
            raise ValueError(
                f"time_step: `{self.time_step}` s is longer than mission_time `{self.mission_time}` s"
            )
        if self.speed * self.time_step >= self.area_side:
            raise ValueError(
                f"speed: one step of `{self.speed}` m/s x `{self.time_step}` s is longer than the area "
                f"side `{self.area_side}` m; the boundary rule cannot keep a drone inside"
            )
        if self.sensing_range >= self.diagonal:
            raise ValueError(
                f"sensing_range: `{self.sensing_range}` m covers the whole area (diagonal "
                f"{self.diagonal:.0f} m) from anywhere; use a range below the diagonal"
            )
        for name in ("comm_range", "bs_range"):
            value = getattr(self, name)
            if value is not None and value > 1000.0 * self.diagonal:
                raise ValueError(
                    f"{name}: `{value}` m is more than 1000 times the area's diagonal "
                    f"({self.diagonal:.0f} m); any range above the diagonal already links every pair"
                )
        if self.altitude >= self.sensing_range or self.altitude >= self.effective_bs_range:
            raise ValueError(
                f"altitude: `{self.altitude}` m must be below sensing_range ({self.sensing_range} m) "
                f"and the BS link range ({self.effective_bs_range} m), or nothing on the ground is reached"
            )
        if self.target_start == "fixed" and self.target_start_time >= self.mission_time:
            raise ValueError(
                f"target_start_time: `{self.target_start_time}` s is not before mission_time "
                f"`{self.mission_time}` s"
            )
        return self

    def to_engine(self) -> dict[str, Any]:
        """The plain dict the Rust engine reads (effective ranges resolved)."""
        d = self.model_dump()
        ground = lambda rng: math.sqrt(max(rng * rng - self.altitude * self.altitude, 0.0))  # noqa: E731
        d["sensing_range"] = ground(self.sensing_range)
        d["bs_range"] = ground(self.effective_bs_range)
        d["steps_per_decision"] = self.steps_per_decision
        d.pop("altitude")
        return d


# ------------------------------------------------------------------------------------
# Building scenarios from user input, with errors a person can act on.


def field_names() -> list[str]:
    return list(Scenario.model_fields)


def _allowed(field: str) -> str:
    info = Scenario.model_fields.get(field)
    if info is None:
        return ""
    ann = info.annotation
    args = getattr(ann, "__args__", None)
    if args and all(isinstance(a, str) for a in args):
        return "one of " + ", ".join(f"`{a}`" for a in args)
    if field == "planner":
        return "one of " + ", ".join(f"`{p}`" for p in (*PLANNERS, PYTHON_PLANNER))
    parts = []
    for m in info.metadata:
        for attr, sym in (("gt", ">"), ("ge", ">="), ("lt", "<"), ("le", "<=")):
            v = getattr(m, attr, None)
            if v is not None:
                parts.append(f"{sym} {v}")
    kind = getattr(ann, "__name__", str(ann))
    return f"a finite {kind}" + (" " + " and ".join(parts) if parts else "")


def _explain(err: ValidationError, source: str) -> ScenarioError:
    lines = []
    hints = []
    for e in err.errors():
        loc = ".".join(str(p) for p in e["loc"]) or "scenario"
        value = e.get("input")
        msg = e["msg"]
        if msg.startswith("Value error, "):
            msg = msg[len("Value error, ") :]
            lines.append(msg)
            continue
        if e["type"] == "extra_forbidden":
            lines.append(f"{loc}: unknown field `{loc}` (value `{value}`)")
            close = [f for f in field_names() if f.startswith(loc[:3])]
            hints.append("known fields: " + ", ".join(close or field_names()))
            continue
        shown = value if not isinstance(value, dict) else "{...}"
        lines.append(f"{loc}: `{shown}` is not allowed: {msg.lower()}")
        allowed = _allowed(loc)
        if allowed:
            hints.append(f"{loc} must be {allowed}")
    text = f"invalid scenario ({source}): " + "; ".join(lines)
    return ScenarioError(text, "; ".join(hints) if hints else None)


def make_scenario(data: dict[str, Any] | None = None, source: str = "arguments", **overrides: Any) -> Scenario:
    """Validate ``data`` (plus keyword overrides) into a :class:`Scenario`.

    Raises :class:`ScenarioError` naming the field, the value and what is allowed.
    """
    merged = dict(data or {})
    merged.update(overrides)
    for k, v in merged.items():
        if isinstance(v, float) and not math.isfinite(v):
            raise ScenarioError(
                f"invalid scenario ({source}): {k}: `{v}` is not a finite number",
                f"{k} must be {_allowed(k) or 'finite'}",
            )
    try:
        return Scenario.model_validate(merged)
    except ValidationError as err:
        raise _explain(err, source) from None


def read_toml(path: str | Path) -> dict[str, Any]:
    """Read a TOML file into a dict, with a clear error for a missing or malformed file."""
    p = Path(path)
    if not p.is_file():
        raise ScenarioError(f"scenario file `{p}` does not exist", "give the path of a .toml file")
    try:
        with p.open("rb") as fh:
            return tomllib.load(fh)
    except tomllib.TOMLDecodeError as err:
        raise ScenarioError(f"scenario file `{p}` is not valid TOML: {err}") from None
    except (OSError, UnicodeDecodeError) as err:
        raise ScenarioError(f"scenario file `{p}` cannot be read: {err}") from None


def load_scenario(path: str | Path, **overrides: Any) -> Scenario:
    """Load and validate a scenario TOML file (a flat table of field = value)."""
    data = read_toml(path)
    if "scenario" in data and isinstance(data["scenario"], dict) and len(data) == 1:
        data = data["scenario"]
    return make_scenario(data, source=str(path), **overrides)


def parse_assignment(text: str) -> tuple[str, Any]:
    """Parse one ``FIELD=VALUE`` override; VALUE is read as TOML, else as a bare string."""
    if "=" not in text:
        raise ScenarioError(f"--set `{text}` is not of the form FIELD=VALUE", "for example --set drones=6")
    key, raw = text.split("=", 1)
    key, raw = key.strip(), raw.strip()
    if not key:
        raise ScenarioError(f"--set `{text}` has no field name", "for example --set drones=6")
    try:
        value = tomllib.loads(f"v = {raw}")["v"]
    except tomllib.TOMLDecodeError:
        if raw.lower() in ("nan", "+nan", "-nan", "inf", "+inf", "-inf"):
            value = float(raw)
        else:
            value = raw
    return key, value


def parse_assignments(items: list[str] | None) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for item in items or []:
        k, v = parse_assignment(item)
        out[k] = v
    return out
