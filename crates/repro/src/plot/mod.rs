//! Drawing with plotters, as SVG and PNG: line charts of a value over seeds
//! (`lines.rs`: its spread as error bars against N or a band against time,
//! each seed's value where there are few) and trajectory panels coloured by
//! cluster (`trajectories.rs`).

use std::sync::Once;

use plotters::prelude::*;

use crate::stats::Estimate;

mod lines;
mod trajectories;

pub use lines::{Domain, Drawn, Figure, drawn, lines};
pub use trajectories::trajectories;

/// A point of a line: its x and the estimate over seeds there.
#[derive(Debug, Clone, PartialEq)]
pub struct Point {
    /// N, or the time in s.
    pub x: f64,
    /// Mean and spread over seeds.
    pub est: Estimate,
}

/// One drawn line: its legend label and points.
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
    pub points: Vec<Point>,
    /// The mean of the unsmoothed samples, drawn faint under a smoothed
    /// line (empty if the line is not smoothed).
    pub raw: Vec<(f64, f64)>,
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

const SIZE: (u32, u32) = (900, 580);

fn fonts() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        let font: &'static [u8] = include_bytes!("../../fonts/DejaVuSans.ttf");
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

/// The smallest and largest finite value, padded by 5 % ((0, 1) if none).
fn range(it: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) =
        it.filter(|v| v.is_finite()).fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| (a.min(v), b.max(v)));
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    let pad = ((hi - lo) * 0.05).max(hi.abs() * 0.01).max(1e-9);
    (lo - pad, hi + pad)
}
