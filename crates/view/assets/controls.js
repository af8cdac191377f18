// The controls (last of the player's scripts): canvas sizes, play and
// pause, the slider, speed, checkboxes, zoom and drag, hover and click;
// window.bincView for tests and scripts; and the start: decode, fit, draw.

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
