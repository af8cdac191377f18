"use strict";
// binc view: plays back one run (positions, roles, links and time series
// that `binc view` packed into this page). No library, no network access.
(() => {
  const $ = (id) => document.getElementById(id);
  const meta = JSON.parse($("meta").textContent);
  const N = meta.n;
  const times = meta.times;
  const F = times.length;
  const T0 = times[0];
  const T1 = times[F - 1];
  const ROLE = { FLAT: 0, UNCLUSTERED: 1, MEMBER: 2, HEAD: 3 };
  const ROLE_NAME = ["(no clusters)", "unclustered", "member", "head"];
  // Cluster colours: distinguishable, none of them the unclustered grey.
  const PALETTE = ["#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2",
    "#17becf", "#bcbd22", "#3b4cc0", "#b40426", "#006d2c"];
  const GREY = "#9a9a9a";
  const FLAT_COLOUR = "#2f6db5";
  const P = PALETTE.length;
  const colourSlot = { unclustered: P, flat: P + 1 };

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
  const ui = {
    play: $("play"), slider: $("slider"), clock: $("clock"), speed: $("speed"), short: $("show-short"),
    long: $("show-long"), trails: $("show-trails"), follow: $("follow"), fit: $("fit"), info: $("info"),
    legend: $("legend"), message: $("message"), plots: $("plots"),
  };

  const state = {
    t: T0, playing: false, speed: 8, view: { cx: 0, cy: 0, s: 0.05 }, hover: -1, selected: -1,
    mouse: null, dirty: true, lastWall: null, width: 1, height: 1,
  };
  const stats = { drawn: 0, drawMs: [], errors: [], phases: {} };
  let data = null;

  async function inflate(text) {
    const bin = atob(text.trim());
    const bytes = new Uint8Array(bin.length);
    for (let i = 0; i < bin.length; i++) bytes[i] = bin.charCodeAt(i);
    const stream = new Blob([bytes]).stream().pipeThrough(new DecompressionStream("gzip"));
    return new Uint8Array(await new Response(stream).arrayBuffer());
  }

  // The inverse of the stream `binc view` writes (crates/view/src/stream.rs).
  function decode(buf) {
    const len = N * F;
    const types = { 4: Uint32Array, 2: Uint16Array, 1: Uint8Array };
    const col = {};
    let at = 0;
    for (const [name, size] of meta.sections) {
      const bytes = len * size;
      if (at + bytes > buf.byteLength) throw new Error("the playback data is shorter than its frames");
      const a = new types[size](buf.buffer.slice(buf.byteOffset + at, buf.byteOffset + at + bytes));
      at += Math.ceil(bytes / 4) * 4;
      if (name[0] !== "v") for (let k = N; k < len; k++) a[k] = a[k] + a[k - N];
      col[name] = a;
    }
    const d = {
      x: new Float32Array(len), y: new Float32Array(len), vx: new Float32Array(len), vy: new Float32Array(len),
      role: col.role, level: col.level, neighbours: col.neighbours,
      head: new Int32Array(len), leader: new Int32Array(len), links: [],
    };
    const xi = new Int32Array(col.x.buffer), yi = new Int32Array(col.y.buffer);
    const vxi = new Int16Array(col.vx.buffer), vyi = new Int16Array(col.vy.buffer);
    for (let k = 0; k < len; k++) {
      d.x[k] = xi[k] * meta.position_step_m;
      d.y[k] = yi[k] * meta.position_step_m;
      d.vx[k] = vxi[k] * meta.velocity_step_mps;
      d.vy[k] = vyi[k] * meta.velocity_step_mps;
      d.head[k] = col.head[k] - 1;
      d.leader[k] = col.leader[k] - 1;
    }
    const words = Math.floor((buf.byteLength - at) / 4);
    const w = new Uint32Array(buf.buffer.slice(buf.byteOffset + at, buf.byteOffset + at + 4 * words));
    let p = 0;
    for (const [time, nShort, nLong] of meta.links) {
      const frame = { time };
      for (const [key, count] of [["short", nShort], ["long", nLong]]) {
        if (p + 2 * count > w.length) throw new Error("the playback data is shorter than its links");
        const pairs = new Uint32Array(2 * count);
        let a = 0;
        for (let q = 0; q < count; q++) {
          a += w[p++];
          pairs[2 * q] = a;
          pairs[2 * q + 1] = a + w[p++];
        }
        frame[key] = pairs;
      }
      d.links.push(frame);
    }
    return d;
  }

  // The last index i with list[i] <= t (0 if none), by bisection.
  function floorIndex(list, t, key) {
    let lo = 0, hi = list.length - 1;
    if (hi < 0 || (key ? list[0][key] : list[0]) > t) return -1;
    while (lo < hi) {
      const mid = (lo + hi + 1) >> 1;
      if ((key ? list[mid][key] : list[mid]) <= t) lo = mid; else hi = mid - 1;
    }
    return lo;
  }

  // Scratch arrays, one entry per node, filled by each draw.
  const sx = new Float32Array(N), sy = new Float32Array(N), wx = new Float64Array(N), wy = new Float64Array(N);
  const ang = new Float32Array(N), slot = new Uint8Array(N);
  const down = new Uint8Array(N);

  function frameAt(t) {
    const f = Math.max(0, floorIndex(times, t));
    const g = Math.min(f + 1, F - 1);
    const a = g > f ? Math.min(1, Math.max(0, (t - times[f]) / (times[g] - times[f]))) : 0;
    return { f, g, a };
  }

  function worldAt(t) {
    const { f, g, a } = frameAt(t);
    const o = f * N, q = g * N;
    for (let i = 0; i < N; i++) {
      wx[i] = data.x[o + i] + (data.x[q + i] - data.x[o + i]) * a;
      wy[i] = data.y[o + i] + (data.y[q + i] - data.y[o + i]) * a;
      const vx = data.vx[o + i] + (data.vx[q + i] - data.vx[o + i]) * a;
      const vy = data.vy[o + i] + (data.vy[q + i] - data.vy[o + i]) * a;
      ang[i] = vx * vx + vy * vy > 1e-4 ? Math.atan2(vy, vx) : 0;
    }
    down.fill(0);
    for (const [time, node, up] of meta.faults) {
      if (time > t) break;
      if (node < N) down[node] = up ? 0 : 1;
    }
    return f;
  }

  function centroid() {
    let x = 0, y = 0, k = 0;
    for (let i = 0; i < N; i++) if (!down[i]) { x += wx[i]; y += wy[i]; k++; }
    return k ? [x / k, y / k] : [0, 0];
  }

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

  function triangle(i, r) {
    const c = Math.cos(ang[i]), s = -Math.sin(ang[i]);
    const x = sx[i], y = sy[i];
    ctx.moveTo(x + c * r * 1.6, y + s * r * 1.6);
    ctx.lineTo(x - c * r + s * r * 0.9, y - s * r - c * r * 0.9);
    ctx.lineTo(x - c * r - s * r * 0.9, y - s * r + c * r * 0.9);
    ctx.closePath();
  }

  function colourOf(k, i) {
    const role = data.role[k + i];
    if (role === ROLE.FLAT) return colourSlot.flat;
    if (role === ROLE.UNCLUSTERED || data.head[k + i] < 0) return colourSlot.unclustered;
    return (Math.imul(data.head[k + i] + 1, 2654435761) >>> 0) % P;
  }

  function slotColour(c) {
    return c < P ? PALETTE[c] : c === colourSlot.unclustered ? GREY : FLAT_COLOUR;
  }

  // "#rrggbb" as a little-endian RGBA pixel.
  function pixel(hex) {
    const v = parseInt(hex.slice(1), 16);
    return (0xff000000 | ((v & 0xff) << 16) | (v & 0xff00) | ((v >> 16) & 0xff)) >>> 0;
  }
  const SLOT_PIXELS = new Uint32Array(P + 2);

  // Fills node i's triangle (as `triangle` draws it) into `pixels`: the
  // pixels whose centres are inside it, no anti-aliasing.
  function rasterTriangle(i, r, colour) {
    const d = window.devicePixelRatio || 1;
    const W = marks.width, H = marks.height;
    const c = Math.cos(ang[i]), s = -Math.sin(ang[i]);
    const x = sx[i] * d, y = sy[i] * d, R = r * d;
    const ax = x + c * R * 1.6, ay = y + s * R * 1.6;
    const bx = x - c * R + s * R * 0.9, by = y - s * R - c * R * 0.9;
    const cx = x - c * R - s * R * 0.9, cy = y - s * R + c * R * 0.9;
    const x0 = Math.max(0, Math.floor(Math.min(ax, bx, cx))), x1 = Math.min(W - 1, Math.ceil(Math.max(ax, bx, cx)));
    const y0 = Math.max(0, Math.floor(Math.min(ay, by, cy))), y1 = Math.min(H - 1, Math.ceil(Math.max(ay, by, cy)));
    if (x0 > x1 || y0 > y1) return;
    const area = (bx - ax) * (cy - ay) - (by - ay) * (cx - ax);
    if (area === 0) return;
    const k = area > 0 ? 1 : -1;
    for (let py = y0; py <= y1; py++) {
      const qy = py + 0.5;
      const row = py * W;
      for (let px = x0; px <= x1; px++) {
        const qx = px + 0.5;
        if (k * ((bx - ax) * (qy - ay) - (by - ay) * (qx - ax)) < 0) continue;
        if (k * ((cx - bx) * (qy - by) - (cy - by) * (qx - bx)) < 0) continue;
        if (k * ((ax - cx) * (qy - cy) - (ay - cy) * (qx - cx)) < 0) continue;
        pixels[row + px] = colour;
      }
    }
  }

  const LINK_PIXEL = pixel("#c4c4c4");

  // The short links of the snapshot shown, as one-pixel lines into
  // `pixels` (no anti-aliasing: Skia strokes 100,000 lines at about 15
  // frames/s on the CPU).
  function rasterLinks(t) {
    const k = floorIndex(data.links, t, "time");
    if (k < 0) return;
    const pairs = data.links[k].short;
    const d = window.devicePixelRatio || 1;
    const W = marks.width, H = marks.height;
    for (let q = 0; q < pairs.length; q += 2) {
      const a = pairs[q], b = pairs[q + 1];
      if (down[a] || down[b]) continue;
      let x0 = Math.round(sx[a] * d), y0 = Math.round(sy[a] * d);
      const x1 = Math.round(sx[b] * d), y1 = Math.round(sy[b] * d);
      if ((x0 < 0 && x1 < 0) || (y0 < 0 && y1 < 0) || (x0 >= W && x1 >= W) || (y0 >= H && y1 >= H)) continue;
      const dx = Math.abs(x1 - x0), dy = -Math.abs(y1 - y0);
      const stepX = x0 < x1 ? 1 : -1, stepY = y0 < y1 ? 1 : -1;
      let err = dx + dy;
      for (let n = 0; n < 4096; n++) {
        if (x0 >= 0 && x0 < W && y0 >= 0 && y0 < H) pixels[y0 * W + x0] = LINK_PIXEL;
        if (x0 === x1 && y0 === y1) break;
        const e2 = 2 * err;
        if (e2 >= dy) { err += dy; x0 += stepX; }
        if (e2 <= dx) { err += dx; y0 += stepY; }
      }
    }
  }

  function drawMarkers(f, counts) {
    const k = f * N;
    const r = Math.min(7, Math.max(2.5, state.view.s * 25));
    for (let i = 0; i < N; i++) slot[i] = colourOf(k, i);
    for (let c = 0; c < P + 2; c++) SLOT_PIXELS[c] = pixel(slotColour(c));
    pixels.fill(0);
    if (ui.short.checked) rasterLinks(state.t);
    for (let i = 0; i < N; i++) {
      if (!down[i] && data.role[k + i] !== ROLE.HEAD) rasterTriangle(i, r, SLOT_PIXELS[slot[i]]);
    }
    marksCtx.putImageData(image, 0, 0);
    ctx = topCtx;
    const dpr = window.devicePixelRatio || 1;
    ctx.setTransform(1, 0, 0, 1, 0, 0);
    ctx.clearRect(0, 0, surface.width, surface.height);
    ctx.setTransform(dpr, 0, 0, dpr, 0, 0);
    const visible = (i) => sx[i] > -30 && sx[i] < state.width + 30 && sy[i] > -30 && sy[i] < state.height + 30;
    // Heads: larger, outlined; leaders: ringed; lost UAVs: crosses.
    ctx.lineWidth = 1.2;
    ctx.strokeStyle = "#111";
    let heads = 0, leaders = 0, unclustered = 0, lost = 0;
    for (let i = 0; i < N; i++) {
      const role = data.role[k + i];
      if (down[i]) { lost++; continue; }
      if (role === ROLE.UNCLUSTERED) unclustered++;
      if (role !== ROLE.HEAD) continue;
      heads++;
      if (!visible(i)) continue;
      ctx.beginPath();
      triangle(i, r * 1.5);
      ctx.fillStyle = slotColour(slot[i]);
      ctx.fill();
      ctx.stroke();
    }
    ctx.beginPath();
    for (let i = 0; i < N; i++) {
      if (down[i] || data.leader[k + i] !== i) continue;
      leaders++;
      if (!visible(i)) continue;
      ctx.moveTo(sx[i] + r * 2.3, sy[i]);
      ctx.arc(sx[i], sy[i], r * 2.3, 0, 2 * Math.PI);
    }
    ctx.strokeStyle = "#111";
    ctx.lineWidth = 1.5;
    ctx.stroke();
    if (lost) {
      ctx.beginPath();
      for (let i = 0; i < N; i++) {
        if (!down[i]) continue;
        ctx.moveTo(sx[i] - r, sy[i] - r); ctx.lineTo(sx[i] + r, sy[i] + r);
        ctx.moveTo(sx[i] + r, sy[i] - r); ctx.lineTo(sx[i] - r, sy[i] + r);
      }
      ctx.strokeStyle = "#555";
      ctx.lineWidth = 1;
      ctx.stroke();
    }
    counts.heads = heads; counts.leaders = leaders; counts.unclustered = unclustered; counts.lost = lost;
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

  // The side panel: one small plot per series, its cursor at the slider.
  const plots = [];
  function buildPlots() {
    const s = meta.series;
    if (!s || !s.plots || s.plots.length === 0) {
      ui.plots.textContent = "This run has no timeseries.csv.";
      return;
    }
    const lineColours = ["#2f6db5", "#d9534f", "#2ca02c"];
    for (const p of s.plots) {
      const box = document.createElement("div");
      box.className = "plot";
      const head = document.createElement("div");
      const name = document.createElement("span");
      name.className = "name";
      name.textContent = p.label;
      const unit = document.createElement("span");
      unit.className = "unit";
      unit.textContent = p.unit ? ` (${p.unit})` : "";
      const value = document.createElement("div");
      value.className = "value";
      head.append(name, unit);
      const c = document.createElement("canvas");
      box.append(head, c, value);
      ui.plots.append(box);
      const dpr = window.devicePixelRatio || 1;
      c.width = 280 * dpr;
      c.height = 64 * dpr;
      let lo = Infinity, hi = -Infinity;
      for (const l of p.lines) for (const v of l.v) if (v !== null) { lo = Math.min(lo, v); hi = Math.max(hi, v); }
      if (!isFinite(lo)) { lo = 0; hi = 1; }
      if (lo > 0 && lo < 0.5 * hi) lo = 0;
      if (hi - lo < 1e-9) { hi = lo + 1; }
      const back = document.createElement("canvas");
      back.width = c.width;
      back.height = c.height;
      const g = back.getContext("2d");
      g.scale(dpr, dpr);
      const X = (t) => 4 + ((t - s.t[0]) / Math.max(1e-9, s.t[s.t.length - 1] - s.t[0])) * 272;
      const Y = (v) => 58 - ((v - lo) / (hi - lo)) * 52;
      g.strokeStyle = "#ccc";
      g.strokeRect(0.5, 0.5, 279, 63);
      g.fillStyle = "#777";
      g.font = "10px system-ui, sans-serif";
      g.fillText(fmt(hi), 6, 12);
      g.fillText(fmt(lo), 6, 60);
      p.lines.forEach((l, n) => {
        g.beginPath();
        let pen = false;
        l.v.forEach((v, k) => {
          if (v === null) { pen = false; return; }
          if (pen) g.lineTo(X(s.t[k]), Y(v)); else g.moveTo(X(s.t[k]), Y(v));
          pen = true;
        });
        g.strokeStyle = lineColours[n % lineColours.length];
        g.lineWidth = 1.2;
        g.stroke();
      });
      plots.push({ p, c, g: c.getContext("2d"), back, X, value, lineColours, dpr });
    }
  }

  function fmt(v) {
    if (v === null || v === undefined) return "-";
    const a = Math.abs(v);
    if (a >= 1000) return v.toFixed(0);
    if (a >= 10) return v.toFixed(1);
    if (a >= 0.1) return v.toFixed(2);
    return v.toPrecision(2);
  }

  function drawPlots(t) {
    const s = meta.series;
    if (!plots.length) return;
    const k = Math.max(0, floorIndex(s.t, t));
    for (const q of plots) {
      const { c, g, back, X, dpr } = q;
      g.setTransform(1, 0, 0, 1, 0, 0);
      g.clearRect(0, 0, c.width, c.height);
      g.drawImage(back, 0, 0);
      g.setTransform(dpr, 0, 0, dpr, 0, 0);
      g.beginPath();
      g.moveTo(X(t), 2);
      g.lineTo(X(t), 62);
      g.strokeStyle = "#000";
      g.lineWidth = 1;
      g.stroke();
      q.value.textContent = q.p.lines.map((l) => `${q.p.lines.length > 1 ? l.name + " " : ""}${fmt(l.v[k])}`).join(", ");
      if (q.p.lines.length > 1) {
        q.value.innerHTML = "";
        q.p.lines.forEach((l, n) => {
          const span = document.createElement("span");
          span.style.color = q.lineColours[n % q.lineColours.length];
          span.textContent = `${l.name} ${fmt(l.v[k])}  `;
          q.value.append(span);
        });
      }
    }
  }

  function resize() {
    const r = canvas.getBoundingClientRect();
    const dpr = window.devicePixelRatio || 1;
    state.width = Math.max(1, r.width);
    state.height = Math.max(1, r.height);
    for (const c of [canvas, marks, surface]) {
      c.width = Math.round(state.width * dpr);
      c.height = Math.round(state.height * dpr);
    }
    image = marksCtx.createImageData(marks.width, marks.height);
    pixels = new Uint32Array(image.data.buffer);
    state.dirty = true;
    // Resizing clears the canvas: draw again at once, not a frame later.
    if (data) draw();
  }

  function setTime(t) {
    state.t = Math.min(T1, Math.max(T0, Number(t)));
    state.dirty = true;
  }

  function setPlaying(on) {
    if (on && state.t >= T1) state.t = T0;
    state.playing = on;
    state.lastWall = null;
    ui.play.textContent = on ? "Pause" : "Play";
    state.dirty = true;
  }

  function tick(wall) {
    if (data) {
      if (state.playing) {
        if (state.lastWall !== null) state.t += ((wall - state.lastWall) / 1000) * state.speed;
        state.lastWall = wall;
        if (state.t >= T1) { state.t = T1; setPlaying(false); }
        state.dirty = true;
      }
      if (state.dirty) draw();
    }
    requestAnimationFrame(tick);
  }

  function bind() {
    ui.slider.min = String(T0);
    ui.slider.max = String(T1);
    ui.play.addEventListener("click", () => setPlaying(!state.playing));
    ui.slider.addEventListener("input", () => setTime(ui.slider.value));
    ui.speed.addEventListener("change", () => { state.speed = Number(ui.speed.value); });
    state.speed = Number(ui.speed.value);
    for (const box of [ui.short, ui.long, ui.trails, ui.follow]) box.addEventListener("change", () => { state.dirty = true; });
    if (!meta.links.length) {
      for (const box of [ui.short, ui.long]) {
        box.checked = false;
        box.disabled = true;
        box.parentElement.title = "This run recorded no links: run it with --set output.links_interval_s=10 (for example)";
      }
    }
    ui.fit.addEventListener("click", () => { ui.follow.checked = false; fit(); });
    document.addEventListener("keydown", (e) => {
      if (e.key === " " && e.target.tagName !== "INPUT" && e.target.tagName !== "SELECT") {
        e.preventDefault();
        setPlaying(!state.playing);
      }
    });
    surface.addEventListener("wheel", (e) => {
      e.preventDefault();
      const r = surface.getBoundingClientRect();
      const mx = e.clientX - r.left, my = e.clientY - r.top;
      const wxm = (mx - state.width / 2) / state.view.s + state.view.cx;
      const wym = (state.height / 2 - my) / state.view.s + state.view.cy;
      state.view.s *= Math.exp(-e.deltaY * 0.0015);
      state.view.cx = wxm - (mx - state.width / 2) / state.view.s;
      state.view.cy = wym - (state.height / 2 - my) / state.view.s;
      if (ui.follow.checked) ui.follow.checked = false;
      state.dirty = true;
    }, { passive: false });
    let drag = null;
    surface.addEventListener("mousedown", (e) => {
      drag = { x: e.clientX, y: e.clientY, cx: state.view.cx, cy: state.view.cy, moved: false };
      surface.classList.add("dragging");
    });
    window.addEventListener("mouseup", (e) => {
      surface.classList.remove("dragging");
      if (drag && !drag.moved) {
        const r = surface.getBoundingClientRect();
        state.mouse = [e.clientX - r.left, e.clientY - r.top];
        state.selected = -1;
        state.selected = hoverTarget();
        state.dirty = true;
      }
      drag = null;
    });
    surface.addEventListener("mousemove", (e) => {
      const r = surface.getBoundingClientRect();
      state.mouse = [e.clientX - r.left, e.clientY - r.top];
      if (drag) {
        const dx = e.clientX - drag.x, dy = e.clientY - drag.y;
        if (Math.abs(dx) + Math.abs(dy) > 3) drag.moved = true;
        if (drag.moved) {
          ui.follow.checked = false;
          state.view.cx = drag.cx - dx / state.view.s;
          state.view.cy = drag.cy + dy / state.view.s;
        }
      }
      state.dirty = true;
    });
    surface.addEventListener("mouseleave", () => { state.mouse = null; state.dirty = true; });
    new ResizeObserver(resize).observe(canvas);
  }

  // For tests and scripts: drive the player and read what it drew.
  const api = {
    meta,
    setTime(t) { setTime(t); draw(); },
    time: () => state.t,
    play: () => setPlaying(true),
    pause: () => setPlaying(false),
    playing: () => state.playing,
    setSpeed(v) { state.speed = Number(v); ui.speed.value = String(v); },
    drawNow: () => draw(),
    // A world point in page (CSS) pixels.
    worldToPage(x, y) {
      const r = canvas.getBoundingClientRect();
      return [r.left + toScreenX(x), r.top + toScreenY(y)];
    },
    // Where node i was drawn last, in page pixels.
    nodeOnPage(i) {
      const r = canvas.getBoundingClientRect();
      return [r.left + sx[i], r.top + sy[i]];
    },
    setView(cx, cy, s) { ui.follow.checked = false; Object.assign(state.view, { cx, cy, s }); draw(); },
    hovered: () => state.hover,
    // Links in the snapshot shown at the slider's time: [short, long].
    linkCounts() {
      const k = floorIndex(data.links, state.t, "time");
      return k < 0 ? [0, 0] : [data.links[k].short.length / 2, data.links[k].long.length / 2];
    },
    stats: () => ({ drawn: stats.drawn, drawMs: stats.drawMs.slice(), errors: stats.errors.slice(), phases: { ...stats.phases } }),
  };
  window.bincView = api;
  window.addEventListener("error", (e) => { stats.errors.push(String(e.message)); });

  api.ready = (async () => {
    bind();
    resize();
    data = decode(await inflate($("data").textContent));
    data.clustered = data.role.some((r) => r !== ROLE.FLAT);
    buildPlots();
    // view.html#t=300 opens at 300 s.
    const at = /(?:^#|&)t=([0-9.]+)/.exec(location.hash);
    if (at) state.t = Math.min(T1, Math.max(T0, Number(at[1])));
    fit();
    ui.message.textContent = "";
    draw();
    requestAnimationFrame(tick);
    return true;
  })().catch((e) => {
    ui.message.textContent = `This view could not be read: ${e.message}`;
    console.error(e);
    throw e;
  });
})();
