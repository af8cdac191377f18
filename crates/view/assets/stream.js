// The player's data and state, the first of the five scripts page.rs joins
// into one function (stream.js, draw.js, markers.js, plots.js, controls.js,
// in that order): they share its scope, and the page gets no global but
// window.bincView. The player plays back one run (positions, roles, links
// and time series that `binc view` packed into the page), with no library
// and no network access. Here: the run's description, the page's elements,
// the playback state, the frame stream decoded, and the swarm between two
// snapshots.

const $ = (id) => document.getElementById(id);
const meta = JSON.parse($("meta").textContent);
const N = meta.n;
const times = meta.times;
const F = times.length;
const T0 = times[0];
const T1 = times[F - 1];
const ROLE = { FLAT: 0, UNCLUSTERED: 1, MEMBER: 2, HEAD: 3 };
const ROLE_NAME = ["(no clusters)", "unclustered", "member", "head"];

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
