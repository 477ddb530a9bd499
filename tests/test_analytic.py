"""Tests of the analytic baselines (docs/model.md section 9)."""

from __future__ import annotations

import doctest
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from swarmscout.paper import analytic
from swarmscout.paper.analytic import (
    clipped_disc_area,
    ideal_mobile,
    reachability_bound,
    static_border_corrected,
    static_eq1,
)

L = 4000.0
A = L * L


def test_doctests() -> None:
    result = doctest.testmod(analytic)
    assert result.attempted > 0
    assert result.failed == 0


def test_eq1_by_hand() -> None:
    # 6 drones, r = 500, V = 5, t = 300: x = 6 (785398.16 + 1.5e6) / 1.6e7 = 0.857024, 1 - e^-x = 0.575577
    x = 6 * (math.pi * 500**2 + 2 * 500 * 5 * 300) / A
    assert float(ideal_mobile(300.0, 6)) == pytest.approx(1 - math.exp(-x), rel=1e-12)
    assert float(ideal_mobile(300.0, 6)) == pytest.approx(0.575577, abs=1e-6)
    # t = 0 is the static Eq. (1): 1 - exp(-6 pi / 64) = 0.25511
    assert float(ideal_mobile(0.0, 6)) == pytest.approx(1 - math.exp(-6 * math.pi / 64), rel=1e-12)
    assert float(static_eq1(26, 500, L)) == pytest.approx(1 - math.exp(-26 * math.pi / 64), rel=1e-12)
    # the docs/model.md section 9 values 0.255 and 0.721
    np.testing.assert_allclose(static_eq1([6, 26], 500, L), [0.255, 0.721], atol=5e-4)


def test_eq1_vectorised_and_monotone() -> None:
    t = np.linspace(0, 2500, 51)
    p = ideal_mobile(t, 6)
    assert p.shape == t.shape
    assert np.all(np.diff(p) > 0)
    assert np.all((p >= 0) & (p < 1))
    grid = ideal_mobile(t[:, None], np.array([6, 26])[None, :])
    assert grid.shape == (51, 2)
    assert np.all(grid[:, 1] > grid[:, 0])
    # uniform speeds: E[V] = V_m / 2
    assert float(ideal_mobile(100.0, 6, mean_speed=2.5)) < float(ideal_mobile(100.0, 6, mean_speed=5.0))


def test_border_corrected_paper_values() -> None:
    p = static_border_corrected([6, 26], sensing_range=500, area_side=L)
    assert round(float(p[0]), 3) == 0.236
    assert round(float(p[1]), 3) == 0.682
    # converged: a much finer quadrature agrees to 1e-6
    fine = static_border_corrected([6, 26], grid=200)
    np.testing.assert_allclose(p, fine, atol=1e-6)
    # below the border-ignoring Eq. (1)
    assert np.all(p < static_eq1([6, 26], 500, L))


def test_border_corrected_monte_carlo() -> None:
    rng = np.random.default_rng(7)
    xy = rng.uniform(0, L, size=(200_000, 2))
    frac = clipped_disc_area(xy[:, 0], xy[:, 1], 500.0, L) / A
    mc = np.mean(1 - (1 - frac) ** 6)
    se = np.std(1 - (1 - frac) ** 6) / math.sqrt(len(frac))
    assert abs(float(static_border_corrected(6)) - mc) < 4 * se


def test_border_corrected_one_drone_is_mean_area() -> None:
    # N = 1: E[a(X)] / A = P(a uniform drone is within r of a uniform target), also by MC
    rng = np.random.default_rng(3)
    d = rng.uniform(0, L, size=(400_000, 2)) - rng.uniform(0, L, size=(400_000, 2))
    hit = np.mean(np.hypot(d[:, 0], d[:, 1]) <= 500)
    se = math.sqrt(hit * (1 - hit) / len(d))
    assert abs(float(static_border_corrected(1)) - hit) < 4 * se


def test_clipped_disc_special_cases() -> None:
    r = 500.0
    full = math.pi * r * r
    assert float(clipped_disc_area(2000, 2000, r, L)) == pytest.approx(full, rel=1e-12)
    assert float(clipped_disc_area(0, 0, r, L)) == pytest.approx(full / 4, rel=1e-12)
    assert float(clipped_disc_area(L, 0, r, L)) == pytest.approx(full / 4, rel=1e-12)
    assert float(clipped_disc_area(0, 2000, r, L)) == pytest.approx(full / 2, rel=1e-12)
    assert float(clipped_disc_area(2000, L, r, L)) == pytest.approx(full / 2, rel=1e-12)
    # half-plane cut at distance h: circular segment removed
    h = 200.0
    segment = r * r * math.acos(h / r) - h * math.sqrt(r * r - h * h)
    assert float(clipped_disc_area(h, 2000, r, L)) == pytest.approx(full - segment, rel=1e-12)
    # covering the whole square
    assert float(clipped_disc_area(2000, 2000, 3000, L)) == pytest.approx(A, rel=1e-12)
    # entirely outside
    assert float(clipped_disc_area(-600, 2000, r, L)) == 0.0
    assert float(clipped_disc_area(2000, 2000, 0.0, L)) == 0.0


def test_clipped_disc_vectorised() -> None:
    x = np.array([0.0, 2000.0, 100.0])
    out = clipped_disc_area(x, 2000.0, 500.0, L)
    assert out.shape == (3,)
    for xi, oi in zip(x, out):
        assert float(clipped_disc_area(xi, 2000.0, 500.0, L)) == oi


@settings(max_examples=40, deadline=None)
@given(
    x=st.floats(0, L),
    y=st.floats(0, L),
    r=st.floats(10, 6000),
)
def test_clipped_disc_against_monte_carlo(x: float, y: float, r: float) -> None:
    rng = np.random.default_rng(0)
    n = 100_000
    rad = r * np.sqrt(rng.uniform(size=n))
    ang = rng.uniform(0, 2 * math.pi, size=n)
    px, py = x + rad * np.cos(ang), y + rad * np.sin(ang)
    frac = np.mean((px >= 0) & (px <= L) & (py >= 0) & (py <= L))
    exact = float(clipped_disc_area(x, y, r, L)) / (math.pi * r * r)
    assert 0.0 <= exact <= 1.0 + 1e-12
    assert abs(exact - frac) < 5 * math.sqrt(max(frac * (1 - frac), 1e-4) / n) + 1e-9


@settings(max_examples=60, deadline=None)
@given(
    x=st.floats(-1000, 5000),
    y=st.floats(-1000, 5000),
    r1=st.floats(0, 6000),
    r2=st.floats(0, 6000),
)
def test_clipped_disc_bounds_and_monotone(x: float, y: float, r1: float, r2: float) -> None:
    lo, hi = sorted((r1, r2))
    a_lo = float(clipped_disc_area(x, y, lo, L))
    a_hi = float(clipped_disc_area(x, y, hi, L))
    assert a_lo <= a_hi + 1e-6 * max(1.0, a_hi)
    assert a_hi <= min(math.pi * hi * hi, A) * (1 + 1e-12) + 1e-6
    # symmetric under the square's reflections
    assert float(clipped_disc_area(L - x, y, hi, L)) == pytest.approx(a_hi, rel=1e-9, abs=1e-6)
    assert float(clipped_disc_area(y, x, hi, L)) == pytest.approx(a_hi, rel=1e-9, abs=1e-6)


def test_reachability() -> None:
    assert float(reachability_bound(300.0)) == pytest.approx(math.pi / 4, rel=1e-12)
    # t_d = 0: the sensing disc around the centre, pi r^2 / A
    assert float(reachability_bound(0.0)) == pytest.approx(math.pi * 500**2 / A, rel=1e-12)
    # reaches the corners (radius >= L / sqrt(2)) -> 1
    assert float(reachability_bound((L / math.sqrt(2) - 500) / 5 + 1)) == pytest.approx(1.0)
    t = np.linspace(0, 600, 31)
    b = reachability_bound(t)
    assert np.all(np.diff(b) >= 0)
    # by Monte Carlo at t_d = 400 (radius 2500, partly clipped)
    rng = np.random.default_rng(11)
    xy = rng.uniform(0, L, size=(400_000, 2))
    hit = np.mean(np.hypot(xy[:, 0] - 2000, xy[:, 1] - 2000) <= 2500)
    assert abs(float(reachability_bound(400.0)) - hit) < 4 * math.sqrt(hit * (1 - hit) / len(xy))
