//! Per-node random streams. Every random draw in a run comes from a stream
//! identified by (seed, node id, purpose), so a node's draws do not depend on
//! how many other nodes exist, on event interleaving elsewhere, or on the
//! thread count.

use rand_pcg::Pcg64Mcg;

/// What a stream is used for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u64)]
pub enum Stream {
    /// Initial position and velocity.
    Placement = 1,
    /// The node's protocol (jitter, start times).
    Protocol = 2,
    /// Fading draws of packets this node receives.
    Channel = 3,
    /// Endpoints and phase of data flow `id` (the id is the flow's).
    Traffic = 4,
    /// The node pairs on which route reachability is measured.
    Reachability = 5,
    /// The node's MAC backoff draws (both interfaces).
    Mac = 6,
    /// The targets fault `id` draws (the id is the fault's index).
    Fault = 7,
}

/// The SplitMix64 finaliser: a well-mixed 64-bit hash of `z`.
pub fn splitmix64(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// The random stream of `node` for `purpose` under `seed`.
pub fn node_stream(seed: u64, node: u32, purpose: Stream) -> Pcg64Mcg {
    let a = splitmix64(seed ^ splitmix64(u64::from(node) ^ ((purpose as u64) << 40)));
    let b = splitmix64(a ^ 0x5851_f42d_4c95_7f2d);
    Pcg64Mcg::new((u128::from(a) << 64) | u128::from(b))
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::RngExt;

    #[test]
    fn streams_are_distinct_and_reproducible() {
        let draw = |s, n, p| node_stream(s, n, p).random::<u64>();
        assert_eq!(draw(1, 5, Stream::Channel), draw(1, 5, Stream::Channel));
        assert_ne!(draw(1, 5, Stream::Channel), draw(1, 6, Stream::Channel));
        assert_ne!(draw(1, 5, Stream::Channel), draw(2, 5, Stream::Channel));
        assert_ne!(draw(1, 5, Stream::Channel), draw(1, 5, Stream::Protocol));
    }
}
