"""The HTML/CSS/JS of the mission viewer (``__TITLE__`` and ``__DATA__`` are filled in by html.py)."""

TEMPLATE = r"""<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<title>__TITLE__</title>
<style>
  body { font-family: system-ui, sans-serif; margin: 12px; color: #222; background: #fafafa; }
  #wrap { display: flex; gap: 16px; align-items: flex-start; flex-wrap: wrap; }
  #wrap > div:first-child { flex: 0 0 auto; }
  canvas { background: #fff; border: 1px solid #bbb; }
  #panel { flex: 0 1 320px; min-width: 240px; font-size: 14px; }
  #clock { font: 600 22px ui-monospace, monospace; margin: 6px 0; }
  #events { min-height: 3em; white-space: pre-line; margin: 6px 0; }
  .row { margin: 8px 0; }
  .sw { display: inline-block; width: 14px; height: 10px; margin-right: 4px; vertical-align: middle; }
  #frameinfo, #hash-note { color: #555; font-size: 13px; }
  label { margin-right: 8px; display: inline-block; }
  #scrubber { width: 720px; max-width: 95vw; }
  button { font-size: 15px; min-width: 70px; }
</style>
</head>
<body>
<h3 id="title"></h3>
<div id="wrap">
  <div>
    <canvas id="view" width="720" height="720"></canvas><br>
    <input type="range" id="scrubber" min="0" max="0" value="0" step="1" aria-label="frame">
  </div>
  <div id="panel">
    <div id="clock">t = 0.0 s</div>
    <div id="frameinfo"></div>
    <div id="hash-note"></div>
    <div class="row"><button id="play">Play</button>
      speed <select id="speed"></select> (simulated s per s)</div>
    <div class="row" id="layers">
      <label><input type="checkbox" id="layer-trails" checked> trails</label>
      <label><input type="checkbox" id="layer-discs" checked> sensing discs</label>
      <label><input type="checkbox" id="layer-links" checked> links</label>
      <label><input type="checkbox" id="layer-coverage" checked> coverage</label>
      <label><input type="checkbox" id="layer-route" checked> route</label>
    </div>
    <div id="events"></div>
    <div class="row" id="legend"></div>
    <pre id="selftest-result"></pre>
  </div>
</div>
<script type="application/json" id="data">__DATA__</script>
<script>
"use strict";
(function () {
  const D = JSON.parse(document.getElementById("data").textContent);
  const C = D.colors, n = D.n, F = D.times.length;
  const cv = document.getElementById("view"), ctx = cv.getContext("2d");
  const W = cv.width, M = 24, S = (W - 2 * M) / D.side;
  const X = (x) => M + x * S, Y = (y) => W - M - y * S;
  const scrub = document.getElementById("scrubber"), clock = document.getElementById("clock");
  const playBtn = document.getElementById("play"), speedSel = document.getElementById("speed");
  const frameinfo = document.getElementById("frameinfo"), hashNote = document.getElementById("hash-note");
  const layer = (k) => document.getElementById("layer-" + k).checked;
  let frame = 0, playing = false, simTime = 0, last = null;

  document.getElementById("title").textContent = D.title;
  scrub.max = String(F - 1);
  for (const s of D.speeds) {
    const o = document.createElement("option");
    o.value = String(s); o.textContent = s + "x"; if (s === D.speed) o.selected = true;
    speedSel.appendChild(o);
  }
  const legend = document.getElementById("legend");
  const item = (color, text) => { const d = document.createElement("div");
    const sw = document.createElement("span"); sw.className = "sw"; sw.style.background = color;
    d.appendChild(sw); d.appendChild(document.createTextNode(text)); legend.appendChild(d); };
  // one swatch per hop count, named (the last one also stands for more hops, if the mission has more)
  const L = D.palette.length;
  for (let h = 1; h <= L; h++) {
    const more = h === L && D.levels > L;
    item(D.palette[h - 1], (more ? h + " or more hops" : h === 1 ? "1 hop" : h + " hops") + " to the BS: " +
         D.paletteNames[h - 1]);
  }
  item(C.unreachable, "no route to the BS");
  item(C.route, "route that notified the BS");
  item(C.coverage, "covered so far");
  item(C.target, "target (red once detected)");

  // coverage raster, painted into an offscreen canvas of cells x cells pixels
  const cov = document.createElement("canvas"); cov.width = cov.height = D.cells;
  const cctx = cov.getContext("2d"), img = cctx.createImageData(D.cells, D.cells);
  const cr = parseInt(C.coverage.slice(1, 3), 16), cg = parseInt(C.coverage.slice(3, 5), 16),
        cb = parseInt(C.coverage.slice(5, 7), 16);
  function paintCoverage(f) {
    const N = D.cells;
    for (let iy = 0; iy < N; iy++) for (let ix = 0; ix < N; ix++) {
      const k = iy * N + ix, ff = D.coverFrom[k], p = ((N - 1 - iy) * N + ix) * 4;
      img.data[p] = cr; img.data[p + 1] = cg; img.data[p + 2] = cb;
      img.data[p + 3] = (ff >= 0 && ff <= f) ? 60 : 0;
    }
    cctx.putImageData(img, 0, 0);
  }
  const P = (f, i) => [D.pos[f][2 * i] * D.scale, D.pos[f][2 * i + 1] * D.scale];
  const hopColor = (h) => h < 1 ? C.unreachable : D.palette[Math.min(h, D.palette.length) - 1];
  function firstFrameAt(t) { let lo = 0, hi = F - 1;
    while (lo < hi) { const mid = (lo + hi) >> 1; if (D.times[mid] < t) lo = mid + 1; else hi = mid; } return lo; }
  function circle(x, y, r) { ctx.beginPath(); ctx.arc(X(x), Y(y), r, 0, 2 * Math.PI); }

  function draw() {
    const f = frame, t = D.times[f], dec = D.decisions[D.dec[f]] || { hops: [], links: [] };
    const hops = dec.hops;
    ctx.clearRect(0, 0, W, W);
    if (layer("coverage")) { paintCoverage(f); ctx.imageSmoothingEnabled = false;
      ctx.drawImage(cov, X(0), Y(D.side), D.side * S, D.side * S); }
    ctx.strokeStyle = "#000"; ctx.lineWidth = 1.2; ctx.strokeRect(X(0), Y(D.side), D.side * S, D.side * S);
    ctx.setLineDash([6, 4]); ctx.strokeStyle = C.bs; ctx.lineWidth = 1;
    circle(D.bs[0], D.bs[1], D.bsRange * S); ctx.stroke(); ctx.setLineDash([]);
    if (layer("discs")) { ctx.fillStyle = "rgba(31,119,180,0.07)"; ctx.strokeStyle = "rgba(31,119,180,0.35)";
      for (let i = 0; i < n; i++) { const p = P(f, i); circle(p[0], p[1], D.r * S); ctx.fill(); ctx.stroke(); } }
    if (layer("trails")) { const f0 = firstFrameAt(t - D.trail); ctx.strokeStyle = "rgba(31,119,180,0.5)";
      ctx.lineWidth = 1;
      for (let i = 0; i < n; i++) { ctx.beginPath();
        for (let g = f0; g <= f; g++) { const p = P(g, i); if (g === f0) ctx.moveTo(X(p[0]), Y(p[1])); else ctx.lineTo(X(p[0]), Y(p[1])); }
        ctx.stroke(); } }
    const notified = D.tNotify !== null && t >= D.tNotify;
    if (layer("route") && notified && D.routePos.length) { ctx.strokeStyle = C.route; ctx.globalAlpha = 0.85;
      ctx.lineWidth = 7; ctx.lineCap = "round"; ctx.beginPath();
      for (let k = 0; k < D.routePos.length; k += 2) { const x = X(D.routePos[k]), y = Y(D.routePos[k + 1]);
        if (k === 0) ctx.moveTo(x, y); else ctx.lineTo(x, y); }
      ctx.stroke(); ctx.globalAlpha = 1; ctx.lineCap = "butt"; }
    if (layer("links")) { ctx.lineWidth = 2;
      for (let k = 0; k < dec.links.length; k += 2) { const i = dec.links[k], j = dec.links[k + 1];
        const a = P(f, i), b = P(f, j); ctx.strokeStyle = hopColor(Math.max(hops[i], hops[j]));
        ctx.beginPath(); ctx.moveTo(X(a[0]), Y(a[1])); ctx.lineTo(X(b[0]), Y(b[1])); ctx.stroke(); }
      for (let i = 0; i < n; i++) if (hops[i] === 1) { const a = P(f, i); ctx.strokeStyle = hopColor(1);
        ctx.beginPath(); ctx.moveTo(X(a[0]), Y(a[1])); ctx.lineTo(X(D.bs[0]), Y(D.bs[1])); ctx.stroke(); } }
    ctx.fillStyle = C.bs; ctx.fillRect(X(D.bs[0]) - 7, Y(D.bs[1]) - 7, 14, 14);
    const detected = D.tDetect !== null && t >= D.tDetect;
    const present = t >= D.targetStart && (D.targetEnd === null || t <= D.targetEnd);
    if (present) { star(X(D.target[0]), Y(D.target[1]), detected ? 13 : 10, detected ? C.detected : C.target); }
    for (let i = 0; i < n; i++) { const p = P(f, i), h = D.head[f][i] * Math.PI / 180;
      const knows = D.knowFrom[i] >= 0 && f >= D.knowFrom[i];
      ctx.save(); ctx.translate(X(p[0]), Y(p[1])); ctx.rotate(-h);
      ctx.beginPath(); ctx.moveTo(9, 0); ctx.lineTo(-6, 5.5); ctx.lineTo(-3, 0); ctx.lineTo(-6, -5.5); ctx.closePath();
      ctx.fillStyle = hopColor(hops[i] === undefined ? -1 : hops[i]); ctx.fill();
      ctx.lineWidth = knows ? 2.5 : 0.8; ctx.strokeStyle = knows ? C.detected : "#fff"; ctx.stroke(); ctx.restore(); }
    clock.textContent = "t = " + t.toFixed(1) + " s";
    const ev = [];
    if (detected) ev.push("detected by drone " + D.detector + " at t = " + D.tDetect.toFixed(1) + " s");
    if (notified) ev.push("BS notified " + (D.immediate ? "immediately" : "later") + " at t = " +
      D.tNotify.toFixed(1) + " s, " + D.route.length + " hop(s)");
    document.getElementById("events").textContent = ev.join("\n");
    scrub.value = String(f);
    frameinfo.textContent = "frame " + f + " of " + (F - 1);
  }
  function star(x, y, r, color) { ctx.beginPath();
    for (let k = 0; k < 10; k++) { const a = -Math.PI / 2 + k * Math.PI / 5, rr = k % 2 ? r * 0.45 : r;
      ctx.lineTo(x + rr * Math.cos(a), y + rr * Math.sin(a)); }
    ctx.closePath(); ctx.fillStyle = color; ctx.fill(); ctx.strokeStyle = "#000"; ctx.lineWidth = 1; ctx.stroke(); }

  function show(i) { frame = Math.max(0, Math.min(F - 1, Math.round(Number(i)) || 0));
    simTime = D.times[frame]; draw(); return frame; }
  function setFrame(i) { show(i); writeHash(); return frame; }

  // The address's fragment names the instant shown: #t=SECONDS (the last frame at or before that
  // time) or #frame=N (the scrubber's frame N). It is followed on load and on hashchange, and kept
  // up to date (history.replaceState: no history entry per frame) as the user scrubs or plays.
  let hashKey = "t", hashWritten = 0;
  const tText = (t) => String(Number(t.toFixed(3)));
  function lastFrameAtOrBefore(t) { let lo = 0, hi = F - 1;
    while (lo < hi) { const mid = (lo + hi + 1) >> 1; if (D.times[mid] <= t + 1e-6) lo = mid; else hi = mid - 1; }
    return lo; }
  function parseHash(hash) {
    const q = new URLSearchParams(hash.replace(/^#/, ""));
    const allowed = "use #t=SECONDS (0 to " + tText(D.times[F - 1]) + ") or #frame=N (0 to " + (F - 1) + ")";
    if (q.has("frame")) { const v = q.get("frame");
      return /^[0-9]+$/.test(v) ? { key: "frame", frame: Math.min(Number(v), F - 1) }
        : { error: "#frame=" + v + " is not a frame number: " + allowed }; }
    if (q.has("t")) { const v = q.get("t");
      return /^([0-9]+[.]?[0-9]*|[.][0-9]+)$/.test(v) ? { key: "t", frame: lastFrameAtOrBefore(Number(v)) }
        : { error: "#t=" + v + " is not a time in seconds: " + allowed }; }
    return null;
  }
  function applyHash() { const r = parseHash(location.hash);
    hashNote.textContent = r && r.error ? "address ignored: " + r.error : "";
    if (!r || r.error) return false;
    stop(); hashKey = r.key; show(r.frame); return true; }
  function writeHash() {
    const h = hashKey === "frame" ? "#frame=" + frame : "#t=" + tText(D.times[frame]);
    hashWritten = performance.now(); hashNote.textContent = "";
    if (location.hash !== h) history.replaceState(history.state, "", h); }
  window.addEventListener("hashchange", applyHash);

  function tick(now) { if (!playing) return;
    if (last !== null) { simTime += (now - last) / 1000 * Number(speedSel.value); }
    last = now; let f = firstFrameAt(simTime); if (D.times[f] > simTime && f > 0) f--;
    if (simTime >= D.times[F - 1]) { f = F - 1; pause(); }
    frame = f; draw(); if (now - hashWritten > 250) writeHash();
    if (playing) requestAnimationFrame(tick); }
  function play() { if (frame >= F - 1) setFrame(0); playing = true; last = null; playBtn.textContent = "Pause";
    requestAnimationFrame(tick); }
  function stop() { playing = false; playBtn.textContent = "Play"; }
  function pause() { const was = playing; stop(); if (was) writeHash(); }
  playBtn.addEventListener("click", () => (playing ? pause() : play()));
  scrub.addEventListener("input", () => { pause(); setFrame(scrub.value); });
  for (const el of document.querySelectorAll("#layers input")) el.addEventListener("change", draw);
  document.addEventListener("keydown", (e) => { if (e.key === " ") { e.preventDefault(); playing ? pause() : play(); }
    else if (e.key === "ArrowRight") setFrame(frame + 1); else if (e.key === "ArrowLeft") setFrame(frame - 1); });

  window.swarmscout = { get frame() { return frame; }, setFrame, nFrames: F, play, pause, data: D };
  if (!applyHash()) show(0);
  if (location.hash === "#selftest") {
    const r = { nFrames: F, clock0: clock.textContent };
    setFrame(F - 1); r.frameEnd = frame; r.clockEnd = clock.textContent;
    scrub.value = String(Math.floor(F / 2)); scrub.dispatchEvent(new Event("input"));
    r.frameScrub = frame; r.clockScrub = clock.textContent;
    r.ok = r.frameEnd === F - 1 && r.frameScrub === Math.floor(F / 2) && r.clockEnd !== r.clock0;
    document.getElementById("selftest-result").textContent = JSON.stringify(r);
  }
})();
</script>
</body>
</html>
"""
