// The side panel (fourth of the player's scripts): a small plot for each
// time series, drawn once behind, with a cursor and the values at the
// slider's time drawn over it each frame.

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
