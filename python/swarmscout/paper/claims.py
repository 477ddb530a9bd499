"""The paper's claims (docs/model.md section 11) as checks over the reproduction's aggregate table.

Each claim is split into the statements it makes; each statement is measured on the table
(columns ``planner, drones, comm_range, t_d`` and the metrics of [`swarmscout.metrics`][swarmscout.metrics]) and
gets a verdict: ``holds``, ``partly``, ``does not hold`` (or ``not checked`` when the table
lacks the points). A claim holds when all its statements hold, does not hold when none does,
and partly holds otherwise. The thresholds that turn the paper's words into numbers are the
module constants below; they are stated in docs/reproduction.md.

>>> combine(["holds", "does not hold", "not checked"])
'partly'
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pandas as pd

from .analytic import ideal_mobile, reachability_bound
from .grid import baseline_params

__all__ = ["CLAIMS", "Check", "Claim", "check_claims", "claims_frame", "claims_markdown", "combine"]

HOLDS, PARTLY, NOT, UNCHECKED = "holds", "partly", "does not hold", "not checked"

#: |difference| of probabilities that counts as "matches" / "similar".
CLOSE = 0.05
#: A probability counted as "= 1" / "about 1".
ONE = 0.98
#: "Detects with probability about 0.9": this interval.
ABOUT_09 = (0.85, 0.95)
#: "Long enough" t_d for claim 1: the coverage curve must match Eq. (1) from here on (s).
LONG_TD = 1500.0
#: "Few drones": N_m up to this.
FEW = 10
#: Share of the compared points that must agree for "holds" (else "partly" above PART_SHARE).
HOLD_SHARE = 0.9
PART_SHARE = 0.5

CLAIMS: dict[int, str] = {
    1: "Coverage-based p_detect matches Eq. (1) once t_d is long enough, for N_m 6 and 26, and beats the static network.",
    2: "Connectivity-based p_detect grows with r_c and N_m, toward coverage-based; at r_c = 500 m it stays low unless N_m is large.",
    3: "At t_d = 300 s adding drones barely helps (all leave from the centre); at t_d = 2400 s a few drones suffice.",
    4: "At t_d = 2400 s, r_c = 1000 m: coverage needs ~40 drones for p_notify_immediate = 1, connectivity ~15; "
    "at 15 drones coverage detects with p ~ 1, connectivity ~ 0.9.",
    5: "With few drones connectivity-based immediate notification is more than twice coverage-based, even at low r_c; "
    "at r_c >= 1000 m it is about 1 even with few drones.",
    6: "Later notification is much higher for coverage-based; total notification of the two is similar once N_m is high.",
    7: "Coverage detects sooner, connectivity notifies sooner; the gaps shrink as r_c and N_m grow; at long t_d "
    "connectivity has the shorter mission time, even at low r_c.",
}


@dataclass
class Check:
    """One statement of a claim: what was measured, the verdict and why."""

    statement: str
    verdict: str
    numbers: str
    reason: str


@dataclass
class Claim:
    """One claim of docs/model.md section 11 with its checks and overall verdict."""

    number: int
    text: str
    checks: list[Check] = field(default_factory=list)

    @property
    def verdict(self) -> str:
        return combine([c.verdict for c in self.checks])

    @property
    def numbers(self) -> str:
        return "; ".join(c.numbers for c in self.checks if c.numbers)

    @property
    def reason(self) -> str:
        return "; ".join(f"{c.statement}: {c.verdict} ({c.reason})" for c in self.checks)


def combine(verdicts: Sequence[str]) -> str:
    """Overall verdict of several statements (``not checked`` ones are left out)."""
    v = [x for x in verdicts if x != UNCHECKED]
    if not v:
        return UNCHECKED
    if all(x == HOLDS for x in v):
        return HOLDS
    if all(x == NOT for x in v):
        return NOT
    return PARTLY


def _share_verdict(share: float) -> str:
    if not math.isfinite(share):
        return UNCHECKED
    return HOLDS if share >= HOLD_SHARE else PARTLY if share >= PART_SHARE else NOT


# ------------------------------------------------------------------------------------------
# Access to the table


class _Table:
    def __init__(self, agg: pd.DataFrame, base: dict[str, float]) -> None:
        self.base = base
        self.agg = agg.copy()
        self.agg["comm_range"] = self.agg["comm_range"].astype(float)
        self.agg["t_d"] = self.agg["t_d"].astype(float)
        self.agg["drones"] = self.agg["drones"].astype(int)
        self._index = {
            (r.planner, float(r.comm_range), int(r.drones), float(r.t_d)): i
            for i, r in enumerate(self.agg[["planner", "comm_range", "drones", "t_d"]].itertuples(index=False))
        }

    def drones(self, planner: str | None = None) -> list[int]:
        sub = self.agg if planner is None else self.agg[self.agg["planner"] == planner]
        return sorted(int(n) for n in sub["drones"].unique())

    def ranges(self, planner: str) -> list[float]:
        return sorted(float(r) for r in self.agg.loc[self.agg["planner"] == planner, "comm_range"].unique())

    def has(self, planner: str, rc: float, n: int, td: float) -> bool:
        return (planner, float(rc), int(n), float(td)) in self._index

    def get(self, planner: str, rc: float, n: int, td: float, metric: str) -> tuple[float, float, float]:
        """(value, lo, hi), NaNs when the point is absent."""
        i = self._index.get((planner, float(rc), int(n), float(td)))
        if i is None:
            return (math.nan, math.nan, math.nan)
        row = self.agg.iloc[i]
        return (float(row[metric]), float(row[f"{metric}_lo"]), float(row[f"{metric}_hi"]))

    def v(self, planner: str, rc: float, n: int, td: float, metric: str) -> float:
        return self.get(planner, rc, n, td, metric)[0]

    def nearest_n(self, n: int, planner: str = "coverage") -> int | None:
        ns = self.drones(planner)
        if not ns:
            return None
        return min(ns, key=lambda m: (abs(m - n), m))

    def curve(self, planner: str, rc: float, td: float, metric: str) -> list[tuple[int, float, float, float]]:
        return [(n, *self.get(planner, rc, n, td, metric)) for n in self.drones(planner) if self.has(planner, rc, n, td)]

    def first_n(self, planner: str, rc: float, td: float, metric: str, level: float) -> int | None:
        """Smallest N_m from which the metric stays >= level for every larger N_m of the grid."""
        pts = [(n, v) for n, v, _, _ in self.curve(planner, rc, td, metric) if math.isfinite(v)]
        ok = None
        for n, v in reversed(pts):
            if v >= level:
                ok = n
            else:
                break
        return ok

    def has_td(self, td: float) -> bool:
        return bool(np.isclose(self.agg["t_d"], td).any())


def _tol(a: tuple[float, float, float], b: tuple[float, float, float]) -> float:
    """Noise allowance for comparing two estimates: the root sum of squares of their half widths."""
    ha = (a[2] - a[1]) / 2 if math.isfinite(a[1]) else 0.0
    hb = (b[2] - b[1]) / 2 if math.isfinite(b[1]) else 0.0
    return math.sqrt(ha * ha + hb * hb)


def _f(x: float, digits: int = 2) -> str:
    return "-" if x is None or not math.isfinite(x) else f"{x:.{digits}f}"


def _n(x: int | None) -> str:
    return "never (in the grid)" if x is None else str(x)


def _unchecked(statement: str, what: str) -> Check:
    return Check(statement, UNCHECKED, "", f"the table lacks {what}")


# ------------------------------------------------------------------------------------------
# The claims


def _claim1(t: _Table) -> Claim:
    c = Claim(1, CLAIMS[1])
    ns = [n for n in (6, 26) if n in t.drones("coverage")]
    rcs = t.ranges("coverage")
    tds = sorted(float(x) for x in t.agg["t_d"].unique())
    if not ns or not rcs:
        c.checks += [_unchecked("matches Eq. (1)", "coverage points at N_m 6 or 26"),
                     _unchecked("beats static", "coverage points at N_m 6 or 26")]
        return c
    # (a) matches Eq. (1) from some t_d on
    starts, gaps_long, parts = [], [], []
    for n in ns:
        for rc in rcs:
            gaps = [(td, t.v("coverage", rc, n, td, "p_detect") - float(ideal_mobile(td, n, t.base["sensing_range"], t.base["mean_speed"], t.base["area_side"]))) for td in tds]
            start = None
            for td, g in reversed(gaps):
                if abs(g) <= CLOSE:
                    start = td
                else:
                    break
            starts.append(start)
            long = [abs(g) for td, g in gaps if td >= LONG_TD]
            gaps_long.append(max(long) if long else math.nan)
            worst = min(gaps, key=lambda x: x[1])
            since = f"within {CLOSE} from t_d = {start:g} s" if start is not None else f"not within {CLOSE} at the last t_d"
            parts.append(f"N={n}, r_c={rc:g}: {since}, largest lag {_f(-worst[1])} at {worst[0]:g} s")
    ok = [s is not None and s <= LONG_TD for s in starts]
    verdict = HOLDS if all(ok) else PARTLY if any(s is not None for s in starts) else NOT
    late = [p for p, good in zip(parts, ok) if not good]
    c.checks.append(Check(
        "matches Eq. (1) at long t_d", verdict,
        f"max |coverage - Eq.(1)| for t_d >= {LONG_TD:g} s: {_f(max(gaps_long))}; " + " | ".join(parts),
        (f"within {CLOSE} of Eq. (1) from t_d <= {LONG_TD:g} s on, for every N_m and r_c" if all(ok) else
         "not from %g s on for: %s" % (LONG_TD, " | ".join(late))),
    ))
    # (b) beats the static network (simulated), at t_d = 300 and 2400 s, r_c = 1000 m (any r_c: same detection)
    rc = min(rcs, key=lambda r: abs(r - 1000.0))
    rows, wins = [], []
    for n in ns:
        for td in (300.0, 2400.0):
            if not t.has("static", rc, n, td) or not t.has("coverage", rc, n, td):
                continue
            cov, st = t.get("coverage", rc, n, td, "p_detect"), t.get("static", rc, n, td, "p_detect")
            wins.append(cov[0] > st[0] + _tol(cov, st))
            rows.append(f"N={n}, t_d={td:g}: {_f(cov[0])} vs static {_f(st[0])}")
    if not rows:
        c.checks.append(_unchecked("beats static", "static points"))
    else:
        share = sum(wins) / len(wins)
        c.checks.append(Check("beats the static network", HOLDS if share == 1 else PARTLY if share > 0 else NOT,
                              "; ".join(rows), f"coverage above static in {sum(wins)} of {len(wins)} (N_m, t_d)"))
    return c


def _claim2(t: _Table) -> Claim:
    c = Claim(2, CLAIMS[2])
    rcs = t.ranges("connectivity")
    ns = t.drones("connectivity")
    tds = [td for td in (300.0, 2400.0) if t.has_td(td)]
    if len(rcs) < 2 or not ns or not tds:
        c.checks.append(_unchecked("grows with r_c and N_m", "connectivity points over r_c"))
        return c
    # (a) grows with r_c
    agree = total = 0
    for n in ns:
        for td in tds:
            for lo_rc, hi_rc in zip(rcs[:-1], rcs[1:]):
                a, b = t.get("connectivity", lo_rc, n, td, "p_detect"), t.get("connectivity", hi_rc, n, td, "p_detect")
                if math.isfinite(a[0]) and math.isfinite(b[0]):
                    total += 1
                    agree += b[0] >= a[0] - _tol(a, b)
    share = agree / total if total else math.nan
    n6 = t.nearest_n(6, "connectivity")
    nums = ", ".join(f"r_c={rc:g}: {_f(t.v('connectivity', rc, n6, 2400.0, 'p_detect'))}" for rc in rcs)
    c.checks.append(Check("grows with r_c", _share_verdict(share), f"N={n6}, t_d=2400 s: {nums}",
                          f"non-decreasing in r_c (within noise) at {agree} of {total} (N_m, t_d) pairs"))
    # (b) grows with N_m
    agree = total = 0
    for rc in rcs:
        for td in tds:
            pts = t.curve("connectivity", rc, td, "p_detect")
            for (n1, v1, l1, h1), (n2, v2, l2, h2) in zip(pts[:-1], pts[1:]):
                total += 1
                agree += v2 >= v1 - _tol((v1, l1, h1), (v2, l2, h2))
    share = agree / total if total else math.nan
    nmax = ns[-1]
    nums = ", ".join(f"r_c={rc:g}: {_f(t.v('connectivity', rc, ns[0], 2400.0, 'p_detect'))} -> "
                     f"{_f(t.v('connectivity', rc, nmax, 2400.0, 'p_detect'))}" for rc in rcs)
    c.checks.append(Check("grows with N_m", _share_verdict(share), f"N={ns[0]} -> {nmax} at t_d=2400 s: {nums}",
                          f"non-decreasing in N_m (within noise) at {agree} of {total} steps"))
    # (c) toward coverage: the gap shrinks with r_c and with N_m
    td = 2400.0 if t.has_td(2400.0) else tds[-1]

    def gap(rc: float, n: int) -> float:
        return t.v("coverage", rc, n, td, "p_detect") - t.v("connectivity", rc, n, td, "p_detect")

    gap_rc = [float(np.nanmean([gap(rc, n) for n in ns])) for rc in rcs]
    shrink_rc = all(b <= a + 0.01 for a, b in zip(gap_rc[:-1], gap_rc[1:]))
    g_small, g_large = gap(rcs[0], n6), gap(rcs[0], nmax)
    shrink_n = g_large <= g_small + 0.01
    verdict = HOLDS if shrink_rc and shrink_n else PARTLY if shrink_rc or shrink_n else NOT
    c.checks.append(Check(
        "toward coverage-based", verdict,
        "mean gap coverage - connectivity at t_d=%g s: %s; at r_c=%g: N=%d %s, N=%d %s" % (
            td, ", ".join(f"r_c={rc:g}: {_f(g)}" for rc, g in zip(rcs, gap_rc)), rcs[0], n6, _f(g_small), nmax, _f(g_large)),
        ("gap shrinks with r_c" if shrink_rc else "gap does not shrink with r_c") + " and " +
        ("with N_m" if shrink_n else "not with N_m"),
    ))
    # (d) at r_c = 500 m it stays low unless N_m is large
    rc = rcs[0]
    conn6, cov6 = t.v("connectivity", rc, n6, td, "p_detect"), t.v("coverage", rc, n6, td, "p_detect")
    n90_conn = t.first_n("connectivity", rc, td, "p_detect", 0.9)
    n90_cov = t.first_n("coverage", rc, td, "p_detect", 0.9)
    low = conn6 <= cov6 - 0.2
    needs_more = n90_conn is None or (n90_cov is not None and n90_conn >= 2 * n90_cov)
    verdict = HOLDS if low and needs_more else PARTLY if low or needs_more else NOT
    c.checks.append(Check(
        f"low at r_c = {rc:g} m unless N_m is large", verdict,
        f"r_c={rc:g}, t_d={td:g}: N={n6} connectivity {_f(conn6)} vs coverage {_f(cov6)}; p_detect >= 0.9 from "
        f"N={_n(n90_conn)} (coverage from N={_n(n90_cov)})",
        ("much lower than coverage with few drones" if low else "not much lower than coverage with few drones")
        + ", " + ("needs at least twice as many drones for 0.9" if needs_more else "does not need many more drones"),
    ))
    return c


def _claim3(t: _Table) -> Claim:
    c = Claim(3, CLAIMS[3])
    ns = t.drones("coverage")
    if not ns or not t.has_td(300.0):
        c.checks.append(_unchecked("barely helps at 300 s", "coverage points at t_d = 300 s"))
        return c
    bound = float(reachability_bound(300.0, t.base["speed"], t.base["sensing_range"], t.base["area_side"]))
    rc = min(t.ranges("coverage"), key=lambda r: abs(r - 1000.0))
    n15, nmax = t.nearest_n(15), ns[-1]
    nums, incs, over = [], [], []
    for planner in ("coverage", "connectivity"):
        pts = {n: t.get(planner, rc, n, 300.0, "p_detect") for n in ns if t.has(planner, rc, n, 300.0)}
        if not pts:
            continue
        incs.append(pts[nmax][0] - pts[n15][0])
        over += [v[1] > bound for v in pts.values()]
        nums.append(f"{planner}: " + ", ".join(f"N={n} {_f(pts[n][0])}" for n in sorted({t.nearest_n(6), n15, t.nearest_n(26), nmax})))
    small = [inc <= CLOSE for inc in incs]
    verdict = HOLDS if all(small) else PARTLY if any(small) or min(incs) <= 2 * CLOSE else NOT
    c.checks.append(Check(
        "barely helps at t_d = 300 s", verdict,
        f"r_c={rc:g}, t_d=300 s: " + "; ".join(nums) + f"; reachability bound {bound:.3f}",
        f"gain from N={n15} to N={nmax}: " + ", ".join(
            f"{p} {_f(inc)}" for p, inc in zip(("coverage", "connectivity"), incs)) + f" (threshold {CLOSE}); "
        + ("no point above the reachability bound" if not any(over) else "some point above the reachability bound"),
    ))
    if not t.has_td(2400.0):
        c.checks.append(_unchecked("few suffice at 2400 s", "t_d = 2400 s"))
        return c
    n95 = t.first_n("coverage", rc, 2400.0, "p_detect", 0.95)
    n95c = t.first_n("connectivity", rc, 2400.0, "p_detect", 0.95)
    verdict = HOLDS if n95 is not None and n95 <= FEW else PARTLY if n95 is not None and n95 <= 15 else NOT
    c.checks.append(Check(
        "a few drones suffice at t_d = 2400 s", verdict,
        f"r_c={rc:g}, t_d=2400 s: p_detect >= 0.95 from N={_n(n95)} (coverage), N={_n(n95c)} (connectivity); "
        f"N={t.nearest_n(6)} coverage {_f(t.v('coverage', rc, t.nearest_n(6), 2400.0, 'p_detect'))}",
        f"coverage reaches 0.95 with {_n(n95)} drones (few = at most {FEW})",
    ))
    return c


def _claim4(t: _Table) -> Claim:
    c = Claim(4, CLAIMS[4])
    td, rc = 2400.0, 1000.0
    if not (t.has_td(td) and rc in t.ranges("coverage") and rc in t.ranges("connectivity")):
        c.checks.append(_unchecked("drones needed", "points at t_d = 2400 s, r_c = 1000 m"))
        return c
    n_cov = t.first_n("coverage", rc, td, "p_notify_immediate", ONE)
    n_conn = t.first_n("connectivity", rc, td, "p_notify_immediate", ONE)
    n_cov95 = t.first_n("coverage", rc, td, "p_notify_immediate", 0.95)
    n_conn95 = t.first_n("connectivity", rc, td, "p_notify_immediate", 0.95)
    nums = (f"p_notify_immediate >= {ONE} from N={_n(n_cov)} (coverage), N={_n(n_conn)} (connectivity); "
            f">= 0.95 from N={_n(n_cov95)} / N={_n(n_conn95)}")
    order = (n_conn is not None) and (n_cov is None or n_conn < n_cov)
    in_cov = n_cov is not None and 32 <= n_cov <= 48
    in_conn = n_conn is not None and 12 <= n_conn <= 18
    verdict = HOLDS if in_cov and in_conn else PARTLY if order or in_cov or in_conn else NOT
    c.checks.append(Check(
        "drones needed for immediate notification ~ 1", verdict, nums,
        f"paper: ~40 and ~15 (we accept 32-48 and 12-18); ours {_n(n_cov)} and {_n(n_conn)}"
        + ("; the order coverage > connectivity holds" if order else "; the order does not hold"),
    ))
    n15 = t.nearest_n(15)
    cov, conn = t.get("coverage", rc, n15, td, "p_detect"), t.get("connectivity", rc, n15, td, "p_detect")
    ok_cov = cov[0] >= 0.97
    ok_conn = ABOUT_09[0] <= conn[0] <= ABOUT_09[1]
    verdict = HOLDS if ok_cov and ok_conn else PARTLY if ok_cov or ok_conn or cov[0] > conn[0] else NOT
    c.checks.append(Check(
        f"at {n15} drones coverage detects ~1, connectivity ~0.9", verdict,
        f"N={n15}: p_detect coverage {_f(cov[0], 3)} [{_f(cov[1], 3)}, {_f(cov[2], 3)}], connectivity "
        f"{_f(conn[0], 3)} [{_f(conn[1], 3)}, {_f(conn[2], 3)}]",
        f"coverage {'>=' if ok_cov else '<'} 0.97; connectivity {'in' if ok_conn else 'outside'} "
        f"[{ABOUT_09[0]}, {ABOUT_09[1]}]",
    ))
    return c


def _claim5(t: _Table) -> Claim:
    c = Claim(5, CLAIMS[5])
    td = 2400.0
    rcs = [rc for rc in t.ranges("connectivity") if rc in t.ranges("coverage")]
    few = [n for n in t.drones("connectivity") if n <= FEW]
    if not t.has_td(td) or not rcs or not few:
        c.checks.append(_unchecked("more than twice", "points with few drones at t_d = 2400 s"))
        return c
    # "more than twice" can only hold where coverage is at most 1/2: the other points are
    # reported but not counted
    agree = total = ceiling = 0
    nums = []
    for rc in rcs:
        ratios = []
        for n in few:
            cov = t.v("coverage", rc, n, td, "p_notify_immediate")
            conn = t.v("connectivity", rc, n, td, "p_notify_immediate")
            if math.isfinite(cov) and math.isfinite(conn):
                ratios.append(conn / cov if cov > 0 else math.inf)
                if cov > 0.5:
                    ceiling += 1
                    continue
                total += 1
                agree += conn > 2 * cov
        if ratios:
            nums.append(f"r_c={rc:g}: ratio {_f(min(ratios), 1)}-{_f(max(ratios), 1)}")
    share = agree / total if total else math.nan
    c.checks.append(Check(
        f"connectivity > 2 x coverage (N_m <= {FEW})", _share_verdict(share),
        f"p_notify_immediate connectivity / coverage at t_d=2400 s, N={few[0]}..{few[-1]}: " + ", ".join(nums),
        f"more than twice at {agree} of {total} (N_m, r_c) where coverage <= 0.5"
        + (f"; {ceiling} points with coverage > 0.5 (doubling impossible) not counted" if ceiling else ""),
    ))
    hi = [rc for rc in rcs if rc >= 1000.0]
    if not hi:
        c.checks.append(_unchecked("about 1 at r_c >= 1000 m", "r_c >= 1000 m"))
        return c
    nums, oks = [], []
    for rc in hi:
        pts = [(n, t.v("connectivity", rc, n, td, "p_notify_immediate")) for n in few]
        pts = [(n, v) for n, v in pts if math.isfinite(v)]
        worst = min(pts, key=lambda x: x[1])
        oks += [v >= 0.95 for _, v in pts]
        nums.append(f"r_c={rc:g}: min {_f(worst[1], 3)} (N={worst[0]})")
    share = sum(oks) / len(oks)
    c.checks.append(Check(
        "about 1 at r_c >= 1000 m with few drones", _share_verdict(share),
        f"connectivity p_notify_immediate, N <= {FEW}: " + ", ".join(nums),
        f">= 0.95 at {sum(oks)} of {len(oks)} (N_m, r_c)",
    ))
    return c


def _claim6(t: _Table) -> Claim:
    c = Claim(6, CLAIMS[6])
    td = 2400.0
    rcs = [rc for rc in t.ranges("connectivity") if rc in t.ranges("coverage")]
    ns = t.drones("connectivity")
    if not t.has_td(td) or not rcs or not ns:
        c.checks.append(_unchecked("later notification", "points at t_d = 2400 s"))
        return c
    agree = total = 0
    means = []
    for rc in rcs:
        diffs = []
        for n in ns:
            a = t.get("coverage", rc, n, td, "p_notify_later")
            b = t.get("connectivity", rc, n, td, "p_notify_later")
            if math.isfinite(a[0]) and math.isfinite(b[0]):
                total += 1
                agree += a[0] >= b[0] - _tol(a, b)
                diffs.append(a[0] - b[0])
        means.append((rc, float(np.mean(diffs)) if diffs else math.nan, max(diffs) if diffs else math.nan))
    share = agree / total if total else math.nan
    much = all(m >= 0.1 for _, _, m in means)
    verdict = _share_verdict(share)
    if verdict == HOLDS and not much:
        verdict = PARTLY
    c.checks.append(Check(
        "later notification much higher for coverage", verdict,
        "coverage - connectivity p_notify_later, t_d=2400 s: " + ", ".join(
            f"r_c={rc:g}: mean {_f(m)}, max {_f(mx)}" for rc, m, mx in means),
        f"coverage >= connectivity (within noise) at {agree} of {total} points; the largest difference "
        + ("is >= 0.1 at every r_c" if much else "is < 0.1 at some r_c"),
    ))
    big = [n for n in ns if n >= 40] or ns[-1:]
    oks, nums = [], []
    for rc in rcs:
        d = [abs(t.v("coverage", rc, n, td, "p_notify") - t.v("connectivity", rc, n, td, "p_notify")) for n in big]
        d = [x for x in d if math.isfinite(x)]
        oks += [x <= CLOSE for x in d]
        nums.append(f"r_c={rc:g}: max {_f(max(d) if d else math.nan, 3)}")
    share = sum(oks) / len(oks) if oks else math.nan
    c.checks.append(Check(
        "total notification similar at high N_m", _share_verdict(share),
        f"|coverage - connectivity| p_notify at N={big[0]}..{big[-1]}: " + ", ".join(nums),
        f"within {CLOSE} at {sum(oks)} of {len(oks)} (N_m, r_c)",
    ))
    return c


def _claim7(t: _Table) -> Claim:
    c = Claim(7, CLAIMS[7])
    td = 2400.0
    rcs = [rc for rc in t.ranges("connectivity") if rc in t.ranges("coverage")]
    ns = t.drones("connectivity")
    if not t.has_td(td) or not rcs or not ns:
        c.checks.append(_unchecked("times", "points at t_d = 2400 s"))
        return c

    def compare(metric: str, faster: str, slower: str) -> tuple[int, int, dict[float, list[float]]]:
        agree = total = 0
        gaps: dict[float, list[float]] = {}
        for rc in rcs:
            for n in ns:
                a, b = t.get(faster, rc, n, td, metric), t.get(slower, rc, n, td, metric)
                if math.isfinite(a[0]) and math.isfinite(b[0]):
                    total += 1
                    agree += a[0] <= b[0] + _tol(a, b)
                    gaps.setdefault(rc, []).append(b[0] - a[0])
        return agree, total, gaps

    results = {}
    for metric, faster, slower, label in (
        ("time_detect", "coverage", "connectivity", "coverage detects sooner"),
        ("time_notify", "connectivity", "coverage", "connectivity notifies sooner"),
    ):
        agree, total, gaps = compare(metric, faster, slower)
        results[metric] = gaps
        share = agree / total if total else math.nan
        nums = ", ".join(f"r_c={rc:g}: mean gap {_f(float(np.mean(g)), 0)} s" for rc, g in gaps.items())
        c.checks.append(Check(label, _share_verdict(share), f"{metric} ({slower} - {faster}), t_d=2400 s: {nums}",
                              f"true (within noise) at {agree} of {total} (N_m, r_c)"))
    # gaps shrink with r_c and N_m
    shrink = []
    parts = []
    for metric, gaps in results.items():
        means = [float(np.mean(gaps[rc])) for rc in rcs if rc in gaps]
        by_rc = all(abs(b) <= abs(a) + 5.0 for a, b in zip(means[:-1], means[1:]))
        g = gaps.get(rcs[0], [])
        by_n = len(g) >= 2 and abs(float(np.mean(g[-max(1, len(g) // 4):]))) <= abs(float(np.mean(g[: max(1, len(g) // 4)]))) + 5.0
        shrink += [by_rc, by_n]
        parts.append(f"{metric}: {'shrinks' if by_rc else 'does not shrink'} with r_c, "
                     f"{'shrinks' if by_n else 'does not shrink'} with N_m (r_c={rcs[0]:g})")
    verdict = HOLDS if all(shrink) else PARTLY if any(shrink) else NOT
    c.checks.append(Check("gaps shrink as r_c and N_m grow", verdict, "", "; ".join(parts)))
    agree, total, gaps = compare("time_mission", "connectivity", "coverage")
    share = agree / total if total else math.nan
    nums = ", ".join(f"r_c={rc:g}: mean (coverage - connectivity) {_f(float(np.mean(g)), 0)} s" for rc, g in gaps.items())
    low_rc = gaps.get(rcs[0], [])
    c.checks.append(Check(
        "connectivity has the shorter mission time at t_d = 2400 s", _share_verdict(share),
        f"time_mission: {nums}",
        f"connectivity shorter (within noise) at {agree} of {total} (N_m, r_c); at r_c={rcs[0]:g} "
        f"{sum(x >= 0 for x in low_rc)} of {len(low_rc)}",
    ))
    return c


CHECKERS: dict[int, Callable[[_Table], Claim]] = {
    1: _claim1, 2: _claim2, 3: _claim3, 4: _claim4, 5: _claim5, 6: _claim6, 7: _claim7,
}


def check_claims(aggregate: pd.DataFrame, scenario: Any = None) -> list[Claim]:
    """Every claim of docs/model.md section 11 checked on the aggregate table (see the module doc).

    ``scenario``: the fields the sweeps were run with, if not docs/model.md's defaults (a dict or a
    Scenario); the analytic baselines (Eq. (1), the reachability bound) are computed for it.
    """
    t = _Table(aggregate, baseline_params(scenario))
    return [fn(t) for fn in CHECKERS.values()]


def claims_frame(claims: Sequence[Claim]) -> pd.DataFrame:
    """One row per check: claim, statement, verdict, numbers, reason (plus the claim's verdict)."""
    rows = []
    for c in claims:
        for k in c.checks:
            rows.append({"claim": c.number, "claim_verdict": c.verdict, "statement": k.statement,
                         "verdict": k.verdict, "numbers": k.numbers, "reason": k.reason})
    return pd.DataFrame(rows, columns=["claim", "claim_verdict", "statement", "verdict", "numbers", "reason"])


def claims_markdown(claims: Sequence[Claim]) -> str:
    """A Markdown table: claim, statement, our numbers, verdict, why."""
    lines = ["| # | claim / statement | our numbers | verdict | why |", "| --- | --- | --- | --- | --- |"]
    esc: Callable[[Any], str] = lambda s: str(s).replace("|", "\\|")  # noqa: E731
    for c in claims:
        lines.append(f"| {c.number} | **{esc(c.text)}** | | **{c.verdict}** | |")
        for k in c.checks:
            lines.append(f"| | {esc(k.statement)} | {esc(k.numbers)} | {k.verdict} | {esc(k.reason)} |")
    return "\n".join(lines) + "\n"
