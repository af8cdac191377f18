//! Trajectory panels: every snapshot's UAVs as dots coloured by cluster head,
//! with the obstacle, on equal axes.

use std::path::PathBuf;

use plotters::coord::Shift;
use plotters::prelude::*;

use super::{COLOURS, Panel, PlotError, err, fonts, range};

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
