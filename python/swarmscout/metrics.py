"""Mission metrics over runs (docs/model.md section 8), with confidence intervals.

``summarize`` turns per-run records (see docs/dev/contracts.md) into one row per target
duration t_d. Probabilities carry a 95% Wilson interval whose ``n`` is the number of runs in
the condition; mean times carry ``mean +- 1.96 s / sqrt(n)``. Times are in seconds.

>>> import pandas as pd
>>> rec = pd.DataFrame({"t_detect": [10.0, 50.0, float("nan")],
...                     "immediate": [True, False, False],
...                     "t_notify": [10.0, 80.0, float("nan")]})
>>> s = summarize(rec, [60.0, 100.0])
>>> s[["t_d", "runs", "detections", "p_detect", "p_notify", "time_mission"]].round(3).to_string(index=False)
'  t_d  runs  detections  p_detect  p_notify  time_mission\\n 60.0     3           2     0.667       0.5          10.0\\n100.0     3           2     0.667       1.0          45.0'
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from typing import TYPE_CHECKING, Any, Union

import numpy as np
from numpy.typing import ArrayLike, NDArray

if TYPE_CHECKING:  # pragma: no cover
    import pandas as pd

#: Per-run records: a DataFrame, or numpy arrays by column name (``simulate_arrays``).
Records = Union["pd.DataFrame", Mapping[str, NDArray[Any]]]
#: A summary: [`summarize`][swarmscout.summarize]'s DataFrame, or [`summary_rows`][swarmscout.metrics.summary_rows]' list of dicts.
Summary = Union["pd.DataFrame", Sequence[Mapping[str, Any]]]

__all__ = [
    "METRICS",
    "PROBABILITIES",
    "TIMES",
    "Z95",
    "mean_interval",
    "metrics_to_json",
    "summarize",
    "summary_rows",
    "wilson_interval",
]

#: Metric names in table order.
METRICS: tuple[str, ...] = (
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
#: Metrics that [`summarize`][swarmscout.summarize] appends after [`METRICS`][swarmscout.metrics.METRICS] when the records carry the
#: column they need (engine records always do): ``p_false_notification`` from ``t_false_notify``.
EXTRA_METRICS: dict[str, str] = {"p_false_notification": "t_false_notify"}
#: The probabilities among [`METRICS`][swarmscout.metrics.METRICS] (Wilson intervals).
PROBABILITIES: tuple[str, ...] = tuple(m for m in METRICS if m.startswith("p_"))
#: The mean times among [`METRICS`][swarmscout.metrics.METRICS] (s; normal intervals).
TIMES: tuple[str, ...] = tuple(m for m in METRICS if m.startswith("time_"))

#: The standard normal quantile of a two-sided 95% interval (``NormalDist().inv_cdf(0.975)``),
#: the one every 95% interval of swarmscout uses.
Z95 = 1.959963984540054


def wilson_interval(
    k: ArrayLike, n: ArrayLike, z: float = Z95
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Wilson score interval for a binomial proportion k / n.

    Args:
        k: successes (count), scalar or array.
        n: trials (count), broadcast with ``k``.
        z: standard normal quantile (1.96 for 95%).

    Returns:
        ``(lo, hi)`` arrays, NaN where ``n == 0``.

    >>> lo, hi = wilson_interval(5, 10)
    >>> round(float(lo), 4), round(float(hi), 4)
    (0.2366, 0.7634)
    """
    k = np.asarray(k, dtype=float)
    n = np.asarray(n, dtype=float)
    k, n = np.broadcast_arrays(k, n)
    with np.errstate(invalid="ignore", divide="ignore"):
        p = k / n
        z2 = z * z
        denom = 1.0 + z2 / n
        centre = (p + z2 / (2.0 * n)) / denom
        half = z * np.sqrt(np.maximum(p * (1.0 - p) / n + z2 / (4.0 * n * n), 0.0)) / denom
        lo = np.where(n > 0, np.clip(centre - half, 0.0, 1.0), np.nan)
        hi = np.where(n > 0, np.clip(centre + half, 0.0, 1.0), np.nan)
    # the exact edges (k = 0 or k = n) are 0 and 1 up to rounding
    lo = np.where((n > 0) & (k <= 0), 0.0, lo)
    hi = np.where((n > 0) & (k >= n), 1.0, hi)
    return lo, hi


def mean_interval(values: ArrayLike, z: float = Z95) -> tuple[float, float, float, int]:
    """Sample mean with a normal interval ``mean +- z s / sqrt(n)`` (s with ddof = 1).

    Non-finite values are dropped. ``n = 1`` gives ``[mean, mean]``; ``n = 0`` gives NaNs.

    Returns:
        ``(mean, lo, hi, n)`` in the unit of ``values``.

    >>> mean_interval([1.0, 2.0, 3.0])[:3] == (2.0, 2.0 - 1.959963984540054 / 3**0.5, 2.0 + 1.959963984540054 / 3**0.5)
    True
    >>> mean_interval([])
    (nan, nan, nan, 0)
    """
    v = np.asarray(values, dtype=float).ravel()
    v = v[np.isfinite(v)]
    n = int(v.size)
    if n == 0:
        return (math.nan, math.nan, math.nan, 0)
    mean = float(v.mean())
    if n == 1:
        return (mean, mean, mean, 1)
    half = z * float(v.std(ddof=1)) / math.sqrt(n)
    return (mean, mean - half, mean + half, n)


def _column(records: Records, name: str, dtype: Any) -> NDArray[Any]:
    """A records column as a plain numpy array (nullable values become NaN / False)."""
    col = records[name]
    if isinstance(col, np.ndarray):
        return col.astype(bool) if dtype is bool else col.astype(float)
    import pandas as pd

    if dtype is bool:
        return col.fillna(False).to_numpy(dtype=bool)
    return pd.to_numeric(col, errors="coerce").to_numpy(dtype=float, na_value=np.nan)


def _names(records: Records) -> Iterable[str]:
    return records.keys() if isinstance(records, Mapping) else records.columns


def _rows_of(records: Records, t_d: float) -> Records:
    """The records of target duration ``t_d`` when they have a ``t_d`` column, else all."""
    if "t_d" not in _names(records):
        return records
    keep = np.isclose(np.asarray(records["t_d"], dtype=float), t_d, rtol=1e-12, atol=0.0)
    if isinstance(records, Mapping):
        return {k: np.asarray(v)[keep] for k, v in records.items()}
    return records[keep]


def _summarize_one(t_detect: NDArray[np.float64], immediate: NDArray[np.bool_], t_notify: NDArray[np.float64], t_d: float) -> dict[str, float]:
    """The metrics of one target duration t_d (s) from per-run arrays."""
    runs = int(t_detect.size)
    with np.errstate(invalid="ignore"):
        detected = t_detect <= t_d  # NaN compares False
        notified = t_notify <= t_d
    notified_now = immediate & detected
    notified_later = ~immediate & notified
    n_det = int(detected.sum())
    row: dict[str, float] = {"t_d": float(t_d), "runs": runs, "detections": n_det}

    counts = {
        "p_detect": (int(detected.sum()), runs),
        "p_notify_immediate": (int(notified_now.sum()), n_det),
        "p_notify_later": (int(notified_later.sum()), n_det),
        "p_notify": (int(notified.sum()), n_det),
        "p_success": (int(notified.sum()), runs),
    }
    for name, (k, n) in counts.items():
        lo, hi = wilson_interval(k, n)
        row[name] = k / n if n > 0 else math.nan
        row[f"{name}_lo"] = float(lo)
        row[f"{name}_hi"] = float(hi)
        row[f"{name}_n"] = n

    samples = {
        "time_detect": t_detect[detected],
        "time_notify": (t_notify - t_detect)[notified],
        "time_notify_later": (t_notify - t_detect)[notified_later],
        "time_mission": t_notify[notified],
    }
    for name, values in samples.items():
        mean, lo, hi, n = mean_interval(values)
        row[name], row[f"{name}_lo"], row[f"{name}_hi"], row[f"{name}_n"] = mean, lo, hi, n
    return row


def summary_columns() -> list[str]:
    """Column names of [`summarize`][swarmscout.summarize]'s table, in order."""
    cols = ["t_d", "runs", "detections"]
    for m in METRICS:
        cols += [m, f"{m}_lo", f"{m}_hi", f"{m}_n"]
    return cols


def summary_rows(records: Records, target_durations: Iterable[float] | float) -> list[dict[str, Any]]:
    """The rows of [`summarize`][swarmscout.summarize] as dicts (same columns and values), without pandas when
    ``records`` is a mapping of numpy arrays."""
    durations: Sequence[float] = (
        [float(target_durations)] if np.isscalar(target_durations) else [float(t) for t in target_durations]  # type: ignore[arg-type]
    )
    rows = []
    for t_d in durations:
        sub = _rows_of(records, t_d)
        rows.append(
            _summarize_one(
                _column(sub, "t_detect", float),
                _column(sub, "immediate", bool),
                _column(sub, "t_notify", float),
                t_d,
            )
        )
    extra = [m for m, col in EXTRA_METRICS.items() if col in _names(records)]
    if extra:
        # p_false_notification: fraction of all runs whose BS got a false notification within
        # t_d (t_false_notify <= t_d), whatever happened to the true target (docs/realism.md)
        for t_d, row in zip(durations, rows):
            t_false = _column(_rows_of(records, t_d), "t_false_notify", float)
            with np.errstate(invalid="ignore"):
                k = int((t_false <= t_d).sum())
            n = int(t_false.size)
            lo, hi = wilson_interval(k, n)
            row["p_false_notification"] = k / n if n > 0 else math.nan
            row["p_false_notification_lo"] = float(lo)
            row["p_false_notification_hi"] = float(hi)
            row["p_false_notification_n"] = n
    return rows


def summarize(records: Records, target_durations: Iterable[float] | float) -> pd.DataFrame:
    """Metrics per target duration (docs/model.md section 8, docs/dev/contracts.md).

    Args:
        records: per-run records with columns ``t_detect`` (s, NaN if never), ``immediate``
            (bool) and ``t_notify`` (s, NaN if never); with a ``t_d`` column, only the rows of
            each requested t_d are used. A DataFrame, or numpy arrays by column name.
        target_durations: the t_d values (s).

    Returns:
        One row per t_d: ``t_d, runs, detections`` and, for every metric m of [`METRICS`][swarmscout.metrics.METRICS],
        ``m, m_lo, m_hi, m_n`` (``m_n`` the number of runs in the condition). NaN where n = 0.
        When the records have a ``t_false_notify`` column (engine records do), the columns of
        ``p_false_notification`` follow, the fraction of all runs with a false notification of
        the BS within t_d.
    """
    import pandas as pd

    rows = summary_rows(records, target_durations)
    columns = summary_columns()
    extra = [m for m, col in EXTRA_METRICS.items() if col in _names(records)]
    columns += [f"{m}{x}" for m in extra for x in ("", "_lo", "_hi", "_n")]
    out = pd.DataFrame(rows, columns=columns)
    int_cols = ["runs", "detections"] + [f"{m}_n" for m in (*METRICS, *extra)]
    return out.astype({c: "int64" for c in int_cols})


def summary_iter(summary: Summary) -> Iterable[Mapping[str, Any]]:
    """The rows of a summary, a DataFrame's or [`summary_rows`][swarmscout.metrics.summary_rows]', one mapping each."""
    if isinstance(summary, Sequence):
        return summary
    return (row for _, row in summary.iterrows())


def _finite_or_none(x: Any) -> float | None:
    x = float(x)
    return x if math.isfinite(x) else None


def metrics_to_json(summary: Summary) -> dict[str, dict[str, Any]]:
    """A [`summarize`][swarmscout.summarize] table as a JSON-ready dict keyed by ``"%g" % t_d``.

    Each entry holds, per metric m, ``m`` (value), ``m_ci`` ([lo, hi]) and ``m_n`` (int);
    NaN becomes None (JSON null). Also ``runs`` and ``detections``.

    Examples:
        >>> import pandas as pd
        >>> rec = pd.DataFrame({"t_detect": [float("nan")], "immediate": [False], "t_notify": [float("nan")]})
        >>> j = metrics_to_json(summarize(rec, [300]))
        >>> j["300"]["p_detect"], j["300"]["p_notify"], j["300"]["p_notify_ci"], j["300"]["p_notify_n"]
        (0.0, None, [None, None], 0)
    """
    out: dict[str, dict[str, Any]] = {}
    for row in summary_iter(summary):
        entry: dict[str, Any] = {"runs": int(row["runs"]), "detections": int(row["detections"])}
        for m in METRICS:
            entry[m] = _finite_or_none(row[m])
            entry[f"{m}_ci"] = [_finite_or_none(row[f"{m}_lo"]), _finite_or_none(row[f"{m}_hi"])]
            entry[f"{m}_n"] = int(row[f"{m}_n"])
        for m in EXTRA_METRICS:
            if m in row:
                entry[m] = _finite_or_none(row[m])
                entry[f"{m}_ci"] = [_finite_or_none(row[f"{m}_lo"]), _finite_or_none(row[f"{m}_hi"])]
                entry[f"{m}_n"] = int(row[f"{m}_n"])
        out["%g" % float(row["t_d"])] = entry
    return out
