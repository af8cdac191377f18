use super::*;
use crate::plot::Point;
use crate::stats::{bare, estimate};

fn line(name: &str, n: Option<u32>, points: Vec<Point>) -> Line {
    Line { label: name.into(), series: name.into(), scenario: String::new(), y: 0, n, points, raw: Vec::new() }
}

fn at(x: f64, values: &[f64]) -> Point {
    Point { x, est: estimate(values).unwrap() }
}

fn figure<'a>(lines: &'a [Line], refs: &'a [Reference], error_bars: bool, domain: Domain) -> Figure<'a> {
    Figure { title: "T", x_label: "x", y_label: "y", lines, refs, error_bars, domain, note: "note" }
}

fn scratch(name: &str) -> (PathBuf, [PathBuf; 2]) {
    let dir = std::env::temp_dir().join(format!("binc-plot-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let files = [dir.join("t.svg"), dir.join("t.png")];
    (dir, files)
}

fn svg_texts(svg: &str) -> Vec<String> {
    svg.split("<text")
        .filter_map(|t| t.split('>').nth(1))
        .map(|t| t.split('<').next().unwrap_or("").trim().to_string())
        .collect()
}

#[test]
fn swarm_sizes_are_labelled_as_whole_numbers() {
    let (dir, files) = scratch("ticks");
    let points = [520.0, 640.0, 760.0, 880.0, 1000.0].iter().map(|&n| at(n, &[n / 100.0 - 0.5, n / 100.0 + 0.5]));
    let lines = [line("A", None, points.collect())];
    super::lines(&files, &Figure { x_label: "Number of UAVs", ..figure(&lines, &[], true, Domain::Real) }).unwrap();
    let ticks = svg_texts(&std::fs::read_to_string(&files[0]).unwrap());
    assert!(ticks.iter().any(|t| *t == "600" || *t == "700"), "whole-number ticks: {ticks:?}");
    assert!(!ticks.iter().any(|t| t.ends_with("50.0") || t.ends_with("00.0")), "no '550.0': {ticks:?}");
    assert!(ticks.iter().any(|t| t == "note"), "the footnote is drawn: {ticks:?}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn the_papers_values_are_drawn_and_in_the_legend() {
    let (dir, files) = scratch("paper");
    let points = vec![at(0.0, &[10900.0, 11100.0]), at(600.0, &[5650.0, 5750.0]), at(1200.0, &[5800.0, 6400.0])];
    let lines = [line("BINC", Some(520), points)];
    let refs = [
        Reference::Line { label: "5,565 m".into(), y: 5565.0, x: None },
        Reference::Line { label: "first minute".into(), y: 9000.0, x: Some([0.0, 60.0]) },
        Reference::Point { label: "at N = 520".into(), x: 600.0, y: 8000.0 },
    ];
    super::lines(&files, &figure(&lines, &refs, false, Domain::Real)).unwrap();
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
    super::lines(&files, &figure(&lines, &[], false, Domain::Real)).unwrap();
    let svg = std::fs::read_to_string(&files[0]).unwrap();
    assert!(!svg.contains("paper:") && !svg.contains("#555555"));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn the_legend_goes_where_it_hides_no_line() {
    // Lines fill the upper left: the legend must not be placed there.
    let points = |hi: bool| {
        (0..=10).map(move |k| Point { x: f64::from(k), est: bare(if hi == (k < 5) { 10.0 } else { 1.0 }, 1) })
    };
    let lines = [line("A", None, points(true).collect())];
    let f = figure(&lines, &[], false, Domain::Real);
    let mut buf = vec![0u8; (SIZE.0 * SIZE.1 * 3) as usize];
    let root = BitMapBackend::with_buffer(&mut buf, SIZE).into_drawing_area();
    fonts();
    let mut ys = (0.0, 10.5);
    let pos = legend_position(&root, &f, (0.0, 10.0), &mut ys, None).unwrap();
    assert!(!matches!(pos, SeriesLabelPosition::UpperLeft), "{pos:?}");
    assert_eq!(ys, (0.0, 10.5), "a free corner needs no room");
    // Lines in every corner and the middle: room is made above them.
    let flat = (0..=10).map(|k| Point { x: f64::from(k), est: bare(5.0, 1) }).collect();
    let lines =
        [line("A", None, points(true).collect()), line("B", None, points(false).collect()), line("C", None, flat)];
    let f = Figure { lines: &lines, ..f };
    let pos = legend_position(&root, &f, (0.0, 10.0), &mut ys, None).unwrap();
    assert!(matches!(pos, SeriesLabelPosition::UpperLeft) && ys.1 > 11.0, "{pos:?} {ys:?}");
    // A share's axis never grows past 1 to make room.
    let mut ys = (0.0, 1.0);
    let scaled: Vec<Line> = lines
        .iter()
        .map(|l| Line {
            points: l.points.iter().map(|p| Point { x: p.x, est: bare(p.est.mean / 10.0, 1) }).collect(),
            ..l.clone()
        })
        .collect();
    legend_position(&root, &Figure { lines: &scaled, ..f }, (0.0, 10.0), &mut ys, Some(1.0)).unwrap();
    assert_eq!(ys, (0.0, 1.0));
}

/// Two seeds of shares at every point, some at 0 and 1, as a quick
/// reproduction makes them: a Student's t interval would reach far beyond.
fn two_seed_shares() -> Vec<Line> {
    let sweep = [(520.0, [0.4, 0.646]), (640.0, [0.0, 1.0]), (760.0, [0.95, 1.0]), (880.0, [0.0, 0.02])];
    vec![
        line("A", None, sweep.iter().map(|(x, v)| at(*x, v)).collect()),
        line("B", None, sweep.iter().map(|(x, v)| at(*x, &[1.0 - v[0], 1.0 - v[1]])).collect()),
    ]
}

#[test]
fn a_share_panel_of_two_seeds_draws_nothing_outside_0_1() {
    let sweep = two_seed_shares();
    let time: Vec<Line> = sweep.iter().map(|l| Line { raw: means(l), n: Some(520), ..l.clone() }).collect();
    let refs = [Reference::Line { label: "paper".into(), y: 0.9, x: None }];
    for (lines, error_bars) in [(&sweep, true), (&time, false)] {
        let d = drawn(&figure(lines, &refs, error_bars, Domain::Share)).unwrap();
        assert!(0.0 <= d.ys.0 && d.ys.1 <= 1.0, "axis {:?}", d.ys);
        for (x, y) in &d.coords {
            assert!((0.0..=1.0).contains(y), "({x}, {y}) drawn outside [0, 1]");
        }
        // Bars, seeds and bands are all there to check.
        let seed_marks = d.coords.iter().filter(|c| c.1 == 0.646).count();
        assert!(seed_marks >= 2, "each seed's value is drawn (and the range's end)");
    }
}

#[test]
fn an_overhead_panel_has_no_negative_bound() {
    // Overhead of 2 seeds, one near 0: the range stays at or above 0, and
    // with 6 seeds the bootstrap interval does too.
    let two = line("OLSR", None, vec![at(520.0, &[0.01, 3.0]), at(1000.0, &[0.0, 5.0])]);
    let six = line("BINC", None, vec![at(520.0, &[0.0, 0.0, 0.1, 0.0, 4.0, 0.2]), at(1000.0, &[0.0; 6])]);
    let lines = [two, six];
    let d = drawn(&figure(&lines, &[], true, Domain::Real)).unwrap();
    assert_eq!(d.ys.0.max(0.0), 0.0);
    for (x, y) in &d.coords {
        assert!(*y >= 0.0, "({x}, {y}): a negative bound");
    }
    for p in lines.iter().flat_map(|l| &l.points) {
        assert!(p.est.lo >= 0.0 && p.est.lo <= p.est.mean && p.est.mean <= p.est.hi, "{:?}", p.est);
    }
}

#[test]
fn a_long_footnote_is_wrapped_into_lines_that_fit_and_keep_every_word() {
    let note = "Mean over 2 to 10 seeds; CLSR, BINC: bars: 95 % percentile bootstrap interval of the mean (2000 \
                resamples) over 10 seeds; OLSR (both radios): bars: range of 2 seeds (fewer than 5), each seed as points.";
    let lines = foot_lines(note);
    assert!(lines.len() >= 2, "{lines:?}");
    assert!(lines.iter().all(|l| l.len() <= FOOT_CHARS), "{lines:?}");
    assert_eq!(lines.join(" "), note);
    assert_eq!(foot_lines("note"), vec!["note".to_string()]);
}

#[test]
fn a_non_negative_panel_starts_its_axis_at_zero() {
    let points = vec![at(520.0, &[2.0, 2.2]), at(1000.0, &[1.5, 1.7])];
    let lines = [line("BINC", None, points)];
    let d = drawn(&figure(&lines, &[], true, Domain::Real)).unwrap();
    assert_eq!(d.ys.0, 0.0, "{:?}", d.ys);
    assert!(d.ys.1 > 2.2);
}

#[test]
fn lines_of_one_point_at_one_swarm_size_are_drawn_side_by_side() {
    let lines = [
        line("A", None, vec![at(520.0, &[1.0, 2.0])]),
        line("B", None, vec![]),
        line("C", None, vec![at(520.0, &[3.0, 4.0])]),
    ];
    let d = drawn(&figure(&lines, &[], true, Domain::Real)).unwrap();
    let xs: std::collections::BTreeSet<u64> = d.coords.iter().map(|c| c.0.to_bits()).collect();
    let xs: Vec<f64> = xs.into_iter().map(f64::from_bits).collect();
    assert_eq!(xs, vec![1.0, 2.0], "A at 1, C at 2, B (no point) left out");
    assert!(d.xs.0 < 1.0 && d.xs.1 > 2.0, "{:?}", d.xs);
    // Lines over several swarm sizes stay where they are.
    let sweep = [line("A", None, vec![at(520.0, &[1.0, 2.0]), at(640.0, &[1.0, 2.0])])];
    let d = drawn(&figure(&sweep, &[], true, Domain::Real)).unwrap();
    assert!(d.coords.iter().all(|c| c.0 >= 520.0 && c.0 <= 640.0));
}
