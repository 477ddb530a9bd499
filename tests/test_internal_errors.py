"""Inputs that used to end in an internal error (exit 3) or a traceback, each now a clear
refusal with exit 2: deeply nested or huge TOML, records with text or infinities handed to the
plots, a SLURM that refuses jobs, and values echoed in full in an error."""

from __future__ import annotations

import os
import stat
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from swarmscout import Scenario, simulate
from swarmscout.cli import main
from swarmscout.errors import ECHO_LIMIT, ScenarioError, SwarmscoutError
from swarmscout.scenario import MAX_NESTING, make_scenario

CLI = [sys.executable, "-m", "swarmscout.cli"]


def cli(capsys: pytest.CaptureFixture[str], *args: str) -> tuple[int, str]:
    code = main(list(args))
    return code, capsys.readouterr().err


def _refused(code: int, err: str, *words: str) -> None:
    assert code == 2, err
    assert "internal error" not in err and "Traceback" not in err, err
    for w in words:
        assert w in err, (w, err)


# -- deeply nested TOML ---------------------------------------------------------------------


@pytest.mark.parametrize("depth", [MAX_NESTING + 1, 5000])
def test_deeply_nested_scenario_and_sweep_files(capsys, tmp_path: Path, depth: int) -> None:
    value = "[" * depth + "]" * depth
    sc = tmp_path / "deep.toml"
    sc.write_text(f"drones = {value}\n")
    _refused(*cli(capsys, "run", str(sc), "--runs", "1", "-q"), "deep.toml", str(MAX_NESTING))
    sw = tmp_path / "deep_sweep.toml"
    sw.write_text(f"[sweep]\nruns = 2\n[scenario]\ndrones = {value}\n")
    _refused(*cli(capsys, "sweep", str(sw), "--out", str(tmp_path / "o")), "deep_sweep.toml")
    _refused(*cli(capsys, "run", "--runs", "1", "-q", "--set", f"drones={value}"), "--set drones")
    assert not (tmp_path / "o").exists()


def test_nesting_a_sweep_needs_is_read(tmp_path: Path) -> None:
    from swarmscout.scenario import read_toml

    f = tmp_path / "ok.toml"
    f.write_text("[sweep]\nruns = 2\n[scenario]\ndrone_speeds = [[5.0, 6.0], [7.0, 8.0]]\n")
    assert read_toml(f)["scenario"]["drone_speeds"] == [[5.0, 6.0], [7.0, 8.0]]


def test_huge_numbers_and_files(capsys, tmp_path: Path) -> None:
    digits = "9" * 100_000
    _refused(*cli(capsys, "run", "--runs", "1", "-q", "--set", f"drones={digits}"), "--set drones", "digits")
    f = tmp_path / "bigint.toml"
    f.write_text(f"drones = {digits}\n")
    _refused(*cli(capsys, "run", str(f), "--runs", "1", "-q"), "bigint.toml")
    big = tmp_path / "big.toml"
    with big.open("w") as fh:  # 50 MB: refused by its size, before it is parsed
        fh.write('planner = "')
        fh.write("y" * 50_000_000)
        fh.write('"\n')
    _refused(*cli(capsys, "run", str(big), "--runs", "1", "-q"), "big.toml", "MiB")


# -- a bad value echoed in full -------------------------------------------------------------


def test_a_long_value_is_echoed_cut(capsys, tmp_path: Path) -> None:
    long = "x" * 100_000
    code, err = cli(capsys, "run", "--runs", "1", "-q", "--set", f"planner={long}")
    _refused(code, err, "planner", "... (100000 characters)")
    assert len(err) < 2000, len(err)
    f = tmp_path / "long.toml"
    f.write_text(f'planner = "{"z" * 1_000_000}"\n')
    code, err = cli(capsys, "run", str(f), "--runs", "1", "-q")
    _refused(code, err, "long.toml", "... (1000000 characters)")
    assert len(err) < 2000, len(err)
    with pytest.raises(ScenarioError) as e:
        make_scenario({"planner": long})
    assert "x" * ECHO_LIMIT + "... (100000 characters)" in str(e.value)
    assert "x" * (ECHO_LIMIT + 1) not in str(e.value)


def test_a_short_value_is_echoed_whole() -> None:
    err = SwarmscoutError(f"drones: `{'7' * ECHO_LIMIT}` is not allowed", "`ok`")
    assert err.message == f"drones: `{'7' * ECHO_LIMIT}` is not allowed" and err.hint == "`ok`"


# -- records handed to the plots ------------------------------------------------------------


@pytest.fixture(scope="module")
def records() -> pd.DataFrame:
    return simulate(Scenario(drones=6, mission_time=300.0), runs=20, seed=1)


def _bad_records(records: pd.DataFrame, tmp_path: Path) -> dict[str, tuple[Path, str]]:
    text = records.copy()
    text["t_detect"] = text["t_detect"].astype(str)
    inf = records.copy()
    inf.loc[1, "t_notify"] = np.inf
    infx = records.copy()
    infx.loc[2, "target_x"] = -np.inf
    out = {}
    for name, df, words in (("text", text, "t_detect"), ("inf", inf, "t_notify"), ("infx", infx, "target_x")):
        p = tmp_path / f"{name}.parquet"
        df.to_parquet(p)
        out[name + ".parquet"] = (p, words)
    c = tmp_path / "inf.csv"
    inf.to_csv(c, index=False)
    out["inf.csv"] = (c, "t_notify")
    t = tmp_path / "text.csv"
    odd = records.copy()
    odd["t_notify"] = odd["t_notify"].astype(object)
    odd.loc[3, "t_notify"] = "never"
    odd.to_csv(t, index=False)
    out["text.csv"] = (t, "t_notify")
    return out


@pytest.mark.parametrize("kind", ["cdf", "missed"])
def test_plots_refuse_records_with_text_or_infinities(capsys, tmp_path: Path, records: pd.DataFrame, kind: str) -> None:
    for name, (path, column) in _bad_records(records, tmp_path).items():
        png = tmp_path / f"{kind}-{name}.png"
        _refused(*cli(capsys, "plot", kind, "--records", str(path), "-o", str(png)), path.name, column)
        assert not png.exists()
    good = tmp_path / "good.parquet"
    records.to_parquet(good)
    code, err = cli(capsys, "plot", kind, "--records", str(good), "-o", str(tmp_path / "ok.png"))
    assert code == 0, err
    assert (tmp_path / "ok.png").stat().st_size > 1000


# -- a SLURM that cannot take the jobs ------------------------------------------------------

SWEEP = "[sweep]\nruns = 4\ntask_runs = 2\ntarget_durations = [300]\n[scenario]\ndrones = [4]\nmission_time = [200]\n"


def _slurm_sweep(tmp_path: Path, env: dict[str, str], timeout: float) -> subprocess.CompletedProcess[str]:
    f = tmp_path / "sw.toml"
    f.write_text(SWEEP)
    return subprocess.run([*CLI, "sweep", str(f), "--out", str(tmp_path / "out"), "--backend", "slurm"],
                          capture_output=True, text=True, env=env, timeout=timeout, cwd=tmp_path)


def test_slurm_without_sbatch_on_path(tmp_path: Path) -> None:
    bin_dir = tmp_path / "bin"
    bin_dir.mkdir()
    os.symlink(sys.executable, bin_dir / "python")
    res = _slurm_sweep(tmp_path, {**os.environ, "PATH": str(bin_dir)}, 120)
    _refused(res.returncode, res.stderr, "sbatch", "not on PATH")


def test_slurm_whose_sbatch_refuses_the_jobs(tmp_path: Path) -> None:
    """An sbatch that fails at once (an account that does not exist): its own message, exit 2."""
    bin_dir = tmp_path / "bin"
    bin_dir.mkdir()
    sbatch = bin_dir / "sbatch"
    sbatch.write_text("#!/bin/sh\necho 'sbatch: error: Batch job submission failed: Invalid account' >&2\nexit 1\n")
    sbatch.chmod(sbatch.stat().st_mode | stat.S_IXUSR)
    res = _slurm_sweep(tmp_path, {**os.environ, "PATH": f"{bin_dir}:{os.environ['PATH']}"}, 120)
    _refused(res.returncode, res.stderr, "sbatch refused the worker job", "Invalid account")
    assert "Status.created" not in res.stderr


def test_slurm_with_a_configuration_that_cannot_be_used(tmp_path: Path) -> None:
    """The machine's own sbatch with SLURM_CONF pointing at an empty file (it gives up at once;
    a missing file makes it retry for a minute, with the same outcome): its message, exit 2."""
    import shutil

    if shutil.which("sbatch") is None:  # the project's script installs slurm-wlm (as test_slurm does)
        subprocess.run(["bash", str(Path(__file__).resolve().parents[1] / "scripts" / "slurm-local"), "start"],
                       check=True, capture_output=True)
    conf = tmp_path / "empty.conf"
    conf.write_text("")
    res = _slurm_sweep(tmp_path, {**os.environ, "SLURM_CONF": str(conf)}, 120)
    _refused(res.returncode, res.stderr, "sbatch refused the worker job", "empty.conf", "ClusterName")
