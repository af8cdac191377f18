// The swarm on the canvas (second of the player's scripts): the three
// layers, the view's scale and centre, the background canvas (obstacle,
// trails, head links), the top one's overlays (hover ring, compass to the
// destination, scale bar) and draw(), which paints one frame of it all.

// Three layers: the base (background, obstacle, trails, links) and the
// top (heads, leaders, hover, compass, scale) are 2D canvases; the
// markers between them are rasterised into pixels by this script (Skia
// rasterises ten thousand anti-aliased triangles too slowly on the CPU).
const canvas = $("swarm");
const baseCtx = canvas.getContext("2d");
const marks = $("marks");
const marksCtx = marks.getContext("2d");
const surface = $("top");
const topCtx = surface.getContext("2d");
let ctx = baseCtx;
let image = null;
let pixels = null;

function fit() {
  worldAt(state.t);
  let x0 = Infinity, x1 = -Infinity, y0 = Infinity, y1 = -Infinity;
  for (let i = 0; i < N; i++) {
    x0 = Math.min(x0, wx[i]); x1 = Math.max(x1, wx[i]); y0 = Math.min(y0, wy[i]); y1 = Math.max(y1, wy[i]);
  }
  const w = Math.max(x1 - x0, 200), h = Math.max(y1 - y0, 200);
  state.view.s = 0.9 * Math.min(state.width / w, state.height / h);
  state.view.cx = (x0 + x1) / 2;
  state.view.cy = (y0 + y1) / 2;
  state.dirty = true;
}

const toScreenX = (x) => (x - state.view.cx) * state.view.s + state.width / 2;
const toScreenY = (y) => state.height / 2 - (y - state.view.cy) * state.view.s;

function niceLength(px) {
  const m = px / state.view.s;
  const p = Math.pow(10, Math.floor(Math.log10(m)));
  for (const k of [5, 2, 1]) if (k * p <= m) return k * p;
  return p;
}

function distanceText(m) {
  return m >= 1000 ? `${(m / 1000).toFixed(m >= 10000 ? 0 : 1)} km` : `${Math.round(m)} m`;
}

function drawObstacle() {
  const ob = meta.obstacle;
  if (!ob) return;
  const x = toScreenX(ob.center[0]), y = toScreenY(ob.center[1]);
  ctx.beginPath();
  ctx.arc(x, y, ob.radius * state.view.s, 0, 2 * Math.PI);
  ctx.fillStyle = "#d9cfc1";
  ctx.fill();
  ctx.strokeStyle = "#8a7a66";
  ctx.lineWidth = 1.5;
  ctx.stroke();
  ctx.beginPath();
  ctx.setLineDash([6, 5]);
  ctx.arc(x, y, ob.avoid_radius * state.view.s, 0, 2 * Math.PI);
  ctx.strokeStyle = "#a0865f";
  ctx.lineWidth = 1;
  ctx.stroke();
  ctx.setLineDash([]);
  ctx.fillStyle = "#6b5b47";
  ctx.font = "12px system-ui, sans-serif";
  ctx.textAlign = "center";
  ctx.fillText("obstacle", x, y);
  ctx.fillText(`avoidance radius ${distanceText(ob.avoid_radius)}`, x, y - ob.avoid_radius * state.view.s - 6);
  ctx.textAlign = "left";
}

function drawDestination(c) {
  const dx = meta.destination[0] - c[0], dy = meta.destination[1] - c[1];
  const d = Math.hypot(dx, dy);
  const ox = state.width - 60, oy = 44;
  ctx.beginPath();
  ctx.arc(ox, oy, 26, 0, 2 * Math.PI);
  ctx.fillStyle = "rgba(255,255,255,0.85)";
  ctx.fill();
  ctx.strokeStyle = "#999";
  ctx.lineWidth = 1;
  ctx.stroke();
  if (d > 0) {
    const ux = dx / d, uy = -dy / d;
    ctx.beginPath();
    ctx.moveTo(ox - ux * 18, oy - uy * 18);
    ctx.lineTo(ox + ux * 18, oy + uy * 18);
    ctx.moveTo(ox + ux * 18, oy + uy * 18);
    ctx.lineTo(ox + ux * 10 - uy * 6, oy + uy * 10 + ux * 6);
    ctx.moveTo(ox + ux * 18, oy + uy * 18);
    ctx.lineTo(ox + ux * 10 + uy * 6, oy + uy * 10 - ux * 6);
    ctx.strokeStyle = "#333";
    ctx.lineWidth = 2;
    ctx.stroke();
  }
  ctx.fillStyle = "#333";
  ctx.font = "11px system-ui, sans-serif";
  ctx.textAlign = "center";
  ctx.fillText(`destination ${distanceText(d)}`, ox, oy + 40);
  ctx.textAlign = "left";
  const px = toScreenX(meta.destination[0]), py = toScreenY(meta.destination[1]);
  if (px > 0 && px < state.width && py > 0 && py < state.height) {
    ctx.fillStyle = "#333";
    ctx.fillRect(px - 4, py - 4, 8, 8);
  }
}

function drawScale() {
  const m = niceLength(120);
  const px = m * state.view.s;
  const x = 12, y = state.height - 14;
  ctx.strokeStyle = "#333";
  ctx.lineWidth = 2;
  ctx.beginPath();
  ctx.moveTo(x, y - 4); ctx.lineTo(x, y); ctx.lineTo(x + px, y); ctx.lineTo(x + px, y - 4);
  ctx.stroke();
  ctx.fillStyle = "#333";
  ctx.font = "11px system-ui, sans-serif";
  ctx.fillText(distanceText(m), x + 4, y - 6);
}

function drawLinks(t) {
  const k = floorIndex(data.links, t, "time");
  if (k < 0) return;
  const frame = data.links[k];
  // Short links (a hundred thousand at 10,000 UAVs) go into the pixel
  // layer under the markers (drawMarkers); head links stay on the canvas.
  const layers = [[ui.long.checked, frame.long, "rgba(224,123,0,0.75)", 1.3]];
  for (const [on, pairs, colour, width] of layers) {
    if (!on || pairs.length === 0) continue;
    ctx.strokeStyle = colour;
    ctx.lineWidth = width;
    ctx.beginPath();
    let inPath = 0;
    for (let q = 0; q < pairs.length; q += 2) {
      const a = pairs[q], b = pairs[q + 1];
      if (down[a] || down[b]) continue;
      ctx.moveTo(sx[a], sy[a]);
      ctx.lineTo(sx[b], sy[b]);
      if (++inPath === 500) { ctx.stroke(); ctx.beginPath(); inPath = 0; }
    }
    if (inPath) ctx.stroke();
  }
}

function drawTrails(f) {
  const seconds = 60;
  const step = F > 1 ? (T1 - T0) / (F - 1) : 1;
  const back = Math.max(2, Math.round(seconds / step));
  const first = Math.max(0, f - back);
  ctx.beginPath();
  for (let i = 0; i < N; i++) {
    ctx.moveTo(toScreenX(data.x[first * N + i]), toScreenY(data.y[first * N + i]));
    for (let g = first + 1; g <= f; g++) ctx.lineTo(toScreenX(data.x[g * N + i]), toScreenY(data.y[g * N + i]));
    ctx.lineTo(sx[i], sy[i]);
  }
  ctx.strokeStyle = "rgba(40,40,40,0.18)";
  ctx.lineWidth = 1;
  ctx.stroke();
}

function hoverTarget() {
  if (state.selected >= 0) return state.selected;
  if (!state.mouse) return -1;
  let best = -1, bestD = 144;
  for (let i = 0; i < N; i++) {
    const dx = sx[i] - state.mouse[0], dy = sy[i] - state.mouse[1];
    const d = dx * dx + dy * dy;
    if (d < bestD) { bestD = d; best = i; }
  }
  return best;
}

function describe(i, f) {
  const k = f * N + i;
  const role = data.role[k];
  const id = (v) => (v >= 0 ? String(v) : "none");
  const speed = Math.hypot(data.vx[k], data.vy[k]);
  const lines = [`UAV ${i}${down[i] ? " (lost to a fault)" : ""}`, `role        ${ROLE_NAME[role]}`];
  if (role !== ROLE.FLAT) {
    lines.push(`cluster     ${data.head[k] >= 0 ? "of head " + data.head[k] : "none"}`);
    lines.push(`head        ${id(data.head[k])}`);
    lines.push(`leader      ${id(data.leader[k])}`);
    lines.push(`level       ${data.level[k] === 255 ? "unassigned" : data.level[k]}`);
  }
  lines.push(`speed       ${speed.toFixed(1)} m/s`);
  if (meta.has_roles) lines.push(`neighbours  ${data.neighbours[k]} (short radio)`);
  lines.push(`position    ${wx[i].toFixed(0)}, ${wy[i].toFixed(0)} m`);
  lines.push(`at          ${times[f].toFixed(1)} s (last snapshot)`);
  return lines.join("\n");
}

function draw() {
  const start = performance.now();
  const marks = [];
  const mark = (name) => marks.push([name, performance.now()]);
  const t = state.t;
  const f = worldAt(t);
  if (ui.follow.checked) [state.view.cx, state.view.cy] = centroid();
  const dpr = window.devicePixelRatio || 1;
  ctx = baseCtx;
  ctx.setTransform(dpr, 0, 0, dpr, 0, 0);
  ctx.fillStyle = "#f7f8fa";
  ctx.fillRect(0, 0, state.width, state.height);
  for (let i = 0; i < N; i++) { sx[i] = toScreenX(wx[i]); sy[i] = toScreenY(wy[i]); }
  mark("world");
  drawObstacle();
  if (ui.trails.checked) drawTrails(f);
  drawLinks(t);
  mark("links");
  const counts = {};
  drawMarkers(f, counts);
  mark("markers");
  const target = hoverTarget();
  state.hover = target;
  if (target >= 0) {
    ctx.beginPath();
    ctx.arc(sx[target], sy[target], 11, 0, 2 * Math.PI);
    ctx.strokeStyle = "#000";
    ctx.lineWidth = 2;
    ctx.stroke();
    ui.info.hidden = false;
    ui.info.textContent = describe(target, f);
    const left = Math.min(sx[target] + 16, state.width - ui.info.offsetWidth - 4);
    const top = Math.min(sy[target] + 16, state.height - ui.info.offsetHeight - 4);
    ui.info.style.left = `${Math.max(4, left)}px`;
    ui.info.style.top = `${Math.max(4, top)}px`;
  } else {
    ui.info.hidden = true;
  }
  drawDestination(centroid());
  drawScale();
  const clustered = data.clustered;
  ui.legend.textContent = clustered
    ? `${counts.heads} heads (outlined), ${counts.leaders} leaders (ringed), ${counts.unclustered} unclustered (grey)` +
      (counts.lost ? `, ${counts.lost} lost (crosses)` : "") + "; colour: cluster"
    : `${N} UAVs` + (counts.lost ? `, ${counts.lost} lost (crosses)` : "");
  ui.clock.textContent = `${t.toFixed(1)} s / ${T1.toFixed(0)} s`;
  if (document.activeElement !== ui.slider) ui.slider.value = String(t);
  mark("overlay");
  drawPlots(t);
  mark("plots");
  let prev = start;
  for (const [name, at] of marks) { stats.phases[name] = (stats.phases[name] || 0) + at - prev; prev = at; }
  stats.drawn++;
  stats.drawMs.push(performance.now() - start);
  if (stats.drawMs.length > 1000) stats.drawMs.shift();
  state.dirty = false;
}
