//! The binary playback stream inside view.html.
//!
//! Sections follow one another, each padded to a multiple of 4 bytes, all
//! little-endian, frame-major (`f * n + i`):
//!
//! | section | type | value |
//! |---|---|---|
//! | `x`, `y` | i32 | position, decimetres |
//! | `head`, `leader` | u32 | node id + 1 (0: none) |
//! | `vx`, `vy` | i16 | velocity, cm/s |
//! | `neighbours` | u16 | symmetric short-radio neighbours |
//! | `role` | u8 | 0 flat, 1 unclustered, 2 member, 3 head |
//! | `level` | u8 | social level (255: unassigned) |
//! | `links` | u32 pairs | per link snapshot, short then long: `a` as the step from the previous pair's `a`, then `b - a` |
//!
//! Every per-node section except the velocities holds, from the second
//! frame on, the difference (wrapping) from the same node's value one frame
//! earlier: most of them are zero, and gzip then shrinks them to almost
//! nothing. The page adds them back up. [`decode`] is the reference reader.

use std::io::{Read, Write};

use flate2::Compression;
use flate2::read::GzDecoder;
use flate2::write::GzEncoder;

use crate::run::{Frames, LinkFrame, NONE};

/// Position quantum, m.
pub const POSITION_STEP_M: f64 = 0.1;
/// Velocity quantum, m/s.
pub const VELOCITY_STEP_MPS: f64 = 0.01;

/// The per-node sections, in order, with their element sizes.
pub const SECTIONS: [(&str, usize); 9] = [
    ("x", 4),
    ("y", 4),
    ("head", 4),
    ("leader", 4),
    ("vx", 2),
    ("vy", 2),
    ("neighbours", 2),
    ("role", 1),
    ("level", 1),
];

fn quantise(v: f64, step: f64, max: f64) -> f64 {
    (v / step).round().clamp(-max, max)
}

fn id_code(id: u32) -> u32 {
    if id == NONE { 0 } else { id + 1 }
}

/// The per-node values of the frames, as the sections hold them before
/// delta coding.
fn columns(f: &Frames) -> [Vec<u32>; 9] {
    let q = |v: f64| quantise(v, POSITION_STEP_M, f64::from(i32::MAX)) as i32 as u32;
    let qv = |v: f64| quantise(v, VELOCITY_STEP_MPS, f64::from(i16::MAX)) as i16 as u16 as u32;
    [
        f.pos.iter().map(|p| q(p[0])).collect(),
        f.pos.iter().map(|p| q(p[1])).collect(),
        f.head.iter().map(|&h| id_code(h)).collect(),
        f.leader.iter().map(|&h| id_code(h)).collect(),
        f.vel.iter().map(|v| qv(v[0])).collect(),
        f.vel.iter().map(|v| qv(v[1])).collect(),
        f.neighbours.iter().map(|&k| u32::from(k)).collect(),
        f.role.iter().map(|&r| u32::from(r)).collect(),
        f.level.iter().map(|&l| u32::from(l)).collect(),
    ]
}

fn pad(out: &mut Vec<u8>) {
    while out.len() % 4 != 0 {
        out.push(0);
    }
}

/// The stream of `frames` and `links`, before compression.
pub fn raw(frames: &Frames, links: &[LinkFrame]) -> Vec<u8> {
    let n = frames.n;
    let mut out = Vec::new();
    for ((name, size), col) in SECTIONS.iter().zip(columns(frames)) {
        let mask: u32 = if *size == 4 { u32::MAX } else { (1u32 << (8 * size)) - 1 };
        // Velocities are not delta coded: they change every frame.
        let delta = !name.starts_with('v');
        for (k, &v) in col.iter().enumerate() {
            let prev = if delta && k >= n { col[k - n] } else { 0 };
            let d = v.wrapping_sub(prev) & mask;
            out.extend_from_slice(&d.to_le_bytes()[..*size]);
        }
        pad(&mut out);
    }
    for l in links {
        for pairs in [&l.short, &l.long] {
            let mut last_a = 0;
            for &(a, b) in pairs.iter() {
                out.extend_from_slice(&(a - last_a).to_le_bytes());
                out.extend_from_slice(&(b - a).to_le_bytes());
                last_a = a;
            }
        }
    }
    out
}

/// `raw` compressed with gzip.
pub fn compress(raw: &[u8]) -> Vec<u8> {
    let mut gz = GzEncoder::new(Vec::new(), Compression::best());
    gz.write_all(raw).expect("writing to memory");
    gz.finish().expect("writing to memory")
}

/// Reads a stream back (gzip-compressed) into frames and links, given the
/// frame times and each link snapshot's time and pair counts: the inverse
/// of [`raw`] up to quantisation. Roles-less frames read back with their
/// derived roles. For tests and as the format's reference.
pub fn decode(
    gz: &[u8],
    n: usize,
    times: &[f64],
    link_counts: &[(f64, usize, usize)],
) -> Result<(Frames, Vec<LinkFrame>), String> {
    let mut raw = Vec::new();
    GzDecoder::new(gz).read_to_end(&mut raw).map_err(|e| e.to_string())?;
    let len = n * times.len();
    let mut at = 0usize;
    let mut cols: Vec<Vec<u32>> = Vec::new();
    for (name, size) in SECTIONS {
        let bytes = raw.get(at..at + len * size).ok_or("the stream is shorter than its frames")?;
        let mut col: Vec<u32> = bytes
            .chunks_exact(size)
            .map(|c| {
                let mut b = [0u8; 4];
                b[..size].copy_from_slice(c);
                u32::from_le_bytes(b)
            })
            .collect();
        let mask: u32 = if size == 4 { u32::MAX } else { (1u32 << (8 * size)) - 1 };
        if !name.starts_with('v') {
            for k in n..len {
                col[k] = col[k].wrapping_add(col[k - n]) & mask;
            }
        }
        cols.push(col);
        at += (len * size).div_ceil(4) * 4;
    }
    let pos_m = |v: u32| f64::from(v as i32) * POSITION_STEP_M;
    let vel_m = |v: u32| f64::from(v as u16 as i16) * VELOCITY_STEP_MPS;
    let id = |v: u32| if v == 0 { NONE } else { v - 1 };
    let frames = Frames {
        n,
        times: times.to_vec(),
        pos: (0..len).map(|k| [pos_m(cols[0][k]), pos_m(cols[1][k])]).collect(),
        head: cols[2].iter().map(|&v| id(v)).collect(),
        leader: cols[3].iter().map(|&v| id(v)).collect(),
        vel: (0..len).map(|k| [vel_m(cols[4][k]), vel_m(cols[5][k])]).collect(),
        neighbours: cols[6].iter().map(|&v| v as u16).collect(),
        role: cols[7].iter().map(|&v| v as u8).collect(),
        level: cols[8].iter().map(|&v| v as u8).collect(),
        has_roles: true,
    };
    let mut links = Vec::new();
    let mut word = || -> Result<u32, String> {
        let b = raw.get(at..at + 4).ok_or("the stream is shorter than its links")?;
        at += 4;
        Ok(u32::from_le_bytes(b.try_into().expect("4 bytes")))
    };
    for &(time, short, long) in link_counts {
        let mut frame = LinkFrame { time, ..LinkFrame::default() };
        for (count, pairs) in [(short, &mut frame.short), (long, &mut frame.long)] {
            let mut a = 0;
            for _ in 0..count {
                a += word()?;
                let b = a + word()?;
                pairs.push((a, b));
            }
        }
        links.push(frame);
    }
    Ok((frames, links))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::run::{NO_LEVEL, role};

    fn frames() -> Frames {
        Frames {
            n: 3,
            times: vec![0.0, 5.0],
            pos: vec![[0.04, -1.0], [14000.0, 250.26], [-3.3, 9.9], [1.0, -2.0], [14000.5, 250.0], [-3.3, 9.9]],
            vel: vec![[0.0, 0.0], [12.345, -0.5], [-19.99, 3.0], [1.0, 0.0], [12.0, -0.5], [0.0, 0.0]],
            role: vec![role::UNCLUSTERED, role::HEAD, role::MEMBER, role::MEMBER, role::HEAD, role::MEMBER],
            head: vec![NONE, 1, 1, 1, 1, 1],
            leader: vec![NONE, 2, 2, 2, 2, 2],
            level: vec![NO_LEVEL, 1, 0, 2, 1, 0],
            neighbours: vec![0, 1, 1, 2, 2, 1],
            has_roles: true,
        }
    }

    #[test]
    fn a_stream_reads_back_to_its_frames_and_links() {
        let f = frames();
        let links = vec![LinkFrame { time: 5.0, short: vec![(0, 1), (0, 2), (1, 2)], long: vec![(1, 2)] }];
        let gz = compress(&raw(&f, &links));
        let (g, l) = decode(&gz, 3, &f.times, &[(5.0, 3, 1)]).unwrap();
        assert_eq!(l, links);
        for (a, b) in f.pos.iter().zip(&g.pos) {
            assert!((a[0] - b[0]).abs() <= 0.05 + 1e-9 && (a[1] - b[1]).abs() <= 0.05 + 1e-9, "{a:?} {b:?}");
        }
        for (a, b) in f.vel.iter().zip(&g.vel) {
            assert!((a[0] - b[0]).abs() <= 0.005 + 1e-9 && (a[1] - b[1]).abs() <= 0.005 + 1e-9, "{a:?} {b:?}");
        }
        assert_eq!(
            (g.role, g.head, g.leader, g.level, g.neighbours),
            (f.role, f.head, f.leader, f.level, f.neighbours)
        );
    }

    #[test]
    fn unchanged_values_are_coded_as_zero_differences() {
        let mut f = frames();
        let first = f.pos[..3].to_vec();
        f.pos[3..].copy_from_slice(&first);
        let r = raw(&f, &[]);
        let n = f.n;
        // The second frame of x: three zero i32s.
        assert_eq!(&r[4 * n..8 * n], &[0u8; 12]);
        assert_ne!(&r[..4 * n], &[0u8; 12]);
    }

    #[test]
    fn a_short_stream_is_an_error_not_a_panic() {
        let gz = compress(&raw(&frames(), &[]));
        assert!(decode(&gz, 4, &[0.0, 5.0], &[]).is_err());
        assert!(decode(&gz, 3, &[0.0, 5.0], &[(5.0, 10, 0)]).is_err());
        assert!(decode(b"not gzip", 3, &[0.0], &[]).is_err());
    }
}
