"""Recording format, animation writers, the HTML viewer file, diagnostic plots and the viz CLI.

None of these needs the native engine: recordings are synthetic.
"""

from __future__ import annotations

import importlib
import json
import math
import re
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import typer
from PIL import Image
from typer.testing import CliRunner

from swarmscout.errors import SwarmscoutError
from swarmscout.recording import Recording, synthetic_recording
from swarmscout.viz import diagnostics as dg
from swarmscout.viz._common import coverage_first_time, covered_fraction

animate_mod = importlib.import_module("swarmscout.viz.animate")  # the module (the package exports the function)


@pytest.fixture(scope="module")
def rec() -> Recording:
    return synthetic_recording(n_drones=5, seconds=40, seed=3)


def _records(n: int = 200, seed: int = 0) -> pd.DataFrame:
    rng = np.random.default_rng(seed)
    x, y = rng.uniform(0, 4000, n), rng.uniform(0, 4000, n)
    td = np.hypot(x - 2000, y - 2000) / 5 + rng.exponential(100, n)
    td[rng.random(n) < 0.2] = np.nan
    tn = td + np.where(rng.random(n) < 0.5, 0.0, rng.exponential(200, n))
    return pd.DataFrame({
        "run": np.arange(n), "t_start": 0.0, "target_x": x, "target_y": y, "t_detect": td,
        "detector": pd.array([1] * n, dtype="Int64"), "immediate": tn == td, "t_notify": tn,
        "hops": pd.array([2] * n, dtype="Int64"),
    })


def test_save_load_round_trip(rec: Recording, tmp_path: Path) -> None:
    path = rec.save(tmp_path / "r.npz")
    back = Recording.load(path)
    assert back.scenario == rec.scenario and back.seed == rec.seed and back.run == rec.run
    for name in ("times", "positions", "headings", "decision_frames", "hops", "link_offsets", "links",
                 "target", "route", "knowers"):
        a, b = getattr(rec, name), getattr(back, name)
        assert a.dtype == b.dtype and np.array_equal(a, b), name
    for name in ("target_start", "t_detect", "t_notify", "detector", "immediate"):
        assert getattr(back, name) == getattr(rec, name), name
    assert back.target_end == math.inf
    assert back.hops.dtype == np.int32 and back.links.dtype == np.int32 and back.link_offsets.dtype == np.int64


def test_load_errors(tmp_path: Path) -> None:
    with pytest.raises(SwarmscoutError, match="does not exist"):
        Recording.load(tmp_path / "missing.npz")
    (tmp_path / "junk.npz").write_bytes(b"not a zip")
    with pytest.raises(SwarmscoutError, match="not a swarmscout recording"):
        Recording.load(tmp_path / "junk.npz")


def _brute_hops(p: np.ndarray, rc: float, rbs: float, bs: np.ndarray) -> np.ndarray:
    n = len(p)
    hops = np.where(np.hypot(*(p - bs).T) <= rbs, 1, -1)
    for _ in range(n):  # Bellman-Ford style relaxation
        for i in range(n):
            for j in range(n):
                if i != j and hops[j] > 0 and math.dist(p[i], p[j]) <= rc and (hops[i] < 0 or hops[j] + 1 < hops[i]):
                    hops[i] = hops[j] + 1
    return hops


def test_from_positions_links_and_hops() -> None:
    rng = np.random.default_rng(7)
    sc = {"drones": 9, "area_side": 1000.0, "comm_range": 220.0, "bs_range": 150.0, "sensing_range": 100.0,
          "mission_time": 10.0, "time_step": 1.0, "decision_period": 2.0, "speed": 5.0}
    times = np.arange(11.0)
    pos = rng.uniform(0, 1000, (11, 9, 2))
    r = Recording.from_positions(sc, times, pos)
    assert r.decision_frames.tolist() == [0, 2, 4, 6, 8, 10]
    bs = np.array([500.0, 500.0])
    for d, f in enumerate(r.decision_frames):
        p = pos[f]
        want = {(i, j) for i in range(9) for j in range(i + 1, 9) if math.dist(p[i], p[j]) <= 220.0}
        assert {tuple(x) for x in r.links_at(d).tolist()} == want
        assert r.hops[d].tolist() == _brute_hops(p, 220.0, 150.0, bs).tolist()
    assert r.frame_at(3.5) == 3 and r.frame_at(-1) == 0 and r.frame_at(99) == 10


def test_synthetic_has_events(rec: Recording) -> None:
    assert rec.n_drones == 5 and rec.times[0] == 0 and rec.times[-1] == 40
    assert math.isfinite(rec.t_detect) and 0 <= rec.detector < 5
    assert rec.knowers[rec.frame_at(rec.t_detect), rec.detector]
    if math.isfinite(rec.t_notify):
        assert rec.t_notify >= rec.t_detect and len(rec.route) >= 1
    assert (np.abs(rec.positions) <= 1000.0 + 1e-9).all()


def test_coverage_raster_matches_brute_force(rec: Recording) -> None:
    first = coverage_first_time(rec, cells=40, path_step=5.0)
    c = (np.arange(40) + 0.5) * rec.area_side / 40
    end = np.hypot(c[None, :, None, None] - rec.positions[None, None, :, :, 0],
                   c[:, None, None, None] - rec.positions[None, None, :, :, 1]).min(axis=(2, 3)) <= 100.0
    assert np.array_equal(np.isfinite(first), end) or (np.isfinite(first) != end).mean() < 0.01
    frac = covered_fraction(first, rec.times)
    assert np.all(np.diff(frac) >= 0) and 0 < frac[0] < frac[-1] <= 1


def test_gif_written(rec: Recording, tmp_path: Path) -> None:
    out = animate_mod.animate(rec, tmp_path / "m.gif", max_frames=12, dpi=50)
    with Image.open(out) as im:
        assert im.n_frames >= 12 and im.size[0] > 200


def test_html_written(rec: Recording, tmp_path: Path) -> None:
    out = animate_mod.animate(rec, tmp_path / "m.html", max_frames=50)
    text = out.read_text()
    assert 'id="scrubber"' in text and "window.swarmscout" in text
    assert not re.search(r"""(src|href)=["']?(https?:)?//""", text), "the viewer must not load anything"
    data = json.loads(re.search(r'<script type="application/json" id="data">(.*?)</script>', text, re.S).group(1))
    assert len(data["times"]) == len(data["pos"]) == len(data["dec"]) and len(data["times"]) <= 53
    assert len(data["coverFrom"]) == data["cells"] ** 2


def chain_recording(n: int) -> Recording:
    """``n`` drones in a row east of the BS, 250 m apart (r_c = 300 m): drone k is k + 1 hops away."""
    side = 4000.0
    pos = np.array([[side / 2 + 250.0 * (k + 1), side / 2] for k in range(n)])
    sc = dict(drones=n, area_side=side, mission_time=10.0, speed=10.0, sensing_range=100.0,
              comm_range=300.0, decision_period=1.0, time_step=1.0)
    return Recording.from_positions(sc, np.array([0.0, 1.0]), np.stack([pos, pos]), target_start=0.0)


def test_hop_palette_is_one_colour_per_hop_in_every_viewer() -> None:
    from matplotlib import colors

    from swarmscout.viz._common import HOP_PALETTE
    from swarmscout.viz.html import viewer_data

    hexes = [h for _, h in HOP_PALETTE]
    assert len(set(hexes)) == len(hexes) == 8  # Okabe-Ito's eight colours
    rec = chain_recording(10)  # hop counts 1..10: more than the palette has
    assert rec.hops[0].tolist() == list(range(1, 11))
    data = viewer_data(rec)
    assert data["levels"] == 10 and data["palette"] == hexes and data["paletteNames"][0] == "blue"
    scene = animate_mod.MissionScene(rec, dpi=40)
    try:
        scene.draw(0)
        faces = [colors.to_hex(c) for c in scene.drones.get_facecolors()]
        assert faces == hexes + [hexes[-1]] * 2  # 9 and 10 hops share the last colour
        links = [colors.to_hex(c) for c in scene.links.get_colors()]  # drone-drone links, then the drone-BS link
        assert links == hexes[1:] + [hexes[-1]] * 2 + [hexes[0]]
        ticks = [t.get_text() for t in scene.fig.axes[-1].get_yticklabels()]
        assert ticks == ["1", "2", "3", "4", "5", "6", "7", "8+"]
    finally:
        from matplotlib import pyplot as plt

        plt.close(scene.fig)
    small = viewer_data(chain_recording(3))
    assert small["palette"] == hexes[:3] and small["paletteNames"] == ["blue", "orange", "bluish green"]


def test_mp4_without_encoder_is_a_clear_error(rec: Recording, tmp_path: Path, monkeypatch) -> None:
    monkeypatch.setattr(animate_mod, "ffmpeg_available", lambda: False)
    with pytest.raises(SwarmscoutError) as err:
        animate_mod.animate(rec, tmp_path / "m.mp4")
    assert "ffmpeg" in str(err.value) and "GIF" in str(err.value) and "HTML" in str(err.value)


def test_unknown_format(rec: Recording, tmp_path: Path) -> None:
    with pytest.raises(SwarmscoutError, match="unknown animation format"):
        animate_mod.animate(rec, tmp_path / "m.avi")


def test_diagnostics_make_figures(rec: Recording, tmp_path: Path) -> None:
    recs = [rec, synthetic_recording(n_drones=5, seconds=40, seed=4)]
    df = _records()
    for name, fig in {
        "coverage": dg.coverage_plot(recs, path=tmp_path / "c.png"),
        "routes": dg.routes_plot(recs, path=tmp_path / "r.png"),
        "cdf": dg.cdf_plot(df, td=600.0, path=tmp_path / "d.png"),
        "missed": dg.missed_heatmap(df, td=600.0, path=tmp_path / "m.png"),
    }.items():
        assert fig.axes, name
    assert all((tmp_path / f).stat().st_size > 5000 for f in ("c.png", "r.png", "d.png", "m.png"))
    with pytest.raises(SwarmscoutError, match="lack column"):
        dg.cdf_plot(pd.DataFrame({"run": [0]}))


def test_ideal_coverage_is_eq1() -> None:
    sc = {"drones": 6, "sensing_range": 500.0, "area_side": 4000.0, "speed": 5.0, "speed_model": "fixed",
          "planner": "coverage"}
    t = np.array([0.0, 300.0, 2400.0])
    want = 1 - np.exp(-6 * (np.pi * 500**2 + 2 * 500 * 5.0 * t) / 4000**2)
    assert np.allclose(dg.ideal_coverage(sc, t), want)


@pytest.fixture
def cli(monkeypatch, rec: Recording) -> typer.Typer:
    import swarmscout.recording
    from swarmscout.cli import app

    fake = lambda scenario, seed=0, run=0: synthetic_recording(n_drones=scenario.drones, seconds=30, seed=seed + run)
    monkeypatch.setattr(swarmscout.recording, "record", fake)
    return app


def test_cli_animate_and_plot(cli: typer.Typer, tmp_path: Path) -> None:
    run = CliRunner().invoke
    res = run(cli, ["animate", "--set", "drones=4", "--seed", "2", "-o", str(tmp_path / "a.html"),
                    "--save-recording", str(tmp_path / "a.npz")])
    assert res.exit_code == 0, res.output
    assert Recording.load(tmp_path / "a.npz").n_drones == 4 and (tmp_path / "a.html").is_file()
    res = run(cli, ["animate", "--recording", str(tmp_path / "a.npz"), "-o", str(tmp_path / "b.gif"), "--max-frames", "5"])
    assert res.exit_code == 0, res.output
    _records().to_parquet(tmp_path / "records.parquet")
    for kind in ("cdf", "missed"):
        res = run(cli, ["plot", kind, "--records", str(tmp_path / "records.parquet"), "--td", "600", "-o", str(tmp_path / f"{kind}.png")])
        assert res.exit_code == 0, res.output
    res = run(cli, ["plot", "routes", "--recording", str(tmp_path / "a.npz"), "-o", str(tmp_path / "routes.png")])
    assert res.exit_code == 0, res.output
    res = run(cli, ["plot", "coverage", "--set", "drones=3", "--runs", "2", "-o", str(tmp_path / "cov.png")])
    assert res.exit_code == 0, res.output


def test_cli_errors(cli: typer.Typer, tmp_path: Path) -> None:
    run = CliRunner().invoke
    for args, match in [
        (["animate", "-o", str(tmp_path / "a.avi")], "unknown format"),
        (["animate", "--recording", str(tmp_path / "none.npz"), "-o", str(tmp_path / "a.gif")], "does not exist"),
        (["plot", "bogus"], "unknown plot"),
        (["plot", "cdf", "-o", str(tmp_path / "x.png")], "needs --records"),
        (["plot", "cdf", "--records", str(tmp_path / "none.parquet")], "does not exist"),
        (["animate", "--set", "drones=0", "-o", str(tmp_path / "a.gif")], "invalid scenario"),
    ]:
        res = run(cli, args)
        assert isinstance(res.exception, SwarmscoutError), (args, res.output)
        assert match in str(res.exception), (args, str(res.exception))


def test_default_run_shows_a_whole_mission() -> None:
    """Run 0 of seed 0 is detected at launch; the default is the first run found later and reported."""
    from swarmscout import Scenario, simulate
    from swarmscout.viz.pick import whole_mission_run

    sc = Scenario()
    chosen = whole_mission_run(sc, 0)
    df = simulate(sc, chosen + 1, 0)
    full = (df["t_detect"] > df["t_start"]) & df["t_notify"].notna()
    assert df["t_detect"].iloc[0] == df["t_start"].iloc[0]  # why run 0 is not shown
    assert full.iloc[chosen] and not full.iloc[:chosen].any()
    for seed in (1, 5):  # any seed: its own first such run
        r = whole_mission_run(sc.model_copy(update={"drones": 6}), seed)
        rec = simulate(sc.model_copy(update={"drones": 6}), r + 1, seed).iloc[r]
        assert rec["t_detect"] > rec["t_start"] and rec["t_notify"] >= rec["t_detect"]


def test_cli_animate_without_run_picks_the_whole_mission_run(cli: typer.Typer, tmp_path: Path) -> None:
    from swarmscout.viz.pick import whole_mission_run

    res = CliRunner().invoke(cli, ["animate", "-o", str(tmp_path / "a.html")])
    assert res.exit_code == 0, res.output
    from swarmscout import Scenario

    expected = whole_mission_run(Scenario(), 0)
    assert f"showing run {expected} of seed 0" in res.output + (res.stderr or "")


def test_colour_tables_are_sized_by_the_palette_not_the_hop_counts() -> None:
    from swarmscout.viz._common import HOP_PALETTE, hop_cmap, hop_colors

    huge = 2**31 - 1  # a hop count read from a file: the tables stop at the palette's "N+" colour
    assert hop_cmap(huge).N == len(HOP_PALETTE) == len(hop_colors(huge))
    assert hop_cmap(3).N == 3 and hop_cmap(0).N == 1
    rec = chain_recording(3)
    rec.hops = np.full_like(rec.hops, huge)
    scene = animate_mod.MissionScene(rec, dpi=40)
    try:
        scene.draw(0)
        assert scene.levels == len(HOP_PALETTE) and scene.cmap.N == len(HOP_PALETTE)
    finally:
        import matplotlib.pyplot as plt

        plt.close(scene.fig)
