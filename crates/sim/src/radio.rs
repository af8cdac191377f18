//! Link models of the two channels and packet airtime.
//!
//! `fading` is the paper's model (Section III-A): received power
//! `P = P0 Gtx Grx (lambda / 4 pi d)^2 |h|^2` with `|h|^2 ~ Gamma(m, 1/m)`
//! (unit mean), and a link when `P >= tau` (the paper prints `<=`, which
//! would link the far nodes; docs/model.md, "Link models"). Choosing `tau` so that the fading-free range is `range_m` = R
//! reduces the condition to `|h|^2 >= (d / R)^2`, so P0, the gains and the
//! wavelength drop out. One independent draw per packet and receiver.

use rand::Rng;
use rand_distr::{Distribution, Gamma};

use binc_proto::SimDuration;

use crate::config::{ChannelConfig, LinkModel};

/// A channel's link decision and airtime.
#[derive(Debug, Clone)]
pub struct ChannelModel {
    model: LinkModel,
    range: f64,
    shape: f64,
    gamma: Gamma<f64>,
    reach: f64,
    bits_per_us: f64,
    frame_overhead_bytes: u32,
}

impl ChannelModel {
    /// Builds the model of one channel.
    pub fn new(c: &ChannelConfig) -> Self {
        let reach = match c.model {
            LinkModel::Disk => c.range_m,
            LinkModel::Fading => c.range_m * fading_reach_factor(c.fading_m, c.fading_min_probability),
        };
        ChannelModel {
            model: c.model,
            range: c.range_m,
            shape: c.fading_m,
            gamma: Gamma::new(c.fading_m, 1.0 / c.fading_m).expect("validated shape"),
            reach,
            bits_per_us: c.bitrate_bps / 1e6,
            frame_overhead_bytes: c.frame_overhead_bytes,
        }
    }

    /// Nominal (fading-free) range R, m.
    pub fn range(&self) -> f64 {
        self.range
    }

    /// Distance beyond which no reception is attempted, m: R for `disk`, and
    /// for `fading` where the reception probability falls below
    /// `fading_min_probability`.
    pub fn reach(&self) -> f64 {
        self.reach
    }

    /// The longest distance at which a packet is received with probability
    /// at least `p` (0 < p <= 1), m: R for `disk`.
    pub fn range_for_probability(&self, p: f64) -> f64 {
        match self.model {
            LinkModel::Disk => self.range,
            LinkModel::Fading => (self.range * fading_reach_factor(self.shape, p)).min(self.reach),
        }
    }

    /// Probability that a packet is received at distance `d`.
    pub fn reception_probability(&self, d: f64) -> f64 {
        match self.model {
            LinkModel::Disk => f64::from(u8::from(d <= self.range)),
            LinkModel::Fading => {
                if d > self.reach {
                    0.0
                } else {
                    let x = (d / self.range).powi(2);
                    gamma_q(self.shape, self.shape * x)
                }
            }
        }
    }

    /// Decides whether one packet is received at distance `d`, drawing the
    /// fading from the receiver's own stream.
    pub fn receives<R: Rng + ?Sized>(&self, d: f64, rng: &mut R) -> bool {
        match self.model {
            LinkModel::Disk => d <= self.range,
            LinkModel::Fading => {
                if d > self.reach {
                    return false;
                }
                let h2 = self.gamma.sample(rng);
                h2 >= (d / self.range).powi(2)
            }
        }
    }

    /// Time on air of a packet of `bytes` (plus the frame overhead).
    pub fn airtime(&self, bytes: usize) -> SimDuration {
        self.mac_airtime(bytes + self.frame_overhead_bytes as usize)
    }

    /// Time on air of `bytes` as they are (a MAC frame with no IP or UDP
    /// header, such as an ACK), at least 1 us.
    pub fn mac_airtime(&self, bytes: usize) -> SimDuration {
        let bits = bytes as f64 * 8.0;
        SimDuration(((bits / self.bits_per_us).ceil() as u64).max(1))
    }
}

/// The factor k such that P(reception at k R) = `p_min`.
fn fading_reach_factor(m: f64, p_min: f64) -> f64 {
    // P(|h|^2 >= x) = Q(m, m x) is decreasing in x; bisect on x.
    let (mut lo, mut hi) = (0.0f64, 1.0f64);
    while gamma_q(m, m * hi) > p_min {
        hi *= 2.0;
    }
    for _ in 0..100 {
        let mid = 0.5 * (lo + hi);
        if gamma_q(m, m * mid) > p_min {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    hi.sqrt()
}

/// ln Gamma(x) for x > 0 (Lanczos approximation, g = 7, 9 terms).
fn ln_gamma(x: f64) -> f64 {
    const G: f64 = 7.0;
    const C: [f64; 9] = [
        0.999_999_999_999_809_9,
        676.520_368_121_885_1,
        -1_259.139_216_722_402_8,
        771.323_428_777_653_1,
        -176.615_029_162_140_6,
        12.507_343_278_686_905,
        -0.138_571_095_265_720_12,
        9.984_369_578_019_572e-6,
        1.505_632_735_149_311_6e-7,
    ];
    if x < 0.5 {
        // Reflection.
        let pi = std::f64::consts::PI;
        return (pi / (pi * x).sin()).ln() - ln_gamma(1.0 - x);
    }
    let x = x - 1.0;
    let mut a = C[0];
    let t = x + G + 0.5;
    for (i, c) in C.iter().enumerate().skip(1) {
        a += c / (x + i as f64);
    }
    0.5 * (2.0 * std::f64::consts::PI).ln() + (x + 0.5) * t.ln() - t + a.ln()
}

/// Regularised upper incomplete gamma Q(a, x) = Gamma(a, x) / Gamma(a).
fn gamma_q(a: f64, x: f64) -> f64 {
    if x <= 0.0 {
        return 1.0;
    }
    let prefix = (-x + a * x.ln() - ln_gamma(a)).exp();
    if x < a + 1.0 {
        // Series for P(a, x).
        let (mut sum, mut term, mut n) = (1.0 / a, 1.0 / a, a);
        for _ in 0..1000 {
            n += 1.0;
            term *= x / n;
            sum += term;
            if term.abs() < sum.abs() * 1e-16 {
                break;
            }
        }
        (1.0 - sum * prefix).clamp(0.0, 1.0)
    } else {
        // Continued fraction for Q(a, x) (modified Lentz).
        let tiny = 1e-300;
        let mut b = x + 1.0 - a;
        let mut c = 1.0 / tiny;
        let mut d = 1.0 / b;
        let mut h = d;
        for i in 1..1000 {
            let an = -(i as f64) * (i as f64 - a);
            b += 2.0;
            d = an * d + b;
            if d.abs() < tiny {
                d = tiny;
            }
            c = b + an / c;
            if c.abs() < tiny {
                c = tiny;
            }
            d = 1.0 / d;
            let delta = d * c;
            h *= delta;
            if (delta - 1.0).abs() < 1e-16 {
                break;
            }
        }
        (prefix * h).clamp(0.0, 1.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::{Config, ScenarioKind};
    use crate::rng::{Stream, node_stream};

    fn channel(model: LinkModel, m: f64) -> ChannelModel {
        let mut c = Config::builtin(ScenarioKind::Straight).radio.short;
        c.model = model;
        c.fading_m = m;
        ChannelModel::new(&c)
    }

    #[test]
    fn incomplete_gamma_known_values() {
        // m = 1: Q(1, x) = exp(-x).
        for x in [0.1, 1.0, 3.0, 10.0] {
            assert!((gamma_q(1.0, x) - (-x).exp()).abs() < 1e-12, "x {x}");
        }
        // m = 2: Q(2, x) = exp(-x) (1 + x).
        for x in [0.5, 2.0, 8.0] {
            assert!((gamma_q(2.0, x) - (-x).exp() * (1.0 + x)).abs() < 1e-12);
        }
        assert!((ln_gamma(5.0) - 24f64.ln()).abs() < 1e-12);
        assert!((ln_gamma(0.5) - std::f64::consts::PI.sqrt().ln()).abs() < 1e-12);
    }

    #[test]
    fn disk_is_sharp() {
        let c = channel(LinkModel::Disk, 2.0);
        let mut rng = node_stream(1, 0, Stream::Channel);
        assert!(c.receives(200.0, &mut rng));
        assert!(!c.receives(200.001, &mut rng));
        assert_eq!(c.reach(), 200.0);
    }

    /// Empirical reception rates of the fading model match its analytic
    /// probability at several distances, and the fading-free range is R:
    /// at d = R the mean received power equals the sensitivity.
    #[test]
    fn fading_range_statistics_match_configured_range() {
        for m in [1.0, 2.0, 4.0] {
            let c = channel(LinkModel::Fading, m);
            let mut rng = node_stream(7, 3, Stream::Channel);
            for d in [50.0, 150.0, 200.0, 260.0, 350.0] {
                let trials = 40_000;
                let hits = (0..trials).filter(|_| c.receives(d, &mut rng)).count();
                let got = hits as f64 / trials as f64;
                let want = c.reception_probability(d);
                let sigma = (want * (1.0 - want) / trials as f64).sqrt();
                assert!((got - want).abs() <= 5.0 * sigma + 1e-4, "m {m} d {d}: got {got}, want {want}");
            }
            // At d = R the condition is |h|^2 >= 1 = its mean.
            let want = gamma_q(m, m);
            assert!((c.reception_probability(200.0) - want).abs() < 1e-12);
            // Reception gets less likely with distance.
            assert!(c.reception_probability(100.0) > c.reception_probability(200.0));
            assert!(c.reception_probability(200.0) > c.reception_probability(300.0));
            // The search reach is where the probability hits the floor.
            assert!((c.reception_probability(c.reach() * 0.999999) - 1e-6).abs() < 1e-7);
        }
    }

    /// The distance of probability p inverts the reception probability,
    /// and the disk channel's is R whatever p.
    #[test]
    fn range_for_probability_inverts_reception_probability() {
        for m in [1.0, 2.0, 4.0] {
            let c = channel(LinkModel::Fading, m);
            for p in [0.1, 0.5, 0.9] {
                let d = c.range_for_probability(p);
                assert!((c.reception_probability(d) - p).abs() < 1e-9, "m {m} p {p}: d {d}");
            }
            assert!(c.range_for_probability(0.5) < c.range_for_probability(0.1));
        }
        // m = 2, p = 0.5: exp(-2x)(1 + 2x) = 0.5 at x = 0.8392, d = 0.9161 R.
        let d = channel(LinkModel::Fading, 2.0).range_for_probability(0.5);
        assert!((d - 183.2).abs() < 0.1, "{d}");
        assert_eq!(channel(LinkModel::Disk, 2.0).range_for_probability(0.5), 200.0);
    }

    #[test]
    fn airtime_counts_frame_overhead() {
        let c = channel(LinkModel::Disk, 2.0);
        // (32 + 56) bytes at 2 Mbit/s = 352 us.
        assert_eq!(c.airtime(32), SimDuration(352));
    }
}
