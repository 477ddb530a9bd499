"""Sweeps: a scenario in which some fields hold lists, run for every combination.

A sweep file is TOML::

    [sweep]
    name = "planners"            # optional
    runs = 2000                  # runs per point
    seed = 1                     # the same seed for every point (see below)
    target_durations = [500, 1000, 2500]
    task_runs = 250              # optional: runs per task (resume granularity)

    [scenario]                   # any Scenario field; a list means "vary"
    planner = ["coverage", "connectivity"]
    drones = [6, 16, 26]
    comm_range = 1000

    [[zip]]                      # optional: lists varied together, pairwise
    sensing_range = [250, 500]
    altitude = [0, 100]

**Point order.** The points are the cartesian product of the varied fields, in the order the
fields appear in ``[scenario]``, followed by each ``[[zip]]`` group (its lists are paired, not
crossed). As in nested ``for`` loops, the first varied field is the outermost loop and the last
one changes fastest. Point ``i`` is the ``i``-th combination; this order is stable.

**Common random numbers.** Every point uses the same ``seed``, and run ``r`` of every point
uses the random stream derived from ``(seed, r)`` only. The random draws (target position,
launch headings, ...) are therefore shared between points wherever the scenarios consume them
alike: the planners are compared on the same targets, which narrows the confidence interval of
their *difference*. Change ``seed`` to get independent replications.

[`swarmscout.sweep`][swarmscout.sweep] ([`swarmscout.sweeps.runner`][swarmscout.sweeps.runner]) runs every point (see
[`swarmscout.sweeps.backends`][swarmscout.sweeps.backends] for the backends) and returns a ``SweepResult``; with
``out=DIR`` it writes resumable results (see ``docs/scaling.md``).
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping

from ..errors import ScenarioError
from ..scenario import Scenario, field_names, make_scenario, read_toml

#: Keys allowed in the ``[sweep]`` table.
SWEEP_KEYS = ("name", "runs", "seed", "target_durations", "task_runs")
#: Fields whose value is itself a list (one value per drone): in a sweep, such a list is one
#: value, and a list of lists varies the field.
LIST_FIELDS = frozenset(
    name for name, info in Scenario.model_fields.items() if "list" in str(info.annotation)
)
#: Default number of runs per task.
DEFAULT_TASK_RUNS = 250
#: Version of the on-disk layout and of the fingerprint recipe.
FORMAT = 1
#: Scenario fields added after results folders were first written, with their defaults: a
#: field at its default is left out of the fingerprint, so that a folder written before the
#: field existed (whose records the default reproduces bit for bit) still resumes and extends.
LATER_FIELDS: dict[str, Any] = {"tc_senders": "all"}


def without_later_defaults(scenario: Mapping[str, Any]) -> dict[str, Any]:
    """A scenario's fields (as ``model_dump(mode="json")`` gives them) without those of
    ``LATER_FIELDS`` at their defaults: what a results folder's fingerprint and its task files
    are compared by."""
    return {k: v for k, v in scenario.items() if k not in LATER_FIELDS or v != LATER_FIELDS[k]}


@dataclass(frozen=True)
class SweepPoint:
    """One combination of a sweep: its index, its scenario and the values of the varied fields."""

    index: int
    scenario: Scenario
    params: dict[str, Any]


@dataclass(frozen=True)
class Sweep:
    """A validated sweep: settings, fixed fields, varied axes and the expanded points."""

    name: str
    runs: int
    seed: int
    target_durations: tuple[float, ...]
    fixed: dict[str, Any]
    axes: dict[str, list[Any]]
    zips: tuple[dict[str, list[Any]], ...]
    points: tuple[SweepPoint, ...]
    task_runs: int | None = None
    source: str = "sweep"

    @property
    def varied(self) -> list[str]:
        """The varied fields, in point order (the columns added to the per-run table)."""
        return list(self.axes) + [f for z in self.zips for f in z]

    def with_settings(self, runs: int | None = None, seed: int | None = None) -> "Sweep":
        """A copy with ``runs`` and/or ``seed`` replaced (validated)."""
        data = self.to_dict()
        if runs is not None:
            data["sweep"]["runs"] = runs
        if seed is not None:
            data["sweep"]["seed"] = seed
        return parse_sweep(data, source=self.source)

    def fingerprint(self) -> str:
        """SHA-256 of what determines the results: the resolved points, seed and t_d list.

        ``runs``, ``task_runs`` and ``name`` are left out on purpose: a results folder can be
        extended to more runs, or resumed with another task size, and keep its results.
        """
        payload = {
            "format": FORMAT,
            "seed": self.seed,
            "target_durations": list(self.target_durations),
            "points": [without_later_defaults(p.scenario.model_dump(mode="json")) for p in self.points],
        }
        blob = json.dumps(payload, sort_keys=True, separators=(",", ":")).encode()
        return hashlib.sha256(blob).hexdigest()

    def to_dict(self) -> dict[str, Any]:
        """The resolved sweep as a TOML-shaped dict (every scenario field written out)."""
        settings: dict[str, Any] = {
            "name": self.name,
            "runs": self.runs,
            "seed": self.seed,
            "target_durations": list(self.target_durations),
        }
        if self.task_runs is not None:
            settings["task_runs"] = self.task_runs
        scenario = {k: v for k, v in self.fixed.items() if v is not None}
        scenario.update(self.axes)
        out: dict[str, Any] = {"sweep": settings, "scenario": scenario}
        if self.zips:
            out["zip"] = [dict(z) for z in self.zips]
        return out

    def to_toml(self) -> str:
        """The resolved sweep as TOML text (loads back to the same sweep)."""
        d = self.to_dict()
        parts = ["[sweep]", _toml_table(d["sweep"]), "", "[scenario]", _toml_table(d["scenario"])]
        for z in d.get("zip", []):
            parts += ["", "[[zip]]", _toml_table(z)]
        return "\n".join(parts) + "\n"

    def to_json(self) -> dict[str, Any]:
        """The resolved sweep plus every point's full scenario and the fingerprint."""
        d = self.to_dict()
        d["fingerprint"] = self.fingerprint()
        d["points"] = [
            {"point": p.index, "params": p.params, "scenario": p.scenario.model_dump(mode="json")}
            for p in self.points
        ]
        return d


# ------------------------------------------------------------------------------------------
# Parsing and validation


def _toml_value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, float)):
        return repr(v)
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    raise TypeError(f"cannot write {v!r} as TOML")


def _toml_table(d: Mapping[str, Any]) -> str:
    return "\n".join(f"{k} = {_toml_value(v)}" for k, v in d.items())


def _check_int(value: Any, key: str, source: str, minimum: int, maximum: int = 2**63 - 1) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or not minimum <= value <= maximum:
        raise ScenarioError(
            f"invalid sweep ({source}): sweep.{key}: `{value}` is not allowed",
            f"sweep.{key} must be a whole number >= {minimum}",
        )
    return value


def _check_durations(value: Any, source: str) -> tuple[float, ...]:
    hint = "sweep.target_durations must be a non-empty list of distinct positive times (s), e.g. [500, 1000]"
    if value is None:
        raise ScenarioError(f"invalid sweep ({source}): sweep.target_durations is missing", hint)
    items = value if isinstance(value, list) else [value]
    if not items:
        raise ScenarioError(f"invalid sweep ({source}): sweep.target_durations is an empty list", hint)
    out = []
    for v in items:
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v <= 0:
            raise ScenarioError(f"invalid sweep ({source}): sweep.target_durations: `{v}` is not allowed", hint)
        out.append(float(v))
    if len(set(out)) != len(out):
        raise ScenarioError(f"invalid sweep ({source}): sweep.target_durations `{items}` has duplicates", hint)
    return tuple(out)


def _as_number(v: Any) -> Any:
    """``v`` with its numbers as floats (booleans are not numbers), for comparing values."""
    if isinstance(v, list):
        return [_as_number(x) for x in v]
    return float(v) if isinstance(v, (int, float)) and not isinstance(v, bool) else v


def _check_axis(name: str, values: list[Any], where: str, source: str) -> list[Any]:
    if name not in field_names():
        close = [f for f in field_names() if f.startswith(name[:3])]
        raise ScenarioError(
            f"invalid sweep ({source}): {where}: unknown field `{name}` (value `{values}`)",
            "known fields: " + ", ".join(close or field_names()),
        )
    if not values:
        raise ScenarioError(
            f"invalid sweep ({source}): {where}.{name} is an empty list",
            f"give at least one value, e.g. {name} = [a, b], or a single value to keep it fixed",
        )
    for v in values:
        if isinstance(v, list) and name in LIST_FIELDS:
            continue  # one per-drone list among the values of a varied per-drone field
        if isinstance(v, (list, dict)):
            raise ScenarioError(
                f"invalid sweep ({source}): {where}.{name}: `{v}` is a nested list or table",
                f"{name} takes a single value, or a flat list of values to vary",
            )
    # 4 and 4.0 are one value (the scenario reads both as 4): compare numbers as numbers
    seen = [json.dumps(_as_number(v), sort_keys=True) for v in values]
    if len(set(seen)) != len(seen):
        raise ScenarioError(
            f"invalid sweep ({source}): {where}.{name}: `{values}` repeats a value",
            "each value of a varied field must appear once",
        )
    return list(values)


def _parse_settings(data: Mapping[str, Any], source: str) -> tuple[str, int, int, int | None, tuple[float, ...]]:
    """The ``[sweep]`` table: (name, runs, seed, task_runs, target durations), checked."""
    settings = data.get("sweep", {})
    if not isinstance(settings, dict):
        raise ScenarioError(f"invalid sweep ({source}): `sweep` must be a table", "write a [sweep] table")
    for k in settings:
        if k not in SWEEP_KEYS:
            raise ScenarioError(
                f"invalid sweep ({source}): sweep.{k}: unknown setting (value `{settings[k]}`)",
                "[sweep] takes " + ", ".join(SWEEP_KEYS) + "; scenario fields go in [scenario]",
            )
    if "runs" not in settings:
        raise ScenarioError(f"invalid sweep ({source}): sweep.runs is missing", "for example runs = 2000")
    runs = _check_int(settings["runs"], "runs", source, 1)
    seed = _check_int(settings.get("seed", 0), "seed", source, 0, 2**64 - 1)
    task_runs = settings.get("task_runs")
    if task_runs is not None:
        task_runs = _check_int(task_runs, "task_runs", source, 1)
    durations = _check_durations(settings.get("target_durations"), source)
    name = settings.get("name", Path(source).stem if source.endswith(".toml") else "sweep")
    if not isinstance(name, str):
        raise ScenarioError(f"invalid sweep ({source}): sweep.name: `{name}` is not a string")
    return name, runs, seed, task_runs, durations


def _parse_scenario_table(
    data: Mapping[str, Any], source: str
) -> tuple[dict[str, Any], dict[str, Any], dict[str, list[Any]]]:
    """The ``[scenario]`` table, split into (table, fixed values, varied axes)."""
    table = data.get("scenario", {})
    if not isinstance(table, dict):
        raise ScenarioError(f"invalid sweep ({source}): `scenario` must be a table", "write a [scenario] table")
    fixed: dict[str, Any] = {}
    axes: dict[str, list[Any]] = {}
    for k, v in table.items():
        if k in LIST_FIELDS and isinstance(v, list) and not any(isinstance(x, list) for x in v):
            fixed[k] = v  # a per-drone list is one value; a list of such lists varies it
        elif isinstance(v, list):
            axes[k] = _check_axis(k, v, "scenario", source)
        elif isinstance(v, dict):
            raise ScenarioError(
                f"invalid sweep ({source}): scenario.{k} is a table", f"{k} takes a value or a list of values"
            )
        else:
            fixed[k] = v
    return table, fixed, axes


def _parse_zip(z: Any, where: str, taken: set[str], source: str) -> dict[str, list[Any]]:
    """One ``[[zip]]`` table: equally long lists of fields not set elsewhere (added to ``taken``)."""
    if not isinstance(z, dict) or not z:
        raise ScenarioError(f"invalid sweep ({source}): {where} must be a non-empty table of lists")
    group: dict[str, list[Any]] = {}
    for k, v in z.items():
        if not isinstance(v, list):
            raise ScenarioError(
                f"invalid sweep ({source}): {where}.{k}: `{v}` is not a list",
                "every field of a [[zip]] table is a list; fixed values go in [scenario]",
            )
        if k in taken:
            raise ScenarioError(
                f"invalid sweep ({source}): {where}.{k} is set twice (also in [scenario] or another [[zip]])"
            )
        taken.add(k)
        group[k] = _check_axis(k, v, where, source)
    lengths = {k: len(v) for k, v in group.items()}
    if len(set(lengths.values())) != 1:
        raise ScenarioError(
            f"invalid sweep ({source}): {where}: paired lists differ in length {lengths}",
            "the lists of one [[zip]] table are paired element by element and must be equally long",
        )
    return group


def _parse_zips(data: Mapping[str, Any], table: dict[str, Any], source: str) -> list[dict[str, list[Any]]]:
    """Every ``[[zip]]`` table, in order."""
    raw_zips = data.get("zip", [])
    if isinstance(raw_zips, dict):
        raw_zips = [raw_zips]
    if not isinstance(raw_zips, list):
        raise ScenarioError(f"invalid sweep ({source}): `zip` must be [[zip]] tables")
    taken = set(table)
    return [_parse_zip(z, f"zip[{i}]", taken, source) for i, z in enumerate(raw_zips)]


def _check_fixed_fields(fixed: dict[str, Any], source: str) -> None:
    for k, v in fixed.items():
        if k not in field_names():
            close = [f for f in field_names() if f.startswith(k[:3])]
            raise ScenarioError(
                f"invalid sweep ({source}): scenario: unknown field `{k}` (value `{v}`)",
                "known fields: " + ", ".join(close or field_names()),
            )


def parse_sweep(data: Mapping[str, Any], source: str = "sweep") -> Sweep:
    """Validate a TOML-shaped sweep dict into a [`Sweep`][swarmscout.sweeps.spec.Sweep] (points expanded and checked).

    Raises [`ScenarioError`][swarmscout.errors.ScenarioError] naming the table, field and value; for a value that is bad
    only in combination, the message names the point and its varied values.
    """
    unknown = [k for k in data if k not in ("sweep", "scenario", "zip")]
    if unknown:
        raise ScenarioError(
            f"invalid sweep ({source}): unknown top-level table `{unknown[0]}`",
            "a sweep file has a [sweep] table, a [scenario] table and optional [[zip]] tables",
        )
    name, runs, seed, task_runs, durations = _parse_settings(data, source)
    table, fixed, axes = _parse_scenario_table(data, source)
    zips = _parse_zips(data, table, source)
    _check_fixed_fields(fixed, source)

    points = _expand(fixed, axes, zips, source)
    varied = set(axes) | {k for z in zips for k in z}
    resolved_fixed = {k: v for k, v in points[0].scenario.model_dump().items() if k not in varied}
    return Sweep(
        name=name,
        runs=runs,
        seed=seed,
        target_durations=durations,
        fixed=resolved_fixed,
        axes=axes,
        zips=tuple(zips),
        points=tuple(points),
        task_runs=task_runs,
        source=source,
    )


def _expand(
    fixed: dict[str, Any], axes: dict[str, list[Any]], zips: list[dict[str, list[Any]]], source: str
) -> list[SweepPoint]:
    from .. import limits

    dims: list[list[dict[str, Any]]] = [[{k: v} for v in vals] for k, vals in axes.items()]
    for z in zips:
        n = len(next(iter(z.values())))
        dims.append([{k: vals[i] for k, vals in z.items()} for i in range(n)])
    limits.check_points(math.prod(len(d) for d in dims), f"{source}: the lists of [scenario] and [[zip]]")
    points = []
    for i, combo in enumerate(itertools.product(*dims)):
        raw: dict[str, Any] = {}
        for part in combo:
            raw.update(part)
        label = ", ".join(f"{k}={v!r}" for k, v in raw.items())
        where = f"{source}, point {i}" + (f": {label}" if label else "")
        scenario = make_scenario({**fixed, **raw}, source=where)
        params = {k: getattr(scenario, k) for k in raw}
        points.append(SweepPoint(index=i, scenario=scenario, params=params))
    return points


def expand(sweep_dict: Mapping[str, Any], source: str = "sweep") -> list[SweepPoint]:
    """The points of a sweep, in the documented order (see the module docstring).

    ``sweep_dict`` is a TOML-shaped dict (``{"sweep": ..., "scenario": ..., "zip": [...]}``) or
    just a scenario table (then ``[sweep]`` settings are not needed).
    """
    if "scenario" not in sweep_dict and "sweep" not in sweep_dict and "zip" not in sweep_dict:
        sweep_dict = {"sweep": {"runs": 1, "target_durations": [1.0]}, "scenario": dict(sweep_dict)}
    return list(parse_sweep(sweep_dict, source=source).points)


def load_sweep(path: str | Path, runs: int | None = None, seed: int | None = None) -> Sweep:
    """Read and validate a sweep TOML file; ``runs``/``seed`` override the file's values."""
    data = read_toml(path)
    settings = dict(data.get("sweep", {})) if isinstance(data.get("sweep", {}), dict) else data.get("sweep")
    if isinstance(settings, dict):
        if runs is not None:
            settings["runs"] = runs
        if seed is not None:
            settings["seed"] = seed
        data = {**data, "sweep": settings}
    return parse_sweep(data, source=str(path))


def as_sweep(sweep_or_path: "Sweep | Mapping[str, Any] | str | Path", runs: int | None = None, seed: int | None = None) -> Sweep:
    """A [`Sweep`][swarmscout.sweeps.spec.Sweep] from a Sweep, a TOML-shaped dict or a path, with overrides applied."""
    if isinstance(sweep_or_path, Sweep):
        return sweep_or_path.with_settings(runs, seed) if runs is not None or seed is not None else sweep_or_path
    if isinstance(sweep_or_path, Mapping):
        data = dict(sweep_or_path)
        settings = dict(data.get("sweep", {}))
        if runs is not None:
            settings["runs"] = runs
        if seed is not None:
            settings["seed"] = seed
        data["sweep"] = settings
        return parse_sweep(data, source="sweep (dict)")
    return load_sweep(sweep_or_path, runs=runs, seed=seed)
