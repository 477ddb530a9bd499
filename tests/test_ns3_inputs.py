"""The ns-3 commands' inputs: every bad one ends in a clear refusal (exit 2 naming the option,
the value and what is allowed) before anything is written, or in a correct result; the
scenario fields the replay does not model are refused; an output folder is never overwritten
or shared; the replay's build honours CXX with flags and an empty HOME."""

from __future__ import annotations

import json
import os
import pwd
import subprocess
import sys

import numpy as np
import pandas as pd
import pytest

from swarmscout.cli import main
from swarmscout.errors import ScenarioError, SwarmscoutError
from swarmscout.ns3 import build
from swarmscout.ns3.mobility import Waypoints, write_mobility
from swarmscout.ns3.replay import (
    MIN_INTERVAL,
    NOT_REPLAYED,
    ONLY_WITH,
    REPLAYED,
    ReplayOptions,
    check_replayed,
    replay_run,
    replay_runs,
)
from swarmscout.recording import record
from swarmscout.scenario import field_reference, make_scenario

SMALL = ["--set", "drones=3", "--set", "mission_time=300", "--runs", "1"]


def _refused(capsys, args, words):
    code = main(args)
    err = capsys.readouterr().err
    assert code == 2, err
    assert all(w in err for w in words), err
    assert "Traceback" not in err and "internal error" not in err


@pytest.mark.parametrize("args, words", [
    (["--td", "nan"], ["--td", "nan", "finite number of seconds > 0"]),
    (["--td", "-5"], ["--td", "-5", "> 0"]),
    (["--td", "0"], ["--td", "`0", "> 0"]),
    (["--td", "inf"], ["--td", "inf", "finite"]),
    (["--interval", "1e-300"], ["interval", "1e-300", ">= 0.001"]),
    (["--interval", "0.0009"], ["interval", "0.0009", ">= 0.001"]),
    (["--jobs", "-1"], ["--jobs", "-1", "whole number >= 1"]),
    (["--jobs", "0"], ["--jobs", "`0`", "whole number >= 1"]),
    (["--jobs", str(10**12)], ["--jobs", str(10**12), "SWARMSCOUT_MAX_THREADS"]),
    (["--first-run", str(2**64)], ["--first-run", str(2**64)]),
])
def test_bad_replay_arguments_exit_2_and_write_nothing(tmp_path, capsys, args, words):
    _refused(capsys, ["ns3", *SMALL, "--out", str(tmp_path / "o"), *args], words)
    assert list(tmp_path.iterdir()) == []


def test_a_huge_replay_is_sized_before_it_starts(tmp_path, capsys):
    """10^8 runs: refused at once by the limits `simulate` applies (memory or time), naming --runs."""
    _refused(capsys, ["ns3", "--runs", "100000000", "--out", str(tmp_path / "o")],
             ["--runs", "100000000 ns-3 replay(s)", "SWARMSCOUT_LIMITS=off"])
    assert list(tmp_path.iterdir()) == []
    # from Python too, before ns-3 is looked for
    with pytest.raises(SwarmscoutError, match="runs: 100000000 ns-3 replay"):
        replay_runs(make_scenario({}), 100_000_000, 0, 2400.0)


@pytest.mark.parametrize("values, field", [
    (dict(drone_comm_ranges=[500.0, 800.0, 900.0]), "drone_comm_ranges"),
    (dict(radio="probabilistic"), "radio"),
    (dict(radio="log_distance", shadowing_sigma_db=4.0), "radio"),
    (dict(targets=2), "targets"),
    (dict(false_alarm_rate=0.001), "false_alarm_rate"),
])
def test_fields_the_replay_does_not_model_are_refused(tmp_path, capsys, values, field):
    sets = sum((["--set", f"{k}={v if isinstance(v, str) else json.dumps(v)}"] for k, v in values.items()), [])
    _refused(capsys, ["ns3", *SMALL, *sets, "--out", str(tmp_path / "o")],
             [f"{field}:", "not modelled by the ns-3 replay", f"leave {field} at its default"])
    assert list(tmp_path.iterdir()) == []
    with pytest.raises(ScenarioError, match=f"^{field}: ") as err:
        replay_run(dict(drones=3, mission_time=300.0, **values), 0, 0, 200.0)
    assert err.value.field == field


def test_every_realism_field_is_replayed_or_refused():
    """A realism field added to the engine must be classified here: modelled by the replay, or refused."""
    realism = {r["name"] for r in field_reference() if r["source"] == "realism"}
    classified = set(NOT_REPLAYED) | set(REPLAYED) | set(ONLY_WITH)
    assert realism == classified
    assert not set(NOT_REPLAYED) & set(REPLAYED)
    assert all(dep in NOT_REPLAYED for dep in ONLY_WITH.values())
    # the modelled ones pass, set away from their defaults
    sc = make_scenario(dict(drones=3, drone_speeds=[4.0, 5.0, 6.0], drone_join_times=[0.0, 10.0, 20.0],
                            battery_time=200.0, drone_sensing_ranges=[300.0, 400.0, 500.0],
                            detection_model="probabilistic", detection_p0=0.9, detection_falloff=1.0,
                            target_speed=2.0, altitude=100.0))
    assert check_replayed(sc) is sc


def test_a_replay_of_modelled_realism_follows_the_recording():
    """Probabilistic detection, per-drone sensing ranges and a moving target are the recording's:
    the replay's detection is the engine's, and ns-3 delivers."""
    sc = dict(planner="connectivity", drones=5, comm_range=900.0, mission_time=900.0, area_side=2000.0,
              detection_model="probabilistic", detection_p0=0.8, detection_falloff=0.5,
              drone_sensing_ranges=[400.0, 450.0, 500.0, 550.0, 600.0], target_speed=3.0)
    for run in range(10):
        rec = record(sc, seed=2, run=run)
        if rec.t_notify - rec.target_start < 800:
            break
    row = replay_run(sc, 2, run, 800.0, ReplayOptions(routing="aodv"))
    assert row["simulated"] and row["t_detect"] == rec.t_detect - rec.target_start
    assert row["detector"] == rec.detector and row["engine_notified"]
    assert row["ns3_delivered"]


def test_the_shortest_interval_ends_with_a_bounded_number_of_packets(tmp_path):
    """At MIN_INTERVAL a sender out of range sends one packet per millisecond, and the replay ends."""
    bs = [1000.0, 1000.0]
    wp = Waypoints(times=[np.array([0.0, 20.0])] * 2, points=[np.array([[31000.0, 1000.0]] * 2), np.array([bs, bs])],
                   end=20.0, area_side=2000.0)
    trace = write_mobility(wp, tmp_path / "far.ns2", "ns2")
    (tmp_path / "s.txt").write_text("0 0.0\n")
    out = json.loads(subprocess.run(
        [str(build.replay_binary()), f"--trace={trace}", "--nodes=2", f"--senders={tmp_path / 's.txt'}",
         "--routing=aodv", "--rc=1000", "--rbs=1000", f"--interval={MIN_INTERVAL!r}", "--stop=5"],
        capture_output=True, text=True, check=True, timeout=120).stdout)
    assert out["delivered"] is False and 4990 <= out["sent"] <= 5000
    assert ReplayOptions(interval=MIN_INTERVAL).check().interval == MIN_INTERVAL


# --- the output folder --------------------------------------------------------------------------


def test_an_earlier_runs_table_is_kept_unless_forced(tmp_path, capsys):
    out = tmp_path / "o"
    args = ["ns3", *SMALL, "--td", "200", "--out", str(out), "-q"]
    assert main(args) == 0, capsys.readouterr().err
    capsys.readouterr()
    table = out / "runs.parquet"
    before = table.read_bytes()
    _refused(capsys, [*args[:-3], "--seed", "5", "--out", str(out)], ["--out", str(out), "runs.parquet", "--force"])
    assert table.read_bytes() == before
    assert main([*args, "--seed", "5", "--force"]) == 0, capsys.readouterr().err
    capsys.readouterr()
    assert list(pd.read_parquet(table)["seed"]) == [5]
    # a runs.parquet that is not a regular file is refused, --force or not
    other = tmp_path / "p"
    (other / "runs.parquet").mkdir(parents=True)
    _refused(capsys, ["ns3", *SMALL, "--out", str(other), "--force"], ["runs.parquet", "not a regular file"])


def test_a_folder_another_replay_holds_is_refused(tmp_path, capsys):
    """A second replay into a folder another process is writing into stops at once."""
    out = tmp_path / "o"
    out.mkdir()
    holder = subprocess.Popen(
        [sys.executable, "-c", "import sys; from filelock import FileLock; l = FileLock(sys.argv[1]); l.acquire(); "
         "print('held', flush=True); sys.stdin.read()", str(out / ".lock")],
        stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline().strip() == "held"
        _refused(capsys, ["ns3", *SMALL, "--out", str(out)], ["another ns-3 replay is writing into", str(out)])
        assert not (out / "runs.parquet").exists()
    finally:
        holder.communicate("", timeout=30)
    assert main(["ns3", *SMALL, "--td", "200", "--out", str(out), "-q"]) == 0, capsys.readouterr().err
    assert (out / "runs.parquet").is_file()


# --- the study ----------------------------------------------------------------------------------

STUDY = """
[sweep]
runs = 1
seed = 4
target_durations = [300]

[scenario]
planner = "connectivity"
drones = 4
comm_range = 800
mission_time = 400
area_side = 2000

[ns3]
routing = "aodv"
"""


def test_a_study_of_another_seed_is_refused_in_the_same_folder(tmp_path, capsys):
    sweep = tmp_path / "s.toml"
    sweep.write_text(STUDY)
    out = tmp_path / "study"
    assert main(["study", "ns3", str(sweep), "--out", str(out)]) == 0, capsys.readouterr().err
    capsys.readouterr()
    files = {p: p.read_bytes() for p in out.rglob("*") if p.is_file()}
    _refused(capsys, ["study", "ns3", str(sweep), "--seed", "5", "--out", str(out)],
             ["--seed", "seed 4, not 5", "--seed 4"])
    assert {p: p.read_bytes() for p in out.rglob("*") if p.is_file()} == files
    # the same seed resumes; another folder gets the other seed's rows
    assert main(["study", "ns3", str(sweep), "--seed", "4", "--out", str(out)]) == 0
    assert main(["study", "ns3", str(sweep), "--seed", "5", "--out", str(tmp_path / "s5")]) == 0
    capsys.readouterr()
    rows = pd.read_parquet(next((tmp_path / "s5" / "runs").glob("*.parquet")))
    assert list(rows["seed"]) == [5]


@pytest.mark.parametrize("args, words", [
    (["--jobs", "-1"], ["--jobs", "-1", "whole number >= 1"]),
    (["--jobs", "0"], ["--jobs", "`0`"]),
    (["--runs", "100000000"], ["100000000", "ns-3 replay(s)"]),
    (["--first-run", str(2**64 - 1)], ["first_run", str(2**64 - 1)]),
])
def test_bad_study_arguments_exit_2_and_write_nothing(tmp_path, capsys, args, words):
    sweep = tmp_path / "s.toml"
    sweep.write_text(STUDY)
    _refused(capsys, ["study", "ns3", str(sweep), "--out", str(tmp_path / "o"), *args], words)
    assert not (tmp_path / "o").exists()


def test_a_study_of_an_unmodelled_field_is_refused(tmp_path, capsys):
    sweep = tmp_path / "s.toml"
    sweep.write_text(STUDY.replace("area_side = 2000", "area_side = 2000\ntargets = [1, 3]"))
    _refused(capsys, ["study", "ns3", str(sweep), "--out", str(tmp_path / "o")], ["targets:", "`3`", "not modelled"])
    assert not (tmp_path / "o").exists()


# --- building the replay --------------------------------------------------------------------------


@pytest.mark.parametrize("home", ["", "relative/home"])
def test_an_empty_or_relative_home_puts_the_cache_in_the_users_home(monkeypatch, home):
    monkeypatch.delenv("SWARMSCOUT_CACHE", raising=False)
    monkeypatch.setenv("HOME", home)
    cache = build._cache_dir()
    assert cache == build.Path(pwd.getpwuid(os.getuid()).pw_dir) / ".cache" / "swarmscout"
    assert cache.is_absolute() and str(cache) != "/.cache/swarmscout"


def test_a_compiler_with_flags_builds_the_replay(monkeypatch, tmp_path):
    monkeypatch.setenv("SWARMSCOUT_CACHE", str(tmp_path))
    monkeypatch.setenv("CXX", "g++ -O0 -g0")
    exe = build.replay_binary()
    assert exe.parent == tmp_path and exe.is_file()
    proc = subprocess.run([str(exe), "--PrintHelp"], capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0 and "--interval" in proc.stdout


@pytest.mark.parametrize("cxx, words", [
    ("no-such-compiler -O0", ["CXX", "no-such-compiler", "not found"]),
    ('g++ "-O0', ["CXX", "is not a command"]),
])
def test_a_bad_compiler_is_named(monkeypatch, tmp_path, capsys, cxx, words):
    monkeypatch.setenv("SWARMSCOUT_CACHE", str(tmp_path / "cache"))
    monkeypatch.setenv("CXX", cxx)
    _refused(capsys, ["ns3", *SMALL, "--td", "200", "--out", str(tmp_path / "o")], words)
    assert not (tmp_path / "o").exists()
