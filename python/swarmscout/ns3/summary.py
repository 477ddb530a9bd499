"""p_notify and notification delays of replayed runs: the engine's disc model against ns-3.

Over the runs whose target is detected within t_d (as the paper's p_notify):
``p_notify_engine`` / ``p_notify_ns3`` are the fractions notified / delivered by t_0 + t_d
(Wilson 95% intervals), ``delay_*`` the mean time from detection to notification / delivery
over those runs (s, with a normal 95% interval, cut at 0), and ``p_immediate_engine`` the fraction
notified at the detection instant; ``p_within_1s_ns3`` the fraction delivered within 1 s of
the detection (ns-3's counterpart of "immediate").
"""

from __future__ import annotations

import math
from typing import Sequence

import numpy as np
import pandas as pd

from ..metrics import mean_interval, wilson_interval

__all__ = ["summarize"]


def _fraction(k: int, n: int) -> tuple[float, float, float]:
    """The fraction ``k / n`` and its Wilson 95% interval (NaN when ``n = 0``)."""
    lo, hi = wilson_interval(k, n)
    return (k / n if n else math.nan), float(lo), float(hi)


def _delay(x: np.ndarray) -> tuple[float, float, float]:
    """The mean of the finite delays (s) and its normal 95% interval, cut at 0 (delays are
    >= 0); NaN where there is no delay, and no interval (NaN) from a single delay."""
    mean, lo, hi, n = mean_interval(x)
    if n < 2:
        return mean, math.nan, math.nan
    return mean, max(lo, 0.0), hi


def summarize(df: pd.DataFrame, extra: Sequence[str] = ()) -> pd.DataFrame:
    """One row per (planner, drones, comm_range, routing, channel, t_d) of a table of replayed
    runs, and per value of the ``extra`` columns (a study's point and other varied fields)."""
    keys = list(dict.fromkeys(k for k in (*extra, "planner", "drones", "comm_range", "routing", "channel", "t_d") if k in df))
    rows = []
    for key, g in df.groupby(keys, sort=False):
        det = g[g["detected"]]
        n = len(det)
        row = dict(zip(keys, key if isinstance(key, tuple) else (key,)))
        row.update(runs=len(g), detected=n)
        for name, col in (("engine", "engine_notified"), ("ns3", "ns3_delivered")):
            p, lo, hi = _fraction(int(det[col].sum()), n)
            row.update({f"p_notify_{name}": p, f"p_notify_{name}_lo": lo, f"p_notify_{name}_hi": hi})
        row["p_immediate_engine"] = _fraction(int(det["engine_immediate"].sum()), n)[0]
        row["p_within_1s_ns3"] = _fraction(int((det["ns3_delivered"] & (det["ns3_delay"] <= 1.0)).sum()), n)[0]
        for name, col, ok in (("engine", "engine_delay", "engine_notified"), ("ns3", "ns3_delay", "ns3_delivered")):
            m, lo, hi = _delay(det.loc[det[ok], col].to_numpy(float))
            row.update({f"delay_{name}": m, f"delay_{name}_lo": lo, f"delay_{name}_hi": hi})
        both = det[det["engine_notified"] & det["ns3_delivered"]]
        row["extra_delay_ns3"] = float((both["ns3_delay"] - both["engine_delay"]).mean()) if len(both) else math.nan
        row["ns3_only"] = int((det["ns3_delivered"] & ~det["engine_notified"]).sum())
        row["engine_only"] = int((~det["ns3_delivered"] & det["engine_notified"]).sum())
        row["packets_sent"] = float(g["packets_sent"].mean())
        row["wall_s"] = float(g["wall_s"].sum())
        rows.append(row)
    return pd.DataFrame(rows)
