//! Drawing with plotters: line charts with 95 % CI (error bars against N,
//! a band against time) and trajectory panels coloured by cluster, each as
//! SVG and PNG.

use std::path::PathBuf;
use std::sync::Once;

use plotters::coord::Shift;
use plotters::coord::ranged1d::ValueFormatter;
use plotters::coord::types::RangedCoordf64;
use plotters::element::DashedPathElement;
use plotters::prelude::*;

/// One drawn line: its legend label and (x, mean, ci95, count) points.
#[derive(Debug, Clone)]
pub struct Line {
    /// Legend label.
    pub label: String,
    /// Its series.
    pub series: String,
    /// Its series' scenario.
    pub scenario: String,
    /// Which of the plot's values it draws.
    pub y: usize,
    /// The swarm size of a time line.
    pub n: Option<u32>,
    /// Points in x order.
    pub points: Vec<(f64, f64, f64, usize)>,
}

/// A UAV in a snapshot: x, y (m) and its cluster head.
pub type Dot = (f64, f64, Option<u32>);

/// One trajectory panel: snapshots of (x, y, head) and the obstacle
/// (centre, radius).
#[derive(Debug, Clone)]
pub struct Panel {
    /// Panel title.
    pub label: String,
    /// (time, positions and heads).
    pub snapshots: Vec<(f64, Vec<Dot>)>,
    /// Obstacle centre and body radius.
    pub obstacle: Option<([f64; 2], f64)>,
}

const COLOURS: [RGBColor; 8] = [
    RGBColor(0x1f, 0x77, 0xb4),
    RGBColor(0xd6, 0x27, 0x28),
    RGBColor(0x2c, 0xa0, 0x2c),
    RGBColor(0xff, 0x7f, 0x0e),
    RGBColor(0x94, 0x67, 0xbd),
    RGBColor(0x8c, 0x56, 0x4b),
    RGBColor(0xe3, 0x77, 0xc2),
    RGBColor(0x17, 0xbe, 0xcf),
];

const SIZE: (u32, u32) = (900, 560);

fn fonts() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        let font: &'static [u8] = include_bytes!("../fonts/DejaVuSans.ttf");
        let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, font);
    });
}

/// A figure that could not be drawn or written.
#[derive(Debug, thiserror::Error)]
#[error("drawing the figure failed: {0}")]
pub struct PlotError(String);

fn err<E: std::fmt::Debug>(e: E) -> PlotError {
    PlotError(format!("{e:?}"))
}

/// A value the paper states, drawn beside ours in grey and labelled
/// `paper: <label>` in the legend.
#[derive(Debug, Clone, PartialEq)]
pub enum Reference {
    /// A dashed horizontal line at `y`, across the figure or over `x`.
    Line {
        /// Legend text after `paper: `.
        label: String,
        /// The value.
        y: f64,
        /// From and to, if not across the figure.
        x: Option<[f64; 2]>,
    },
    /// A hollow point.
    Point {
        /// Legend text after `paper: `.
        label: String,
        /// Where.
        x: f64,
        /// The value.
        y: f64,
    },
}

impl Reference {
    /// The legend label.
    pub fn legend(&self) -> String {
        let (Reference::Line { label, .. } | Reference::Point { label, .. }) = self;
        format!("paper: {label}")
    }
}

/// The paper's marks: dark grey, each line with its own dash pattern.
const PAPER: RGBColor = RGBColor(0x55, 0x55, 0x55);
const DASHES: [(i32, i32); 4] = [(10, 4), (2, 3), (5, 5), (1, 7)];

/// Draws `lines` and the paper's `refs` to the SVG and PNG in `files`.
pub fn lines(
    files: &[PathBuf; 2],
    title: &str,
    x_label: &str,
    y_label: &str,
    lines: &[Line],
    refs: &[Reference],
    error_bars: bool,
) -> Result<(), PlotError> {
    fonts();
    let f = Figure { title, x_label, y_label, lines, refs, error_bars };
    draw_lines(SVGBackend::new(&files[0], SIZE).into_drawing_area(), &f)?;
    draw_lines(BitMapBackend::new(&files[1], SIZE).into_drawing_area(), &f)
}

struct Figure<'a> {
    title: &'a str,
    x_label: &'a str,
    y_label: &'a str,
    lines: &'a [Line],
    refs: &'a [Reference],
    error_bars: bool,
}

fn range(it: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) =
        it.filter(|v| v.is_finite()).fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| (a.min(v), b.max(v)));
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    let pad = ((hi - lo) * 0.05).max(hi.abs() * 0.01).max(1e-9);
    (lo - pad, hi + pad)
}

/// A point's interval, if it has one.
fn interval(p: &(f64, f64, f64, usize)) -> Option<f64> {
    p.2.is_finite().then_some(p.2)
}

const CANDIDATES: [SeriesLabelPosition; 8] = [
    SeriesLabelPosition::UpperLeft,
    SeriesLabelPosition::UpperRight,
    SeriesLabelPosition::LowerLeft,
    SeriesLabelPosition::LowerRight,
    SeriesLabelPosition::UpperMiddle,
    SeriesLabelPosition::LowerMiddle,
    SeriesLabelPosition::MiddleLeft,
    SeriesLabelPosition::MiddleRight,
];

/// The legend's top-left corner in the plotting area for `pos` (as
/// plotters lays it out).
fn legend_corner(pos: &SeriesLabelPosition, legend: (i32, i32), area: (i32, i32)) -> (i32, i32) {
    use SeriesLabelPosition::*;
    let x = match pos {
        UpperLeft | MiddleLeft | LowerLeft => 5,
        UpperMiddle | MiddleMiddle | LowerMiddle => (area.0 - legend.0) / 2,
        _ => area.0 - legend.0 - 5,
    };
    let y = match pos {
        UpperLeft | UpperMiddle | UpperRight => 5,
        MiddleLeft | MiddleMiddle | MiddleRight => (area.1 - legend.1) / 2,
        _ => area.1 - legend.1 - 5,
    };
    (x, y)
}

/// What is drawn, as points in data coordinates: every line sampled
/// along its segments, error bars, the paper's marks.
fn drawn_points(f: &Figure, xs: (f64, f64)) -> Vec<(f64, f64)> {
    let mut out = Vec::new();
    let mut segment = |a: (f64, f64), b: (f64, f64)| {
        for k in 0..=24 {
            let t = f64::from(k) / 24.0;
            out.push((a.0 + (b.0 - a.0) * t, a.1 + (b.1 - a.1) * t));
        }
    };
    for l in f.lines {
        for w in l.points.windows(2) {
            segment((w[0].0, w[0].1), (w[1].0, w[1].1));
        }
        for p in &l.points {
            segment((p.0, p.1 - interval(p).unwrap_or(0.0)), (p.0, p.1 + interval(p).unwrap_or(0.0)));
        }
    }
    for r in f.refs {
        match r {
            Reference::Line { y, x, .. } => {
                let [a, b] = x.unwrap_or([xs.0, xs.1]);
                segment((a, *y), (b, *y));
            }
            Reference::Point { x, y, .. } => segment((*x, *y), (*x, *y)),
        }
    }
    out
}

fn draw_lines<DB: DrawingBackend>(root: DrawingArea<DB, Shift>, f: &Figure) -> Result<(), PlotError> {
    root.fill(&WHITE).map_err(err)?;
    let lines = f.lines;
    let ref_x = f.refs.iter().flat_map(|r| match r {
        Reference::Line { x, .. } => x.map_or(vec![], |x| x.to_vec()),
        Reference::Point { x, .. } => vec![*x],
    });
    let xs = range(lines.iter().flat_map(|l| l.points.iter().map(|p| p.0)).chain(ref_x));
    let ref_y = f.refs.iter().map(|r| match r {
        Reference::Line { y, .. } | Reference::Point { y, .. } => *y,
    });
    let (y0, y1) = range(
        lines
            .iter()
            .flat_map(|l| {
                l.points.iter().flat_map(|p| [p.1, p.1 - interval(p).unwrap_or(0.0), p.1 + interval(p).unwrap_or(0.0)])
            })
            .chain(ref_y),
    );
    let mut ys = (y0.min(0.0), y1.max(0.0));
    let chart_builder = |root: &DrawingArea<DB, Shift>, ys: (f64, f64)| {
        ChartBuilder::on(root)
            .caption(f.title, ("sans-serif", 20))
            .margin(12)
            .x_label_area_size(42)
            .y_label_area_size(64)
            .build_cartesian_2d(xs.0..xs.1, ys.0..ys.1)
            .map_err(err)
    };
    let position = legend_position(&root, f, xs, &mut ys)?;
    let mut chart = chart_builder(&root, ys)?;
    // Swarm sizes and times are whole numbers: "550", not "550.0".
    let x_tick = |x: &f64| {
        let t = format!("{x:.2}");
        t.trim_end_matches('0').trim_end_matches('.').to_string()
    };
    // Over a span of more than 10 the y ticks are whole numbers too.
    let whole = ys.1 - ys.0 > 10.0;
    let y_tick = |y: &f64| match format!("{y:.0}") {
        t if whole && t == "-0" => "0".to_string(),
        t if whole => t,
        _ => <RangedCoordf64 as ValueFormatter<f64>>::format(y),
    };
    chart
        .configure_mesh()
        .x_desc(f.x_label)
        .y_desc(f.y_label)
        .x_label_formatter(&x_tick)
        .y_label_formatter(&y_tick)
        .label_style(("sans-serif", 14))
        .draw()
        .map_err(err)?;
    for (k, l) in lines.iter().enumerate() {
        let c = COLOURS[k % COLOURS.len()];
        if !f.error_bars && l.points.len() > 1 && l.points.iter().any(|p| interval(p).is_some_and(|ci| ci > 0.0)) {
            let half = |p: &(f64, f64, f64, usize)| interval(p).unwrap_or(0.0);
            let mut band: Vec<(f64, f64)> = l.points.iter().map(|p| (p.0, p.1 + half(p))).collect();
            band.extend(l.points.iter().rev().map(|p| (p.0, p.1 - half(p))));
            chart.draw_series(std::iter::once(Polygon::new(band, c.mix(0.15).filled()))).map_err(err)?;
        }
        chart
            .draw_series(LineSeries::new(l.points.iter().map(|p| (p.0, p.1)), c.stroke_width(2)))
            .map_err(err)?
            .label(l.label.clone())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2)));
        if f.error_bars {
            chart
                .draw_series(l.points.iter().filter_map(|p| {
                    interval(p).map(|ci| ErrorBar::new_vertical(p.0, p.1 - ci, p.1, p.1 + ci, c.filled(), 8))
                }))
                .map_err(err)?;
            chart.draw_series(l.points.iter().map(|p| Circle::new((p.0, p.1), 3, c.filled()))).map_err(err)?;
        }
    }
    draw_references(&mut chart, f.refs, xs)?;
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", 14))
        .position(position)
        .draw()
        .map_err(err)?;
    root.present().map_err(err)
}

type Chart<'a, DB> = ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// The paper's marks: dashed lines, hollow points (circle, square,
/// diamond, triangle in turn).
fn draw_references<'a, DB: DrawingBackend + 'a>(
    chart: &mut Chart<'a, DB>,
    refs: &[Reference],
    xs: (f64, f64),
) -> Result<(), PlotError> {
    let style = PAPER.stroke_width(2);
    let (mut nl, mut np) = (0, 0);
    for r in refs {
        match r {
            Reference::Line { y, x, .. } => {
                let (size, gap) = DASHES[nl % DASHES.len()];
                nl += 1;
                let [a, b] = x.unwrap_or([xs.0, xs.1]);
                chart
                    .draw_series(DashedLineSeries::new([(a, *y), (b, *y)], size, gap, style))
                    .map_err(err)?
                    .label(r.legend())
                    .legend(move |(x, y)| DashedPathElement::new(vec![(x, y), (x + 20, y)], size, gap, style));
            }
            Reference::Point { x, y, .. } => {
                let shape = np;
                np += 1;
                let at = (*x, *y);
                if shape % 4 == 0 {
                    chart
                        .draw_series(std::iter::once(EmptyElement::at(at) + Circle::new((0, 0), 7, style)))
                        .map_err(err)?
                        .label(r.legend())
                        .legend(move |(x, y)| EmptyElement::at((x + 10, y)) + Circle::new((0, 0), 6, style));
                } else {
                    chart
                        .draw_series(std::iter::once(EmptyElement::at(at) + PathElement::new(outline(shape), style)))
                        .map_err(err)?
                        .label(r.legend())
                        .legend(move |(x, y)| EmptyElement::at((x + 10, y)) + PathElement::new(outline(shape), style));
                }
            }
        }
    }
    Ok(())
}

/// The outline of the `shape`-th hollow marker (1: square, 2: diamond,
/// 3: triangle; 0, a circle, is drawn as one), in pixels around its point.
fn outline(shape: usize) -> Vec<(i32, i32)> {
    match shape % 4 {
        1 => vec![(-6, -6), (6, -6), (6, 6), (-6, 6), (-6, -6)],
        2 => vec![(0, -8), (8, 0), (0, 8), (-8, 0), (0, -8)],
        _ => vec![(0, -8), (7, 6), (-7, 6), (0, -8)],
    }
}

/// Where the legend hides nothing drawn: the first place of
/// [`CANDIDATES`] that covers no drawn point; if every one covers some,
/// the y range grows upward to leave room above everything, legend top left.
fn legend_position<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    f: &Figure,
    xs: (f64, f64),
    ys: &mut (f64, f64),
) -> Result<SeriesLabelPosition, PlotError> {
    // The plotting area's size, from a chart drawn nowhere.
    let (w, h) = root.dim_in_pixel();
    let mut buf = vec![0u8; (w * h * 3) as usize];
    let area = {
        let scratch = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
        let chart = ChartBuilder::on(&scratch)
            .caption(f.title, ("sans-serif", 20))
            .margin(12)
            .x_label_area_size(42)
            .y_label_area_size(64)
            .build_cartesian_2d(xs.0..xs.1, ys.0..ys.1)
            .map_err(err)?;
        let (px, py) = chart.plotting_area().get_pixel_range();
        (px.end - px.start, py.end - py.start)
    };
    let font: TextStyle = ("sans-serif", 14).into_font().into();
    let mut text = plotters::element::MultiLineText::<(i32, i32), String>::new((0, 0), &font);
    for l in f.lines {
        text.push_line(l.label.clone());
    }
    for r in f.refs {
        text.push_line(r.legend());
    }
    let (tw, th) = text.estimate_dimension().map_err(err)?;
    // As plotters adds them: the legend glyph area and margins.
    let legend = (tw + 30 + 20, th + 20);
    let points = drawn_points(f, xs);
    let to_px = |(x, y): (f64, f64), ys: (f64, f64)| {
        let px = (x - xs.0) / (xs.1 - xs.0) * f64::from(area.0);
        let py = (ys.1 - y) / (ys.1 - ys.0) * f64::from(area.1);
        (px, py)
    };
    let covered = |pos: &SeriesLabelPosition| {
        let (lx, ly) = legend_corner(pos, legend, area);
        let (lx, ly) = (f64::from(lx) - 4.0, f64::from(ly) - 4.0);
        let (rx, ry) = (lx + f64::from(legend.0) + 8.0, ly + f64::from(legend.1) + 8.0);
        points
            .iter()
            .filter(|&&p| {
                let (x, y) = to_px(p, *ys);
                x >= lx && x <= rx && y >= ly && y <= ry
            })
            .count()
    };
    if let Some(pos) = CANDIDATES.iter().find(|p| covered(p) == 0) {
        return Ok(pos.clone());
    }
    // Room above the data: the data keep the lower part of the area.
    let share = f64::from(legend.1 + 14) / f64::from(area.1.max(1));
    if share < 0.6 {
        ys.1 = ys.0 + (ys.1 - ys.0) / (1.0 - share);
        return Ok(SeriesLabelPosition::UpperLeft);
    }
    let best = CANDIDATES.iter().min_by_key(|p| covered(p)).cloned();
    Ok(best.unwrap_or(SeriesLabelPosition::UpperLeft))
}

/// Draws the trajectory panels side by side to the SVG and PNG in `files`.
pub fn trajectories(files: &[PathBuf; 2], title: &str, panels: &[Panel]) -> Result<(), PlotError> {
    fonts();
    let size = (560 * panels.len().max(1) as u32, 560);
    draw_panels(SVGBackend::new(&files[0], size).into_drawing_area(), title, panels)?;
    draw_panels(BitMapBackend::new(&files[1], size).into_drawing_area(), title, panels)
}

fn draw_panels<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    title: &str,
    panels: &[Panel],
) -> Result<(), PlotError> {
    root.fill(&WHITE).map_err(err)?;
    let root = root.titled(title, ("sans-serif", 20)).map_err(err)?;
    let all = || panels.iter().flat_map(|p| p.snapshots.iter().flat_map(|s| s.1.iter()));
    let (mut x0, mut x1) = range(all().map(|p| p.0));
    let (mut y0, mut y1) = range(all().map(|p| p.1));
    for p in panels {
        if let Some((c, r)) = p.obstacle {
            (x0, x1) = (x0.min(c[0] - r), x1.max(c[0] + r));
            (y0, y1) = (y0.min(c[1] - r), y1.max(c[1] + r));
        }
    }
    // Equal scales on both axes.
    let half = ((x1 - x0).max(y1 - y0)) / 2.0;
    let (cx, cy) = ((x0 + x1) / 2.0, (y0 + y1) / 2.0);
    let areas = root.split_evenly((1, panels.len().max(1)));
    for (p, area) in panels.iter().zip(areas) {
        let mut chart = ChartBuilder::on(&area)
            .caption(&p.label, ("sans-serif", 16))
            .margin(10)
            .x_label_area_size(36)
            .y_label_area_size(56)
            .build_cartesian_2d(cx - half..cx + half, cy - half..cy + half)
            .map_err(err)?;
        chart.configure_mesh().x_desc("x (m)").y_desc("y (m)").label_style(("sans-serif", 12)).draw().map_err(err)?;
        if let Some((c, r)) = p.obstacle {
            let ring: Vec<(f64, f64)> = (0..=96)
                .map(|k| {
                    let a = std::f64::consts::TAU * f64::from(k) / 96.0;
                    (c[0] + r * a.cos(), c[1] + r * a.sin())
                })
                .collect();
            chart
                .draw_series(std::iter::once(Polygon::new(ring.clone(), RGBColor(200, 200, 200).filled())))
                .map_err(err)?;
            chart.draw_series(std::iter::once(PathElement::new(ring, BLACK.stroke_width(1)))).map_err(err)?;
        }
        for (_, pts) in &p.snapshots {
            chart
                .draw_series(pts.iter().map(|&(x, y, h)| {
                    let c = h.map_or(RGBColor(150, 150, 150), |h| {
                        COLOURS[(h as usize * 7 + h as usize / 8) % COLOURS.len()]
                    });
                    Circle::new((x, y), 1, c.filled())
                }))
                .map_err(err)?;
        }
    }
    root.present().map_err(err)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn swarm_sizes_are_labelled_as_whole_numbers() {
        let dir = std::env::temp_dir().join(format!("binc-plot-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let files = [dir.join("t.svg"), dir.join("t.png")];
        let points = [520.0, 640.0, 760.0, 880.0, 1000.0].iter().map(|&n| (n, n / 100.0, 0.5, 2)).collect();
        let line = Line { label: "A".into(), series: "A".into(), scenario: "straight".into(), y: 0, n: None, points };
        lines(&files, "T", "Number of UAVs", "Y", &[line], &[], true).unwrap();
        let svg = std::fs::read_to_string(&files[0]).unwrap();
        let ticks: Vec<&str> = svg
            .split("<text")
            .filter_map(|t| t.split('>').nth(1))
            .map(|t| t.split('<').next().unwrap_or("").trim())
            .collect();
        assert!(ticks.iter().any(|t| *t == "600" || *t == "700"), "whole-number ticks: {ticks:?}");
        assert!(!ticks.iter().any(|t| t.ends_with("50.0") || t.ends_with("00.0")), "no '550.0': {ticks:?}");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    fn svg_texts(svg: &str) -> Vec<String> {
        svg.split("<text")
            .filter_map(|t| t.split('>').nth(1))
            .map(|t| t.split('<').next().unwrap_or("").trim().to_string())
            .collect()
    }

    #[test]
    fn the_papers_values_are_drawn_and_in_the_legend() {
        let dir = std::env::temp_dir().join(format!("binc-plot-paper-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let files = [dir.join("t.svg"), dir.join("t.png")];
        let points = vec![(0.0, 11000.0, 100.0, 2), (600.0, 5700.0, 50.0, 2), (1200.0, 6100.0, 300.0, 2)];
        let line = Line {
            label: "BINC".into(),
            series: "BINC".into(),
            scenario: "obstacle".into(),
            y: 0,
            n: Some(520),
            points,
        };
        let refs = [
            Reference::Line { label: "5,565 m".into(), y: 5565.0, x: None },
            Reference::Line { label: "first minute".into(), y: 9000.0, x: Some([0.0, 60.0]) },
            Reference::Point { label: "at N = 520".into(), x: 600.0, y: 8000.0 },
        ];
        lines(&files, "T", "Time (s)", "m", std::slice::from_ref(&line), &refs, false).unwrap();
        let svg = std::fs::read_to_string(&files[0]).unwrap();
        let texts = svg_texts(&svg);
        for label in ["paper: 5,565 m", "paper: first minute", "paper: at N = 520", "BINC"] {
            assert!(texts.iter().any(|t| t == label), "{label} in the legend: {texts:?}");
        }
        // Dashed: many short segments of the paper's grey; the hollow point
        // is a circle with no fill.
        assert!(svg.matches("stroke=\"#555555\"").count() > 20, "dashed grey lines");
        assert!(svg.contains("<circle") && svg.contains("fill=\"none\""), "a hollow marker");
        // Without them, no paper label.
        lines(&files, "T", "Time (s)", "m", &[line], &[], false).unwrap();
        let svg = std::fs::read_to_string(&files[0]).unwrap();
        assert!(!svg.contains("paper:") && !svg.contains("#555555"));
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn the_legend_goes_where_it_hides_no_line() {
        // Lines fill the upper left: the legend must not be placed there.
        let points =
            |hi: bool| (0..=10).map(|k| (f64::from(k), if hi == (k < 5) { 10.0 } else { 1.0 }, 0.0, 1)).collect();
        let l = |name: &str, hi: bool| Line {
            label: name.into(),
            series: name.into(),
            scenario: String::new(),
            y: 0,
            n: None,
            points: points(hi),
        };
        let lines = [l("A", true)];
        let f = Figure { title: "T", x_label: "x", y_label: "y", lines: &lines, refs: &[], error_bars: false };
        let mut buf = vec![0u8; (SIZE.0 * SIZE.1 * 3) as usize];
        let root = BitMapBackend::with_buffer(&mut buf, SIZE).into_drawing_area();
        fonts();
        let mut ys = (0.0, 10.5);
        let pos = legend_position(&root, &f, (0.0, 10.0), &mut ys).unwrap();
        assert!(!matches!(pos, SeriesLabelPosition::UpperLeft), "{pos:?}");
        assert_eq!(ys, (0.0, 10.5), "a free corner needs no room");
        // Lines in every corner and the middle: room is made above them.
        let lines = [
            l("A", true),
            l("B", false),
            Line { points: (0..=10).map(|k| (f64::from(k), 5.0, 0.0, 1)).collect(), ..l("C", true) },
        ];
        let f = Figure { lines: &lines, ..f };
        let pos = legend_position(&root, &f, (0.0, 10.0), &mut ys).unwrap();
        assert!(matches!(pos, SeriesLabelPosition::UpperLeft) && ys.1 > 11.0, "{pos:?} {ys:?}");
    }
}
