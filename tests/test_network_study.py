"""The pure functions of scripts/network_study.py (the study of docs/network.md): the paired
gain and its interval, the capped time to notification, the pairing by run, the fit."""

from __future__ import annotations

import importlib.util
import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from swarmscout.metrics import Z95, mean_interval

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def study():
    spec = importlib.util.spec_from_file_location("network_study", ROOT / "scripts" / "network_study.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_paired_interval_is_the_interval_of_the_differences(study):
    rng = np.random.default_rng(3)
    shared = rng.exponential(300.0, 400)  # what both planners' runs share (the target)
    a = shared + rng.normal(80.0, 10.0, 400)
    b = shared
    mean, lo, hi, n = study.paired_gain(a, b)
    d = a - b
    half = Z95 * d.std(ddof=1) / math.sqrt(400)
    assert n == 400
    assert mean == pytest.approx(d.mean())
    assert (lo, hi) == pytest.approx((d.mean() - half, d.mean() + half))
    # common random numbers: far narrower than the unpaired interval of either sample
    _, alo, ahi, _ = mean_interval(a)
    assert hi - lo < 0.2 * (ahi - alo)
    assert lo < 80.0 < hi


def test_paired_gain_refuses_samples_of_different_length(study):
    with pytest.raises(ValueError, match="differ in length"):
        study.paired_gain([1.0, 2.0], [1.0])


def test_capped_time_counts_a_run_not_notified_within_td_as_td(study):
    t = study.capped_time([10.0, np.nan, 500.0, 300.0], 300.0)
    assert t.tolist() == [10.0, 300.0, 300.0, 300.0]
    assert study.notified([10.0, np.nan, 500.0, 300.0], 300.0).tolist() == [True, False, False, True]


def test_gain_pairs_runs_by_run_number_not_by_position(study):
    cov = pd.DataFrame({"run": [2, 0, 1], "t_detect": [20.0, 10.0, 5.0], "t_notify": [100.0, 50.0, np.nan]})
    conn = pd.DataFrame({"run": [0, 1, 2, 3], "t_detect": [30.0, 900.0, 85.0, 1.0], "t_notify": [40.0, 1000.0, 90.0, 5.0]})
    g = study.gain_row(cov, conn, 300.0)
    assert g["pairs"] == 3  # run 3 has no coverage twin
    # runs 0, 1, 2: coverage 50, 300 (never), 100; connectivity 40, 300 (too late), 90
    assert g["gain_time"] == pytest.approx((10.0 + 0.0 + 10.0) / 3)
    assert g["gain_p_success"] == pytest.approx(0.0)
    # the delay from detection, on runs 0 and 2 (both notified): coverage 40 and 80, connectivity 10 and 5
    assert g["pairs_notified"] == 2
    assert g["gain_delay"] == pytest.approx((30.0 + 75.0) / 2)


def test_difference_interval_combines_both_standard_errors(study):
    x = {"m": 1.0, "m_lo": 1.0 - Z95 * 0.3, "m_hi": 1.0 + Z95 * 0.3}
    y = {"m": 0.5, "m_lo": 0.5 - Z95 * 0.4, "m_hi": 0.5 + Z95 * 0.4}
    d, lo, hi = study.difference(x, y, "m")
    assert d == pytest.approx(0.5)
    assert (lo, hi) == pytest.approx((0.5 - Z95 * 0.5, 0.5 + Z95 * 0.5))


def test_fit_picks_the_loss_whose_runs_are_nearest(study):
    rng = np.random.default_rng(5)

    def runs(delay: float, n: int = 300) -> pd.DataFrame:
        t_detect = rng.uniform(0.0, 1000.0, n)
        return pd.DataFrame({"run": np.arange(n), "t_detect": t_detect, "immediate": False,
                             "t_notify": t_detect + rng.exponential(delay, n)})

    ns3 = runs(60.0)
    model = {0.0: runs(5.0), 0.1: runs(55.0), 0.3: runs(400.0)}
    assert study.fit_loss(ns3, model, 2400.0) == 0.1


@pytest.mark.parametrize("args", [["loop", "--threads", "0"], ["replay", "--jobs", "-1"], ["fit", "--runs", "x"],
                                  ["loop", "--task-runs", "0"]])
def test_counts_out_of_range_exit_2_naming_the_option(study, args, capsys, tmp_path):
    with pytest.raises(SystemExit) as exc:
        study.main([*args, "--out", str(tmp_path)])
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert f"argument {args[1]}: `{args[2]}` is not a whole number >= 1" in err
    assert "Traceback" not in err
    assert not any(tmp_path.iterdir())


@pytest.mark.parametrize("args, says", [
    (["trace", "--first-run", "-1"], "argument --first-run: `-1` is not a whole number >= 0"),
    (["trace", "--point", "foo"], "--point: `foo` is not allowed"),
    (["trace", "--point", "nosuch:6:1000"], "unknown planner `nosuch`"),
    (["loop", "--point", "coverage:6:-5"], "comm_range: `-5` must be a finite number > 0"),
    (["table", "--fields", "tc_senders=x"], "tc_senders: `x` is not allowed"),
    (["table", "--fields", "nosuch=1"], "unknown field `nosuch`"),
    (["table", "--fields", "tc_senders"], "--fields: `tc_senders` is not allowed"),
    (["table", "--table", "no/such/file.md"], "--table: `no/such/file.md` has no agreement table"),
    (["table", "--fields", "message_loss=0.2"], "--fields: `message_loss` is set by `table` itself"),
    (["hello", "--fields", "hello_interval=3"], "--fields: `hello_interval` is set by `hello` itself"),
    (["planners", "--fields", "drones=10"], "--fields: `drones` is set by `planners` itself"),
])
def test_a_bad_point_or_run_exits_2_saying_what_is_wrong(study, args, says, capsys, tmp_path):
    with pytest.raises(SystemExit) as exc:
        study.main([*args, "--out", str(tmp_path)])
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert says in err and "Traceback" not in err
    assert not any(tmp_path.iterdir())


def test_loop_planners_count_a_closed_loop_success_by_its_notification_time(study, tmp_path):
    # closed-loop runs fly t_d = 2400 s (their t_d column); their success within 300 s is their
    # notification by 300 s, and the gain pairs only the runs that all six sets have
    def frame(t_notify, runs, **extra):
        t = np.asarray(t_notify, float)
        return pd.DataFrame({"run": runs, "t_detect": np.where(np.isnan(t), np.nan, t - 10.0), "immediate": False,
                             "t_notify": t, **extra})

    loops = {"coverage": [100.0, 500.0, np.nan, 200.0], "connectivity": [50.0, 250.0, 2000.0, 100.0]}
    for planner, t in loops.items():
        folder = tmp_path / "loop" / f"{planner}-6-1000"
        folder.mkdir(parents=True)
        frame(t, [0, 1, 2, 3], t_d=2400.0).to_parquet(folder / "runs.parquet")
    grid = pd.concat([frame([90.0, 400.0, np.nan, 310.0, 5.0], [0, 1, 2, 3, 4], planner=p, drones=6, comm_range=1000.0,
                            network=net)
                      for p in loops for net in ("ideal", "protocol")], ignore_index=True)
    grid = grid[~((grid.planner == "connectivity") & (grid.network == "ideal") & (grid.run == 3))]
    metrics, gains, diffs = study.loop_planners(tmp_path, grid)
    ns3 = metrics[(metrics.network == "ns-3 closed loop") & (metrics.t_d == 300.0)].set_index("planner")
    assert ns3.loc["coverage", "p_success"] == pytest.approx(2 / 4)
    assert ns3.loc["connectivity", "p_success"] == pytest.approx(3 / 4)
    ideal = metrics[(metrics.network == "ideal") & (metrics.t_d == 300.0)].set_index("planner")
    assert ideal.loc["coverage", "runs"] == 4  # run 4 has no closed-loop twin
    assert ideal.loc["connectivity", "runs"] == 3
    g = gains[(gains.network == "ns-3 closed loop") & (gains.t_d == 300.0)].iloc[0]
    assert g["pairs"] == 3  # run 3 is missing from one of the six
    assert g["gain_p_success"] == pytest.approx((0 + 1 + 0) / 3)
    # the closed loop minus the grid, paired: coverage within 300 s notified 100 and 200 (ns-3)
    # against 90 (both networks): +1/4 over its four runs
    d = diffs[(diffs.planner == "coverage") & (diffs.t_d == 300.0) & (diffs.against == "ideal")].iloc[0]
    assert (d["pairs"], d["diff"]) == (4, pytest.approx(1 / 4))
    path = study.loop_figure(tmp_path / "loop.png", metrics)
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_loop_tables_print_when_no_point_has_both_coverage_and_connectivity(study, tmp_path, capsys):
    # one closed-loop point of one planner: the planners' table and the differences print, and
    # the gain table (which needs coverage and connectivity at one point) is left out
    runs = [0, 1, 2]
    t = np.array([100.0, np.nan, 900.0])
    base = {"run": runs, "t_detect": t - 10.0, "immediate": False, "t_notify": t}
    folder = tmp_path / "loop" / "hybrid-26-500"
    folder.mkdir(parents=True)
    pd.DataFrame({**base, "t_d": 2400.0}).to_parquet(folder / "runs.parquet")
    grid = pd.concat([pd.DataFrame({**base, "planner": "hybrid", "drones": 26, "comm_range": 500.0, "network": net})
                      for net in ("ideal", "protocol")], ignore_index=True)
    metrics, gains, diffs = study.loop_planners(tmp_path, grid)
    assert gains.empty and len(metrics) and len(diffs)
    study.print_loop_planners(metrics, gains, diffs)
    out = capsys.readouterr().out
    assert "| 500 | 26 | hybrid | 3 |" in out
    assert "gain over coverage" not in out


def test_flights_part_at_the_first_time_a_position_differs_by_a_bit(study):
    times = [0.0, 2.0, 4.0, 6.0]
    a = [np.array([[1.0, 2.0], [3.0, 4.0]]) + t for t in times]
    b = [p.copy() for p in a]
    assert math.isnan(study.first_parting(times, a, b))
    b[2][1, 0] = np.nextafter(b[2][1, 0], np.inf)  # one drone, one coordinate, one ulp
    b[3][0, 0] += 5.0
    assert study.first_parting(times, a, b) == 4.0
    # positions as the closed loop's trace keeps them (lists) against arrays
    assert study.first_parting(times, [p.tolist() for p in a], b) == 4.0


def test_the_even_half_of_a_published_table_is_what_its_runs_give(study):
    # 200 runs of made-up detections and delays; the table's rows for all runs and the odd
    # ones, printed as docs/network.md prints them, read back; the even half derived from them
    rng = np.random.default_rng(4)
    t_detect = np.where(rng.random(200) < 0.8, rng.uniform(0, 2000, 200), np.nan)
    t_notify = np.where(rng.random(200) < 0.7, t_detect + rng.exponential(150, 200), np.nan)
    df = pd.DataFrame({"run": np.arange(200), "t_detect": t_detect, "t_notify": t_notify,
                       "immediate": np.zeros(200, bool)})
    rows = []
    for half, part in (("all", df), ("odd", df[df.run % 2 == 1])):
        m = study.metrics_row(part, study.LOOP_TD)
        cells = " | ".join(f"{(study.fmt_p if k.startswith('p_') else study.fmt_t)(m, k)} / x | yes +0 [-1, +1]"
                           for k in study.AGREE)
        rows.append(f"| coverage-6-1000 ({half}) | {len(part)} | model (defaults) | {cells} |")
    table = study.parse_agreement_table("\n".join(["| point | runs |", *rows, "| other | row |"]))
    assert set(table) == {"coverage-6-1000"} and set(table["coverage-6-1000"]) == {"all", "odd"}
    even = study.even_half(table["coverage-6-1000"]["all"], table["coverage-6-1000"]["odd"])
    want = study.metrics_row(df[df.run % 2 == 0], study.LOOP_TD)
    for k in ("p_detect", "p_notify"):
        for x in ("", "_lo", "_hi"):
            assert even[k + x] == pytest.approx(want[k + x], abs=1e-12)
    # the delays are printed to the second: the even mean is off by at most half a second per
    # notified run of both printed means, over the even ones
    notified = [want["time_notify_n"], study.metrics_row(df, study.LOOP_TD)["time_notify_n"]]
    odd_n = notified[1] - notified[0]
    assert abs(even["time_notify"] - want["time_notify"]) <= 0.5 * (notified[1] + odd_n) / notified[0]
    assert even["time_notify_lo"] < even["time_notify"] < even["time_notify_hi"]


def test_the_grids_take_the_protocol_models_fields(study):
    # with fields (OLSR's relays, say) the planners grid runs the protocol model only: those
    # fields are refused with the ideal network
    plain, mpr = study.planners_spec(), study.planners_spec({"tc_senders": "mpr"})
    assert plain["scenario"]["network"] == ["ideal", "protocol"] and "tc_senders" not in plain["scenario"]
    assert mpr["scenario"]["network"] == ["protocol"] and mpr["scenario"]["tc_senders"] == "mpr"
    assert study.hello_spec({"tc_senders": "mpr"})["scenario"]["tc_senders"] == "mpr"
    assert study.parse_fields(["tc_senders=mpr", "message_loss=0.1", "dead_reckoning=true"], "planners") == {
        "tc_senders": "mpr", "message_loss": 0.1, "dead_reckoning": True}
