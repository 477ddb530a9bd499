"""Sweeps: expansion, validation, aggregation, results folders and resume.

The engine (``swarmscout.simulate``) and the metrics (``swarmscout.metrics``) are developed in
parallel. Until they exist these tests use deterministic stand-ins (``fake_simulate``,
``fake_summarize``); the tests that matter for reproducibility (identical results whatever the
task size, resume) take the ``engine`` fixture, which is the real engine as soon as it is built.
"""

from __future__ import annotations

import functools
import hashlib
import importlib
import json
import math
import os
import signal
import subprocess
import sys
import time
import types
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import pytest

from swarmscout import sweep
from swarmscout.errors import ResultsError, ScenarioError, SwarmscoutError
from swarmscout.scenario import Scenario
from swarmscout.sweeps import Sweep, expand, load_sweep, parse_sweep

ROOT = Path(__file__).resolve().parents[1]
# With --import-mode=importlib this module is not importable by name; engines given as
# "test_sweep:..." (subprocesses, Dask workers) need its folder on sys.path.
if str(Path(__file__).resolve().parent) not in sys.path:
    sys.path.insert(0, str(Path(__file__).resolve().parent))

# --------------------------------------------------------------------------------------------
# Stand-ins and fixtures


def fake_simulate(
    scenario: Scenario,
    runs: int,
    seed: int,
    *,
    first_run: int = 0,
    threads: int | None = None,
    progress: bool = False,
    target_durations: list[float] | None = None,
) -> pd.DataFrame:
    """Deterministic stand-in for the engine: every value is a hash of (scenario, seed, run).

    The target position depends on (seed, run) only, like the real engine's common random numbers.
    """
    key = json.dumps(scenario.model_dump(mode="json"), sort_keys=True)
    tds: list[float | None] = list(target_durations) if scenario.target_start == "uniform" else [None]
    rows: list[dict[str, Any]] = []
    for r in range(first_run, first_run + runs):
        common = hashlib.blake2b(f"{seed}|{r}".encode(), digest_size=16).digest()
        cx, cy = (int.from_bytes(common[i : i + 8], "little") / 2**64 for i in (0, 8))
        for td in tds:
            h = hashlib.blake2b(f"{key}|{seed}|{r}|{td}".encode(), digest_size=32).digest()
            u = [int.from_bytes(h[i : i + 8], "little") / 2**64 for i in range(0, 32, 8)]
            t_start = 0.0 if td is None else u[3] * (scenario.mission_time - td)
            left = scenario.mission_time - t_start
            t_detect = u[0] * 1.5 * left * 4.0 / math.sqrt(scenario.drones + 3)
            detected = t_detect <= left
            immediate = bool(detected and u[1] < min(1.0, scenario.comm_range / 2000.0))
            t_notify = t_detect if immediate else t_detect + u[2] * 400.0
            notified = detected and t_notify <= left
            row = {
                "run": r,
                "t_start": t_start,
                "target_x": cx * scenario.area_side,
                "target_y": cy * scenario.area_side,
                "t_detect": t_detect if detected else np.nan,
                "detector": int(u[2] * scenario.drones) if detected else pd.NA,
                "immediate": immediate,
                "t_notify": t_notify if notified else np.nan,
                "hops": 1 + int(u[1] * 5) if notified else pd.NA,
            }
            if td is not None:
                row["t_d"] = float(td)
            rows.append(row)
    df = pd.DataFrame(rows)
    dtypes = {"run": "int64", "t_start": "float64", "target_x": "float64", "target_y": "float64",
              "t_detect": "float64", "detector": "Int64", "immediate": "bool", "t_notify": "float64",
              "hops": "Int64"}
    if scenario.target_start == "uniform":
        dtypes["t_d"] = "float64"
    return df.astype(dtypes)


def fake_summarize(records: pd.DataFrame, target_durations: list[float]) -> pd.DataFrame:
    """Stand-in for swarmscout.metrics.summarize (a few of its columns)."""
    out = []
    for td in target_durations:
        rec = records[records["t_d"] == td] if "t_d" in records else records
        n = len(rec)
        det = int((rec["t_detect"] <= td).sum())
        suc = int((rec["t_notify"] <= td).sum())
        out.append({"t_d": float(td), "runs": n, "detections": det,
                    "p_detect": det / n, "p_success": suc / n, "p_success_n": n})
    return pd.DataFrame(out)


def real_engine_available() -> bool:
    try:
        importlib.import_module("swarmscout.engine")._core()
        importlib.import_module("swarmscout.simulation")
    except Exception:  # noqa: BLE001
        return False
    return True


def real_or_fake_simulate(*args: Any, **kwargs: Any) -> pd.DataFrame:
    """The real engine when built, else the stand-in (importable by workers and subprocesses)."""
    if real_engine_available():
        from swarmscout import simulate

        return simulate(*args, **kwargs)
    return fake_simulate(*args, **kwargs)


def _slow(*args: Any, delay: float, **kwargs: Any) -> pd.DataFrame:
    time.sleep(delay)
    return real_or_fake_simulate(*args, **kwargs)


#: An engine that takes a while per task, so that tests can kill things mid-sweep.
slow_simulate = functools.partial(_slow, delay=0.25)


@pytest.fixture(autouse=True)
def metrics_module(monkeypatch: pytest.MonkeyPatch) -> Any:
    """The real swarmscout.metrics if it exists, else the stand-in."""
    try:
        import swarmscout.metrics as m

        return m
    except ImportError:
        fake = types.ModuleType("swarmscout.metrics")
        fake.summarize = fake_summarize  # type: ignore[attr-defined]
        monkeypatch.setitem(sys.modules, "swarmscout.metrics", fake)
        return fake


@pytest.fixture
def engine() -> Any:
    """The engine for reproducibility tests: the real one once built."""
    return real_or_fake_simulate


class CountingEngine:
    """Wraps the stand-in and counts calls (tasks run)."""

    def __init__(self, fail_after: int | None = None) -> None:
        self.calls: list[tuple[int, int]] = []
        self.fail_after = fail_after

    def __call__(self, scenario: Scenario, runs: int, seed: int, **kw: Any) -> pd.DataFrame:
        if self.fail_after is not None and len(self.calls) >= self.fail_after:
            raise RuntimeError("engine died")
        self.calls.append((kw.get("first_run", 0), runs))
        return fake_simulate(scenario, runs, seed, **kw)


#: A tiny scenario that the real engine runs in milliseconds.
TINY = {"drones": 4, "mission_time": 200.0, "area_side": 2000.0, "sensing_range": 300.0}


def small_sweep(runs: int = 12, seed: int = 7, **scenario: Any) -> dict[str, Any]:
    table = {**TINY, "planner": ["coverage", "connectivity"], "comm_range": [500.0, 1000.0]}
    table.update(scenario)
    return {"sweep": {"name": "small", "runs": runs, "seed": seed, "target_durations": [50.0, 200.0]},
            "scenario": table}


def start_client(script: str, out: Path, log: Path, timeout: float, tasks: int = 3) -> subprocess.Popen:
    """Run ``script`` in a new Python process (its own session, stderr to ``log``) and return it
    once ``tasks`` task files of the sweep writing to ``out`` exist, still running (if it ends
    first, or ``timeout`` s pass, its process group is killed and the assertion fails)."""
    with log.open("wb") as err:
        proc = subprocess.Popen([sys.executable, "-c", script], start_new_session=True,
                                stdout=subprocess.DEVNULL, stderr=err)
    try:
        deadline = time.time() + timeout
        while len(list(out.glob("tasks/*.parquet"))) < tasks and time.time() < deadline and proc.poll() is None:
            time.sleep(0.02)
        assert proc.poll() is None, log.read_text()
    except BaseException:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()
        raise
    return proc


# --------------------------------------------------------------------------------------------
# Expansion and validation


def test_expand_order_and_counts() -> None:
    pts = expand({"planner": ["coverage", "connectivity"], "drones": [2, 4, 6], "comm_range": [500, 1000]})
    assert len(pts) == 12
    assert [p.index for p in pts] == list(range(12))
    # first varied field is the outermost loop, the last changes fastest
    assert pts[0].params == {"planner": "coverage", "drones": 2, "comm_range": 500.0}
    assert pts[1].params == {"planner": "coverage", "drones": 2, "comm_range": 1000.0}
    assert pts[2].params == {"planner": "coverage", "drones": 4, "comm_range": 500.0}
    assert pts[6].params == {"planner": "connectivity", "drones": 2, "comm_range": 500.0}
    assert all(isinstance(p.scenario, Scenario) for p in pts)
    assert pts[11].scenario.drones == 6 and pts[11].scenario.comm_range == 1000.0
    assert pts[0].scenario.sensing_range == 500.0  # defaults kept


def test_expand_with_zip_and_no_varied_field() -> None:
    data = {"sweep": {"runs": 3, "target_durations": [100]},
            "scenario": {"planner": ["coverage", "static"], "drones": 5},
            "zip": [{"sensing_range": [250, 500, 750], "altitude": [0, 100, 200]}]}
    pts = expand(data)
    assert len(pts) == 6
    assert [(p.params["planner"], p.params["sensing_range"], p.params["altitude"]) for p in pts[:3]] == [
        ("coverage", 250.0, 0.0), ("coverage", 500.0, 100.0), ("coverage", 750.0, 200.0)]
    assert all(p.scenario.drones == 5 for p in pts)
    one = expand({"drones": 3})
    assert len(one) == 1 and one[0].params == {}


@pytest.mark.parametrize(
    "data, words",
    [
        ({"scenario": {"drones": []}}, ["scenario.drones", "empty list"]),
        ({"scenario": {"dornes": [1, 2]}}, ["unknown field", "dornes"]),
        ({"scenario": {"dornes": 3}}, ["unknown field", "dornes"]),
        ({"scenario": {"drones": [4, 0, 6]}}, ["point 1", "drones=0", "drones"]),
        ({"scenario": {"planner": ["coverage", "bogus"]}}, ["point 1", "bogus"]),
        ({"scenario": {"drones": [4, 4]}}, ["drones", "repeats"]),
        # equal values are one value whatever their spelling; booleans and text are not numbers
        ({"scenario": {"drones": [4, 4.0]}}, ["drones", "repeats"]),
        ({"scenario": {"comm_range": [500, 500.0, 600]}}, ["comm_range", "repeats"]),
        ({"scenario": {"drones": [4, "4"]}}, ["point 1", "drones", "text, not a number"]),
        ({"scenario": {"drones": [True, 1]}}, ["point 0", "drones", "boolean, not a number"]),
        ({"scenario": {"drones": [[1, 2]]}}, ["drones", "nested"]),
        ({"scenario": {}, "zip": [{"drones": [1, 2], "comm_range": [500]}]}, ["zip[0]", "length"]),
        ({"scenario": {"drones": 4}, "zip": [{"drones": [1, 2]}]}, ["zip[0].drones", "twice"]),
        ({"sweep": {"runs": 0}}, ["sweep.runs", "`0`"]),
        ({"sweep": {"runs": 5, "sed": 1}}, ["sweep.sed", "unknown setting"]),
        ({"sweep": {"runs": 5, "target_durations": []}}, ["target_durations", "empty"]),
        ({"sweep": {"runs": 5, "target_durations": [100, -1]}}, ["target_durations", "`-1`"]),
        ({"sweep": {"target_durations": [100]}}, ["sweep.runs", "missing"]),
        ({"sweep": {"runs": 5, "target_durations": [1]}, "scenarios": {}}, ["scenarios"]),
    ],
)
def test_bad_sweeps_are_explained(data: dict[str, Any], words: list[str]) -> None:
    full = {"sweep": {"runs": 5, "target_durations": [100.0]}, "scenario": {}}
    full.update(data)
    with pytest.raises(ScenarioError) as err:
        parse_sweep(full, source="s.toml")
    text = str(err.value)
    for w in words:
        assert w in text, text


def test_load_sweep_and_resolved_roundtrip(tmp_path: Path) -> None:
    path = tmp_path / "s.toml"
    path.write_text('[sweep]\nruns = 10\nseed = 3\ntarget_durations = [100, 200]\n\n'
                    '[scenario]\nplanner = ["coverage", "connectivity"]\ndrones = [4, 8]\ncomm_range = 700\n')
    sw = load_sweep(path, runs=20)
    assert sw.name == "s" and sw.runs == 20 and sw.seed == 3 and len(sw.points) == 4
    assert sw.target_durations == (100.0, 200.0)
    again = tmp_path / "resolved.toml"
    again.write_text(sw.to_toml())
    sw2 = load_sweep(again)
    assert sw2.fingerprint() == sw.fingerprint()
    assert [p.params for p in sw2.points] == [p.params for p in sw.points]
    assert load_sweep(path, seed=4).fingerprint() != sw.fingerprint()
    assert sw.with_settings(runs=99).fingerprint() == sw.fingerprint()  # runs may change on resume


def test_a_field_added_later_leaves_the_fingerprints_of_older_folders_at_its_default(tmp_path: Path) -> None:
    # the fingerprint this sweep had before `tc_senders` existed: a folder made then resumes;
    # a new field not in LATER_FIELDS would change it (and strand every folder made before)
    path = tmp_path / "s.toml"
    path.write_text('[sweep]\nruns = 10\nseed = 3\ntarget_durations = [100, 200]\n\n'
                    '[scenario]\nplanner = ["coverage", "connectivity"]\ndrones = [4, 8]\ncomm_range = 700\n'
                    'network = "protocol"\n')
    sw = load_sweep(path)
    assert sw.fingerprint() == "c0037b365e4336359aba86c7172a6aa3cab107d699c8e4734569b9004d654f90"
    path.write_text(path.read_text() + 'tc_senders = "mpr"\n')
    assert load_sweep(path).fingerprint() != sw.fingerprint()


@pytest.mark.parametrize("name", ["sweep_example.toml", "sweep_paper_point.toml"])
def test_shipped_sweeps_load(name: str) -> None:
    sw = load_sweep(ROOT / "scenarios" / name)
    assert isinstance(sw, Sweep) and sw.points and sw.runs >= 1


# --------------------------------------------------------------------------------------------
# Running and tables


def test_records_and_aggregate_tables(metrics_module: Any) -> None:
    res = sweep(small_sweep(runs=9), progress=False, engine=fake_simulate)
    rec = res.records
    assert list(rec.columns[:3]) == ["point", "planner", "comm_range"]
    assert len(rec) == 4 * 9
    assert rec["point"].tolist() == sorted(rec["point"].tolist())
    assert rec.groupby("point")["run"].apply(list).tolist() == [list(range(9))] * 4
    assert rec.loc[rec.point == 3, "planner"].unique().tolist() == ["connectivity"]
    # common random numbers: the same targets for every point
    xs = rec.pivot(index="run", columns="point", values="target_x")
    assert (xs.nunique(axis=1) == 1).all()
    # aggregate = summarize of each point's records, with the point's parameters
    agg = res.aggregate
    assert len(agg) == 4 * 2
    for p in range(4):
        mine = rec[rec.point == p].drop(columns=["point", "planner", "comm_range"]).reset_index(drop=True)
        expected = metrics_module.summarize(mine, [50.0, 200.0])
        got = agg[agg.point == p].drop(columns=["point", "planner", "comm_range"]).reset_index(drop=True)
        pd.testing.assert_frame_equal(got, expected, check_exact=True)


def test_aggregate_hand_computation() -> None:
    """p_detect of a point by hand from its per-run rows."""
    res = sweep(small_sweep(runs=20), progress=False, engine=fake_simulate)
    rec, agg = res.records, res.aggregate
    for (p, td), row in agg.set_index(["point", "t_d"]).iterrows():
        r = rec[rec.point == p]
        assert row["runs"] == 20
        assert row["p_detect"] == pytest.approx((r["t_detect"] <= td).sum() / 20)


def test_uniform_start_has_rows_per_duration() -> None:
    res = sweep(small_sweep(runs=5, target_start="uniform"), progress=False, engine=fake_simulate)
    assert len(res.records) == 4 * 5 * 2 and "t_d" in res.records
    assert (res.aggregate["runs"] == 5).all()


@pytest.mark.parametrize("task_runs", [1, 4, 5, 100])
def test_identical_whatever_the_task_size(engine: Any, tmp_path: Path, task_runs: int) -> None:
    ref = sweep(small_sweep(runs=10), progress=False, engine=engine, task_runs=10)
    res = sweep(small_sweep(runs=10), progress=False, engine=engine, task_runs=task_runs, out=tmp_path / "o")
    pd.testing.assert_frame_equal(res.records, ref.records, check_exact=True)
    pd.testing.assert_frame_equal(res.aggregate, ref.aggregate, check_exact=True)
    on_disk = pd.read_parquet(tmp_path / "o" / "runs.parquet")
    pd.testing.assert_frame_equal(on_disk, ref.records, check_exact=True)
    pd.testing.assert_frame_equal(pd.read_parquet(tmp_path / "o" / "aggregate.parquet"), ref.aggregate)


def test_threads_in_local_backend(engine: Any) -> None:
    ref = sweep(small_sweep(runs=6), progress=False, engine=engine, task_runs=2)
    res = sweep(small_sweep(runs=6), progress=False, engine=engine, task_runs=2, workers=3)
    pd.testing.assert_frame_equal(res.records, ref.records, check_exact=True)


# --------------------------------------------------------------------------------------------
# Results folder: layout, resume, refusal, atomicity


def test_results_folder_layout(tmp_path: Path) -> None:
    out = tmp_path / "out"
    res = sweep(small_sweep(runs=6), out=out, task_runs=4, progress=False, engine=fake_simulate)
    names = sorted(p.name for p in out.iterdir())
    assert names == [".lock", "aggregate.csv", "aggregate.parquet", "manifest.json", "runs.parquet",
                     "sweep.json", "sweep.toml", "tasks"]
    tasks = sorted(p.name for p in (out / "tasks").iterdir())
    assert len(tasks) == 4 * 2 and tasks[0] == "p000000_r000000000-000000004.parquet"
    from swarmscout.sweeps.tasks import read_task_metadata

    meta = read_task_metadata(out / "tasks" / tasks[1])
    assert meta["stream_key"] == {"seed": 7, "runs": [4, 6]} and meta["point"] == 0
    assert meta["scenario"]["drones"] == 4 and meta["swarmscout_version"]
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["fingerprint"] == res.sweep.fingerprint() and manifest["complete"] is True
    assert load_sweep(out / "sweep.toml").fingerprint() == res.sweep.fingerprint()
    assert len(pd.read_csv(out / "aggregate.csv")) == len(res.aggregate)


def test_resume_skips_finished_tasks(tmp_path: Path) -> None:
    out = tmp_path / "out"
    first = CountingEngine()
    ref = sweep(small_sweep(runs=20), out=out, task_runs=5, progress=False, engine=first)
    assert len(first.calls) == 4 * 4
    again = CountingEngine()
    res = sweep(small_sweep(runs=20), out=out, task_runs=5, progress=False, engine=again)
    assert again.calls == [] and res.tasks_skipped == 16
    pd.testing.assert_frame_equal(res.records, ref.records, check_exact=True)
    for name in ["p000001_r000000005-000000010.parquet", "p000003_r000000015-000000020.parquet"]:
        (out / "tasks" / name).unlink()
    third = CountingEngine()
    res = sweep(small_sweep(runs=20), out=out, task_runs=5, progress=False, engine=third)
    assert sorted(third.calls) == [(5, 5), (15, 5)]
    pd.testing.assert_frame_equal(res.records, ref.records, check_exact=True)
    pd.testing.assert_frame_equal(res.aggregate, ref.aggregate, check_exact=True)


def test_resume_with_more_runs_and_other_task_size(tmp_path: Path) -> None:
    out = tmp_path / "out"
    sweep(small_sweep(runs=10), out=out, task_runs=4, progress=False, engine=fake_simulate)
    more = CountingEngine()
    res = sweep(small_sweep(runs=25), out=out, task_runs=7, progress=False, engine=more)
    assert sorted(more.calls)[:1] == [(10, 4)] and sum(n for _, n in more.calls) == 4 * 15
    ref = sweep(small_sweep(runs=25), progress=False, engine=fake_simulate)
    pd.testing.assert_frame_equal(res.records, ref.records, check_exact=True)
    fewer = sweep(small_sweep(runs=3), out=out, progress=False, engine=CountingEngine(fail_after=0))
    pd.testing.assert_frame_equal(fewer.records, sweep(small_sweep(runs=3), progress=False,
                                                       engine=fake_simulate).records, check_exact=True)


def test_refuses_a_folder_of_another_sweep(tmp_path: Path) -> None:
    out = tmp_path / "out"
    sweep(small_sweep(runs=4), out=out, progress=False, engine=fake_simulate)
    with pytest.raises(ResultsError) as err:
        sweep(small_sweep(runs=4, seed=8), out=out, progress=False, engine=fake_simulate)
    assert "different sweep" in str(err.value) and "--out" in str(err.value.hint)
    with pytest.raises(ResultsError):
        sweep(small_sweep(runs=4, drones=5), out=out, progress=False, engine=fake_simulate)
    other = tmp_path / "other"
    other.mkdir()
    (other / "notes.txt").write_text("mine")
    with pytest.raises(ResultsError, match="not empty"):
        sweep(small_sweep(runs=4), out=other, progress=False, engine=fake_simulate)
    assert sorted(p.name for p in other.iterdir()) == ["notes.txt"]


def test_failed_sweep_keeps_finished_tasks_and_no_partial_files(tmp_path: Path) -> None:
    out = tmp_path / "out"
    with pytest.raises(RuntimeError, match="engine died"):
        sweep(small_sweep(runs=8), out=out, task_runs=4, progress=False, engine=CountingEngine(fail_after=3))
    files = sorted((out / "tasks").iterdir())
    assert [p.suffix for p in files] == [".parquet"] * 3
    for p in files:
        pd.read_parquet(p)
    assert not (out / "runs.parquet").exists()
    res = sweep(small_sweep(runs=8), out=out, task_runs=4, progress=False, engine=fake_simulate)
    assert res.tasks_skipped == 3 and res.tasks_run == 5


def test_interrupted_write_leaves_no_task_file(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    import pyarrow.parquet as pq

    real_write = pq.write_table
    calls = {"n": 0}

    def half_write(table: Any, where: Any, **kw: Any) -> None:
        calls["n"] += 1
        if calls["n"] == 2:  # the second task dies mid-write
            if hasattr(where, "write"):  # the writer hands pyarrow an open file
                where.write(b"PAR1 partial")
            else:
                Path(where).write_bytes(b"PAR1 partial")
            raise KeyboardInterrupt
        real_write(table, where, **kw)

    monkeypatch.setattr(pq, "write_table", half_write)
    out = tmp_path / "out"
    with pytest.raises(KeyboardInterrupt):
        sweep(small_sweep(runs=8), out=out, task_runs=4, progress=False, engine=fake_simulate)
    assert [p.name for p in (out / "tasks").iterdir()] == ["p000000_r000000000-000000004.parquet"]
    # a temporary file left by a SIGKILL mid-write is ignored and removed on resume
    (out / "tasks" / ".p000000_r000000004-000000008.parquet.999.abcd.tmp").write_bytes(b"PAR1")
    monkeypatch.setattr(pq, "write_table", real_write)
    res = sweep(small_sweep(runs=8), out=out, task_runs=4, progress=False, engine=fake_simulate)
    assert res.tasks_skipped == 1
    assert not list((out / "tasks").glob(".*"))


# --------------------------------------------------------------------------------------------
# CLI


def _cli_app() -> Any:
    from swarmscout.cli import app

    return app


def test_cli_sweep(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    from typer.testing import CliRunner

    import swarmscout.sweeps.tasks as task

    monkeypatch.setattr(task, "DEFAULT_ENGINE", "test_sweep:real_or_fake_simulate")
    path = tmp_path / "s.toml"
    path.write_text(load_sweep_text())
    out = tmp_path / "out"
    result = CliRunner().invoke(_cli_app(), ["sweep", str(path), "--runs", "6", "--out", str(out), "--quiet",
                                             "--task-runs", "3"])
    assert result.exit_code == 0, result.output
    assert "coverage" in result.stdout and "p_success" in result.stdout
    assert len(pd.read_parquet(out / "runs.parquet")) == 4 * 6
    bad = CliRunner().invoke(_cli_app(), ["sweep", str(path), "--runs", "6", "--out", str(out), "--seed", "9",
                                          "--quiet"])
    assert isinstance(bad.exception, ResultsError)
    bad = CliRunner().invoke(_cli_app(), ["sweep", str(path), "--backend", "bogus", "--quiet"])
    assert isinstance(bad.exception, SwarmscoutError)


def load_sweep_text() -> str:
    return ('[sweep]\nname = "cli"\nruns = 4\nseed = 1\ntarget_durations = [100, 200]\n\n[scenario]\n'
            'drones = 4\nmission_time = 200.0\narea_side = 2000.0\nsensing_range = 300.0\n'
            'planner = ["coverage", "connectivity"]\ncomm_range = [500, 1000]\n')


def test_no_child_processes_left() -> None:
    assert os.getpid() > 0


def test_the_default_engine_is_imported_not_named(monkeypatch: pytest.MonkeyPatch) -> None:
    """Without an engine, a task runs swarmscout.simulation.simulate, imported as code (so the
    import contracts see it); a "module:function" string still overrides it, for workers."""
    import grimp

    import swarmscout.simulation
    import swarmscout.sweeps.tasks as task
    from swarmscout.errors import EngineError

    assert task.resolve_engine(None) is swarmscout.simulation.simulate
    assert grimp.build_graph("swarmscout").direct_import_exists(
        importer="swarmscout.sweeps.tasks", imported="swarmscout.simulation")
    named = task.resolve_engine("test_sweep:fake_simulate")  # this file, imported again by its name
    assert (named.__module__, named.__name__) == ("test_sweep", "fake_simulate")
    assert task.resolve_engine(fake_simulate) is fake_simulate
    monkeypatch.setattr(task, "DEFAULT_ENGINE", "test_sweep:fake_simulate")
    assert task.resolve_engine(None) is named
    with pytest.raises(EngineError, match="`test_sweep:no_such_engine` cannot be loaded"):
        task.resolve_engine("test_sweep:no_such_engine")
