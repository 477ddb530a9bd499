"""The HTML viewer in headless Chromium (Debian's `chromium`), driven over the DevTools protocol.

Checks: the page loads without console errors or exceptions, `setFrame` and the scrubber move the
frame (and the clock); the address's fragment (`#t=`, `#frame=`) opens an instant, follows
`hashchange`, ignores what it cannot read and is kept up to date while scrubbing and playing, and
the screenshot shows the drones where they are at that instant; in a screenshot of a chain of
drones, the links of hop counts 1 to 7 have their palette colours, all distinct. `make test`
installs Chromium (scripts/ensure-chromium); without it these tests skip, except under CI, where
they fail.
"""

from __future__ import annotations

import base64
import io
import json
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from swarmscout.recording import Recording, synthetic_recording
from swarmscout.viz._common import COLORS, HOP_PALETTE, hop_levels, select_frames
from swarmscout.viz.html import write_html

sys.path.insert(0, str(Path(__file__).resolve().parent))  # the recordings of test_viz
from test_viz import chain_recording  # noqa: E402

CHROMIUM = os.environ.get("SWARMSCOUT_CHROMIUM", "/usr/bin/chromium")
websocket = pytest.importorskip("websocket", reason="websocket-client is needed to drive Chromium")
if not Path(CHROMIUM).exists() and not shutil.which(CHROMIUM):
    if os.environ.get("CI"):
        raise RuntimeError(f"{CHROMIUM} is not installed: `make test` installs it (scripts/ensure-chromium)")
    pytest.skip(f"{CHROMIUM} not installed (apt-get install chromium)", allow_module_level=True)


class DevTools:
    """A minimal Chrome DevTools Protocol client over one page's websocket."""

    def __init__(self, url: str) -> None:
        self.ws = websocket.create_connection(url, timeout=20, suppress_origin=True)
        self.next_id, self.events = 0, []

    def call(self, method: str, **params) -> dict:
        self.next_id += 1
        self.ws.send(json.dumps({"id": self.next_id, "method": method, "params": params}))
        while True:
            msg = json.loads(self.ws.recv())
            if msg.get("id") == self.next_id:
                if "error" in msg:
                    raise RuntimeError(f"{method}: {msg['error']}")
                return msg.get("result", {})
            self.events.append(msg)

    def eval(self, expr: str):
        res = self.call("Runtime.evaluate", expression=expr, returnByValue=True, awaitPromise=True)
        if "exceptionDetails" in res:
            raise AssertionError(f"{expr}: {res['exceptionDetails']}")
        return res["result"].get("value")

    def errors(self) -> list[str]:
        out = []
        for e in self.events:
            m, p = e.get("method"), e.get("params", {})
            if m == "Runtime.exceptionThrown":
                out.append(json.dumps(p.get("exceptionDetails", {}))[:300])
            elif m == "Runtime.consoleAPICalled" and p.get("type") in ("error", "assert"):
                out.append(json.dumps(p.get("args", []))[:300])
            elif m == "Log.entryAdded" and p.get("entry", {}).get("level") == "error":
                out.append(p["entry"].get("text", "")[:300])
        return out


@pytest.fixture
def browser(tmp_path: Path):
    profile = tmp_path / "profile"
    proc = subprocess.Popen(
        [CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
         "--disable-component-update", "--disable-sync", "--no-first-run", "--disable-extensions",
         f"--user-data-dir={profile}", "--remote-debugging-port=0", "--window-size=1200,900", "about:blank"],
        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
    )
    try:
        port_file = profile / "DevToolsActivePort"
        deadline = time.time() + 30
        while not (port_file.exists() and port_file.read_text().count("\n") >= 1):
            if time.time() > deadline or proc.poll() is not None:
                pytest.fail("chromium did not start its DevTools endpoint")
            time.sleep(0.1)
        port = int(port_file.read_text().split("\n")[0])
        yield port
    finally:
        proc.terminate()
        try:
            proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            proc.kill()


def _page_ws(port: int) -> str:
    import urllib.request

    deadline = time.time() + 10
    while time.time() < deadline:
        with urllib.request.urlopen(f"http://127.0.0.1:{port}/json/list", timeout=5) as r:
            pages = [t for t in json.load(r) if t.get("type") == "page"]
        if pages:
            return pages[0]["webSocketDebuggerUrl"]
        time.sleep(0.2)
    raise AssertionError("no page target in chromium")


def _open(port: int, url: str) -> DevTools:
    """A DevTools session on the viewer at ``url``, once it has loaded."""
    dt = DevTools(_page_ws(port))
    for domain in ("Runtime.enable", "Log.enable", "Page.enable"):
        dt.call(domain)
    dt.call("Page.navigate", url=url)
    _until(dt, "document.readyState === 'complete' && !!window.swarmscout", "the viewer did not load")
    return dt


def _until(dt: DevTools, expr: str, what: str, timeout: float = 20.0) -> None:
    deadline = time.time() + timeout
    while not dt.eval(expr):
        assert time.time() < deadline, what
        time.sleep(0.05)


def _text(dt: DevTools, element_id: str) -> str:
    return dt.eval(f"document.getElementById('{element_id}').textContent")


def test_viewer_in_chromium(browser: int, tmp_path: Path) -> None:
    rec = synthetic_recording(n_drones=6, seconds=80, seed=1)
    page = write_html(rec, tmp_path / "mission.html", max_frames=200)
    dt = _open(browser, page.as_uri())
    n = dt.eval("window.swarmscout.nFrames")
    assert n > 10
    legend = dt.eval("[...document.querySelectorAll('#legend > div')].map(d => d.textContent)")
    levels = hop_levels(rec)
    assert levels == 2, levels
    assert legend[:2] == ["1 hop to the BS: blue", "2 hops to the BS: orange"]  # one named swatch per hop count
    assert len(legend) == levels + 4, legend
    assert dt.eval("window.swarmscout.frame") == 0
    clock0 = dt.eval("document.getElementById('clock').textContent")
    assert dt.eval(f"window.swarmscout.setFrame({n - 1})") == n - 1
    assert dt.eval("window.swarmscout.frame") == n - 1
    assert dt.eval("document.getElementById('clock').textContent") != clock0
    mid = n // 2
    dt.eval(f"(() => {{ const s = document.getElementById('scrubber'); s.value = '{mid}';"
            " s.dispatchEvent(new Event('input')); })()")
    assert dt.eval("window.swarmscout.frame") == mid
    assert dt.eval("document.getElementById('clock').textContent").startswith("t = ")
    for layer in ("trails", "discs", "links", "coverage", "route"):  # toggling redraws without errors
        dt.eval(f"document.getElementById('layer-{layer}').click()")
        dt.eval(f"document.getElementById('layer-{layer}').click()")
    dt.eval("document.getElementById('play').click()")
    time.sleep(0.5)
    dt.eval("window.swarmscout.pause()")
    assert dt.eval("window.swarmscout.frame") >= mid
    shot = dt.call("Page.captureScreenshot", format="png")["data"]
    out = tmp_path / "viewer.png"
    out.write_bytes(base64.b64decode(shot))
    assert out.stat().st_size > 10_000
    assert dt.errors() == [], dt.errors()
    dt.ws.close()


def test_selftest_hash_in_dump_dom(tmp_path: Path) -> None:
    page = write_html(synthetic_recording(n_drones=3, seconds=20, seed=2), tmp_path / "m.html")
    out = subprocess.run(
        [CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu", "--no-first-run", "--disable-background-networking",
         f"--user-data-dir={tmp_path / 'p2'}", "--dump-dom", page.as_uri() + "#selftest"],
        capture_output=True, text=True, timeout=60,
    ).stdout
    start = out.index('id="selftest-result">') + len('id="selftest-result">')
    result = json.loads(out[start : out.index("</pre>", start)])
    assert result["ok"], result


def _hide_layers(dt: DevTools) -> None:
    """Leave only the links, the drones, the BS and the target on the canvas."""
    for layer in ("trails", "discs", "coverage", "route"):
        dt.eval(f"(() => {{ const b = document.getElementById('layer-{layer}'); if (b.checked) b.click(); }})()")


def _canvas_shot(dt: DevTools) -> tuple[Image.Image, callable]:
    """A screenshot of the canvas, and the map from area coordinates (m) to its pixels."""
    box = dt.eval("(() => { const c = document.getElementById('view'), r = c.getBoundingClientRect();"
                  " return [r.left + c.clientLeft, r.top + c.clientTop, c.width, c.height,"
                  " window.swarmscout.data.side]; })()")
    left, top, w, h, side = box
    shot = dt.call("Page.captureScreenshot", format="png",
                   clip=dict(x=left, y=top, width=w, height=h, scale=1))["data"]
    img = Image.open(io.BytesIO(base64.b64decode(shot))).convert("RGB")
    assert img.size == (w, h)
    margin = 24  # the viewer's margin around the area (px)
    scale = (w - 2 * margin) / side

    def px(x: float, y: float) -> tuple[int, int]:
        return int(margin + x * scale), int(h - margin - y * scale)

    return img, px


def _rgb(hex_colour: str) -> np.ndarray:
    return np.array([int(hex_colour[k : k + 2], 16) for k in (1, 3, 5)])


def _moving_recording() -> Recording:
    """Three drones flying east at 8 m/s, one frame a second, the target out of their way."""
    times = np.arange(101.0)
    x = 100.0 + 8.0 * times
    pos = np.stack([np.stack([x, np.full_like(x, y)], 1) for y in (150.0, 500.0, 850.0)], 1)
    sc = dict(drones=3, area_side=1000.0, mission_time=100.0, speed=8.0, sensing_range=100.0,
              comm_range=300.0, decision_period=1.0, time_step=1.0)
    return Recording.from_positions(sc, times, pos, target=np.array([950.0, 50.0]), target_start=0.0)


def test_fragment_opens_and_follows_an_instant(browser: int, tmp_path: Path) -> None:
    rec = _moving_recording()
    page = write_html(rec, tmp_path / "mission.html")
    times = rec.times[select_frames(rec, 1000)]
    assert len(times) == 101
    dt = _open(browser, page.as_uri() + "#t=60.4")  # the last frame at or before t = 60.4 s: t = 60
    assert dt.eval("window.swarmscout.frame") == 60
    assert _text(dt, "clock") == "t = 60.0 s" and _text(dt, "frameinfo") == "frame 60 of 100"
    assert dt.eval("location.hash") == "#t=60.4"  # opening does not rewrite the address
    _hide_layers(dt)
    img, px = _canvas_shot(dt)
    hops = rec.hops[rec.decision_at_frame(60)]
    for i, y in enumerate((150.0, 500.0, 850.0)):  # the screenshot shows each drone at t = 60 (x = 580 m),
        want = _rgb(COLORS["unreachable"] if hops[i] < 1 else HOP_PALETTE[hops[i] - 1][1])  # in its hop colour
        assert np.abs(np.array(img.getpixel(px(580.0, y))) - want).max() <= 8, (i, hops[i])
        assert tuple(img.getpixel(px(100.0, y))) == (255, 255, 255), y  # and not where it was at t = 0
    assert sorted(hops.tolist()) == [-1, -1, 1]  # the middle one within the BS range

    dt.eval("location.hash = '#frame=12'")  # typed into the address bar: followed on hashchange
    _until(dt, "window.swarmscout.frame === 12", "#frame=12 was not followed")
    assert _text(dt, "clock") == "t = 12.0 s" and _text(dt, "frameinfo") == "frame 12 of 100"
    for bad in ("#t=abc", "#t=-5", "#t=", "#frame=1.5", "#frame=x", "#t=1e400x"):
        dt.eval(f"location.hash = {json.dumps(bad)}")
        _until(dt, "document.getElementById('hash-note').textContent !== ''", f"{bad} was not refused")
        assert dt.eval("window.swarmscout.frame") == 12, bad  # ignored: the frame stays
        note = _text(dt, "hash-note")
        assert note.startswith("address ignored: " + bad) and "#t=SECONDS (0 to 100)" in note, note
        dt.eval("location.hash = '#frame=12'")
        _until(dt, "document.getElementById('hash-note').textContent === ''", "a good fragment clears the note")
    dt.eval("location.hash = '#t=99999'")  # past the end: the last frame
    _until(dt, "window.swarmscout.frame === 100", "#t=99999 did not open the last frame")

    # scrubbing writes the address (in the form last used), without adding history entries
    history = dt.eval("history.length")
    dt.eval("location.hash = '#frame=3'")
    _until(dt, "window.swarmscout.frame === 3", "#frame=3 was not followed")
    dt.eval("(() => { const s = document.getElementById('scrubber'); s.value = '41';"
            " s.dispatchEvent(new Event('input')); })()")
    assert dt.eval("location.hash") == "#frame=41"
    dt.eval("location.hash = '#t=10'")
    _until(dt, "window.swarmscout.frame === 10", "#t=10 was not followed")
    dt.eval("document.dispatchEvent(new KeyboardEvent('keydown', {key: 'ArrowRight'}))")
    assert dt.eval("location.hash") == "#t=11" and _text(dt, "clock") == "t = 11.0 s"
    dt.eval("document.getElementById('speed').value = '20'; document.getElementById('play').click()")
    time.sleep(1.0)
    playing_hash = dt.eval("location.hash")  # kept up to date while playing
    assert playing_hash != "#t=11" and playing_hash.startswith("#t="), playing_hash
    dt.eval("window.swarmscout.pause()")
    frame = dt.eval("window.swarmscout.frame")
    assert frame > 11 and dt.eval("location.hash") == f"#t={times[frame]:g}"
    link = dt.eval("location.href")
    assert dt.eval("history.length") <= history + 8  # the hash assignments above, not one per frame
    assert dt.errors() == [], dt.errors()
    dt.ws.close()

    again = _open(browser, link)  # the address reopens the same instant
    assert again.eval("window.swarmscout.frame") == frame
    assert _text(again, "clock") == f"t = {times[frame]:.1f} s"
    again.ws.close()


def test_hop_colours_are_distinct_in_a_screenshot(browser: int, tmp_path: Path) -> None:
    rec = chain_recording(7)
    assert rec.hops[0].tolist() == [1, 2, 3, 4, 5, 6, 7]
    page = write_html(rec, tmp_path / "chain.html")
    dt = _open(browser, page.as_uri())
    _hide_layers(dt)
    img, px = _canvas_shot(dt)
    img.save(tmp_path / "chain.png")
    side = rec.area_side
    seen = []
    for hop in range(1, 8):
        # the link that reaches hop count `hop` (the BS to drone 0, then drone k-1 to drone k) is
        # drawn in that hop's colour; read it at the link's middle, and inside the drone's arrow
        x_mid = side / 2 + 250.0 * (hop - 0.5)
        link = np.array([img.getpixel((px(x_mid, side / 2)[0] + d, px(x_mid, side / 2)[1])) for d in (-3, 0, 3)])
        drone = np.array(img.getpixel(px(side / 2 + 250.0 * hop, side / 2)))
        want = _rgb(HOP_PALETTE[hop - 1][1])
        assert np.abs(link - want).max() <= 8, (hop, link.tolist(), want.tolist())
        assert np.abs(drone - want).max() <= 8, (hop, drone.tolist(), want.tolist())
        seen.append(link[1])
    for a in range(7):  # every pair of hop counts is told apart: RGB distance far above the 8 of antialiasing
        for b in range(a + 1, 7):
            assert np.linalg.norm(seen[a].astype(float) - seen[b]) > 60, (a + 1, b + 1)
    legend = dt.eval("[...document.querySelectorAll('#legend > div')].map(d => d.textContent)")
    names = [name for name, _ in HOP_PALETTE]
    assert legend[:7] == [f"{h} hop{'s' if h > 1 else ''} to the BS: {names[h - 1]}" for h in range(1, 8)]
    swatches = dt.eval("[...document.querySelectorAll('#legend .sw')].slice(0, 7).map(s => s.style.background)")
    assert swatches == ["rgb({}, {}, {})".format(*_rgb(h).tolist()) for _, h in HOP_PALETTE[:7]]
    assert dt.errors() == [], dt.errors()
    dt.ws.close()


#: Strings a recording's metadata could hold, each trying to run a script or to break the page.
HOSTILE = {
    "seed": "</title><script>window.__pwned = 'seed'</script><title>",
    "run": "<img src=x onerror=\"window.__pwned = 'run'\">",
    "planner": "<!--<script></script><script>window.__pwned = 'planner'</script>\u2028&amp;]]>",
}


def test_hostile_metadata_runs_no_script_and_the_viewer_draws(browser: int, tmp_path: Path) -> None:
    # a Recording built in Python is not checked as a file is on load (that refuses these
    # strings): the page must be safe whatever it is handed
    rec = synthetic_recording(n_drones=5, seconds=40, seed=4)
    rec.seed, rec.run = HOSTILE["seed"], HOSTILE["run"]
    rec.scenario = {**rec.scenario, "planner": HOSTILE["planner"]}
    page = write_html(rec, tmp_path / "hostile.html")
    dt = _open(browser, page.as_uri())
    assert dt.eval("window.__pwned === undefined"), dt.eval("String(window.__pwned)")
    assert dt.eval("document.title") == f"swarmscout mission: seed {HOSTILE['seed']}, run {HOSTILE['run']}"
    assert dt.eval("document.querySelectorAll('script').length") == 2  # the data and the viewer's own code
    assert dt.eval("document.querySelectorAll('img').length") == 0
    assert _text(dt, "title") == (f"{HOSTILE['planner']} planner, 5 drones, seed {HOSTILE['seed']} run {HOSTILE['run']}")
    assert dt.eval("window.swarmscout.nFrames") == len(select_frames(rec, 1000))
    assert dt.eval(f"window.swarmscout.setFrame({len(select_frames(rec, 1000)) - 1})") > 0
    img, _ = _canvas_shot(dt)
    drawn = (np.asarray(img) < 250).any(axis=2).mean()
    assert drawn > 0.01, drawn  # the canvas shows the mission, not a blank page
    assert dt.errors() == [], dt.errors()
    dt.ws.close()
