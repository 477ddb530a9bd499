"""The command line: output contracts and the bad inputs a user can give (each a one-paragraph error)."""

from __future__ import annotations

import json
import subprocess
import sys

import pandas as pd
import pytest

from swarmscout.cli import main
from swarmscout.metrics import METRICS


def run_cli(capsys, *args: str) -> tuple[int, str, str]:
    code = main(list(args))
    out, err = capsys.readouterr()
    return code, out, err


def test_json_output_has_every_field_and_metric(capsys):
    code, out, err = run_cli(capsys, "run", "--runs", "30", "--seed", "4", "--td", "300,2400", "--json", "--set", "drones=5")
    assert code == 0, err
    doc = json.loads(out)
    assert doc["runs"] == 30 and doc["seed"] == 4
    for field in ("planner", "drones", "area_side", "mission_time", "speed", "sensing_range", "comm_range",
                  "bs_range", "decision_period", "time_step", "info", "target_start", "speed_model"):
        assert field in doc["scenario"]
    assert doc["scenario"]["drones"] == 5
    assert set(doc["metrics"]) == {"300", "2400"}
    for m in METRICS:
        assert m in doc["metrics"]["2400"]
        assert f"{m}_ci" in doc["metrics"]["2400"]
    p = doc["metrics"]["2400"]["p_detect"]
    lo, hi = doc["metrics"]["2400"]["p_detect_ci"]
    assert 0 <= lo <= p <= hi <= 1


def test_table_output_and_records_file(capsys, tmp_path):
    out_file = tmp_path / "rec.parquet"
    code, out, err = run_cli(capsys, "run", "--runs", "20", "-q", "--set", "drones=4", "--out", str(out_file))
    assert code == 0, err
    assert "p_detect" in out and "t_d = 2400 s" in out
    df = pd.read_parquet(out_file)
    assert len(df) == 20
    csv = tmp_path / "rec.csv"
    assert main(["run", "--runs", "5", "-q", "--set", "drones=3", "--out", str(csv)]) == 0
    assert len(pd.read_csv(csv)) == 5


def test_scenario_file_and_set_override(capsys, tmp_path):
    f = tmp_path / "s.toml"
    f.write_text('planner = "connectivity"\ndrones = 7\ncomm_range = 500.0\n')
    code, out, err = run_cli(capsys, "run", str(f), "--runs", "10", "--json", "--set", "drones=3")
    assert code == 0, err
    sc = json.loads(out)["scenario"]
    assert sc["planner"] == "connectivity" and sc["drones"] == 3 and sc["comm_range"] == 500.0


BAD = [
    (["run", "missing.toml"], "does not exist"),
    (["run", "--set", "planner=warp"], "planner"),
    (["run", "--set", "colour=red"], "colour"),
    (["run", "--set", "info=everyone"], "info"),
    (["run", "--set", "comm_range=0"], "comm_range"),
    (["run", "--set", "sensing_range=-1"], "sensing_range"),
    (["run", "--set", "speed=-5"], "speed"),
    (["run", "--set", "area_side=0"], "area_side"),
    (["run", "--set", "mission_time=-1"], "mission_time"),
    (["run", "--set", "time_step=0"], "time_step"),
    (["run", "--set", "drones=0"], "drones"),
    (["run", "--set", "drones=2.5"], "drones"),
    (["run", "--set", "time_step=0.3"], "decision_period"),
    (["run", "--set", "speed=nan"], "speed"),
    (["run", "--set", "comm_range=inf"], "comm_range"),
    (["run", "--set", "sensing_range=6000"], "sensing_range"),
    (["run", "--set", "speed=50000"], "speed"),
    (["run", "--runs", "0"], "runs"),
    (["run", "--seed", "-3"], "seed"),
    (["run", "--seed", "1.5"], "seed"),
    (["run", "--td", "0"], "target duration"),
    (["run", "--td", "abc"], "target duration"),
    (["run", "--set", "novalue"], "FIELD=VALUE"),
    (["run", "--out", "x.xlsx"], "--out"),
]


@pytest.mark.parametrize("args,needle", BAD, ids=[" ".join(a) for a, _ in BAD])
def test_bad_input_is_one_clear_error(capsys, args, needle):
    code, out, err = run_cli(capsys, *args, "--runs" if "--runs" not in args else "--quiet", *( ["1"] if "--runs" not in args else []))
    assert code != 0
    assert needle in err, err
    assert "Traceback" not in err and "Traceback" not in out


def test_malformed_toml(capsys, tmp_path):
    f = tmp_path / "bad.toml"
    f.write_text("drones = = 3\n")
    code, _, err = run_cli(capsys, "run", str(f), "--runs", "1")
    assert code == 2 and "not valid TOML" in err


def test_bad_values_in_toml_name_the_field(capsys, tmp_path):
    f = tmp_path / "bad.toml"
    f.write_text('drones = "many"\n')
    code, _, err = run_cli(capsys, "run", str(f), "--runs", "1")
    assert code == 2 and "drones" in err and "many" in err


def test_console_script_exit_status_and_no_traceback():
    proc = subprocess.run(
        [sys.executable, "-m", "swarmscout.cli", "run", "--set", "drones=-1", "--runs", "1"],
        capture_output=True, text=True,
    )
    assert proc.returncode == 2
    assert "drones" in proc.stderr and "Traceback" not in proc.stderr


def test_help_lists_fields_with_units(capsys):
    code, out, _ = run_cli(capsys, "run", "--help")
    assert code == 0
    for field in ("comm_range", "decision_period", "info", "target_start"):
        assert field in out
    assert "(m)" in out and "(s)" in out
    code, out, _ = run_cli(capsys, "fields")
    assert "sensing_range" in out and code == 0


def test_version_option_prints_the_version(capsys):
    from swarmscout import __version__

    assert run_cli(capsys, "--version") == (0, f"{__version__}\n", "")
    # eager: it wins over a command that follows, and needs none
    code, out, _ = run_cli(capsys, "--version", "run", "--runs", "0")
    assert (code, out) == (0, f"{__version__}\n")
    assert run_cli(capsys, "version")[:2] == (0, f"{__version__}\n")


def test_version_option_of_the_installed_command():
    from swarmscout import __version__

    out = subprocess.run([sys.executable, "-m", "swarmscout.cli", "--version"], capture_output=True, text=True)
    assert (out.returncode, out.stdout) == (0, f"{__version__}\n")


def test_every_command_is_a_function_of_its_module_registered_in_one_table():
    import ast
    from pathlib import Path

    import typer

    from swarmscout import cli

    for c in cli.COMMANDS:
        module = sys.modules[c.function.__module__]
        assert module.__name__.startswith("swarmscout.cli."), c
        assert c.function.__qualname__ == c.function.__name__ and getattr(module, c.function.__name__) is c.function, c
    # the modules of the commands register nothing themselves
    for path in sorted(Path(cli.__file__).parent.glob("*.py")):
        if path.name in ("__init__.py", "__main__.py"):
            continue
        calls = [n.func.attr for n in ast.walk(ast.parse(path.read_text())) if isinstance(n, ast.Call)
                 and isinstance(n.func, ast.Attribute)]
        assert not {"command", "add_typer", "callback"} & set(calls), path.name
    # what the command line has is the table: 11 commands, the 3 studies, the one renamed name
    group = typer.main.get_command(cli.app)
    top = {c.name for c in cli.COMMANDS if not c.group}
    assert len(cli.COMMANDS) == 14 and set(group.commands) == top | {"study"} | set(cli.MOVED)
    assert set(group.commands["study"].commands) == {"hybrid", "readings", "ns3"}


def test_every_command_has_its_help(capsys):
    from swarmscout.cli import COMMANDS

    for c in COMMANDS:
        path = [c.group, c.name] if c.group else [c.name]
        code, out, err = run_cli(capsys, *path, "--help")
        assert code == 0, (path, err)
        assert f"{' '.join(path)} [OPTIONS]" in out, (path, out)
    code, out, _ = run_cli(capsys, "--help")
    assert code == 0 and "ns3-study" not in out and "study" in out


@pytest.mark.parametrize("args", [["ns3-study", "--runs", "50", "--out", "results/my study"], ["ns3-study", "--help"]])
def test_the_former_ns3_study_is_refused_with_its_new_name(args):
    proc = subprocess.run([sys.executable, "-m", "swarmscout.cli", *args], capture_output=True, text=True)
    assert proc.returncode == 2 and proc.stdout == ""
    assert "`swarmscout ns3-study` is now `swarmscout study ns3`" in proc.stderr
    assert f"swarmscout study ns3 {' '.join(args[1:])}" in proc.stderr.replace("'results/my study'", "results/my study")
    assert "Traceback" not in proc.stderr


def test_study_ns3_runs_the_ns3_study(capsys, tmp_path, monkeypatch):
    import swarmscout.ns3.study as ns3_study

    calls = []

    def fake_study(out, first_run, jobs, study, say):
        calls.append((out, study.sweep.runs, study.sweep.seed, first_run, jobs))
        return pd.DataFrame({"planner": ["coverage"], "drones": [6], "comm_range": [500.0], "routing": ["olsr"],
                             "t_d": [2400.0], "runs": [3],
                             "detected": [3], "p_notify_engine": [1.0], "p_notify_ns3": [0.5],
                             "delay_engine": [0.0], "delay_ns3": [1.5]})

    monkeypatch.setattr(ns3_study, "run_study", fake_study)
    monkeypatch.setattr(ns3_study, "write_figures", lambda summary, folder: [])
    tmp_path.joinpath("o").mkdir()
    code, out, err = run_cli(capsys, "study", "ns3", "--runs", "3", "--seed", "2", "--out", str(tmp_path / "o"))
    assert code == 0, err
    assert calls == [(tmp_path / "o", 3, 2, 0, None)]
    assert "coverage" in out and len(pd.read_csv(tmp_path / "o" / "summary.csv")) == 1
