// The UAV markers (third of the player's scripts): cluster colours, the
// triangles and short links written straight into the pixel layer, and the
// heads, leaders and lost UAVs stroked on the top canvas.

// Cluster colours: distinguishable, none of them the unclustered grey.
const PALETTE = ["#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2",
  "#17becf", "#bcbd22", "#3b4cc0", "#b40426", "#006d2c"];
const GREY = "#9a9a9a";
const FLAT_COLOUR = "#2f6db5";
const P = PALETTE.length;
const colourSlot = { unclustered: P, flat: P + 1 };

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
