"""Tests of the metrics (docs/model.md section 8, docs/dev/contracts.md)."""

from __future__ import annotations

import doctest
import json
import math
import statistics
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from swarmscout import metrics
from swarmscout.metrics import METRICS, PROBABILITIES, mean_interval, metrics_to_json, summarize, wilson_interval

NAN = math.nan
Z = 1.959963984540054


def hand_records() -> pd.DataFrame:
    """Seven runs written out by hand (times in s)."""
    return pd.DataFrame(
        {
            "run": np.arange(7, dtype="int64"),
            "t_start": np.zeros(7),
            "target_x": np.zeros(7),
            "target_y": np.zeros(7),
            "t_detect": [0.0, 50.0, 80.0, 150.0, NAN, 90.0, 180.0],
            "detector": pd.array([0, 1, 2, 0, None, 3, 1], dtype="Int64"),
            "immediate": [True, False, True, False, False, False, True],
            "t_notify": [0.0, 120.0, 80.0, 300.0, NAN, NAN, 180.0],
            "hops": pd.array([1, 2, 3, 1, None, None, 2], dtype="Int64"),
        }
    )


def test_doctests() -> None:
    result = doctest.testmod(metrics)
    assert result.attempted > 0
    assert result.failed == 0


def test_names() -> None:
    assert METRICS == (
        "p_detect",
        "p_notify_immediate",
        "p_notify_later",
        "p_notify",
        "p_success",
        "time_detect",
        "time_notify",
        "time_notify_later",
        "time_mission",
    )
    assert PROBABILITIES == ("p_detect", "p_notify_immediate", "p_notify_later", "p_notify", "p_success")


def test_one_95_percent_quantile() -> None:
    """Every 95% interval of the package takes its z from metrics.Z95: the value is written once."""
    assert metrics.Z95 == pytest.approx(statistics.NormalDist().inv_cdf(0.975), rel=1e-15)
    package = Path(metrics.__file__).parent
    holders = sorted(str(p.relative_to(package)) for p in package.rglob("*.py") if "1.95996" in p.read_text())
    assert holders == ["metrics.py"]


def test_wilson_known_values() -> None:
    lo, hi = wilson_interval(5, 10)
    assert float(lo) == pytest.approx(0.2366, abs=1e-4)
    assert float(hi) == pytest.approx(0.7634, abs=1e-4)
    lo, hi = wilson_interval(0, 10)
    assert float(lo) == 0.0
    assert float(hi) == pytest.approx(Z**2 / 10 / (1 + Z**2 / 10), rel=1e-12)  # 0.27753
    lo, hi = wilson_interval(10, 10)
    assert float(lo) == pytest.approx(1 - 0.27753, abs=1e-5)
    assert float(hi) == 1.0
    # 81 of 263 (a textbook example): [0.2553, 0.3662]
    lo, hi = wilson_interval(81, 263)
    assert (round(float(lo), 4), round(float(hi), 4)) == (0.2553, 0.3662)


def test_wilson_vectorised_and_nan() -> None:
    lo, hi = wilson_interval([0, 5, 3], [0, 10, 3])
    assert np.isnan(lo[0]) and np.isnan(hi[0])
    assert lo[1] == pytest.approx(0.2366, abs=1e-4)
    assert hi[2] == 1.0
    lo99, hi99 = wilson_interval(5, 10, z=2.5758293035489)
    assert lo99 < 0.2366 and hi99 > 0.7634


def test_mean_interval() -> None:
    m, lo, hi, n = mean_interval([0.0, 80.0])
    assert (m, n) == (40.0, 2)
    half = Z * math.sqrt(3200.0) / math.sqrt(2)  # s = 56.5685, half = 78.3986
    assert lo == pytest.approx(40 - half) and hi == pytest.approx(40 + half)
    assert mean_interval([7.0]) == (7.0, 7.0, 7.0, 1)
    m, lo, hi, n = mean_interval([])
    assert n == 0 and all(math.isnan(v) for v in (m, lo, hi))


def test_summarize_by_hand() -> None:
    s = summarize(hand_records(), [100.0, 200.0])
    assert list(s["t_d"]) == [100.0, 200.0]
    assert list(s["runs"]) == [7, 7]
    assert list(s["detections"]) == [4, 6]
    cols = ["t_d", "runs", "detections"] + [f"{m}{x}" for m in METRICS for x in ("", "_lo", "_hi", "_n")]
    assert list(s.columns) == cols

    a, b = s.iloc[0], s.iloc[1]
    # t_d = 100: detected runs 0, 1, 2, 5; notified (t_notify <= 100) runs 0, 2, both immediate
    expected_a = {
        "p_detect": (4 / 7, 7),
        "p_notify_immediate": (2 / 4, 4),
        "p_notify_later": (0 / 4, 4),
        "p_notify": (2 / 4, 4),
        "p_success": (2 / 7, 7),
        "time_detect": ((0 + 50 + 80 + 90) / 4, 4),
        "time_notify": (0.0, 2),
        "time_mission": (40.0, 2),
    }
    # t_d = 200: detected 0, 1, 2, 3, 5, 6; immediate 0, 2, 6; later 1 (at 120); run 3 at 300 is late
    expected_b = {
        "p_detect": (6 / 7, 7),
        "p_notify_immediate": (3 / 6, 6),
        "p_notify_later": (1 / 6, 6),
        "p_notify": (4 / 6, 6),
        "p_success": (4 / 7, 7),
        "time_detect": (550 / 6, 6),
        "time_notify": (70 / 4, 4),
        "time_notify_later": (70.0, 1),
        "time_mission": ((0 + 120 + 80 + 180) / 4, 4),
    }
    for row, expected in ((a, expected_a), (b, expected_b)):
        for m, (value, n) in expected.items():
            assert row[m] == pytest.approx(value, abs=1e-12), m
            assert row[f"{m}_n"] == n, m
            assert row[f"{m}_lo"] <= row[m] <= row[f"{m}_hi"], m
    # no later notification by t_d = 100: the mean is undefined
    assert a["time_notify_later_n"] == 0
    assert math.isnan(a["time_notify_later"]) and math.isnan(a["time_notify_later_lo"])
    # intervals: Wilson for probabilities, normal for means
    lo, hi = wilson_interval(2, 4)
    assert (a["p_notify_lo"], a["p_notify_hi"]) == (pytest.approx(float(lo)), pytest.approx(float(hi)))
    half = Z * math.sqrt(3200.0) / math.sqrt(2)
    assert a["time_mission_lo"] == pytest.approx(40 - half) and a["time_mission_hi"] == pytest.approx(40 + half)
    assert (a["time_notify_lo"], a["time_notify_hi"]) == (0.0, 0.0)
    assert (b["time_notify_later_lo"], b["time_notify_later_hi"]) == (70.0, 70.0)
    # p_notify is the sum of its parts
    for row in (a, b):
        assert row["p_notify"] == pytest.approx(row["p_notify_immediate"] + row["p_notify_later"])
        assert row["p_success"] == pytest.approx(row["p_detect"] * row["p_notify"])


def test_summarize_nothing_detected() -> None:
    rec = pd.DataFrame({"t_detect": [NAN, NAN], "immediate": [False, False], "t_notify": [NAN, NAN]})
    s = summarize(rec, [300.0]).iloc[0]
    assert s["p_detect"] == 0.0 and s["p_detect_n"] == 2
    assert s["p_detect_lo"] == 0.0 and 0 < s["p_detect_hi"] < 1
    assert s["p_success"] == 0.0
    for m in ("p_notify_immediate", "p_notify_later", "p_notify"):
        assert s[f"{m}_n"] == 0
        assert math.isnan(s[m]) and math.isnan(s[f"{m}_lo"]) and math.isnan(s[f"{m}_hi"])
    for m in ("time_detect", "time_notify", "time_notify_later", "time_mission"):
        assert s[f"{m}_n"] == 0 and math.isnan(s[m])
    # and with no runs at all
    empty = summarize(rec.iloc[:0], [300.0]).iloc[0]
    assert empty["runs"] == 0 and math.isnan(empty["p_detect"])


def test_summarize_uses_t_d_column() -> None:
    rec = pd.DataFrame(
        {
            "t_d": [100.0, 100.0, 200.0, 200.0, 200.0],
            "t_detect": [10.0, NAN, 150.0, 190.0, NAN],
            "immediate": [True, False, False, True, False],
            "t_notify": [10.0, NAN, 199.0, 190.0, NAN],
        }
    )
    s = summarize(rec, [100.0, 200.0])
    assert list(s["runs"]) == [2, 3]
    assert list(s["p_detect"]) == [0.5, pytest.approx(2 / 3)]
    assert s.iloc[1]["p_notify_later"] == 0.5
    assert s.iloc[1]["time_notify_later"] == pytest.approx(49.0)


def test_metrics_to_json() -> None:
    j = metrics_to_json(summarize(hand_records(), [100.0, 200.0, 2400.0]))
    assert set(j) == {"100", "200", "2400"}
    e = j["100"]
    assert e["p_detect"] == pytest.approx(4 / 7)
    assert e["p_detect_n"] == 7 and isinstance(e["p_detect_n"], int)
    assert len(e["p_detect_ci"]) == 2 and e["p_detect_ci"][0] < e["p_detect"] < e["p_detect_ci"][1]
    assert e["time_notify_later"] is None and e["time_notify_later_ci"] == [None, None]
    assert e["time_mission"] == 40.0 and e["time_mission_n"] == 2
    text = json.dumps(j, allow_nan=False)  # no NaN leaks into the JSON
    assert json.loads(text)["200"]["p_notify_later"] == pytest.approx(1 / 6)


record_strategy = st.lists(
    st.tuples(
        st.one_of(st.just(NAN), st.floats(0, 1000)),
        st.booleans(),
        st.one_of(st.just(NAN), st.floats(0, 500)),
    ),
    min_size=0,
    max_size=40,
)


@settings(max_examples=80, deadline=None)
@given(rows=record_strategy, t_d=st.floats(0, 1200))
def test_probabilities_in_unit_interval(rows: list[tuple[float, bool, float]], t_d: float) -> None:
    # make the records consistent: notified only if detected, immediate ones at t_detect
    t_detect = [r[0] for r in rows]
    immediate = [bool(r[1]) and not math.isnan(r[0]) for r in rows]
    t_notify = [
        NAN if math.isnan(td) else (td if imm else td + dn)
        for td, imm, dn in zip(t_detect, immediate, (r[2] for r in rows))
    ]
    rec = pd.DataFrame({"t_detect": t_detect, "immediate": immediate, "t_notify": t_notify})
    s = summarize(rec, [t_d]).iloc[0]
    for m in PROBABILITIES:
        if s[f"{m}_n"] == 0:
            assert math.isnan(s[m])
            continue
        assert 0.0 <= s[f"{m}_lo"] <= s[m] <= s[f"{m}_hi"] <= 1.0
    if s["detections"] > 0:
        assert s["p_notify"] == pytest.approx(s["p_notify_immediate"] + s["p_notify_later"])
        assert s["p_notify"] <= 1.0
    for m in ("time_detect", "time_notify", "time_mission"):
        if s[f"{m}_n"] > 0:
            assert s[m] >= 0.0
            assert s[f"{m}_lo"] <= s[m] <= s[f"{m}_hi"]
