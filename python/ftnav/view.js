// The ftnav run viewer: canvas 2D, no libraries. The data (view.py build_data) is JSON with
// base64 little-endian arrays: x (F x N x dim) Float32 [m], t (F) Float64 [s], and so on;
// the world (view.py world_data): the workspace, obstacles, waypoints and routes.
// Runs whose events add or remove agents: column i of x is agent IDS[i], NaN at the frames
// where it does not exist (not drawn); agents are named by id; goals may change over time.
// window.ftnav exposes the state for tests: setFrame(f), frame(), toScreen(p), pixel(p).
"use strict";
(function () {
  const D = JSON.parse(document.getElementById("ftnav-data").textContent);

  // --- data ----------------------------------------------------------------------------
  function bytes(b64) {
    const s = atob(b64), a = new Uint8Array(s.length);
    for (let i = 0; i < s.length; ++i) a[i] = s.charCodeAt(i);
    return a.buffer;
  }
  const f32 = (k) => new Float32Array(bytes(D[k]));
  const i32 = (k) => new Int32Array(bytes(D[k]));
  const T = new Float64Array(bytes(D.t)), X = f32("x"), GOAL = f32("goal");
  const STAT = f32("static"), STAT_R = f32("static_r"), ARRIVAL = new Float64Array(bytes(D.arrival));
  // each agent's own radius [m] (older pages without it: all r)
  const AGENT_R = D.agent_r ? f32("agent_r") : new Float32Array(D.N).fill(D.r);
  const PAIR_I = i32("pair_i"), PAIR_J = i32("pair_j"), PAIR_D = f32("pair_d");
  const ARRIVED = i32("arrived"), TRAIL = i32("trail_agents");
  const N = D.N, M = D.M, F = D.F, DIM = D.dim;
  // obstacle k: kind name D.obstacle_kinds[OBS_KIND[k]], numbers OBS_V[OBS_START[k] ..]
  const OBS_KIND = i32("obstacle_kind"), OBS_START = i32("obstacle_start"), OBS_V = f32("obstacle_values");
  const K = OBS_KIND.length, OBS_NAME = Array.from(OBS_KIND, (c) => D.obstacle_kinds[c]);
  const START = f32("start"), ROUTE = f32("route"), ROUTE_START = i32("route_start");
  const WAYPOINT = f32("waypoint"), WAYPOINT_START = i32("waypoint_start");
  const LO = D.bounds.slice(0, DIM), HI = D.bounds.slice(DIM);  // the corners to show [m]
  const P = new Float32Array(2 * N);  // current projected positions (N x 2) [m], NaN: not there
  // the id of each column; the agents there at each frame; each agent's goals and their times
  const IDS = D.ids ? i32("ids") : Int32Array.from({ length: N }, (_, i) => i);
  const PRESENT = D.present ? i32("present") : new Int32Array(F).fill(N);
  const GOALS = D.goals ? f32("goals") : GOAL, GOAL_T = D.goal_times ? new Float64Array(bytes(D.goal_times)) : new Float64Array(N);
  const GOAL_START = D.goal_start ? i32("goal_start") : Int32Array.from({ length: N + 1 }, (_, i) => i);
  // goals drawn with each frame (those of the agents there, as at that time) rather than once
  const CHANGING = !!D.agents_change || GOAL_START[N] > N;

  // --- elements --------------------------------------------------------------------------
  const $ = (id) => document.getElementById(id);
  const canvas = $("view"), ctx = canvas.getContext("2d");
  const slider = $("slider"), play = $("play"), speedSel = $("speed"), trailSel = $("trails");
  const planeSel = $("plane"), status = $("status");
  slider.max = String(Math.max(F - 1, 0));
  if (DIM === 3) $("plane-label").hidden = false;
  if (CHANGING) $("ids-label").hidden = false;

  // speed: simulated seconds per wall second; default plays the whole run in about 10 s
  const duration = F > 1 ? T[F - 1] - T[0] : 1;
  const speeds = [0.001, 0.01, 0.05, 0.1, 0.25, 0.5, 1, 2, 5, 10, 20, 50];
  let best = 0;
  speeds.forEach((s, k) => {
    const o = document.createElement("option");
    o.value = String(s); o.textContent = s + "x";
    speedSel.appendChild(o);
    if (Math.abs(Math.log(s * 10 / duration)) < Math.abs(Math.log(speeds[best] * 10 / duration))) best = k;
  });
  speedSel.selectedIndex = best;

  // --- view transform: world [m] -> canvas pixels -----------------------------------------
  let plane = [0, 1], frame = 0, playing = false, zoom = 1, panX = 0, panY = 0, draws = 0;
  let scale = 1, cx = 0, cy = 0;
  function layout() {
    const r = canvas.parentElement.getBoundingClientRect(), dpr = window.devicePixelRatio || 1;
    canvas.width = Math.max(1, Math.round(r.width * dpr));
    canvas.height = Math.max(1, Math.round(r.height * dpr));
    staticCache = null;
    transform();
  }
  function transform() {  // LO..HI fills the canvas (the disk: +-R) at zoom 1
    const w = canvas.width, h = canvas.height, [u, v] = plane;
    scale = zoom * Math.min(w / (1.05 * (HI[u] - LO[u])), h / (1.05 * (HI[v] - LO[v])));
    cx = w / 2 + panX - scale * (LO[u] + HI[u]) / 2; cy = h / 2 + panY + scale * (LO[v] + HI[v]) / 2;
  }
  const sx = (x) => cx + x * scale, sy = (y) => cy - y * scale;

  // --- positions at fractional frame f: linear between recorded frames --------------------
  function positions(f) {
    const k = Math.min(Math.floor(f), F - 1), a = f - k, k1 = Math.min(k + 1, F - 1);
    const o0 = k * N * DIM, o1 = k1 * N * DIM, [u, v] = plane;
    for (let i = 0; i < N; ++i) {
      const b0 = o0 + i * DIM, b1 = o1 + i * DIM;
      P[2 * i] = X[b0 + u] + a * (X[b1 + u] - X[b0 + u]);
      P[2 * i + 1] = X[b0 + v] + a * (X[b1 + v] - X[b0 + v]);
      if (Number.isNaN(P[2 * i])) {  // there at one of the two frames only: as at the nearer
        const b = a < 0.5 ? b0 : b1;
        P[2 * i] = X[b + u]; P[2 * i + 1] = X[b + v];
      }
    }
  }
  function goalOf(i, t) {  // the offset in GOALS of agent i's goal at time t
    let q = GOAL_START[i];
    while (q + 1 < GOAL_START[i + 1] && GOAL_T[q + 1] <= t + 1e-9) ++q;
    return q * DIM;
  }
  const timeAt = (f) => {
    const k = Math.min(Math.floor(f), F - 1), k1 = Math.min(k + 1, F - 1);
    return T[k] + (f - k) * (T[k1] - T[k]);
  };

  // --- drawing ---------------------------------------------------------------------------
  function drawWorkspace() {  // the disk as a faint circle, a box as its outline, none: nothing
    if (D.workspace === "none") return;
    ctx.beginPath();
    if (D.workspace === "box") {
      const [u, v] = plane, x0 = sx(D.box[u]), x1 = sx(D.box[DIM + u]);
      const y0 = sy(D.box[v]), y1 = sy(D.box[DIM + v]);
      ctx.strokeStyle = "#555"; ctx.lineWidth = 1.5;
      ctx.rect(x0, y1, x1 - x0, y0 - y1);
    } else {
      ctx.strokeStyle = "#ddd"; ctx.lineWidth = 1;
      ctx.arc(sx(0), sy(0), D.R * scale, 0, 2 * Math.PI);
    }
    ctx.stroke();
  }
  function traceObstacle(g, k) {  // obstacle k's outline in the plane, clockwise on the screen
    const [u, v] = plane, o = OBS_START[k], n = OBS_START[k + 1] - o, kind = OBS_NAME[k];
    if (kind === "polygon" || kind === "segment") {
      let area = 0;  // polygons counter-clockwise in the world, so that one fill unites them all
      for (let q = 0; q < n; q += 2) {
        const r = (q + 2) % n;
        area += OBS_V[o + q] * OBS_V[o + r + 1] - OBS_V[o + r] * OBS_V[o + q + 1];
      }
      const at = (q) => o + (area < 0 ? n - 2 - q : q);
      g.moveTo(sx(OBS_V[at(0)]), sy(OBS_V[at(0) + 1]));
      for (let q = 2; q < n; q += 2) g.lineTo(sx(OBS_V[at(q)]), sy(OBS_V[at(q) + 1]));
      if (kind === "polygon") g.closePath();
    } else if (kind === "box") {  // min then max; in 3D its projection
      const x0 = sx(OBS_V[o + u]), x1 = sx(OBS_V[o + DIM + u]);
      const y0 = sy(OBS_V[o + v]), y1 = sy(OBS_V[o + DIM + v]);
      g.rect(x0, y1, x1 - x0, y0 - y1);
    } else {  // circle, sphere: centre then radius
      const x = sx(OBS_V[o + u]), y = sy(OBS_V[o + v]), rr = Math.max(OBS_V[o + DIM] * scale, 0.8);
      g.moveTo(x + rr, y); g.arc(x, y, rr, 0, 2 * Math.PI);
    }
  }
  function obstacleCentre(k) {  // where its label goes [px]
    const [u, v] = plane, o = OBS_START[k], n = OBS_START[k + 1] - o, kind = OBS_NAME[k];
    if (kind === "box")
      return [sx((OBS_V[o + u] + OBS_V[o + DIM + u]) / 2), sy((OBS_V[o + v] + OBS_V[o + DIM + v]) / 2)];
    if (kind === "circle" || kind === "sphere") return [sx(OBS_V[o + u]), sy(OBS_V[o + v])];
    let x = 0, y = 0;  // polygon, segment: the mean of the vertices
    for (let q = 0; q < n; q += 2) { x += OBS_V[o + q]; y += OBS_V[o + q + 1]; }
    return [sx(2 * x / n), sy(2 * y / n)];
  }
  function drawObstacles(g) {
    // filled grey: polygons, boxes, circles; in 3D the projections of boxes and spheres, faint
    g.beginPath();
    for (let k = 0; k < K; ++k) if (OBS_NAME[k] !== "segment") traceObstacle(g, k);
    g.fillStyle = DIM === 3 ? "rgba(150,150,150,0.35)" : "#b8b8b8"; g.fill();
    g.strokeStyle = "#666"; g.lineWidth = 1; g.stroke();
    g.beginPath();  // segments: thick lines
    for (let k = 0; k < K; ++k) if (OBS_NAME[k] === "segment") traceObstacle(g, k);
    g.strokeStyle = "#555"; g.lineWidth = Math.max(3, 0.3 * scale); g.lineCap = "round"; g.stroke();
    g.lineCap = "butt";
    g.fillStyle = "#222"; g.font = "11px sans-serif"; g.textAlign = "center"; g.textBaseline = "middle";
    for (const [k, text] of Object.entries(D.obstacle_labels)) g.fillText(text, ...obstacleCentre(Number(k)));
  }
  function drawRoutes(g) {
    // routes: dashed from the start through the route's points to the goal
    const [u, v] = plane;
    g.beginPath();
    for (let i = 0; i < N; ++i) {
      const a = ROUTE_START[i], b = ROUTE_START[i + 1];
      if (a === b) continue;
      g.moveTo(sx(START[i * DIM + u]), sy(START[i * DIM + v]));
      for (let q = a; q < b; ++q) g.lineTo(sx(ROUTE[q * DIM + u]), sy(ROUTE[q * DIM + v]));
      g.lineTo(sx(GOAL[i * DIM + u]), sy(GOAL[i * DIM + v]));
    }
    g.setLineDash([5, 4]); g.strokeStyle = "rgba(80,80,160,0.6)"; g.lineWidth = 1; g.stroke();
    g.setLineDash([]);
    g.beginPath();  // waypoints: small diamonds
    for (let q = 0; q < WAYPOINT_START[N]; ++q) {
      const x = sx(WAYPOINT[q * DIM + u]), y = sy(WAYPOINT[q * DIM + v]);
      g.moveTo(x, y - 4); g.lineTo(x + 4, y); g.lineTo(x, y + 4); g.lineTo(x - 4, y); g.closePath();
    }
    g.strokeStyle = "#c05a00"; g.lineWidth = 1.5; g.stroke();
  }

  let staticCache = null;  // the world, static agents and goals, redrawn when the view changes
  function drawStatic() {
    const c = document.createElement("canvas");
    c.width = canvas.width; c.height = canvas.height;
    const g = c.getContext("2d"), [u, v] = plane;
    drawObstacles(g);
    drawRoutes(g);
    g.fillStyle = DIM === 3 ? "rgba(150,150,150,0.15)" : "#999";  // a 3D fence covers the disk
    g.beginPath();
    for (let s = 0; s < M; ++s) {
      const x = sx(STAT[s * DIM + u]), y = sy(STAT[s * DIM + v]), rr = Math.max(STAT_R[s] * scale, 0.8);
      g.moveTo(x + rr, y); g.arc(x, y, rr, 0, 2 * Math.PI);
    }
    g.fill();
    if (!CHANGING) drawGoals(g, -1, 0);
    return c;
  }
  function drawGoals(g, k, t) {  // k < 0: every agent's goal; else those there at frame k, at t
    const [u, v] = plane;
    g.strokeStyle = "#888"; g.lineWidth = 1;
    const q = Math.max(2, Math.min(5, D.r * scale));
    g.beginPath();
    for (let i = 0; i < N; ++i) {
      if (k >= 0 && Number.isNaN(P[2 * i])) continue;
      const o = k < 0 ? i * DIM : goalOf(i, t), G = k < 0 ? GOAL : GOALS;
      const x = sx(G[o + u]), y = sy(G[o + v]);
      g.moveTo(x - q, y - q); g.lineTo(x + q, y + q); g.moveTo(x - q, y + q); g.lineTo(x + q, y - q);
    }
    g.stroke();
  }
  function drawIds() {  // each agent there labelled by its id
    if (!CHANGING || !$("ids").checked || N > 500) return;
    ctx.fillStyle = "#123"; ctx.font = "11px sans-serif"; ctx.textAlign = "left"; ctx.textBaseline = "bottom";
    for (let i = 0; i < N; ++i) {
      if (Number.isNaN(P[2 * i])) continue;
      const rr = Math.max(AGENT_R[i] * scale, 3);
      ctx.fillText(String(IDS[i]), sx(P[2 * i]) + 0.7 * rr + 2, sy(P[2 * i + 1]) - 0.7 * rr - 1);
    }
  }
  function drawTrails(f) {
    const len = Number(trailSel.value);
    if (len === 0 || F < 2) return;
    const k = Math.min(Math.floor(f), F - 1), k0 = len < 0 ? 0 : Math.max(0, k - len);
    const [u, v] = plane;
    ctx.strokeStyle = "rgba(90,120,200,0.45)"; ctx.lineWidth = 1;
    ctx.beginPath();
    for (let n = 0; n < TRAIL.length; ++n) {
      const i = TRAIL[n];
      let gap = true;  // a new line where the agent (re)appears: nothing drawn where it is not
      for (let j = k0; j <= k; ++j) {
        const x = X[(j * N + i) * DIM + u], y = X[(j * N + i) * DIM + v];
        if (Number.isNaN(x)) { gap = true; continue; }
        if (gap) ctx.moveTo(sx(x), sy(y)); else ctx.lineTo(sx(x), sy(y));
        gap = false;
      }
      if (!gap && !Number.isNaN(P[2 * i])) ctx.lineTo(sx(P[2 * i]), sy(P[2 * i + 1]));
    }
    ctx.stroke();
  }
  function drawAgents(t, moving) {
    ctx.fillStyle = moving ? "#1f77b4" : "#2ca02c";
    ctx.beginPath();
    let small = true;
    for (let i = 0; i < N; ++i) {
      if ((ARRIVAL[i] <= t) === moving || Number.isNaN(P[2 * i])) continue;
      const x = sx(P[2 * i]), y = sy(P[2 * i + 1]), rr = AGENT_R[i] * scale;
      small = rr < 1.5;
      if (small) ctx.rect(x - 1.5, y - 1.5, 3, 3);
      else { ctx.moveTo(x + rr, y); ctx.arc(x, y, rr, 0, 2 * Math.PI); }
    }
    ctx.fill();
    if (!small && N <= 2000) { ctx.strokeStyle = "#123"; ctx.lineWidth = 0.7; ctx.stroke(); }
  }
  function drawPair(k) {
    const i = PAIR_I[k], j = PAIR_J[k];
    if (i < 0) return;
    const [u, v] = plane, rr = Math.max(AGENT_R[i] * scale, 3) + 2;
    const ax = sx(P[2 * i]), ay = sy(P[2 * i + 1]);
    const bx = j < N ? sx(P[2 * j]) : sx(STAT[(j - N) * DIM + u]);
    const by = j < N ? sy(P[2 * j + 1]) : sy(STAT[(j - N) * DIM + v]);
    ctx.strokeStyle = "#d62728"; ctx.lineWidth = 2;
    ctx.beginPath();
    ctx.moveTo(ax + rr, ay); ctx.arc(ax, ay, rr, 0, 2 * Math.PI);
    ctx.moveTo(bx + rr, by); ctx.arc(bx, by, rr, 0, 2 * Math.PI);
    const len = Math.hypot(bx - ax, by - ay);
    if (len > 2 * rr) {  // the link from ring to ring, leaving the agents themselves clear
      const ux = (bx - ax) / len, uy = (by - ay) / len;
      ctx.moveTo(ax + rr * ux, ay + rr * uy); ctx.lineTo(bx - rr * ux, by - rr * uy);
    }
    ctx.stroke();
  }
  function draw() {
    const f = frame, k = Math.min(Math.round(f), F - 1), t = timeAt(f);
    positions(f);
    ctx.setTransform(1, 0, 0, 1, 0, 0);
    ctx.fillStyle = "#fff"; ctx.fillRect(0, 0, canvas.width, canvas.height);
    drawWorkspace();
    if (!staticCache) staticCache = drawStatic();
    ctx.drawImage(staticCache, 0, 0);
    drawTrails(f);
    if (CHANGING) drawGoals(ctx, k, t);
    drawAgents(t, true);
    drawAgents(t, false);
    drawIds();
    drawPair(k);
    const d = PAIR_D[k], bad = d < D.d_c;
    const pair = PAIR_I[k] < 0 ? "" : " (agents " + IDS[PAIR_I[k]] + ", " +
        (PAIR_J[k] < N ? IDS[PAIR_J[k]] : "static " + (PAIR_J[k] - N)) + ")";
    status.innerHTML = "t = " + t.toFixed(4) + " s   frame " + k + "/" + (F - 1) +
        "   arrived " + ARRIVED[k] + "/" + PRESENT[k] + "   min distance " +
        "<span class='" + (bad ? "bad" : "") + "'>" + (isFinite(d) ? d.toPrecision(4) : "-") + " m</span>" +
        pair + "   d_c " + D.d_c + " m   " + D.name + " / " + D.controller +
        (D.stop_reason ? "   (" + D.stop_reason + ")" : "");
    slider.value = String(f);
    ++draws;
  }

  // --- controls --------------------------------------------------------------------------
  function setFrame(f) { frame = Math.max(0, Math.min(F - 1, Number(f) || 0)); draw(); }
  slider.addEventListener("input", () => setFrame(Number(slider.value)));
  trailSel.addEventListener("change", draw);
  $("ids").addEventListener("change", draw);
  planeSel.addEventListener("change", () => {
    plane = planeSel.value.split(",").map(Number); transform(); staticCache = null; draw();
  });
  let last = 0;
  function tick(now) {
    if (!playing) return;
    const dt = Math.min(0.1, (now - last) / 1000); last = now;
    let t = timeAt(frame) + dt * Number(speedSel.value);
    if (t >= T[F - 1]) { t = T[F - 1]; setPlaying(false); }
    let lo = 0, hi = F - 1;  // the frame interval holding t
    while (hi - lo > 1) { const mid = (lo + hi) >> 1; if (T[mid] <= t) lo = mid; else hi = mid; }
    setFrame(T[hi] > T[lo] ? lo + Math.min(1, (t - T[lo]) / (T[hi] - T[lo])) : hi);
    if (playing) requestAnimationFrame(tick);
  }
  function setPlaying(p) {
    playing = p && F > 1;
    play.textContent = playing ? "Pause" : "Play";
    if (playing) {
      if (frame >= F - 1) frame = 0;
      last = performance.now();
      requestAnimationFrame(tick);
    }
  }
  play.addEventListener("click", () => setPlaying(!playing));
  window.addEventListener("keydown", (e) => {
    if (e.key === " ") { setPlaying(!playing); e.preventDefault(); }
    else if (e.key === "ArrowRight") setFrame(Math.floor(frame) + 1);
    else if (e.key === "ArrowLeft") setFrame(Math.ceil(frame) - 1);
  });
  canvas.addEventListener("wheel", (e) => {
    e.preventDefault();
    const z = Math.exp(-e.deltaY * 0.0015), dpr = window.devicePixelRatio || 1;
    const mx = e.offsetX * dpr - canvas.width / 2, my = e.offsetY * dpr - canvas.height / 2;
    panX = mx - (mx - panX) * z; panY = my - (my - panY) * z; zoom *= z;
    transform(); staticCache = null; draw();
  }, { passive: false });
  let drag = null;
  canvas.addEventListener("mousedown", (e) => { drag = [e.clientX, e.clientY]; });
  window.addEventListener("mouseup", () => { drag = null; });
  window.addEventListener("mousemove", (e) => {
    if (!drag) return;
    const dpr = window.devicePixelRatio || 1;
    panX += (e.clientX - drag[0]) * dpr; panY += (e.clientY - drag[1]) * dpr;
    drag = [e.clientX, e.clientY];
    transform(); staticCache = null; draw();
  });
  $("fit").addEventListener("click", () => { zoom = 1; panX = panY = 0; transform(); staticCache = null; draw(); });
  window.addEventListener("resize", () => { layout(); draw(); });

  // #frame=N | #frame=last | #t=SECONDS, and #play
  function fromHash() {
    const h = new URLSearchParams(location.hash.slice(1));
    if (h.get("frame") === "last") frame = F - 1;
    else if (h.has("frame")) frame = Math.max(0, Math.min(F - 1, Number(h.get("frame")) || 0));
    else if (h.has("t")) { const t = Number(h.get("t")); frame = 0; while (frame < F - 1 && T[frame + 1] <= t) ++frame; }
    if (h.has("trails")) trailSel.value = h.get("trails");
    draw();
    if (h.has("play")) setPlaying(true);
  }
  window.addEventListener("hashchange", fromHash);
  layout();
  fromHash();

  window.ftnav = {
    setFrame, frame: () => frame, frames: F, draws: () => draws,
    toScreen: (p) => [sx(p[plane[0]]), sy(p[plane[1]])],
    pixel: (p) => Array.from(ctx.getImageData(Math.round(sx(p[plane[0]])), Math.round(sy(p[plane[1]])), 1, 1).data),
  };
})();
