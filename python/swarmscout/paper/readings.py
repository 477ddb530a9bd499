"""Which combination of the model's [chosen] readings reproduces the paper? A designed search.

The readings (docs/model.md section 13) were measured one at a time in docs/reproduction.md;
this module searches their combinations. A *reading* is one value per [`FACTORS`][swarmscout.paper.readings.FACTORS] entry
(categorical options of the scenario, and the continuous values the paper leaves open). An
*evaluation* runs the reproduction's sweeps ([`swarmscout.paper.reproduce.run_sweeps`][swarmscout.paper.reproduce.run_sweeps]:
planner x r_c per N_m) under that reading and scores it with the claims checks
([`swarmscout.paper.claims.check_claims`][swarmscout.paper.claims.check_claims]):

- ``held``: the claims' statements that hold, counting a statement that partly holds as 1/2
  (18 statements in all);
- ``distance``: mean |ours - paper| over the paper's quantitative statements
  ([`PAPER_TARGETS`][swarmscout.paper.readings.PAPER_TARGETS], the same five numbers as the one-at-a-time table of
  docs/reproduction.md).

The study has three stages, all on one seed (common random numbers: run k of every evaluation
has the same target and launch draws, wherever the readings consume them alike):

1. **Screening**: Morris elementary effects (SALib) over every factor, on a reduced grid; the
   influence of each factor on each claim's score and on the distance (mu*, sigma).
2. **Search**: a multi-objective optimisation (Optuna, TPE) of (held, distance) over the same
   factors, on the same grid and seed; the default reading is its first trial.
3. **Confirmation**: the best candidates of the Pareto front over every evaluation are rerun
   on the full reproduction grid with 2000 runs per point and a *fresh* seed, so that the
   winner's advantage from picking the best of many noisy scores does not carry over.

Every evaluation is a set of sweep folders (resumable, [`swarmscout.sweeps`][swarmscout.sweeps]) under
``OUT/evals/<key>/``, ``key`` a hash of the scenario fields, grid, runs and seed; its score is
kept in ``OUT/evals/<key>/score.json`` once its sweeps are complete. The Morris design and the
Optuna sampler are seeded and the trials run one after the other, so a rerun of a killed study
replays the same sequence and finds the finished evaluations in their folders: the same seed
gives the same evaluations, interrupted or not.
"""

from __future__ import annotations

import hashlib
import json
import math
import time
import warnings
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from .. import engine
from ..errors import SwarmscoutError
from ..outputs import check_output, make_output_folder
from ..scenario import Scenario, make_scenario
from .claims import HOLDS, PARTLY, UNCHECKED, Claim, check_claims
from .grid import FULL_DRONES, FULL_RUNS, FULL_TD, QUICK_DRONES, QUICK_TD

__all__ = [
    "FACTORS",
    "PAPER_TARGETS",
    "Evaluation",
    "Factor",
    "ReadingsStudy",
    "default_reading",
    "distance",
    "evaluate",
    "morris_screening",
    "optuna_search",
    "pareto_front",
    "reading_scenario",
    "run_readings_study",
]


@dataclass(frozen=True)
class Factor:
    """One reading the search varies.

    ``levels`` for a categorical factor (the first is docs/model.md's default); ``low, high``
    (and ``log``) for a continuous one, whose default is ``default``. ``needs`` names a
    (factor, values) condition under which the factor has any effect (e.g. V_m only with a
    uniform speed model); Optuna suggests it only then, Morris always varies it.
    """

    name: str
    what: str
    levels: tuple[Any, ...] = ()
    low: float = math.nan
    high: float = math.nan
    log: bool = False
    default: Any = None
    needs: tuple[str, tuple[Any, ...]] | None = None

    @property
    def categorical(self) -> bool:
        return bool(self.levels)

    @property
    def default_value(self) -> Any:
        return self.levels[0] if self.categorical else self.default

    def from_unit(self, u: float) -> Any:
        """The value at ``u`` in [0, 1] (Morris works on the unit cube): equal-width bins for a
        categorical factor, a linear (or log) map for a continuous one."""
        u = min(max(float(u), 0.0), 1.0)
        if self.categorical:
            return self.levels[min(int(u * len(self.levels)), len(self.levels) - 1)]
        if self.log:
            return float(math.exp(math.log(self.low) + u * (math.log(self.high) - math.log(self.low))))
        return float(self.low + u * (self.high - self.low))


def _option(name: str, what: str) -> Factor:
    """A categorical factor over every value the engine's schema allows for the scenario field
    ``name``: its default first, then the others in the order the engine declares them."""
    (field,) = [f for f in engine.schema() if f["name"] == name]
    values = (False, True) if field["kind"] == "bool" else tuple(field["choices"])
    return Factor(name, what, levels=(field["default"], *(v for v in values if v != field["default"])))


#: The factors of the search: every [chosen] option of the scenario that the paper's text leaves
#: open (docs/model.md section 13), and the open continuous values. Left out: ``launch =
#: "uniform"`` (the paper's drones leave from the BS); ``target_start`` (the paper explains Fig. 4,
#: "adding more drones does not improve the performance, since all nodes depart from a single
#: ground station", by a target present from the launch; and a target appearing at U[0, T - t_d]
#: runs one mission per t_d, which multiplies the cost of an evaluation by the length of the t_d
#: axis); ``altitude`` (the paper's model is planar); the decision period (2 s, given by the
#: paper); ``time_step = 0.05`` (within noise of 0.1 s in the one-at-a-time table, twice the cost).
FACTORS: tuple[Factor, ...] = (
    _option("speed_model", "speed model: fixed V, U[0, V_m] per drone, or redrawn per decision"),
    Factor("v_max", "V_m of a uniform speed model (m/s); the fixed speed is the paper's 5 m/s",
           low=5.0, high=10.0, default=5.0, needs=("speed_model", ("uniform", "uniform_per_decision"))),
    _option("coverage_neighbor_range", "coverage neighbours within r_c or within r"),
    Factor("bs_range_rule", "BS range: r_bs = r_c, or one fixed r_bs for every r_c", levels=("comm", "fixed")),
    Factor("bs_range", "the fixed r_bs (m)", low=500.0, high=2500.0, default=1000.0,
           needs=("bs_range_rule", ("fixed",))),
    _option("decision_every", "decisions every t_s or every t_i"),
    Factor("repulsion_gain", "coverage repulsion constant (1/m)", low=0.25, high=4.0, log=True, default=1.0),
    _option("info", "who knows of the target: sensing drones or their component"),
    _option("predict_moves", "connectivity predictions move all drones or the neighbours"),
    _option("predict_boundary", "predicted positions straight or clipped to the area"),
    _option("last_contact_point", "pull toward the link-break point or the neighbour"),
    _option("next_hop_tie", "next-hop ties to the nearest or the lowest index"),
    _option("boundary_rule", "boundary turn: uniform redraw or reflection"),
    _option("boundary_resets_timer", "a boundary turn restarts the decision timer"),
    _option("initial_heading", "launch headings i.i.d. or evenly spread"),
    Factor("time_step", "time increment t_i (s)", levels=(0.1, 0.2, 0.5)),
    _option("detection", "detection instant exact or at the increment's end"),
    _option("immediate_check", "immediate route at the detection instant or the increment's end"),
)
FACTOR_NAMES: tuple[str, ...] = tuple(f.name for f in FACTORS)
_BY_NAME = {f.name: f for f in FACTORS}

#: The paper's quantitative statements at r_c = 1000 m, t_d = 2400 s (claims 4 and 5):
#: (planner, N_m, metric, the paper's value); the same as the one-at-a-time table's.
PAPER_TARGETS: tuple[tuple[str, int, str, float], ...] = (
    ("coverage", 15, "p_detect", 1.0),
    ("connectivity", 15, "p_detect", 0.9),
    ("coverage", 40, "p_notify_immediate", 1.0),
    ("connectivity", 15, "p_notify_immediate", 1.0),
    ("connectivity", 6, "p_notify_immediate", 1.0),
)

#: A statement's contribution to ``held``.
CREDIT = {HOLDS: 1.0, PARTLY: 0.5}

#: The grid of the screening and the search: the t_d the claims read (300 s, 2400 s and, for
#: claim 1, some from 1500 s on) and the N_m they name: 2 and 6 ("few"), 15, 26 and 40 (claim 4
#: accepts 12-18 and 32-48 drones, claim 6 reads N_m >= 40).
SEARCH_TD: tuple[float, ...] = (300.0, 600.0, 900.0, 1200.0, 1500.0, 2000.0, 2400.0)
SEARCH_DRONES: tuple[int, ...] = (2, 6, 15, 26, 40)


def default_reading() -> dict[str, Any]:
    """docs/model.md's reading, as factor values."""
    return {f.name: f.default_value for f in FACTORS}


def check_reading(reading: Mapping[str, Any]) -> dict[str, Any]:
    """Every factor's value (missing ones at the default), checked against [`FACTORS`][swarmscout.paper.readings.FACTORS]."""
    out = default_reading()
    for k, v in reading.items():
        f = _BY_NAME.get(k)
        if f is None:
            raise SwarmscoutError(f"reading: unknown factor `{k}`", "factors: " + ", ".join(FACTOR_NAMES))
        if f.categorical:
            if v not in f.levels:
                raise SwarmscoutError(f"reading: {k} = `{v}` is not allowed",
                                      f"{k} is one of " + ", ".join(f"`{x}`" for x in f.levels))
        elif not (isinstance(v, (int, float)) and not isinstance(v, bool) and f.low <= float(v) <= f.high):
            raise SwarmscoutError(f"reading: {k} = `{v}` is not allowed", f"{k} is a number in [{f.low:g}, {f.high:g}]")
        out[k] = v if f.categorical else float(v)
    return out


def reading_scenario(reading: Mapping[str, Any]) -> dict[str, Any]:
    """The scenario fields of a reading (only those that differ from docs/model.md's defaults),
    validated; ``planner``, ``drones`` and ``comm_range`` are the reproduction's to vary."""
    r = check_reading(reading)
    base = Scenario()
    fields: dict[str, Any] = {}
    for f in FACTORS:
        if f.name in ("v_max", "bs_range_rule", "bs_range"):
            continue
        if r[f.name] != getattr(base, f.name):
            fields[f.name] = r[f.name]
    if r["speed_model"] != "fixed":
        fields["speed"] = round(float(r["v_max"]), 6)
    if r["bs_range_rule"] == "fixed":
        fields["bs_range"] = round(float(r["bs_range"]), 3)
    if "repulsion_gain" in fields:
        fields["repulsion_gain"] = round(float(fields["repulsion_gain"]), 6)
    make_scenario(fields, source="reading")  # a reading the engine rejects fails here
    return fields


def scenario_reading(fields: Mapping[str, Any]) -> dict[str, Any]:
    """The reading (factor values) of scenario fields, the inverse of [`reading_scenario`][swarmscout.paper.readings.reading_scenario]."""
    sc = make_scenario(dict(fields), source="reading")
    r = {f.name: getattr(sc, f.name) for f in FACTORS if f.name not in ("v_max", "bs_range_rule", "bs_range")}
    r["v_max"] = float(sc.speed) if sc.speed_model != "fixed" else _BY_NAME["v_max"].default
    r["bs_range_rule"] = "comm" if sc.bs_range is None else "fixed"
    r["bs_range"] = float(sc.bs_range) if sc.bs_range is not None else _BY_NAME["bs_range"].default
    return check_reading(r)


# ------------------------------------------------------------------------------------------
# One evaluation


@dataclass
class Evaluation:
    """One reading run on one grid: its scores, claims and where its sweeps are."""

    reading: dict[str, Any]
    scenario: dict[str, Any]
    key: str
    held: float
    distance: float
    claim_scores: dict[int, float]
    verdicts: dict[str, str]
    targets: dict[str, float]
    seconds: float
    fresh: bool
    folder: Path | None = None
    claims: list[Claim] = field(default_factory=list, repr=False)
    aggregate: pd.DataFrame | None = field(default=None, repr=False)

    def row(self) -> dict[str, Any]:
        out: dict[str, Any] = {"key": self.key, "held": self.held, "distance": self.distance}
        out.update({f"claim{c}": s for c, s in self.claim_scores.items()})
        out.update(self.targets)
        out.update(self.reading)
        out["scenario"] = json.dumps(self.scenario, sort_keys=True)
        out["seconds"] = self.seconds
        return out


def _key(scenario: Mapping[str, Any], drones: Sequence[int], tds: Sequence[float], runs: int, seed: int) -> str:
    payload = {"scenario": dict(sorted(scenario.items())), "drones": [int(n) for n in drones],
               "t_d": [float(t) for t in tds], "runs": int(runs), "seed": int(seed)}
    blob = json.dumps(payload, sort_keys=True, separators=(",", ":"), default=str).encode()
    return hashlib.sha256(blob).hexdigest()[:16]


def _statement_id(claim: int, i: int) -> str:
    return f"{claim}.{i + 1}"


def score_claims(claims: Sequence[Claim]) -> tuple[float, dict[int, float], dict[str, str]]:
    """(held, per-claim score in [0, 1], verdict per statement ``"claim.i"``)."""
    held = 0.0
    per: dict[int, float] = {}
    verdicts: dict[str, str] = {}
    for c in claims:
        credits = [CREDIT.get(k.verdict, 0.0) for k in c.checks if k.verdict != UNCHECKED]
        held += sum(credits)
        per[c.number] = float(np.mean(credits)) if credits else math.nan
        for i, k in enumerate(c.checks):
            verdicts[_statement_id(c.number, i)] = k.verdict
    return held, per, verdicts


def _value(agg: pd.DataFrame, planner: str, n: int, metric: str, rc: float = 1000.0, td: float = 2400.0) -> float:
    ns = sorted(int(x) for x in agg.loc[agg["planner"] == planner, "drones"].unique())
    if not ns:
        return math.nan
    near = min(ns, key=lambda m: (abs(m - n), m))
    sel = agg[(agg["planner"] == planner) & (agg["drones"] == near) & (agg["comm_range"].astype(float) == rc)
              & (agg["t_d"].astype(float) == td)]
    return float(sel[metric].iloc[0]) if len(sel) else math.nan


def target_values(agg: pd.DataFrame) -> dict[str, float]:
    """Our value of each of [`PAPER_TARGETS`][swarmscout.paper.readings.PAPER_TARGETS] (columns ``<planner>_<metric>_N<n>``)."""
    return {f"{p}_{m}_N{n}": _value(agg, p, n, m) for p, n, m, _ in PAPER_TARGETS}


def distance(agg: pd.DataFrame) -> float:
    """Mean |ours - paper| over [`PAPER_TARGETS`][swarmscout.paper.readings.PAPER_TARGETS] (r_c = 1000 m, t_d = 2400 s)."""
    errs = [abs(_value(agg, p, n, m) - v) for p, n, m, v in PAPER_TARGETS]
    return float(np.mean(errs))


def evaluate(
    reading: Mapping[str, Any],
    out: str | Path | None,
    runs: int,
    seed: int,
    drones: Sequence[int] = SEARCH_DRONES,
    target_durations: Sequence[float] = SEARCH_TD,
    backend: Any = "local",
    progress: bool = False,
    keep: bool = False,
) -> Evaluation:
    """Run (or resume, or read back) the reproduction's sweeps under ``reading`` and score it.

    With ``out``, the sweeps live in ``OUT/evals/<key>/`` and the score in its ``score.json``;
    a finished evaluation is read back without running anything (``fresh`` is False).
    ``keep`` returns the aggregate table and the claims too (they are recomputed from the
    sweep folders when the score was cached).
    """
    from .reproduce import run_sweeps

    r = check_reading(reading)
    scen = reading_scenario(r)
    tds = sorted({float(t) for t in target_durations} | {300.0, 2400.0})
    key = _key(scen, drones, tds, runs, seed)
    folder = Path(out) / "evals" / key if out is not None else None
    cache = folder / "score.json" if folder is not None else None
    if cache is not None and cache.is_file() and not keep:
        d = json.loads(cache.read_text())
        return Evaluation(reading=r, scenario=scen, key=key, held=d["held"], distance=d["distance"],
                          claim_scores={int(k): v for k, v in d["claim_scores"].items()}, verdicts=d["verdicts"],
                          targets=d["targets"], seconds=d["seconds"], fresh=False, folder=folder)
    fresh = cache is None or not cache.is_file()
    t0 = time.perf_counter()
    agg = run_sweeps(drones, runs=runs, seed=seed, out=folder, target_durations=tds, backend=backend,
                     progress=progress, scenario=scen or None)
    claims = check_claims(agg, scenario=scen)
    held, per, verdicts = score_claims(claims)
    ev = Evaluation(reading=r, scenario=scen, key=key, held=held, distance=distance(agg), claim_scores=per,
                    verdicts=verdicts, targets=target_values(agg), seconds=time.perf_counter() - t0, fresh=fresh,
                    folder=folder, claims=claims if keep else [], aggregate=agg if keep else None)
    if cache is not None and fresh:
        if not cache.is_file():
            doc = {"reading": r, "scenario": scen, "runs": runs, "seed": seed, "drones": list(drones), "t_d": tds,
                   "held": ev.held, "distance": ev.distance, "claim_scores": per, "verdicts": verdicts,
                   "targets": ev.targets, "seconds": ev.seconds}
            tmp = cache.with_suffix(".tmp")
            tmp.write_text(json.dumps(doc, indent=1, sort_keys=True, default=str))
            tmp.replace(cache)
    return ev


# ------------------------------------------------------------------------------------------
# Stage 1: Morris screening (SALib)


def _problem() -> dict[str, Any]:
    return {"num_vars": len(FACTORS), "names": list(FACTOR_NAMES), "bounds": [[0.0, 1.0]] * len(FACTORS)}


#: Morris grid levels: 4 levels and a jump of 2/3 move every two-level factor across its bin
#: boundary at every step.
MORRIS_LEVELS = 4


def morris_design(trajectories: int, seed: int) -> np.ndarray:
    """The Morris sample (``trajectories x (k + 1)`` rows on the unit cube), seeded."""
    from SALib.sample import morris as morris_sample

    return morris_sample.sample(_problem(), N=int(trajectories), num_levels=MORRIS_LEVELS, seed=int(seed))


def unit_reading(u: Sequence[float]) -> dict[str, Any]:
    return {f.name: f.from_unit(x) for f, x in zip(FACTORS, u)}


#: The outputs whose elementary effects are analysed (columns of the evaluations table).
MORRIS_OUTPUTS: tuple[str, ...] = ("held", "distance", *(f"claim{c}" for c in range(1, 8)),
                                   *(f"{p}_{m}_N{n}" for p, n, m, _ in PAPER_TARGETS))


def morris_screening(
    evaluate_fn: Callable[[dict[str, Any], str], Evaluation], trajectories: int, seed: int,
) -> tuple[pd.DataFrame, pd.DataFrame]:
    """Evaluate the Morris design; return (evaluations table, effects table).

    The effects table has one row per (output, factor): ``mu``, ``mu_star``, ``sigma``,
    ``mu_star_conf`` (SALib's bootstrap 95% half width), in the output's units per unit of the
    factor's range (a two-level factor: the effect of switching it).
    """
    from SALib.analyze import morris as morris_analyze

    X = morris_design(trajectories, seed)
    rows = []
    for i, u in enumerate(X):
        ev = evaluate_fn(unit_reading(u), f"morris {i + 1}/{len(X)}")
        rows.append({"stage": "morris", "index": i, **ev.row()})
    table = pd.DataFrame(rows)
    effects = []
    for out in MORRIS_OUTPUTS:
        y = table[out].to_numpy(dtype=float)
        if not np.all(np.isfinite(y)):
            y = np.nan_to_num(y, nan=float(np.nanmean(y)) if np.isfinite(y).any() else 0.0)
        with warnings.catch_warnings():  # one trajectory: sigma has no degree of freedom (NaN)
            warnings.simplefilter("ignore", RuntimeWarning)
            res = morris_analyze.analyze(_problem(), X, y, num_levels=MORRIS_LEVELS, print_to_console=False,
                                         seed=int(seed))
        for j, name in enumerate(FACTOR_NAMES):
            effects.append({"output": out, "factor": name, "mu": float(res["mu"][j]),
                            "mu_star": float(res["mu_star"][j]), "sigma": float(res["sigma"][j]),
                            "mu_star_conf": float(res["mu_star_conf"][j])})
    return table, pd.DataFrame(effects)


# ------------------------------------------------------------------------------------------
# Stage 2: multi-objective search (Optuna)


def _suggest(trial: Any) -> dict[str, Any]:
    r: dict[str, Any] = {}
    for f in FACTORS:
        if f.needs is not None and r.get(f.needs[0]) not in f.needs[1]:
            r[f.name] = f.default_value
            continue
        if f.categorical:
            r[f.name] = trial.suggest_categorical(f.name, list(f.levels))
        else:
            r[f.name] = trial.suggest_float(f.name, f.low, f.high, log=f.log)
    return r


#: Random trials before TPE models the front; a constant, so that a search of n trials is the
#: first n trials of a longer one (a larger budget resumes a smaller one).
STARTUP_TRIALS = 6


def optuna_search(
    evaluate_fn: Callable[[dict[str, Any], str], Evaluation], trials: int, seed: int,
    start: Sequence[Mapping[str, Any]] = (),
) -> pd.DataFrame:
    """``trials`` trials of a seeded multi-objective TPE search (maximise held, minimise distance),
    the readings of ``start`` first; returns the evaluations table (stage ``optuna``)."""
    import optuna

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    with warnings.catch_warnings():  # multivariate TPE is marked experimental
        warnings.simplefilter("ignore", optuna.exceptions.ExperimentalWarning)
        sampler = optuna.samplers.TPESampler(seed=int(seed), n_startup_trials=STARTUP_TRIALS, multivariate=True)
    study = optuna.create_study(directions=["maximize", "minimize"], sampler=sampler,
                                study_name="swarmscout-readings")
    for r in list(start)[:trials]:
        study.enqueue_trial({f.name: r[f.name] for f in FACTORS
                             if f.needs is None or r.get(f.needs[0]) in f.needs[1]})
    rows: list[dict[str, Any]] = []

    def objective(trial: Any) -> tuple[float, float]:
        r = _suggest(trial)
        ev = evaluate_fn(r, f"optuna {trial.number + 1}/{trials}")
        rows.append({"stage": "optuna", "index": trial.number, **ev.row()})
        return ev.held, ev.distance

    study.optimize(objective, n_trials=int(trials), n_jobs=1, catch=())
    return pd.DataFrame(rows)


# ------------------------------------------------------------------------------------------
# The Pareto front and the candidates


def pareto_front(table: pd.DataFrame) -> pd.DataFrame:
    """The rows not dominated in (held: higher is better, distance: lower is better), one per
    reading (``key``), sorted by held (descending) then distance."""
    t = table.drop_duplicates("key").reset_index(drop=True)
    h, d = t["held"].to_numpy(float), t["distance"].to_numpy(float)
    keep = []
    for i in range(len(t)):
        dominated = np.any((h >= h[i]) & (d <= d[i]) & ((h > h[i]) | (d < d[i])))
        keep.append(not dominated)
    front = t[np.array(keep, dtype=bool)] if len(t) else t
    return front.sort_values(["held", "distance"], ascending=[False, True], kind="stable").reset_index(drop=True)


def candidates(front: pd.DataFrame, count: int) -> list[str]:
    """Keys to confirm: the front's most-held, its nearest to the paper, then the rest of the front
    in order of held + (1 - distance) ... up to ``count``."""
    if front.empty or count <= 0:
        return []
    order = [front.iloc[0]["key"], front.sort_values("distance", kind="stable").iloc[0]["key"]]
    rest = front.assign(_s=front["held"] / 18.0 - front["distance"]).sort_values("_s", ascending=False, kind="stable")
    order += list(rest["key"])
    out: list[str] = []
    for k in order:
        if k not in out:
            out.append(k)
    return out[:count]


# ------------------------------------------------------------------------------------------
# The whole study


@dataclass
class StudyPlan:
    """The budget of a study: the search grid and runs, and the confirmation."""

    trajectories: int
    trials: int
    runs: int
    drones: tuple[int, ...]
    target_durations: tuple[float, ...]
    confirm: int
    confirm_runs: int
    confirm_drones: tuple[int, ...]
    confirm_target_durations: tuple[float, ...]
    confirm_default: bool = True


FULL_PLAN = StudyPlan(trajectories=4, trials=40, runs=60, drones=SEARCH_DRONES, target_durations=SEARCH_TD,
                      confirm=2, confirm_runs=FULL_RUNS, confirm_drones=FULL_DRONES,
                      confirm_target_durations=FULL_TD, confirm_default=True)
#: ``--quick``: a few seconds; exercises every stage for real (CI).
QUICK_PLAN = StudyPlan(trajectories=1, trials=3, runs=6, drones=(4, 8), target_durations=(300.0, 1500.0, 2400.0),
                       confirm=1, confirm_runs=8, confirm_drones=(4, 8),
                       confirm_target_durations=(300.0, 1500.0, 2400.0))
#: The confirmation grids: the full reproduction's, the quick reproduction's (9 N_m, t_d every
#: 100 s) and the search grid, for budgets that cannot afford the full one.
CONFIRM_GRIDS = {"full": (FULL_DRONES, FULL_TD), "quick": (QUICK_DRONES, QUICK_TD), "search": (SEARCH_DRONES, SEARCH_TD)}


@dataclass
class ReadingsStudy:
    """What [`run_readings_study`][swarmscout.paper.readings.run_readings_study] returns."""

    evaluations: pd.DataFrame  # every evaluation of the search grid (Morris, then Optuna)
    effects: pd.DataFrame  # Morris: one row per (output, factor)
    front: pd.DataFrame  # the Pareto front of the evaluations
    confirmed: pd.DataFrame  # the candidates (and the default) on the confirmation grid, fresh seed
    best: dict[str, Any]  # the best confirmed reading's scenario fields
    best_claims: list[Claim]
    plan: StudyPlan
    seed: int
    confirm_seed: int
    computed: int  # evaluations run (not read back) in this call
    out: Path | None


def run_readings_study(
    out: str | Path | None,
    plan: StudyPlan = FULL_PLAN,
    seed: int = 1,
    confirm_seed: int | None = None,
    backend: Any = "local",
    log: Callable[[str], None] | None = None,
    on_evaluation: Callable[[Evaluation], None] | None = None,
) -> ReadingsStudy:
    """Screening, search and confirmation (see the module doc); resumable under ``out``.

    ``seed``: the seed of every search evaluation; ``confirm_seed`` (default ``seed + 1000``)
    that of the confirmation. ``on_evaluation`` is called after each evaluation (tests use it to
    interrupt a study).
    """
    from ..sweeps import get_executor

    confirm_seed = int(seed) + 1000 if confirm_seed is None else int(confirm_seed)
    if confirm_seed == seed:
        raise SwarmscoutError("the confirmation seed equals the search seed",
                              "confirm on a fresh seed: leave --confirm-seed unset or give another one")
    out_path = Path(out) if out is not None else None
    executor = get_executor(backend)
    own = executor is not backend
    computed = 0

    def ev_done(ev: Evaluation, label: str) -> None:
        nonlocal computed
        computed += ev.fresh
        if log is not None:
            log(f"{label}: held {ev.held:g}/18, distance {ev.distance:.3f}"
                + (f" ({ev.seconds:.1f} s)" if ev.fresh else " (read back)"))
        if on_evaluation is not None:
            on_evaluation(ev)

    def ev_search(r: dict[str, Any], label: str) -> Evaluation:
        ev = evaluate(r, out_path, runs=plan.runs, seed=seed, drones=plan.drones,
                      target_durations=plan.target_durations, backend=executor)
        ev_done(ev, label)
        return ev

    try:
        morris_table, effects = morris_screening(ev_search, plan.trajectories, seed)
        start = [default_reading()]
        search = optuna_search(ev_search, plan.trials, seed, start=start)
        table = pd.concat([morris_table, search], ignore_index=True)
        front = pareto_front(table)
        if out_path is not None:  # the search's tables before the (long) confirmation
            make_output_folder(out_path)
            table.to_csv(check_output(out_path / "evaluations.csv", "--out"), index=False)
            effects.to_csv(check_output(out_path / "effects.csv", "--out"), index=False)
            front.to_csv(check_output(out_path / "pareto.csv", "--out"), index=False)
        keys = candidates(front, plan.confirm)
        by_key = {row["key"]: row for _, row in table.drop_duplicates("key").iterrows()}
        confirm_readings = [(f"candidate {i + 1}", {f: by_key[k][f] for f in FACTOR_NAMES}) for i, k in enumerate(keys)]
        confirm_readings += [("default", default_reading())] if plan.confirm_default else []
        rows, claims_of = [], {}
        for label, r in confirm_readings:
            ev = evaluate(r, out_path, runs=plan.confirm_runs, seed=confirm_seed, drones=plan.confirm_drones,
                          target_durations=plan.confirm_target_durations, backend=executor, keep=True)
            ev_done(ev, f"confirm {label}")
            rows.append(_confirmed_row(label, ev, by_key, plan, seed))
            claims_of[label] = ev.claims
        confirmed = pd.DataFrame(rows)
        cand = confirmed[confirmed["label"] != "default"]
        pool = cand if len(cand) else confirmed
        best_row = pool.sort_values(["held", "distance"], ascending=[False, True], kind="stable").iloc[0]
        result = ReadingsStudy(evaluations=table, effects=effects, front=front, confirmed=confirmed,
                               best=json.loads(best_row["scenario"]), best_claims=claims_of[best_row["label"]],
                               plan=plan, seed=int(seed), confirm_seed=confirm_seed, computed=computed, out=out_path)
    finally:
        if own:
            executor.close()
    if out_path is not None:
        write_tables(result, out_path)
    return result


def _confirmed_row(label: str, ev: Evaluation, by_key: Mapping[str, Any], plan: StudyPlan, seed: int) -> dict[str, Any]:
    """A confirmation's row, with the reading's score on the search grid next to it."""
    search_row = by_key.get(_key(ev.scenario, plan.drones, sorted({*plan.target_durations, 300.0, 2400.0}),
                                 plan.runs, seed))
    row = {"label": label, **ev.row(), **{f"verdict_{k}": v for k, v in ev.verdicts.items()}}
    row["search_held"] = float(search_row["held"]) if search_row is not None else math.nan
    row["search_distance"] = float(search_row["distance"]) if search_row is not None else math.nan
    return row


def make_plan(quick: bool = False, confirm_grid: str | None = None, confirm_default: bool = True,
              **counts: int | None) -> StudyPlan:
    """[`FULL_PLAN`][swarmscout.paper.readings.FULL_PLAN] (or [`QUICK_PLAN`][swarmscout.paper.readings.QUICK_PLAN]) with the given counts (``trajectories``,
    ``trials``, ``runs``, ``confirm``, ``confirm_runs``; None keeps the plan's) and grid, checked."""
    import dataclasses

    from ..scenario import check_runs

    changes: dict[str, Any] = {"confirm_default": bool(confirm_default)}
    for name, value in counts.items():
        if name not in ("trajectories", "trials", "runs", "confirm", "confirm_runs"):
            raise SwarmscoutError(f"study plan: unknown setting `{name}`")
        if value is None:
            continue
        if name == "confirm":
            if isinstance(value, bool) or not isinstance(value, int) or value < 0:
                raise SwarmscoutError(f"--confirm: `{value}` is not allowed", "--confirm is a whole number >= 0")
            changes[name] = value
        else:
            changes[name] = check_runs(value, f"--{name.replace('_', '-')}")
    if confirm_grid is not None:
        if confirm_grid not in CONFIRM_GRIDS:
            raise SwarmscoutError(f"--confirm-grid `{confirm_grid}` is not a grid", "use full, quick or search")
        changes["confirm_drones"], changes["confirm_target_durations"] = CONFIRM_GRIDS[confirm_grid]
    return dataclasses.replace(QUICK_PLAN if quick else FULL_PLAN, **changes)


def write_tables(res: ReadingsStudy, out: Path) -> list[Path]:
    """evaluations.csv, effects.csv, pareto.csv, confirmed.csv and best_reading.toml under ``out``."""
    make_output_folder(out)
    paths = []
    for name, frame in (("evaluations", res.evaluations), ("effects", res.effects), ("pareto", res.front),
                        ("confirmed", res.confirmed), ("tension", tension(res.evaluations).reset_index())):
        p = check_output(out / f"{name}.csv", "--out")
        frame.to_csv(p, index=False)
        paths.append(p)
    p = check_output(out / "best_reading.toml", "--out")
    p.write_text(scenario_toml(res.best))
    paths.append(p)
    return paths


def _toml_value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, float)):
        return repr(float(v)) if isinstance(v, float) else str(v)
    return json.dumps(str(v))


def scenario_toml(fields: Mapping[str, Any], header: str = "") -> str:
    """A flat scenario TOML of ``fields`` (the paper's default scenario plus them)."""
    lines = [f"# {line}" if line else "#" for line in header.splitlines()]
    lines += ['planner = "coverage"', "drones = 26", "comm_range = 1000.0"]
    lines += [f"{k} = {_toml_value(v)}" for k, v in sorted(fields.items()) if k not in ("planner", "drones", "comm_range")]
    return "\n".join(lines) + "\n"


def tension(table: pd.DataFrame) -> pd.DataFrame:
    """Spearman correlation of the claims' scores over the evaluations (one row per reading):
    a negative entry means the readings that make one claim hold make the other fail."""
    t = table.drop_duplicates("key")
    cols = [f"claim{c}" for c in range(1, 8)] + ["distance"]
    return t[cols].astype(float).corr(method="spearman")


# ------------------------------------------------------------------------------------------
# Figures


def figure_effects(effects: pd.DataFrame):
    """Heat map of the Morris screening per factor (rows) and output (columns): each claim's score,
    the statements held and the distance to the paper. The numbers are mu* x Delta, the mean
    |change of the output| over the Morris steps of the factor (Delta = 2/3 of its range: for a
    two-level option, the effect of switching it); colours are scaled per column."""
    import matplotlib.pyplot as plt

    cols = [f"claim{c}" for c in range(1, 8)] + ["held", "distance"]
    labels = [f"claim {c}" for c in range(1, 8)] + ["held (of 18)", "distance"]
    delta = MORRIS_LEVELS / (2.0 * (MORRIS_LEVELS - 1))
    m = delta * effects.pivot(index="factor", columns="output", values="mu_star").reindex(index=list(FACTOR_NAMES))[cols]
    scaled = (m / m.max(axis=0).replace(0, np.nan)).fillna(0.0)
    fig, ax = plt.subplots(figsize=(7.0, 6.4))
    im = ax.imshow(scaled.to_numpy(float), cmap="viridis", aspect="auto", vmin=0, vmax=1)
    ax.set_xticks(range(len(cols)), labels, rotation=45, ha="right", fontsize=8)
    ax.set_yticks(range(len(m.index)), m.index, fontsize=8)
    for i in range(m.shape[0]):
        for j in range(m.shape[1]):
            v = m.iat[i, j]
            if math.isfinite(v):
                ax.text(j, i, f"{v:.2f}", ha="center", va="center", fontsize=6,
                        color="white" if (scaled.iat[i, j] or 0) < 0.6 else "black")
    ax.set_title("Morris screening: mean |change| of each claim's score (0-1), of the statements\n"
                 "held (of 18) and of the distance when the reading is switched (one Morris step)", fontsize=8)
    fig.colorbar(im, ax=ax, label="relative to the largest of the column", shrink=0.8)
    fig.tight_layout()
    return fig


def figure_pareto(table: pd.DataFrame, front: pd.DataFrame, confirmed: pd.DataFrame | None = None,
                  confirmation: str = "confirmation grid, fresh seed"):
    """Every evaluation in (distance, held), the Pareto front, the default and the confirmed
    candidates (search-grid score to fresh-seed full-grid score)."""
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(5.0, 3.8))
    for stage, colour in (("morris", "tab:grey"), ("optuna", "tab:blue")):
        s = table[table["stage"] == stage]
        ax.scatter(s["distance"], s["held"], s=12, color=colour, alpha=0.6, label=f"{stage} evaluations")
    f = front.sort_values("distance")
    ax.step(f["distance"], f["held"], where="post", color="tab:red", lw=1.2, label="Pareto front")
    ax.scatter(f["distance"], f["held"], s=22, color="tab:red", zorder=3)
    if confirmed is not None and len(confirmed):
        for _, r in confirmed.iterrows():
            colour = "black" if r["label"] == "default" else "tab:green"
            if math.isfinite(r.get("search_distance", math.nan)):
                ax.annotate("", xy=(r["distance"], r["held"]), xytext=(r["search_distance"], r["search_held"]),
                            arrowprops=dict(arrowstyle="->", color=colour, lw=0.8))
            ax.scatter([r["distance"]], [r["held"]], marker="*", s=90, color=colour, zorder=4)
            ax.annotate(r["label"], (r["distance"], r["held"]), fontsize=7, xytext=(4, -8), textcoords="offset points")
    ax.set_xlabel("distance to the paper's numbers (mean |ours - paper|)")
    ax.set_ylabel("claims' statements held (of 18)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="lower left")
    ax.set_title(f"dots: search grid and seed; stars: {confirmation}", fontsize=7)
    fig.tight_layout()
    return fig


def write_figures(res: ReadingsStudy, out: Path) -> list[Path]:
    import matplotlib.pyplot as plt

    out.mkdir(parents=True, exist_ok=True)
    paths = []
    for name, fig in (("readings_effects", figure_effects(res.effects)),
                      ("readings_pareto", figure_pareto(
                          res.evaluations, res.front, res.confirmed,
                          f"{len(res.plan.confirm_drones)} N_m x 9 points, {res.plan.confirm_runs} runs, "
                          f"seed {res.confirm_seed}"))):
        p = check_output(out / f"{name}.png", "--out")
        fig.savefig(p, dpi=150)
        plt.close(fig)
        paths.append(p)
    return paths
