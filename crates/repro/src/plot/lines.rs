//! Line charts of values over seeds. Against N each point has an error bar
//! from its spread; against time the spread is a band. Where the spread is
//! the range of a few seeds, every seed's value is drawn too: points against
//! N, thin lines against time. A smoothed line has its unsmoothed mean faint
//! beneath it. The paper's values are drawn in grey. A footnote says what
//! the spread is.
//!
//! Everything drawn is first laid out in data coordinates by the functions
//! below, which [`drawn`] collects, so a test can check the exact
//! coordinates the chart uses.

use std::path::PathBuf;

use plotters::coord::Shift;
use plotters::coord::ranged1d::ValueFormatter;
use plotters::coord::types::RangedCoordf64;
use plotters::element::DashedPathElement;
use plotters::prelude::*;

use super::{COLOURS, Line, PlotError, Reference, SIZE, err, fonts, range};
use crate::stats::Spread;

/// Where a chart's values can lie.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Domain {
    /// A share: the y axis stays within [0, 1].
    Share,
    /// Any value (the axis also takes in 0).
    Real,
}

/// A line chart.
#[derive(Debug, Clone, Copy)]
pub struct Figure<'a> {
    /// The title above.
    pub title: &'a str,
    /// The x axis' name.
    pub x_label: &'a str,
    /// The y axis' name.
    pub y_label: &'a str,
    /// The lines.
    pub lines: &'a [Line],
    /// The paper's values.
    pub refs: &'a [Reference],
    /// Error bars at the points (against N) rather than a band (time).
    pub error_bars: bool,
    /// Where the values can lie.
    pub domain: Domain,
    /// A footnote under the chart: what the spread is, over how many seeds.
    pub note: &'a str,
}

/// An axis' range.
type Span = (f64, f64);

/// Height of one line of the footnote's strip, px.
const FOOT_LINE: u32 = 17;

/// Characters per footnote line (13 px sans-serif across the chart).
const FOOT_CHARS: usize = 145;

/// The footnote broken into lines at spaces, none longer than
/// [`FOOT_CHARS`] unless one word is.
pub fn foot_lines(note: &str) -> Vec<String> {
    let mut lines: Vec<String> = Vec::new();
    for word in note.split(' ') {
        match lines.last_mut() {
            Some(l) if l.len() + 1 + word.len() <= FOOT_CHARS => {
                l.push(' ');
                l.push_str(word);
            }
            _ => lines.push(word.to_string()),
        }
    }
    lines
}

/// Height of the footnote's strip, px.
fn foot_height(note: &str) -> u32 {
    FOOT_LINE * foot_lines(note).len().max(1) as u32 + 5
}

/// What a chart draws, in data coordinates.
#[derive(Debug, Clone)]
pub struct Drawn {
    /// The x axis' range.
    pub xs: (f64, f64),
    /// The y axis' range.
    pub ys: (f64, f64),
    /// Every drawn point: line vertices, band corners, error bar ends, seed
    /// values, the faint raw lines, the paper's marks.
    pub coords: Vec<(f64, f64)>,
}

/// Draws `f` to the SVG and PNG in `files`.
pub fn lines(files: &[PathBuf; 2], f: &Figure) -> Result<(), PlotError> {
    fonts();
    draw_lines(SVGBackend::new(&files[0], SIZE).into_drawing_area(), f)?;
    draw_lines(BitMapBackend::new(&files[1], SIZE).into_drawing_area(), f)
}

/// The mean line's vertices.
fn means(l: &Line) -> Vec<(f64, f64)> {
    l.points.iter().map(|p| (p.x, p.est.mean)).collect()
}

/// A band around a time line: its upper ends forth, its lower ends back
/// (none if nothing has a spread).
fn band(f: &Figure, l: &Line) -> Option<Vec<(f64, f64)>> {
    let spread = l.points.iter().any(|p| p.est.spread != Spread::None && p.est.hi > p.est.lo);
    if f.error_bars || l.points.len() < 2 || !spread {
        return None;
    }
    let mut band: Vec<(f64, f64)> = l.points.iter().map(|p| (p.x, p.est.hi)).collect();
    band.extend(l.points.iter().rev().map(|p| (p.x, p.est.lo)));
    Some(band)
}

/// Error bars at the points that have a spread: (x, lo, mean, hi).
fn bars(f: &Figure, l: &Line) -> Vec<(f64, f64, f64, f64)> {
    if !f.error_bars {
        return Vec::new();
    }
    let bar = |p: &super::Point| (p.x, p.est.lo, p.est.mean, p.est.hi);
    l.points.iter().filter(|p| p.est.spread != Spread::None).map(bar).collect()
}

/// Each seed's value where the spread is a few seeds' range: points
/// against N; against time, one thin line per seed.
fn seeds(f: &Figure, l: &Line) -> Vec<Vec<(f64, f64)>> {
    let few = |p: &&super::Point| p.est.spread == Spread::Range;
    if f.error_bars {
        return l.points.iter().filter(few).map(|p| p.est.values.iter().map(|&v| (p.x, v)).collect()).collect();
    }
    let k = l.points.iter().filter(few).map(|p| p.est.values.len()).max().unwrap_or(0);
    (0..k).map(|j| l.points.iter().filter_map(|p| p.est.values.get(j).map(|&v| (p.x, v))).collect()).collect()
}

/// Every point the chart draws within `xs`, in data coordinates: the
/// lines' and bars' vertices and 24 points along each of their segments
/// (so that a legend over a segment is seen), the band's corners, the
/// seeds' values and the paper's marks.
fn coords(f: &Figure, xs: (f64, f64)) -> Vec<(f64, f64)> {
    let mut out = Vec::new();
    let mut path = |v: &[(f64, f64)]| {
        out.extend(v.first().copied());
        for w in v.windows(2) {
            let (a, b) = (w[0], w[1]);
            out.extend((1..=24).map(|k| {
                let t = f64::from(k) / 24.0;
                (a.0 + (b.0 - a.0) * t, a.1 + (b.1 - a.1) * t)
            }));
        }
    };
    for l in f.lines {
        path(&means(l));
        path(&l.raw);
        for (x, lo, _, hi) in bars(f, l) {
            path(&[(x, lo), (x, hi)]);
        }
        for s in seeds(f, l) {
            path(&s);
        }
    }
    for r in f.refs {
        match r {
            Reference::Line { y, x, .. } => {
                let [a, b] = x.unwrap_or([xs.0, xs.1]);
                path(&[(a, *y), (b, *y)]);
            }
            Reference::Point { x, y, .. } => path(&[(*x, *y)]),
        }
    }
    for l in f.lines {
        out.extend(band(f, l).into_iter().flatten());
    }
    out
}

/// A sweep whose every line is one point at the same swarm size (the
/// faults, one N): drawn with the lines side by side, line k at x = k
/// (from 1), named "k: label" in the legend, instead of on top of each
/// other. Returns the lines so placed and the x axis' name.
fn side_by_side(f: &Figure) -> Option<(Vec<Line>, String)> {
    // Lines without a point (a value the series does not have) draw
    // nothing and are left out.
    let drawn: Vec<&Line> = f.lines.iter().filter(|l| !l.points.is_empty()).collect();
    let first = drawn.first()?.points[0].x;
    let one_x = drawn.iter().all(|l| l.points.len() == 1 && l.points[0].x == first);
    // The paper's points are placed by swarm size: such a figure stays
    // as it is.
    let paper_points = f.refs.iter().any(|r| matches!(r, Reference::Point { .. }));
    if !f.error_bars || drawn.len() < 2 || !one_x || paper_points {
        return None;
    }
    let lines = drawn
        .into_iter()
        .enumerate()
        .map(|(k, l)| {
            let mut l = (*l).clone();
            l.points[0].x = (k + 1) as f64;
            l.label = format!("{}: {}", k + 1, l.label);
            l
        })
        .collect();
    let x = format!("{first}");
    Some((lines, format!("Series, as numbered in the legend ({}: {})", f.x_label, x.trim_end_matches(".0"))))
}

/// The axes and everything drawn, as [`lines`] draws `f`.
pub fn drawn(f: &Figure) -> Result<Drawn, PlotError> {
    let placed = side_by_side(f);
    let f = &match &placed {
        Some((lines, x_label)) => Figure { lines, x_label, ..*f },
        None => *f,
    };
    fonts();
    let mut buf = vec![0u8; (SIZE.0 * SIZE.1 * 3) as usize];
    let root = BitMapBackend::with_buffer(&mut buf, SIZE).into_drawing_area();
    let (chart, _) = root.split_vertically(SIZE.1 - foot_height(f.note));
    let (xs, ys, _) = axes(&chart, f)?;
    Ok(Drawn { xs, ys, coords: coords(f, xs) })
}

/// The x and y ranges and the legend's place.
fn axes<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    f: &Figure,
) -> Result<(Span, Span, SeriesLabelPosition), PlotError> {
    let ref_x = f.refs.iter().flat_map(|r| match r {
        Reference::Line { x, .. } => x.map_or(vec![], |x| x.to_vec()),
        Reference::Point { x, .. } => vec![*x],
    });
    let xs = range(f.lines.iter().flat_map(|l| l.points.iter().map(|p| p.x)).chain(ref_x));
    let ys_data: Vec<f64> = coords(f, xs).into_iter().map(|c| c.1).collect();
    let (y0, y1) = range(ys_data.iter().copied());
    let mut ys = (y0.min(0.0), y1.max(0.0));
    // Nothing drawn below 0: the axis starts there (overhead, times and
    // counts are never negative).
    if ys_data.iter().all(|y| *y >= 0.0) {
        ys.0 = 0.0;
    }
    let top = match f.domain {
        Domain::Share => {
            ys = (ys.0.max(0.0), ys.1.min(1.0));
            Some(1.0)
        }
        Domain::Real => None,
    };
    let position = legend_position(root, f, xs, &mut ys, top)?;
    Ok((xs, ys, position))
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

fn build<'a, DB: DrawingBackend>(
    root: &'a DrawingArea<DB, Shift>,
    f: &Figure,
    xs: (f64, f64),
    ys: (f64, f64),
) -> Result<Chart<'a, DB>, PlotError> {
    ChartBuilder::on(root)
        .caption(f.title, ("sans-serif", 20))
        .margin(12)
        .x_label_area_size(42)
        .y_label_area_size(64)
        .build_cartesian_2d(xs.0..xs.1, ys.0..ys.1)
        .map_err(err)
}

fn draw_lines<DB: DrawingBackend>(root: DrawingArea<DB, Shift>, f: &Figure) -> Result<(), PlotError> {
    let placed = side_by_side(f);
    let categories = placed.as_ref().map_or(0, |(l, _)| l.len());
    let f = &match &placed {
        Some((lines, x_label)) => Figure { lines, x_label, ..*f },
        None => *f,
    };
    root.fill(&WHITE).map_err(err)?;
    let (area, foot) = root.split_vertically(SIZE.1 - foot_height(f.note));
    let (xs, ys, position) = axes(&area, f)?;
    let mut chart = build(&area, f, xs, ys)?;
    // Swarm sizes and times are whole numbers: "550", not "550.0".
    // Side by side, only the lines' numbers.
    let x_tick = |x: &f64| {
        let t = format!("{x:.2}");
        let t = t.trim_end_matches('0').trim_end_matches('.').to_string();
        let numbered = x.fract() == 0.0 && *x >= 1.0 && *x <= categories as f64;
        if categories > 0 && !numbered { String::new() } else { t }
    };
    // Over a span of more than 10 the y ticks are whole numbers too.
    let whole = ys.1 - ys.0 > 10.0;
    let y_tick = |y: &f64| match format!("{y:.0}") {
        t if whole && t == "-0" => "0".to_string(),
        t if whole => t,
        _ => <RangedCoordf64 as ValueFormatter<f64>>::format(y),
    };
    let mut mesh = chart.configure_mesh();
    if categories > 0 {
        mesh.x_labels(categories + 2);
    }
    mesh.x_desc(f.x_label)
        .y_desc(f.y_label)
        .x_label_formatter(&x_tick)
        .y_label_formatter(&y_tick)
        .label_style(("sans-serif", 14))
        .draw()
        .map_err(err)?;
    for (k, l) in f.lines.iter().enumerate() {
        let c = COLOURS[k % COLOURS.len()];
        if !l.raw.is_empty() {
            chart.draw_series(LineSeries::new(l.raw.iter().copied(), c.mix(0.3).stroke_width(1))).map_err(err)?;
        }
        if let Some(band) = band(f, l) {
            chart.draw_series(std::iter::once(Polygon::new(band, c.mix(0.15).filled()))).map_err(err)?;
        }
        for s in seeds(f, l) {
            if f.error_bars {
                chart.draw_series(s.into_iter().map(|p| Circle::new(p, 3, c.stroke_width(1)))).map_err(err)?;
            } else {
                chart.draw_series(LineSeries::new(s, c.mix(0.45).stroke_width(1))).map_err(err)?;
            }
        }
        chart
            .draw_series(LineSeries::new(means(l), c.stroke_width(2)))
            .map_err(err)?
            .label(l.label.clone())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2)));
        if f.error_bars {
            let bar = |(x, lo, m, hi)| ErrorBar::new_vertical(x, lo, m, hi, c.filled(), 8);
            chart.draw_series(bars(f, l).into_iter().map(bar)).map_err(err)?;
            chart.draw_series(means(l).into_iter().map(|p| Circle::new(p, 3, c.filled()))).map_err(err)?;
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
    let font = ("sans-serif", 13).into_font().color(&RGBColor(0x44, 0x44, 0x44));
    for (k, line) in foot_lines(f.note).iter().enumerate() {
        foot.draw_text(line, &font, (14, 2 + FOOT_LINE as i32 * k as i32)).map_err(err)?;
    }
    root.present().map_err(err)
}

type Chart<'a, DB> = ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// The paper's marks: dark grey, each line with its own dash pattern.
const PAPER: RGBColor = RGBColor(0x55, 0x55, 0x55);
const DASHES: [(i32, i32); 4] = [(10, 4), (2, 3), (5, 5), (1, 7)];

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

/// Where the legend hides nothing drawn: the first place of [`CANDIDATES`]
/// that covers no drawn point. If every one covers some, the y range grows
/// upward to leave room above everything, legend top left, but never past
/// `top` (a share's 1): there the place covering the fewest points.
fn legend_position<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    f: &Figure,
    xs: (f64, f64),
    ys: &mut (f64, f64),
    top: Option<f64>,
) -> Result<SeriesLabelPosition, PlotError> {
    // The plotting area's size, from a chart drawn nowhere.
    let (w, h) = root.dim_in_pixel();
    let mut buf = vec![0u8; (w * h * 3) as usize];
    let area = {
        let scratch = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
        let chart = build(&scratch, f, xs, *ys)?;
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
    let points = coords(f, xs);
    let to_px = |(x, y): (f64, f64), ys: (f64, f64)| {
        let px = (x - xs.0) / (xs.1 - xs.0) * f64::from(area.0);
        let py = (ys.1 - y) / (ys.1 - ys.0) * f64::from(area.1);
        (px, py)
    };
    let covered = |pos: &SeriesLabelPosition, ys: (f64, f64)| {
        let (lx, ly) = legend_corner(pos, legend, area);
        let (lx, ly) = (f64::from(lx) - 4.0, f64::from(ly) - 4.0);
        let (rx, ry) = (lx + f64::from(legend.0) + 8.0, ly + f64::from(legend.1) + 8.0);
        points
            .iter()
            .filter(|&&p| {
                let (x, y) = to_px(p, ys);
                x >= lx && x <= rx && y >= ly && y <= ry
            })
            .count()
    };
    if let Some(pos) = CANDIDATES.iter().find(|p| covered(p, *ys) == 0) {
        return Ok(pos.clone());
    }
    // Room above the data: the data keep the lower part of the area.
    let share = f64::from(legend.1 + 14) / f64::from(area.1.max(1));
    let grown = ys.0 + (ys.1 - ys.0) / (1.0 - share);
    if share < 0.6 && top.is_none_or(|t| grown <= t) {
        ys.1 = grown;
        return Ok(SeriesLabelPosition::UpperLeft);
    }
    if let Some(t) = top.filter(|t| *t > ys.1) {
        ys.1 = t;
        if let Some(pos) = CANDIDATES.iter().find(|p| covered(p, *ys) == 0) {
            return Ok(pos.clone());
        }
    }
    let best = CANDIDATES.iter().min_by_key(|p| covered(p, *ys)).cloned();
    Ok(best.unwrap_or(SeriesLabelPosition::UpperLeft))
}

#[cfg(test)]
#[path = "lines_tests.rs"]
mod tests;
