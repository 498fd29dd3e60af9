// The replay page's script (docs/replay.md, "The page"). It reads the replay's data from the
// JSON element "replay-data" and draws it: everything it draws is in the data, computed by
// the simulator (the maze's outlines, the laser fan, the footprints, the doors closed, the
// markers seen), so it holds no constant of the robot or its sensors. Text from the data
// (the title, the column names) goes into the page with textContent only.
"use strict";
(function () {
  const D = JSON.parse(document.getElementById("replay-data").textContent);
  const TYPES = {
    f8: Float64Array, f4: Float32Array, u4: Uint32Array, i4: Int32Array,
    u2: Uint16Array, i2: Int16Array, u1: Uint8Array,
  };
  function decode(col) {
    const raw = atob(col.data);
    const bytes = new Uint8Array(raw.length);
    for (let i = 0; i < raw.length; i++) bytes[i] = raw.charCodeAt(i);
    return new TYPES[col.dtype](bytes.buffer);
  }
  // Keyed by the log's column names, which are data: no prototype to collide with.
  const C = Object.create(null), shapes = Object.create(null);
  for (const name of Object.keys(D.columns)) {
    C[name] = decode(D.columns[name]); shapes[name] = D.columns[name].shape;
  }
  const doorsClosed = decode(D.derived.doors_closed), seen = decode(D.derived.seen);
  const doors = D.maze.doors.length;
  const footprints = decode(D.derived.footprint);
  const fanOrigin = decode(D.derived.fan_origin), fan = decode(D.derived.fan_mm);
  const rays = D.derived.fan_mm.shape[1];
  const n = C.t.length, T = D.transform;
  document.title = D.title;
  document.getElementById("title").textContent = D.title;
  const canvas = document.getElementById("maze"), ctx = canvas.getContext("2d");
  canvas.width = T.width; canvas.height = T.height;
  const panel = document.getElementById("panel"), pctx = panel.getContext("2d");
  const timeline = document.getElementById("timeline");
  timeline.max = String(n - 1);
  function px(x) { return (x - T.xmin) * T.scale; }
  function py(y) { return (T.ymax - y) * T.scale; }
  function path(c, pts) {
    c.beginPath(); c.moveTo(px(pts[0][0]), py(pts[0][1]));
    for (let k = 1; k < pts.length; k++) c.lineTo(px(pts[k][0]), py(pts[k][1]));
    c.closePath();
  }
  function poly(c, pts, fill) { path(c, pts); c.fillStyle = fill; c.fill(); }
  const COLOURS = { robot: "rgb(200,0,120)", alpha: "rgb(40,160,40)", bar: "rgb(110,110,200)",
    fan: "rgb(255,236,170)", trail: "rgb(120,160,220)", marker: "rgb(0,200,220)",
    seen: "rgb(0,110,255)", closed: "rgb(200,30,30)", opening: "rgb(255,140,0)",
    antigen: "rgb(255,190,40)" };
  let index = 0, timer = null;
  function footprint(i) {
    const out = [];
    for (let k = 0; k < 4; k++) out.push([footprints[i * 8 + 2 * k], footprints[i * 8 + 2 * k + 1]]);
    return out;
  }
  function drawMaze(i) {
    ctx.fillStyle = "#fff"; ctx.fillRect(0, 0, canvas.width, canvas.height);
    const ox = fanOrigin[2 * i], oy = fanOrigin[2 * i + 1];
    ctx.beginPath(); ctx.moveTo(px(ox), py(oy));
    for (let k = 0; k < rays; k++) {
      const j = 2 * (i * rays + k);
      ctx.lineTo(px(ox + fan[j] / 1000), py(oy + fan[j + 1] / 1000));
    }
    ctx.closePath(); ctx.fillStyle = COLOURS.fan; ctx.fill();
    ctx.beginPath(); ctx.moveTo(px(C.x[0]), py(C.y[0]));
    for (let k = 1; k <= i; k++) ctx.lineTo(px(C.x[k]), py(C.y[k]));
    ctx.strokeStyle = COLOURS.trail; ctx.lineWidth = 2; ctx.stroke();
    for (const w of D.maze.walls) poly(ctx, w, "#141414");
    for (const ob of D.maze.obstacles) poly(ctx, ob, "#5a5a5a");
    D.maze.doors.forEach(function (door, k) {
      if (k < doorsClosed[i]) { poly(ctx, door.closing, COLOURS.closed); return; }
      const o = door.opening;
      ctx.beginPath(); ctx.moveTo(px(o[0][0]), py(o[0][1])); ctx.lineTo(px(o[1][0]), py(o[1][1]));
      ctx.strokeStyle = COLOURS.opening; ctx.lineWidth = 1; ctx.stroke();
      const isSeen = seen[i * doors + k] === 1;
      poly(ctx, door.marker, isSeen ? COLOURS.seen : COLOURS.marker);
      if (isSeen) {
        path(ctx, door.marker); ctx.strokeStyle = "#000"; ctx.lineWidth = 2; ctx.stroke();
      }
    });
    poly(ctx, footprint(i), COLOURS.robot);
    const th = C.theta[i];
    ctx.beginPath(); ctx.moveTo(px(C.x[i] + 0.1 * Math.cos(th)), py(C.y[i] + 0.1 * Math.sin(th)));
    ctx.lineTo(px(C.x[i] + 0.3 * Math.cos(th)), py(C.y[i] + 0.3 * Math.sin(th)));
    ctx.strokeStyle = "#000"; ctx.lineWidth = 2; ctx.stroke();
  }
  let concMax = 1;
  if (C.concentrations) for (let k = 0; k < C.concentrations.length; k++) {
    if (isFinite(C.concentrations[k])) concMax = Math.max(concMax, C.concentrations[k]);
  }
  function drawPanel(i) {
    const alpha = C.alpha[i], ex = C.executed[i], pres = C.presenting[i], dom = C.dominant[i];
    pctx.fillStyle = "#f5f5f5"; pctx.fillRect(0, 0, panel.width, panel.height);
    pctx.fillStyle = "#000"; pctx.font = "11px sans-serif";
    pctx.fillText("antibody", 0, 14); pctx.fillText("antigens", 0, 40);
    for (let j = 0; j < 16; j++) {
      pctx.fillStyle = j === ex ? COLOURS.robot : (j === alpha ? COLOURS.alpha : "#fff");
      pctx.fillRect(52 + j * 15, 3, 13, 13);
    }
    for (let k = 0; k < 8; k++) {
      pctx.fillStyle = (pres >> k) & 1 ? COLOURS.antigen : "#fff";
      pctx.fillRect(52 + k * 30, 29, 26, 14);
      pctx.lineWidth = k === dom ? 2 : 1; pctx.strokeStyle = k === dom ? "#000" : "#ccc";
      pctx.strokeRect(52 + k * 30, 29, 26, 14);
      pctx.fillStyle = "#000"; pctx.fillText(String(k), 62 + k * 30, 40);
    }
    if (!C.concentrations) { pctx.fillText("no concentrations (no network)", 0, 70); return; }
    pctx.fillText("concentrations", 0, 70);
    for (let j = 0; j < 16; j++) {
      const v = C.concentrations[i * 16 + j], h = isFinite(v) ? Math.max(0, v) / concMax * 160 : 0;
      pctx.fillStyle = j === ex ? COLOURS.robot : (j === alpha ? COLOURS.alpha : COLOURS.bar);
      pctx.fillRect(j * 18, 240 - h, 15, h);
      pctx.fillStyle = "#000"; pctx.fillText(j.toString(16), j * 18 + 4, 254);
    }
  }
  const table = document.getElementById("values");
  const DERIVED = ["doors_closed", "markers_seen", "concentration_executed"];
  const names = Object.keys(C).filter((k) => shapes[k].length === 1 && !DERIVED.includes(k));
  const cells = Object.create(null);
  for (const name of names.concat(DERIVED)) {
    const tr = table.insertRow(), a = tr.insertCell(), b = tr.insertCell();
    a.textContent = name; b.id = "value-" + name; cells[name] = b;
  }
  function fmt(v) {
    return Number.isInteger(v) ? String(v) : (isFinite(v) ? v.toFixed(4) : String(v));
  }
  function robotCanvasPosition(i) { return [px(C.x[i]), py(C.y[i])]; }
  function render() {
    const i = index;
    drawMaze(i); drawPanel(i);
    timeline.value = String(i);
    document.getElementById("t").textContent = C.t[i].toFixed(1);
    document.getElementById("index").textContent = String(i);
    document.getElementById("antibody").textContent = String(C.executed[i]);
    document.getElementById("alpha").textContent = String(C.alpha[i]);
    document.getElementById("verdict").textContent =
      C.executed[i] === C.alpha[i] ? "alpha" : "not alpha";
    for (const name of names) cells[name].textContent = fmt(C[name][i]);
    cells.doors_closed.textContent = String(doorsClosed[i]);
    const s = []; for (let k = 0; k < doors; k++) if (seen[i * doors + k] === 1) s.push(k);
    cells.markers_seen.textContent = s.length ? s.join(", ") : "none";
    cells.concentration_executed.textContent =
      C.concentrations ? fmt(C.concentrations[i * 16 + C.executed[i]]) : "-";
    const pos = robotCanvasPosition(i), rect = canvas.getBoundingClientRect();
    const pixel = Array.from(ctx.getImageData(Math.floor(pos[0]), Math.floor(pos[1]), 1, 1).data);
    document.getElementById("probe").textContent = JSON.stringify({
      index: i, robot: pos, pixel: pixel, antibody: document.getElementById("antibody").textContent,
      canvas: [rect.left, rect.top], playing: timer !== null });
  }
  function setIndex(i) { index = Math.max(0, Math.min(n - 1, Math.round(i))); render(); }
  function step(d) { setIndex(index + (d === undefined ? 1 : d)); }
  function pause() {
    if (timer !== null) { clearInterval(timer); timer = null; }
    document.getElementById("play").textContent = "play";
    render();
  }
  function play() {
    if (timer !== null) return;
    // Rows are one control interval apart: a tick of 100 ms advances speed / 10 s of the run.
    const interval = n > 1 ? (C.t[n - 1] - C.t[0]) / (n - 1) : 0.5;
    timer = setInterval(function () {
      const speed = Number(document.getElementById("speed").value);
      const rows = Math.max(1, Math.round(speed / 10 / interval));
      if (index >= n - 1) { pause(); return; }
      setIndex(index + rows);
    }, 100);
    document.getElementById("play").textContent = "pause";
  }
  document.getElementById("play").onclick = function () { timer === null ? play() : pause(); };
  document.getElementById("step").onclick = function () { step(1); };
  document.getElementById("back").onclick = function () { step(-1); };
  timeline.oninput = function () { setIndex(Number(timeline.value)); };
  window.replay = { n: n, setIndex: setIndex, step: step, play: play, pause: pause,
    robotCanvasPosition: robotCanvasPosition, get index() { return index; } };
  // "#index=K&step=S&play=1" opens the page at row K, steps S times, and plays.
  const q = new URLSearchParams(location.hash.slice(1));
  setIndex(Number(q.get("index") || 0));
  for (let k = 0; k < Number(q.get("step") || 0); k++) step(1);
  if (q.get("play") === "1") play();
  // The page's own script ran to its end (what the browser test checks).
  document.documentElement.dataset.replay = "ready";
})();
