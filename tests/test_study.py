"""The hybrid study: paired comparisons, the comparison table and its figures."""

from __future__ import annotations

import numpy as np
import pytest

from swarmscout.paper.study import paired_difference, run_study, write_figures


def test_paired_difference_by_hand():
    a = np.array([1, 1, 0, 1], dtype=bool)
    b = np.array([1, 0, 0, 0], dtype=bool)
    m, lo, hi = paired_difference(a, b)
    # differences 0, 1, 0, 1: mean 0.5, sd 0.57735, half-width 1.96 * 0.57735 / 2
    assert m == pytest.approx(0.5)
    assert hi - m == pytest.approx(1.959963984540054 * 0.5773502691896258 / 2)
    assert m - lo == pytest.approx(hi - m)


def test_small_study_writes_table_and_figures(tmp_path):
    res = run_study(runs=40, seed=3, out=tmp_path, drones=(6,), comm_ranges=(1000.0,), weights=(0.5,),
                    target_durations=(600.0, 2400.0), progress=False)
    t = res.table
    assert len(t) == 2 and set(t["t_d"]) == {600.0, 2400.0}
    for col in ("p_coverage", "p_connectivity", "p_detect_then_deliver", "best_w", "hybrid_gain", "winner"):
        assert col in t
    assert t["best_w"].eq(0.5).all()
    # success probabilities grow with t_d for every scheme
    a, b = t.sort_values("t_d").iloc[0], t.sort_values("t_d").iloc[1]
    for col in ("p_coverage", "p_connectivity", "p_detect_then_deliver", "p_best_hybrid"):
        assert 0 <= a[col] <= b[col] <= 1
    # every planner saw the same targets (common random numbers)
    xs = res.records.groupby("label")["target_x"].apply(lambda s: tuple(s.round(9)))
    assert xs.nunique() == 1
    figs = write_figures(res, tmp_path / "figures")
    assert len(figs) == 4 and all(p.stat().st_size > 1000 for p in figs)
    assert (tmp_path / "comparison.csv").is_file()
