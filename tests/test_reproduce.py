"""reproduce: the sweeps, figures 3-6 (files and data), the claims checks and the CLI command."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

import swarmscout.paper.reproduce as reproduce_module
from swarmscout.errors import SwarmscoutError
from swarmscout.metrics import METRICS
from swarmscout.paper import figures, grid
from swarmscout.paper.analytic import ideal_mobile, static_border_corrected
from swarmscout.paper.claims import HOLDS, NOT, UNCHECKED, check_claims, claims_frame, claims_markdown, combine
from swarmscout.paper.reproduce import reproduce

GRID_N = [2, 6, 10, 15, 26, 40, 50]
GRID_RC = [500.0, 1000.0, 2000.0]
GRID_TD = [100.0, 300.0, 1200.0, 1500.0, 2000.0, 2400.0]


def paper_like_table(swap: bool = False, tds=GRID_TD) -> pd.DataFrame:
    """A hand-made aggregate table built to satisfy claims 1, 2, 4, 6 and 7 (no noise).

    coverage p_detect = Eq. (1); connectivity lower, growing with r_c and N_m; immediate
    notification N/40 for coverage (1 from 40 drones at r_c = 1000 m), from 0.8 to 1 at 15
    drones for connectivity; everything is eventually notified; coverage detects 100 s sooner
    (x 1000 / r_c), connectivity notifies sooner. ``swap`` exchanges the planners' labels.
    """
    rows = []
    for planner in ("coverage", "connectivity", "static"):
        for rc in GRID_RC:
            k = 1000.0 / rc
            for n in GRID_N:
                for td in tds:
                    cov_pd = float(ideal_mobile(td, n))
                    if planner == "coverage":
                        pdet = cov_pd
                        pni = min(1.0, n / 40.0 * math.sqrt(rc / 1000.0))
                        tdet, tnot = 500.0 - 5 * n, 300.0 * k
                    elif planner == "connectivity":
                        pdet = cov_pd * (1.0 - 0.5 * (500.0 / rc) * math.exp(-n / 15.0))
                        pni = min(1.0, 0.5 + n / 50.0) if rc < 1000 else min(1.0, 0.8 + 0.2 * n / 15.0)
                        tdet, tnot = 500.0 - 5 * n + 100.0 * k, 50.0
                    else:
                        pdet = float(static_border_corrected(n))
                        pni = min(1.0, n / 30.0)
                        tdet, tnot = 0.0, 0.0
                    later = 0.0 if planner == "static" else 1.0 - pni
                    values = {
                        "p_detect": pdet, "p_notify_immediate": pni, "p_notify_later": later,
                        "p_notify": pni + later, "p_success": pdet * (pni + later), "time_detect": tdet,
                        "time_notify": tnot, "time_notify_later": tnot, "time_mission": tdet + tnot,
                    }
                    label = {"coverage": "connectivity", "connectivity": "coverage"}.get(planner, planner) if swap else planner
                    row = {"planner": label, "drones": n, "comm_range": rc, "t_d": td, "runs": 2000,
                           "detections": int(2000 * pdet)}
                    for m in METRICS:
                        row[m] = row[f"{m}_lo"] = row[f"{m}_hi"] = values[m]
                        row[f"{m}_n"] = 2000
                    rows.append(row)
    return pd.DataFrame(rows)


# --- figures on a hand-made table -------------------------------------------------------------


@pytest.mark.parametrize("number", grid.FIGURES)
def test_figure_functions_on_a_hand_made_table(number, tmp_path):
    agg = paper_like_table()
    fig, data = figures.FIGURE_FUNCTIONS[number](agg)
    assert list(data.columns) == list(figures.DATA_COLUMNS)
    assert len(data) > 0 and set(data["figure"]) == {number}
    curves = set(data["curve"])
    for planner in ("coverage", "connectivity"):
        for rc in GRID_RC:
            assert f"{planner}, $r_c$ = {rc:g} m" in curves
    if number in ("3", "4"):
        assert {"ideal mobile, Eq. (1)", "static, Eq. (1) at t = 0", "static, border-corrected", "static, simulated"} <= curves
        assert len(fig.axes) == 2
        # the simulated coverage values are the table's
        cov = data[(data["curve"] == "coverage, $r_c$ = 1000 m") & (data["source"] == "simulation")]
        assert np.allclose(cov["value"], cov["lo"])
    if number == "3":
        assert set(data["panel"]) == {"N_m = 6", "N_m = 26"}
        ideal = data[data["curve"] == "ideal mobile, Eq. (1)"]
        assert np.allclose(ideal["value"], ideal_mobile(ideal["t_d"].to_numpy(), ideal["drones"].to_numpy()))
    if number == "5":
        assert len(fig.axes) == 3
        static = data[data["planner"] == "static"]
        assert set(static["metric"]) == {"p_notify_immediate", "p_notify"}
    if number == "6":
        assert set(data["metric"]) == {"time_detect", "time_notify", "time_mission"}
        assert "static" not in set(data["planner"])
    paths = figures.write_figure(fig, data, tmp_path, f"fig{number}")
    assert all(p.stat().st_size > 0 for p in paths)


def test_figures_name_what_is_missing():
    agg = paper_like_table(tds=[100.0, 1200.0])
    with pytest.raises(SwarmscoutError, match="t_d = 300"):
        figures.figure4(agg)
    with pytest.raises(SwarmscoutError, match="2400"):
        figures.figure5(agg)
    with pytest.raises(SwarmscoutError, match="N_m"):
        figures.figure3(agg[~agg["drones"].isin([6, 26])])
    with pytest.raises(SwarmscoutError, match="columns"):
        figures.figure6(agg.drop(columns=["planner"]))


def test_parse_figures():
    assert grid.parse_figures("all") == ["3", "4", "5", "6"]
    assert grid.parse_figures("5,3") == ["3", "5"]
    with pytest.raises(SwarmscoutError, match="7"):
        grid.parse_figures("7")
    assert grid.drones_for(["3"], grid.FULL_DRONES) == [6, 26]


# --- claims on hand-made tables ---------------------------------------------------------------


def test_claims_on_a_paper_like_table():
    claims = {c.number: c for c in check_claims(paper_like_table())}
    assert set(claims) == set(range(1, 8))
    for number in (1, 2, 4, 6, 7):
        assert claims[number].verdict == HOLDS, (number, claims[number].reason)
    # claim 3: Eq. (1) itself grows with N at 300 s and crosses the reachability bound
    assert claims[3].checks[0].verdict == NOT
    # claim 5: connectivity at r_c = 1000 is 0.8-0.93 below 15 drones, not ~1
    assert claims[5].checks[1].verdict != HOLDS
    frame = claims_frame(claims.values())
    assert list(frame.columns) == ["claim", "claim_verdict", "statement", "verdict", "numbers", "reason"]
    assert "| 4 |" in claims_markdown(list(claims.values()))


def test_claims_with_the_planners_swapped_do_not_hold():
    claims = {c.number: c for c in check_claims(paper_like_table(swap=True))}
    assert claims[7].checks[0].verdict == NOT  # "coverage detects sooner"
    assert claims[7].checks[1].verdict == NOT  # "connectivity notifies sooner"
    assert claims[7].checks[3].verdict == NOT  # mission time
    assert claims[6].checks[0].verdict == NOT  # later notification higher for coverage
    assert claims[2].checks[3].verdict == NOT  # connectivity low at r_c = 500 m


def test_claims_without_the_points_are_not_checked():
    agg = paper_like_table(tds=[100.0, 1200.0])
    claims = {c.number: c for c in check_claims(agg)}
    for number in (4, 5, 6, 7):
        assert claims[number].verdict == UNCHECKED


def test_combine():
    assert combine([HOLDS, HOLDS]) == HOLDS
    assert combine([NOT, UNCHECKED]) == NOT
    assert combine([HOLDS, NOT]) == "partly"
    assert combine([UNCHECKED]) == UNCHECKED


# --- the real thing, small --------------------------------------------------------------------


@pytest.fixture
def tiny_quick(monkeypatch):
    """`--quick` with a tiny grid, so the command runs in seconds."""
    monkeypatch.setattr(reproduce_module, "QUICK_DRONES", (2, 6, 26))
    monkeypatch.setattr(reproduce_module, "QUICK_TD", (300.0, 1200.0, 2400.0))


def test_cli_reproduce_quick_writes_every_figure(tiny_quick, tmp_path, capsys):
    from swarmscout.cli import main

    out = tmp_path / "quick"
    assert main(["reproduce", "--quick", "--runs", "12", "--out", str(out), "--quiet"]) == 0
    printed = capsys.readouterr().out
    for f in grid.FIGURES:
        for ext in ("png", "pdf", "csv"):
            path = out / "figures" / f"fig{f}.{ext}"
            assert path.is_file() and path.stat().st_size > 0, path
            assert str(path) in printed
        data = pd.read_csv(out / "figures" / f"fig{f}.csv")
        assert list(data.columns) == list(figures.DATA_COLUMNS)
        assert len(data) > 0
    agg = pd.read_csv(out / "aggregate.csv")
    assert set(agg["planner"]) == {"coverage", "connectivity", "static"}
    assert sorted(agg["drones"].unique()) == [2, 6, 26]
    assert set(agg["runs"]) == {12}
    assert (out / "claims.csv").stat().st_size > 0
    assert "The paper's claims" in printed
    # resumable: a second call runs nothing and gives the same table
    res = reproduce(quick=True, runs=12, out=out, progress=False)
    pd.testing.assert_frame_equal(
        res.aggregate.reset_index(drop=True), agg, check_dtype=False, check_exact=False, rtol=1e-12
    )


def test_reproduce_single_figure_runs_only_what_it_needs(tmp_path):
    res = reproduce("3", runs=8, out=tmp_path, progress=False, target_durations=[500.0, 2500.0])
    assert sorted(res.aggregate["drones"].unique()) == [6, 26]
    assert set(res.files) == {"3"}
    assert sorted(p.name for p in (tmp_path / "sweeps").iterdir()) == ["N06", "N26"]


@pytest.mark.parametrize(
    "args, message",
    [
        (["--figure", "7"], "not a figure"),
        (["--backend", "ray"], "not supported"),
        (["--runs", "0"], "--runs"),
        (["--seed", "-1"], "seed"),
    ],
)
def test_cli_reproduce_bad_input(args, message, tmp_path, capsys):
    from swarmscout.cli import main

    assert main(["reproduce", "--out", str(tmp_path / "x"), "--quiet", *args]) == 2
    err = capsys.readouterr().err
    assert message in err and "hint" in err


def test_analytic_curves_follow_the_scenario():
    agg = paper_like_table()
    _, data = figures.figure3(agg, scenario={"speed_model": "uniform"})
    ideal = data[data["curve"] == "ideal mobile, Eq. (1)"]
    expected = ideal_mobile(ideal["t_d"].to_numpy(), ideal["drones"].to_numpy(), mean_speed=2.5)
    assert np.allclose(ideal["value"], expected)
    assert grid.baseline_params({"speed_model": "uniform", "speed": 10.0})["mean_speed"] == 5.0
