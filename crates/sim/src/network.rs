//! Building each node's protocol instance from the configuration.

use std::sync::Arc;

use binc_control::starling::StarlingLaw;
use binc_proto::binc::{Directory, Membership, Variant};
use binc_proto::law::{GroupLaw, NoGroupLaw};
use binc_proto::olsr::Interfaces;
use binc_proto::olsr::state::Hysteresis;
use binc_proto::{BeaconProtocol, Binc, BincParams, Olsr, OlsrParams, OlsrTiming, Protocol, SimDuration};

use crate::config::{Config, DirectoryMode, HysteresisMode, LinkModel, MembershipMode, OlsrInterfaces, ProtocolKind};
use crate::rng::{Stream, node_stream};

/// The protocol instance of node `id`, with its own random stream.
pub fn build_protocol(cfg: &Config, id: u32) -> Box<dyn Protocol> {
    let rng = node_stream(cfg.seed, id, Stream::Protocol);
    let binc = |variant: Variant| {
        // The baselines carry no formation data between heads: no group law.
        let law: Arc<dyn GroupLaw> = match variant {
            Variant::Binc => Arc::new(StarlingLaw(cfg.control.starling)),
            Variant::Holsr | Variant::Clsr => Arc::new(NoGroupLaw),
        };
        Box::new(Binc::new(id, BincParams { variant, ..binc_params(cfg) }, rng.clone(), law))
    };
    match cfg.network.protocol {
        ProtocolKind::Beacon => Box::new(BeaconProtocol::new(id, olsr_timing(cfg), rng)),
        ProtocolKind::Olsr => Box::new(Olsr::new(id, olsr_params(cfg), rng)),
        ProtocolKind::Binc => binc(Variant::Binc),
        ProtocolKind::Holsr => binc(Variant::Holsr),
        ProtocolKind::Clsr => binc(Variant::Clsr),
    }
}

/// The RFC 3626 timing from the `[network]` section, for every protocol.
pub fn olsr_timing(cfg: &Config) -> OlsrTiming {
    let n = &cfg.network;
    let s = SimDuration::from_secs_f64;
    OlsrTiming {
        hello_interval: s(n.hello_interval_s),
        tc_interval: s(n.tc_interval_s),
        neighb_hold: s(n.neighbour_hold_s),
        top_hold: s(n.topology_hold_s),
        dup_hold: s(n.duplicate_hold_s),
        max_jitter: s(n.hello_interval_s * n.max_jitter_fraction),
        willingness: n.willingness,
        hysteresis: [&cfg.radio.short, &cfg.radio.long].map(|c| {
            let on = match n.link_hysteresis {
                HysteresisMode::Off => false,
                HysteresisMode::On => true,
                HysteresisMode::Auto => c.model == LinkModel::Fading,
            };
            on.then_some(Hysteresis { high: n.hyst_threshold_high, low: n.hyst_threshold_low, scaling: n.hyst_scaling })
        }),
        ..OlsrTiming::default()
    }
}

/// Flat OLSR from the `[network]` section.
pub fn olsr_params(cfg: &Config) -> OlsrParams {
    let interfaces = match cfg.network.olsr_interfaces {
        OlsrInterfaces::Short => Interfaces::Short,
        OlsrInterfaces::Long => Interfaces::Long,
        OlsrInterfaces::Both => Interfaces::Both,
    };
    OlsrParams { timing: olsr_timing(cfg), interfaces, ..OlsrParams::default() }
}

/// Whether nodes have a second OLSR interface on the long radio, with its
/// own address (flat OLSR on both radios).
pub fn second_interfaces(cfg: &Config) -> bool {
    cfg.network.protocol == ProtocolKind::Olsr && cfg.network.olsr_interfaces == OlsrInterfaces::Both
}

/// HELLO intervals before the first clustering round: as many as a new
/// short link needs to be held (one without hysteresis, three with RFC
/// 3626's constants, six with HYST_SCALING 0.25), then two more, one for
/// the link to be symmetric both ways and one for degrees to be known two
/// hops away (docs/model.md, Clustering with size limitation).
pub fn election_hellos(cfg: &Config) -> u32 {
    let short = olsr_timing(cfg).hysteresis[0];
    short.map_or(1, |h| h.hellos_to_establish()) + 2
}

/// BINC timing from the `[network]` section (Table I).
pub fn binc_params(cfg: &Config) -> BincParams {
    let n = &cfg.network;
    let s = SimDuration::from_secs_f64;
    BincParams {
        timing: olsr_timing(cfg),
        c_hello_interval: s(n.c_hello_interval_s),
        htc_interval: s(n.htc_interval_s),
        htc_trigger: (n.htc_trigger_s > 0.0).then(|| s(n.htc_trigger_s)),
        cmn_interval: s(n.cmn_interval_s),
        membership: match n.binc_membership {
            MembershipMode::Paper => Membership::Paper,
            MembershipMode::Symmetric => Membership::Symmetric,
            MembershipMode::Links => Membership::Links,
        },
        directory: match n.binc_directory {
            DirectoryMode::Paper => Directory::Paper,
            DirectoryMode::Heard => Directory::Heard,
        },
        max_waiting_time: s(n.max_waiting_time_s),
        levels: n.binc_levels,
        election_delay: s(f64::from(election_hellos(cfg)) * n.hello_interval_s),
        destination: Some(glam::DVec2::from(cfg.mission.destination_m)),
        leader_margin_m: cfg.control.binc.leader_margin_m,
        ..BincParams::default()
    }
}
