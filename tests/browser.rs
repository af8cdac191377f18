//! view.html in a real browser: headless Chromium (Debian's `chromium`)
//! driven over its DevTools protocol. Ignored by plain `cargo test` (it
//! needs the browser); `.ci/run` installs Chromium and runs them.

#[path = "browser/cdp.rs"]
mod cdp;

use std::collections::BTreeMap;
use std::fs;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

use cdp::Browser;

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("binc-browser-{name}-{}", std::process::id()));
    let _ = fs::remove_dir_all(&dir);
    fs::create_dir_all(&dir).unwrap();
    dir
}

fn binc(dir: &Path, args: &[&str]) {
    let o = Command::new(env!("CARGO_BIN_EXE_binc")).args(args).current_dir(dir).output().unwrap();
    assert!(o.status.success(), "binc {args:?}: {}", String::from_utf8_lossy(&o.stderr));
}

/// The grid of the small run: 5 x 4 UAVs 150 m apart (short range 200 m).
const COLS: usize = 5;
const ROWS: usize = 4;
const SPACING_M: f64 = 150.0;
const OBSTACLE: [f64; 2] = [1300.0, 225.0];
/// The view's scale in the pixel checks, px/m.
const SCALE: f64 = 0.55;

fn grid_position(i: usize) -> (f64, f64) {
    ((i % COLS) as f64 * SPACING_M, (i / COLS) as f64 * SPACING_M)
}

/// A 60 s BINC run of 20 static UAVs on a grid beside an obstacle, with its
/// view; returns the run directory.
fn small_run() -> PathBuf {
    let dir = scratch("small");
    let rows: String = (0..COLS * ROWS).map(grid_position).map(|(x, y)| format!("{x},{y}\n")).collect();
    fs::write(dir.join("grid.csv"), format!("x,y\n{rows}")).unwrap();
    let sets = [
        format!("swarm.n={}", COLS * ROWS),
        "swarm.positions_file=grid.csv".into(),
        "swarm.mobility=static".into(),
        "network.protocol=binc".into(),
        "sim.duration_s=60".into(),
        "obstacle.enabled=true".into(),
        format!("obstacle.center_m=[{}, {}]", OBSTACLE[0], OBSTACLE[1]),
        "obstacle.radius_m=150".into(),
        "obstacle.avoid_radius_m=250".into(),
        "output.trajectory_interval_s=5".into(),
    ];
    let mut args = vec!["run", "--quiet", "--out", "run", "--view"];
    for s in &sets {
        args.extend(["--set", s.as_str()]);
    }
    binc(&dir, &args);
    dir.join("run")
}

/// trajectories.csv rows at `time`: node -> (role, neighbours).
fn recorded_at(run: &Path, time: f64) -> BTreeMap<usize, (String, u32)> {
    let text = fs::read_to_string(run.join("trajectories.csv")).unwrap();
    let mut out = BTreeMap::new();
    for row in text.lines().skip(1) {
        let f: Vec<&str> = row.split(',').collect();
        if f[0].parse::<f64>().unwrap() == time {
            out.insert(f[1].parse().unwrap(), (f[7].to_string(), f[10].parse().unwrap()));
        }
    }
    assert!(!out.is_empty(), "a snapshot at {time} s");
    out
}

const PALETTE: [[u8; 3]; 12] = [
    [0x1f, 0x77, 0xb4],
    [0xff, 0x7f, 0x0e],
    [0x2c, 0xa0, 0x2c],
    [0xd6, 0x27, 0x28],
    [0x94, 0x67, 0xbd],
    [0x8c, 0x56, 0x4b],
    [0xe3, 0x77, 0xc2],
    [0x17, 0xbe, 0xcf],
    [0xbc, 0xbd, 0x22],
    [0x3b, 0x4c, 0xc0],
    [0xb4, 0x04, 0x26],
    [0x00, 0x6d, 0x2c],
];
const GREY: [u8; 3] = [0x9a, 0x9a, 0x9a];
const OBSTACLE_FILL: [u8; 3] = [0xd9, 0xcf, 0xc1];

struct Image {
    w: u32,
    h: u32,
    rgba: Vec<u8>,
}

impl Image {
    fn at(&self, x: f64, y: f64) -> [u8; 3] {
        let (x, y) = (x.round() as u32, y.round() as u32);
        let k = 4 * (y * self.w + x) as usize;
        [self.rgba[k], self.rgba[k + 1], self.rgba[k + 2]]
    }

    /// Blobs (4-connected, at least 6 pixels) of pixels whose colour is one
    /// of `colours`, inside the box: (colour, centre x, centre y).
    fn blobs(&self, colours: &[[u8; 3]], x0: u32, y0: u32, x1: u32, y1: u32) -> Vec<([u8; 3], f64, f64)> {
        let (x1, y1) = (x1.min(self.w - 1), y1.min(self.h - 1));
        let mut seen = vec![false; (self.w * self.h) as usize];
        let mut out = Vec::new();
        for y in y0..=y1 {
            for x in x0..=x1 {
                let c = self.at(f64::from(x), f64::from(y));
                if seen[(y * self.w + x) as usize] || !colours.contains(&c) {
                    continue;
                }
                let (mut stack, mut n, mut sx, mut sy) = (vec![(x, y)], 0u32, 0f64, 0f64);
                seen[(y * self.w + x) as usize] = true;
                while let Some((px, py)) = stack.pop() {
                    n += 1;
                    sx += f64::from(px);
                    sy += f64::from(py);
                    let next = [(px.wrapping_sub(1), py), (px + 1, py), (px, py.wrapping_sub(1)), (px, py + 1)];
                    for (qx, qy) in next {
                        if qx < x0 || qx > x1 || qy < y0 || qy > y1 || seen[(qy * self.w + qx) as usize] {
                            continue;
                        }
                        if self.at(f64::from(qx), f64::from(qy)) == c {
                            seen[(qy * self.w + qx) as usize] = true;
                            stack.push((qx, qy));
                        }
                    }
                }
                if n >= 6 {
                    out.push((c, sx / f64::from(n), sy / f64::from(n)));
                }
            }
        }
        out
    }
}

fn shot(b: &mut Browser) -> Image {
    let (w, h, rgba) = b.screenshot();
    Image { w, h, rgba }
}

fn point(v: &serde_json::Value) -> (f64, f64) {
    (v[0].as_f64().unwrap(), v[1].as_f64().unwrap())
}

#[test]
#[ignore = "needs chromium; .ci/run runs it"]
fn the_view_plays_a_run_and_draws_its_uavs_and_the_obstacle() {
    let run = small_run();
    let mut b = Browser::launch(1280, 800);
    b.open(&run.join("view.html"));
    assert_eq!(b.eval("bincView.ready"), serde_json::json!(true));
    let n = COLS * ROWS;
    assert_eq!(b.eval("bincView.meta.n"), serde_json::json!(n));

    // A fixed time and view: the grid and the obstacle at 0.55 px/m, links
    // off.
    let t = 50.0;
    b.eval(
        "document.getElementById('show-long').checked = false; document.getElementById('show-short').checked = false",
    );
    b.eval(&format!("bincView.setTime({t}); bincView.setView(745, 225, {SCALE})"));
    b.settle();
    let img = shot(&mut b);

    // The page draws each UAV where the simulator placed it.
    for i in 0..n {
        let (x, y) = grid_position(i);
        let want = point(&b.eval(&format!("bincView.worldToPage({x}, {y})")));
        let got = point(&b.eval(&format!("bincView.nodeOnPage({i})")));
        assert!((want.0 - got.0).abs() < 0.5 && (want.1 - got.1).abs() < 0.5, "UAV {i}: {got:?}, want {want:?}");
    }
    // One marker per UAV, each at a UAV, coloured by its cluster (grey:
    // unclustered) as trajectories.csv records them at that time.
    let (x0, y0) = point(&b.eval("bincView.worldToPage(-60, 510)"));
    let (x1, y1) = point(&b.eval("bincView.worldToPage(660, -60)"));
    let mut colours = PALETTE.to_vec();
    colours.push(GREY);
    let blobs = img.blobs(&colours, x0 as u32, y0 as u32, x1 as u32, y1 as u32);
    assert_eq!(blobs.len(), n, "markers drawn: {blobs:?}");
    let recorded = recorded_at(&run, t);
    for (c, bx, by) in &blobs {
        let near = (0..n).find(|&i| {
            let (x, y) = grid_position(i);
            let (px, py) = point(&b.eval(&format!("bincView.worldToPage({x}, {y})")));
            (px - bx).hypot(py - by) < 8.0
        });
        let i = near.unwrap_or_else(|| panic!("a marker at ({bx}, {by}) is at no UAV"));
        let unclustered = recorded[&i].0 == "unclustered";
        assert_eq!(*c == GREY, unclustered, "UAV {i}: colour {c:?}, recorded role {}", recorded[&i].0);
    }
    let clustered = recorded.values().filter(|(r, _)| r != "unclustered").count();
    assert!(clustered >= n / 2, "most of the grid is clustered at {t} s: {clustered}");

    // The obstacle body is filled, and its avoidance radius drawn (dashed).
    let (ox, oy) = point(&b.eval(&format!("bincView.worldToPage({}, {})", OBSTACLE[0] + 75.0, OBSTACLE[1])));
    assert_eq!(img.at(ox, oy), OBSTACLE_FILL, "the obstacle at ({ox}, {oy})");
    let (cx, cy) = point(&b.eval(&format!("bincView.worldToPage({}, {})", OBSTACLE[0], OBSTACLE[1])));
    let ring = (0..72)
        .filter(|k| {
            let a = f64::from(*k) * 5f64.to_radians();
            let p = img.at(cx + 250.0 * SCALE * a.cos(), cy - 250.0 * SCALE * a.sin());
            p.iter().map(|&v| u32::from(v)).sum::<u32>() < 600
        })
        .count();
    assert!((15..72).contains(&ring), "the dashed avoidance circle: {ring} of 72 points dark");

    // Hovering a UAV names it with its neighbour count of that time.
    let probe = 7;
    let (px, py) = point(&b.eval(&format!("bincView.nodeOnPage({probe})")));
    b.mouse("mouseMoved", px, py);
    b.settle();
    let info = b.eval("document.getElementById('info').hidden ? '' : document.getElementById('info').textContent");
    let info = info.as_str().unwrap().to_string();
    assert!(info.starts_with(&format!("UAV {probe}")), "{info}");
    assert!(info.contains(&format!("neighbours  {} ", recorded[&probe].1)), "{info}");
    assert!(info.contains(&format!("role        {}", recorded[&probe].0)), "{info}");

    // The slider: a click a quarter of the way along sets about a quarter
    // of the run.
    let r = b.eval(
        "(() => { const r = document.getElementById('slider').getBoundingClientRect(); return [r.left, r.top + r.height / 2, r.width]; })()",
    );
    let (left, mid, width) = (r[0].as_f64().unwrap(), r[1].as_f64().unwrap(), r[2].as_f64().unwrap());
    b.click(left + 0.25 * width, mid);
    let at = b.eval("bincView.time()").as_f64().unwrap();
    assert!((10.0..20.0).contains(&at), "slider at a quarter: {at} s of 60");

    // Play advances time; pause stops it.
    b.eval("bincView.setSpeed(4)");
    let (bx, by) = b.centre_of("#play");
    b.click(bx, by);
    assert_eq!(b.eval("bincView.playing()"), serde_json::json!(true));
    std::thread::sleep(Duration::from_millis(1500));
    b.settle();
    let later = b.eval("bincView.time()").as_f64().unwrap();
    assert!(later > at + 1.0, "playing at 4x for 1.5 s: {at} -> {later}");
    b.click(bx, by);
    let paused = b.eval("bincView.time()").as_f64().unwrap();
    std::thread::sleep(Duration::from_millis(300));
    b.settle();
    assert_eq!(b.eval("bincView.time()").as_f64().unwrap(), paused, "paused");
    assert_eq!(b.eval("document.getElementById('play').textContent"), serde_json::json!("Play"));

    // Every side-panel plot is there.
    let plots = b.eval("[...document.querySelectorAll('.plot .name')].map(e => e.textContent)");
    for name in
        ["Clusters", "Route reachability", "Overhead by layer", "Velocity variance", "Minimum obstacle distance"]
    {
        assert!(plots.as_array().unwrap().iter().any(|p| p == name), "plot {name}: {plots}");
    }
    b.settle();
    assert!(b.errors.is_empty(), "console errors: {:?}", b.errors);
    assert_eq!(b.eval("bincView.stats().errors.length"), serde_json::json!(0));
}

/// Frames per second while playing, and the mean time of a draw's script,
/// ms, over `seconds`, with the toggles `short`, `long` and `trails`.
fn frame_rate(b: &mut Browser, short: bool, long: bool, trails: bool, seconds: f64) -> (f64, f64) {
    b.eval(&format!(
        "document.getElementById('show-short').checked = {short}; document.getElementById('show-long').checked = {long}; \
         document.getElementById('show-trails').checked = {trails}; bincView.setSpeed(1); bincView.setTime(bincView.meta.links.length ? bincView.meta.links[0][0] : 0); bincView.play()"
    ));
    let v = b.eval(&format!(
        "new Promise(r => requestAnimationFrame(() => {{ const s = bincView.stats().drawn, t = performance.now(); \
         setTimeout(() => {{ const d = bincView.stats(); const k = d.drawn - s; const ms = d.drawMs.slice(-k); \
         r([k / ((performance.now() - t) / 1000), ms.reduce((a, b) => a + b, 0) / Math.max(1, ms.length)]); }}, {}); }}))",
        seconds * 1000.0
    ));
    b.eval("bincView.pause()");
    println!("    time per phase so far (ms): {}", b.eval("JSON.stringify(bincView.stats().phases)"));
    (v[0].as_f64().unwrap(), v[1].as_f64().unwrap())
}

#[test]
#[ignore = "needs chromium; .ci/run runs it. A benchmark: it reports the frame rate"]
fn frame_rate_at_ten_thousand_uavs() {
    // BINC_VIEW_RUN reuses a run directory (when working on the player).
    let (run, sim_s) = match std::env::var("BINC_VIEW_RUN") {
        Ok(dir) => (PathBuf::from(dir), 0.0),
        Err(_) => {
            let dir = scratch("fps");
            let start = Instant::now();
            binc(
                &dir,
                &[
                    "run",
                    "--quiet",
                    "--out",
                    "run",
                    "--view",
                    "--set",
                    "swarm.n=10000",
                    "--set",
                    "network.protocol=binc",
                    "--set",
                    "control.algorithm=binc",
                    "--set",
                    "sim.duration_s=12",
                    "--set",
                    "output.trajectory_interval_s=1",
                    "--set",
                    "output.links_interval_s=6",
                ],
            );
            (dir.join("run"), start.elapsed().as_secs_f64())
        }
    };
    let html = run.join("view.html");
    let mb = fs::metadata(&html).unwrap().len() as f64 / 1e6;
    let mut b = Browser::launch(1280, 800);
    b.open(&html);
    assert_eq!(b.eval("bincView.ready"), serde_json::json!(true));
    assert_eq!(b.eval("bincView.meta.n"), serde_json::json!(10000));
    let links = b.eval("bincView.setTime(bincView.meta.links[0][0]); bincView.linkCounts()");
    let at = b.eval("bincView.meta.links[0][0]");
    println!("view of 10,000 UAVs: {mb:.1} MB, {sim_s:.0} s to simulate; [short, long] links at {at} s: {links}");
    for (what, short, long, trails) in [
        ("markers only", false, false, false),
        ("markers and head links (the default)", false, true, false),
        ("with short links", true, true, false),
        ("with trails", false, true, true),
    ] {
        let (fps, ms) = frame_rate(&mut b, short, long, trails, 4.0);
        println!("  {what}: {fps:.1} frames/s, {ms:.1} ms of script per frame");
        assert!(fps > 0.0 && ms > 0.0, "it drew");
    }
    assert!(b.errors.is_empty(), "console errors: {:?}", b.errors);
}
