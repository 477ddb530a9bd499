"""The scenario: every parameter of one simulated mission, validated.

The fields are declared once, in the engine (``crates/swarmscout-core/src/config.rs``), and
[`Scenario`][swarmscout.Scenario] is built from that declaration ([`swarmscout.engine.schema`][swarmscout.engine.schema]): names,
types, defaults (the paper's, Section IV), units and descriptions. Every reading that the paper
leaves open is a named field (see ``docs/model.md``; the defaults are the reference readings).
Every check is the engine's too, so a scenario is refused with the same message however it
reaches the engine; this module keeps what is Python's own: TOML files and ``--set``
overrides, the altitude and its ground footprints, ``bs_range`` unset meaning ``comm_range``,
errors explained for a person, and the run request ([`RunRequest`][swarmscout.scenario.RunRequest]).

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
import numbers
import re
import tomllib
from collections.abc import Iterable
from dataclasses import dataclass
from functools import cache
from pathlib import Path
from typing import Annotated, Any, Literal

from pydantic import BaseModel, BeforeValidator, ConfigDict, Field, ValidationError, create_model, model_validator

from . import engine
from .errors import ScenarioError

#: Planners implemented in the Rust engine, as the engine lists them (docs/planners.md).
PLANNERS: tuple[str, ...] = tuple(engine.planners())

#: The `planner` value of a scenario whose planner is written in Python: such a scenario runs
#: only as ``simulate(scenario, ..., planner=obj)`` (see [`swarmscout.planners`][swarmscout.planners]).
PYTHON_PLANNER = "python"

#: The prefix of a planner named by its import path, ``python:package.module:Class``: the class
#: (or function, or object) is imported where the runs happen, instantiated without arguments
#: when it is a class, and run as ``simulate(..., planner=obj)`` runs it.
PYTHON_PATH_PREFIX = "python:"
_PYTHON_PATH = re.compile(r"^python:[A-Za-z_][\w.]*:[A-Za-z_][\w.]*$")

#: The entry point group under which installed packages register planners by name (a planner
#: crate built outside swarmscout, say: see docs/planners.md).
PLANNER_ENTRY_POINTS = "swarmscout.planners"


@cache
def registered_planners() -> dict[str, Any]:
    """The planners installed packages register (entry point group ``swarmscout.planners``):
    name -> entry point, without the names of built-in planners."""
    from importlib.metadata import entry_points

    return {ep.name: ep for ep in entry_points(group=PLANNER_ENTRY_POINTS) if ep.name not in (*PLANNERS, PYTHON_PLANNER)}


def is_outside_planner(name: str) -> bool:
    """Whether the ``planner`` field names a planner outside the engine: ``python``, an import
    path ``python:module:Class`` or a registered planner."""
    return name == PYTHON_PLANNER or name.startswith(PYTHON_PATH_PREFIX) or name in registered_planners()

#: The fields that are Python's own (not the engine's), with what they allow: the altitude,
#: which the engine never sees (the ranges it gets are ground footprints).
_OWN_ALLOWED = {"altitude": "a finite number >= 0, below sensing_range and the BS link range"}


def _not_bool_or_text(value: Any) -> Any:
    """A number field's value as given, unless it is a boolean or text: pydantic would read
    ``true`` as 1 and ``"35"`` as 35, and a scenario that says ``drones = true`` means no number."""
    if isinstance(value, bool) or getattr(getattr(value, "dtype", None), "kind", "") == "b":
        raise ValueError(f"{str(bool(value)).lower()} is a boolean, not a number")
    if isinstance(value, (str, bytes)):
        raise ValueError(f"{value!r} is text, not a number (write it without quotes)")
    return value


_Number = Annotated[float, BeforeValidator(_not_bool_or_text)]
_Whole = Annotated[int, BeforeValidator(_not_bool_or_text)]


def _annotation(field: dict[str, Any]) -> Any:
    """The Python type of a field of the engine's schema (numbers refuse booleans and text)."""
    kind = field["kind"]
    if kind == "choice":
        return Literal[tuple(field["choices"])]
    return {
        "number": _Number,
        "integer": _Whole,
        "bool": bool,
        "optional_number": _Number | None,
        "per_drone": list[_Number] | None,
        "text": str,
    }[kind]


def _description(field: dict[str, Any]) -> str:
    doc = field["doc"]
    if field["name"] == "planner":
        doc += " `python`: a planner written in Python, passed as simulate(..., planner=obj)."
    return f"{doc} [{field['source']}]"


def _fields() -> dict[str, Any]:
    """The pydantic fields of [`Scenario`][swarmscout.Scenario], from the engine's schema, in its order; the
    Python-own ``altitude`` after ``bs_range``, whose default here is unset (comm_range)."""
    out: dict[str, Any] = {}
    for f in engine.schema():
        name = f["name"]
        if name == "bs_range":
            out[name] = (_Number | None, Field(None, description=_description(f)))
            out["altitude"] = (
                _Number,
                Field(
                    0.0,
                    description="Flight altitude h (m). 0 ignores it (2-D distances); otherwise it shortens the "
                    "ground footprint of the sensing disc and of the link to the ground base station. [chosen]",
                ),
            )
            continue
        out[name] = (_annotation(f), Field(f["default"], description=_description(f), json_schema_extra=_json_bounds(f)))
    return out


def _json_bounds(field: dict[str, Any]) -> dict[str, Any]:
    """The field's unit and bounds for ``Scenario.model_json_schema()`` (editors of scenario
    files read them); the engine checks them, so pydantic is not given them to check."""
    out: dict[str, Any] = {"unit": field["unit"]} if field["unit"] else {}
    if field["kind"] in ("number", "integer", "optional_number"):
        if field["min"] is not None:
            out["minimum" if field["min_inclusive"] else "exclusiveMinimum"] = field["min"]
        if field["max"] is not None:
            out["maximum" if field["max_inclusive"] else "exclusiveMaximum"] = field["max"]
    return out


class _ScenarioChecks(BaseModel):
    """What [`Scenario`][swarmscout.Scenario] adds to the engine's fields: the derived values, the checks
    (each field and every check across fields by the engine; the altitude's here), and the
    engine's configuration."""

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)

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
    def _check(self) -> "_ScenarioChecks":
        # the engine checks every field and every rule across fields on the ranges as given
        # (before the altitude shortens them), then the altitude rule, which is Python's own
        # (a planner written in Python may react to detection: its own flag is checked by the run)
        self._check_planner_name()
        outside = is_outside_planner(self.planner)
        engine.check_config(engine.grouped(self.to_engine(ground=False)), True if outside else None)
        self._check_altitude()
        return self

    def _check_planner_name(self) -> None:
        name = self.planner
        if name.startswith(PYTHON_PATH_PREFIX) and not _PYTHON_PATH.match(name):
            raise ScenarioError(
                f"planner: `{name}` is not an import path of the form `python:package.module:Name`",
                "for example planner = \"python:mypkg.planners:MyPlanner\"",
                fields=["planner"], value=name, allowed=_allowed("planner"),
            )

    def _check_altitude(self) -> None:
        h = self.altitude
        if not h >= 0:
            raise ScenarioError(f"altitude: `{h}` must be a finite number >= 0", fields=["altitude"], value=str(h),
                                allowed=_OWN_ALLOWED["altitude"])
        if h >= self.sensing_range or h >= self.effective_bs_range:
            raise ScenarioError(
                f"altitude: `{h}` m must be below sensing_range ({self.sensing_range} m) "
                f"and the BS link range ({self.effective_bs_range} m), or nothing on the ground is reached",
                fields=["altitude", "sensing_range", "bs_range"], value=str(h), allowed=_OWN_ALLOWED["altitude"],
            )
        for v in self.drone_sensing_ranges or ():
            if v <= h:
                raise ScenarioError(
                    f"drone_sensing_ranges: `{v}` m must be above the altitude ({h} m)",
                    fields=["drone_sensing_ranges", "altitude"], value=str(v), allowed="above the altitude",
                )

    @property
    def log_distance_range(self) -> float:
        """Log-distance radio: where the median received power meets the threshold,
        ``d0 * 10 ** ((P_t - PL0 - P_th) / (10 n))`` (m); the disc radius when sigma = 0."""
        margin = self.tx_power_dbm - self.path_loss_ref_db - self.rx_threshold_dbm
        try:
            return float(self.path_loss_ref_distance * 10.0 ** (margin / (10.0 * self.path_loss_exponent)))
        except OverflowError:
            return math.inf

    def to_engine(self, ground: bool = True) -> dict[str, Any]:
        """The flat fields the Rust engine reads: bs_range resolved, and (``ground``) every
        range the ground footprint that the altitude leaves of it."""
        d = self.model_dump()
        h = d.pop("altitude")
        d["bs_range"] = self.effective_bs_range
        if ground and h != 0:
            # without altitude a range is its own ground footprint (also where r * r underflows)
            foot = lambda rng: math.sqrt(max(rng * rng - h * h, 0.0))  # noqa: E731
            d["sensing_range"] = foot(self.sensing_range)
            d["bs_range"] = foot(self.effective_bs_range)
            if self.drone_sensing_ranges is not None:
                d["drone_sensing_ranges"] = [foot(r) for r in self.drone_sensing_ranges]
        return d


#: One mission: the world, the team, the planner and the model readings; lengths in metres,
#: times in seconds, speeds in metres per second. Its fields are the engine's schema
#: (``swarmscout fields``, docs/fields.md), built here from it.
Scenario = create_model("Scenario", __base__=_ScenarioChecks, __module__=__name__, **_fields())
Scenario.__doc__ = """One mission: the world, the team, the planner and the model readings.

Lengths are in metres, times in seconds, speeds in metres per second. The fields, their
defaults (the paper's), bounds and meanings are declared once, in the engine; see
``swarmscout fields`` or docs/fields.md.
"""


# ------------------------------------------------------------------------------------
# The field reference: `swarmscout fields` and docs/fields.md, from the engine's schema


def field_reference() -> list[dict[str, Any]]:
    """One row per scenario field, in [`Scenario`][swarmscout.Scenario]'s order: ``name``, ``group``, ``kind``,
    ``unit``, ``default``, ``allowed``, ``source`` and ``doc``, as the engine declares them (the
    altitude, Python's own, as this module does)."""
    by_name = {f["name"]: f for f in engine.schema()}
    rows = []
    for name, info in Scenario.model_fields.items():
        f = by_name.get(name)
        if f is None:  # the altitude
            f = {"name": name, "group": "python", "kind": "number", "unit": "m", "source": "chosen",
                 "doc": (info.description or "").removesuffix(" [chosen]")}
        rows.append({
            "name": name, "group": f["group"] or "-", "kind": f["kind"], "unit": f["unit"],
            "default": info.default, "allowed": _allowed(name), "source": f["source"], "doc": f["doc"],
        })
    return rows


def _toml(value: Any) -> str:
    if value is None:
        return "unset"
    if isinstance(value, bool):
        return str(value).lower()
    return f'"{value}"' if isinstance(value, str) else repr(value)


def fields_markdown() -> str:
    """The field reference as the Markdown page docs/fields.md (a test keeps that page current)."""
    lines = [
        "# Scenario fields",
        "",
        "Every field of a scenario: its TOML key (and `--set` name), its group in the engine, unit,",
        "default (the paper's scenario), what it allows, and whether the paper states it (`paper`),",
        "swarmscout chose the reading (`chosen`, see [model.md](model.md)), it is a realism option",
        "beyond the paper (`realism`, see [realism.md](realism.md)) or a parameter of a planner",
        "beyond the paper's two (`planner`, see [planners.md](planners.md)).",
        "",
        "This page is generated from the engine's declaration of the fields",
        "(`crates/swarmscout-core/src/config.rs`) by `swarmscout fields --markdown`; a test fails",
        "when it is stale.",
        "",
        "| field | group | unit | default | allowed | source | meaning |",
        "| --- | --- | --- | --- | --- | --- | --- |",
    ]
    esc = lambda t: str(t).replace("|", "\\|")  # noqa: E731
    for r in field_reference():
        lines.append(
            f"| `{r['name']}` | {r['group']} | {r['unit'] or '-'} | `{_toml(r['default'])}` | {esc(r['allowed'])} "
            f"| {r['source']} | {esc(r['doc'])} |"
        )
    return "\n".join(lines) + "\n"


# ------------------------------------------------------------------------------------
# Building scenarios from user input, with errors a person can act on.


def field_names() -> list[str]:
    """The names of every scenario field, in the model's order (the TOML keys)."""
    return list(Scenario.model_fields)


@cache
def _allowed_by_field() -> dict[str, str]:
    out = {f["name"]: f["allowed"] for f in engine.schema()}
    names = (*PLANNERS, *sorted(registered_planners()), PYTHON_PLANNER)
    out["planner"] = "one of " + ", ".join(f"`{p}`" for p in names) + ", or `python:package.module:Name`"
    out["bs_range"] = out["bs_range"].replace("a finite number", "a finite number (or unset: comm_range)")
    return out | _OWN_ALLOWED


def _allowed(field: str) -> str:
    """What ``field`` allows, in words, as the engine's schema says (empty if not a field)."""
    return _allowed_by_field().get(field, "")


def _explain(err: ValidationError, source: str) -> ScenarioError:
    lines = []
    hints = []
    fields: list[str] = []
    first: ScenarioError | None = None
    for e in err.errors():
        loc = ".".join(str(p) for p in e["loc"]) or "scenario"
        value = e.get("input")
        cause = (e.get("ctx") or {}).get("error")
        if isinstance(cause, ScenarioError):  # the engine's check (or the altitude's)
            lines.append(cause.message)
            # a check across fields says what it allows; a field's own check, its bounds
            cross = len(cause.fields) > 1 and cause.allowed
            allowed = cause.allowed if cross else _allowed(cause.field or "") or cause.allowed
            hints.append(cause.hint or (allowed if cross else f"{cause.field} must be {allowed}" if allowed else ""))
            fields.extend(cause.fields)
            first = first or cause
            continue
        fields.append(loc)
        if e["type"] == "extra_forbidden":
            lines.append(f"{loc}: unknown field `{loc}` (value `{_shown(value)}`)")
            close = [f for f in field_names() if f.startswith(loc[:3])]
            hints.append("known fields: " + ", ".join(close or field_names()))
            continue
        msg = e["msg"].removeprefix("Value error, ")
        lines.append(f"{loc}: `{_shown(value)}` is not allowed: {msg.lower()}")
        allowed = _allowed(loc)
        if allowed:
            hints.append(f"{loc} must be {allowed}")
    text = f"invalid scenario ({source}): " + "; ".join(lines)
    hint = "; ".join(h for h in hints if h) or None
    return ScenarioError(
        text, hint, fields=fields, value=first.value if first else None, allowed=first.allowed if first else None
    )


def _shown(value: Any, limit: int = 60) -> str:
    """A user's value as an error shows it: ``{...}`` for a table, cut to ``limit`` characters."""
    text = "{...}" if isinstance(value, dict) else str(value)
    return text if len(text) <= limit else text[:limit] + "..."


def explain_validation(err: ValidationError, source: str) -> ScenarioError:
    """A pydantic error about a Scenario as a [`ScenarioError`][swarmscout.errors.ScenarioError] naming each field."""
    return _explain(err, source)


def make_scenario(data: dict[str, Any] | None = None, source: str = "arguments", **overrides: Any) -> Scenario:
    """Validate ``data`` (plus keyword overrides) into a [`Scenario`][swarmscout.Scenario].

    Raises [`ScenarioError`][swarmscout.errors.ScenarioError] naming the field, the value and what is allowed.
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
    if p.is_dir():
        raise ScenarioError(f"scenario file `{p}` is a folder", "give the path of a .toml file in it")
    if not p.is_file():
        raise ScenarioError(f"scenario file `{p}` does not exist", "give the path of a .toml file")
    try:
        size = p.stat().st_size
        if size > MAX_TOML_BYTES:
            raise ScenarioError(f"scenario file `{p}` is {size} bytes, more than a scenario or sweep needs",
                                f"scenario and sweep files are at most {MAX_TOML_BYTES // 2**20} MiB")
        with p.open("rb") as fh:
            data = tomllib.load(fh)
    except tomllib.TOMLDecodeError as err:
        raise ScenarioError(f"scenario file `{p}` is not valid TOML: {err}") from None
    except ScenarioError:
        raise
    except ValueError as err:  # a whole number of thousands of digits
        raise ScenarioError(f"scenario file `{p}` holds a value that cannot be read: {err}") from None
    except RecursionError:
        raise ScenarioError(f"scenario file `{p}` nests its values too deeply to read",
                            f"no value nests deeper than {MAX_NESTING} lists or tables") from None
    except (OSError, UnicodeDecodeError) as err:
        raise ScenarioError(f"scenario file `{p}` cannot be read: {err}") from None
    check_nesting(data, f"scenario file `{p}`")
    return data


#: The largest scenario or sweep file read (per-drone lists of 10,000 drones take well under 1 MiB).
MAX_TOML_BYTES = 8 * 2**20

#: The deepest a TOML value may nest lists and tables (a sweep's list of per-drone lists is 3).
MAX_NESTING = 16


def check_nesting(value: Any, source: str) -> None:
    """Refuse a value that nests lists or tables deeper than [`MAX_NESTING`][swarmscout.scenario.MAX_NESTING]
    (looked at without recursion, so that no depth can overflow Python's stack)."""
    stack = [(value, 0)]
    while stack:
        v, depth = stack.pop()
        if isinstance(v, (list, dict)):
            if depth >= MAX_NESTING:
                raise ScenarioError(f"{source}: a value nests lists or tables more than {MAX_NESTING} deep",
                                    "scenario and sweep values are numbers, strings, lists of them or tables")
            stack.extend((x, depth + 1) for x in (v.values() if isinstance(v, dict) else v))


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
        check_nesting(value, f"--set {key}")
    except RecursionError:
        raise ScenarioError(f"--set {key}: the value nests too deeply to read",
                            f"no value nests deeper than {MAX_NESTING} lists or tables") from None
    except tomllib.TOMLDecodeError:
        if raw.lower() in ("nan", "+nan", "-nan", "inf", "+inf", "-inf"):
            value = float(raw)
        else:
            value = raw
    except ScenarioError:
        raise
    except ValueError as err:  # a whole number of thousands of digits
        raise ScenarioError(f"--set {key}: the value cannot be read: {err}") from None
    return key, value


def parse_assignments(items: list[str] | None) -> dict[str, Any]:
    """``FIELD=VALUE`` strings (the CLI's ``--set``) as a dict of field overrides."""
    out: dict[str, Any] = {}
    for item in items or []:
        k, v = parse_assignment(item)
        out[k] = v
    return out


# ------------------------------------------------------------------------------------------
# The arguments of a run: seed, number of runs, target durations


#: Largest seed the engine accepts (seeds are unsigned 64-bit integers).
MAX_SEED = 2**64 - 1


def check_seed(seed: Any, name: str = "seed") -> int:
    """``seed`` (or another run index, named ``name``) as an int, or a [`ScenarioError`][swarmscout.errors.ScenarioError]
    (numpy integers are accepted)."""
    if isinstance(seed, bool) or not isinstance(seed, numbers.Integral) or not 0 <= int(seed) <= MAX_SEED:
        raise ScenarioError(f"{name}: `{seed}` is not allowed", f"{name} is an integer from 0 to {MAX_SEED}")
    return int(seed)


def check_runs(runs: Any, name: str = "runs") -> int:
    """``runs`` (a whole number >= 1) as an int, or a [`ScenarioError`][swarmscout.errors.ScenarioError] naming ``name``."""
    if isinstance(runs, bool) or not isinstance(runs, numbers.Integral) or not 1 <= int(runs) <= MAX_SEED:
        raise ScenarioError(f"{name}: `{runs}` is not allowed", f"{name} must be a whole number from 1 to {MAX_SEED}")
    return int(runs)


def check_durations(target_durations: Iterable[Any], name: str = "target durations") -> list[float]:
    """The target durations t_d (s) as floats, each finite and > 0, at least one (``name``:
    the argument's name in errors)."""
    if isinstance(target_durations, (str, bytes)) or not isinstance(target_durations, Iterable):
        raise ScenarioError(f"{name}: `{_shown(target_durations)}` is not a list of numbers",
                            "give t_d values in seconds, e.g. [300, 1200]", fields=[name])
    out = []
    for td in target_durations:
        try:  # a number, or its text (the command line's --td)
            if isinstance(td, bool) or not isinstance(td, (numbers.Real, str)):
                raise TypeError
            v = float(td)
        except (TypeError, ValueError):
            raise ScenarioError(f"target duration: `{_shown(td)}` is not a number", "t_d is in seconds, > 0", fields=[name]) from None
        if not math.isfinite(v) or v <= 0:
            raise ScenarioError(f"target duration: `{td}` is not allowed", "t_d must be a finite number of seconds > 0",
                                fields=[name], value=str(td))
        out.append(v)
    if not out:
        raise ScenarioError(f"{name}: the list is empty", "give at least one t_d, e.g. --td 300,1200,2400", fields=[name])
    return out


@dataclass(frozen=True)
class RunRequest:
    """What a caller asks the engine to run, checked: runs ``first_run .. first_run + runs - 1``
    of ``scenario`` with ``seed``, for each of ``target_durations`` (``(None,)`` when the
    target's start does not depend on t_d: one pass serves every t_d), on ``threads`` threads
    (0: all cores). Built by [`check`][swarmscout.scenario.RunRequest.check], the one place where a run request is checked;
    [`swarmscout.limits`][swarmscout.limits] sizes it."""

    scenario: Scenario
    runs: int
    seed: int
    first_run: int
    target_durations: tuple[float | None, ...]
    threads: int = 0
    #: For a planner written in Python, whether it reacts to detection; None for the
    #: scenario's built-in planner.
    external: bool | None = None

    @classmethod
    def check(
        cls,
        scenario: Scenario,
        runs: Any = 1,
        seed: Any = 0,
        *,
        first_run: Any = 0,
        target_durations: Iterable[Any] | None = None,
        threads: int = 0,
        external: bool | None = None,
        run_name: str = "first_run",
        duration_name: str = "target_durations",
    ) -> RunRequest:
        """Check every argument (types here, the rest by the engine) and return the request.
        ``run_name`` and ``duration_name`` are the argument names the errors use. A planner
        named outside the engine and not given (``external`` None) is checked when it runs,
        with its own abilities; here as one that does not react to detection."""
        if external is None and is_outside_planner(scenario.planner):
            external = False
        runs = check_runs(runs)
        seed = check_seed(seed)
        first_run = check_seed(first_run, run_name)
        if scenario.target_start != "uniform":
            durations: tuple[float | None, ...] = (None,)
            if target_durations is not None:
                check_durations(target_durations, duration_name)
        elif target_durations is None:
            durations = (None,)  # refused by the engine's check, which says what to give
        else:
            durations = tuple(check_durations(target_durations, duration_name))
        engine.check_request(engine.engine_config(scenario), first_run, runs, list(durations), external)
        return cls(scenario, runs, seed, first_run, durations, threads, external)

    @classmethod
    def one_run(cls, scenario: Scenario, seed: Any, run: Any, target_duration: Any) -> tuple[RunRequest, float | None]:
        """The request of run ``run`` alone (a [`Mission`][swarmscout.Mission], a recording), checked
        with the argument names ``run`` and ``target_duration``; and that duration as a float
        (None if not given)."""
        req = cls.check(scenario, 1, seed, first_run=run, run_name="run", duration_name="target_duration",
                        target_durations=None if target_duration is None else [target_duration])
        return req, None if target_duration is None else float(target_duration)
