//! Drawing with plotters: line charts with 95 % CI (error bars against N,
//! a band against time) and trajectory panels coloured by cluster, each as
//! SVG and PNG.

use std::path::PathBuf;
use std::sync::Once;

use plotters::coord::Shift;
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

/// Draws `lines` to the SVG and PNG in `files`.
pub fn lines(
    files: &[PathBuf; 2],
    title: &str,
    x_label: &str,
    y_label: &str,
    lines: &[Line],
    error_bars: bool,
) -> Result<(), PlotError> {
    fonts();
    draw_lines(SVGBackend::new(&files[0], SIZE).into_drawing_area(), title, x_label, y_label, lines, error_bars)?;
    draw_lines(BitMapBackend::new(&files[1], SIZE).into_drawing_area(), title, x_label, y_label, lines, error_bars)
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

fn draw_lines<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    title: &str,
    x_label: &str,
    y_label: &str,
    lines: &[Line],
    error_bars: bool,
) -> Result<(), PlotError> {
    root.fill(&WHITE).map_err(err)?;
    let xs = range(lines.iter().flat_map(|l| l.points.iter().map(|p| p.0)));
    let (y0, y1) = range(lines.iter().flat_map(|l| l.points.iter().flat_map(|p| [p.1 - p.2, p.1 + p.2])));
    let ys = (y0.min(0.0), y1);
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 20))
        .margin(12)
        .x_label_area_size(42)
        .y_label_area_size(64)
        .build_cartesian_2d(xs.0..xs.1, ys.0..ys.1)
        .map_err(err)?;
    // Swarm sizes and times are whole numbers: "550", not "550.0".
    let x_tick = |x: &f64| {
        let t = format!("{x:.2}");
        t.trim_end_matches('0').trim_end_matches('.').to_string()
    };
    chart
        .configure_mesh()
        .x_desc(x_label)
        .y_desc(y_label)
        .x_label_formatter(&x_tick)
        .label_style(("sans-serif", 14))
        .draw()
        .map_err(err)?;
    for (k, l) in lines.iter().enumerate() {
        let c = COLOURS[k % COLOURS.len()];
        if !error_bars && l.points.len() > 1 && l.points.iter().any(|p| p.2 > 0.0) {
            let mut band: Vec<(f64, f64)> = l.points.iter().map(|p| (p.0, p.1 + p.2)).collect();
            band.extend(l.points.iter().rev().map(|p| (p.0, p.1 - p.2)));
            chart.draw_series(std::iter::once(Polygon::new(band, c.mix(0.15).filled()))).map_err(err)?;
        }
        chart
            .draw_series(LineSeries::new(l.points.iter().map(|p| (p.0, p.1)), c.stroke_width(2)))
            .map_err(err)?
            .label(l.label.clone())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2)));
        if error_bars {
            chart
                .draw_series(
                    l.points.iter().map(|p| ErrorBar::new_vertical(p.0, p.1 - p.2, p.1, p.1 + p.2, c.filled(), 8)),
                )
                .map_err(err)?;
            chart.draw_series(l.points.iter().map(|p| Circle::new((p.0, p.1), 3, c.filled()))).map_err(err)?;
        }
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", 14))
        .position(SeriesLabelPosition::UpperLeft)
        .draw()
        .map_err(err)?;
    root.present().map_err(err)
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
        lines(&files, "T", "Number of UAVs", "Y", &[line], true).unwrap();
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
}
