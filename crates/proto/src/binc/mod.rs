//! BINC networking (Section IV-B): two-hop clusters around the
//! highest-degree node, shared with formation control; the fused message set
//! (BINC HELLO, C-HELLO, CMN, intra-cluster TC, HTC); clustering rounds and
//! maintenance (split, overlap, merge); hierarchical routing.
//!
//! Every node runs OLSR's link sensing, 2-hop set and MPR selection on the
//! short channel, from BINC HELLOs. Heads also run them on the long channel,
//! from C-HELLOs, and flood HTCs over the head graph through long-channel
//! MPRs. Control fields (positions, velocities, group state, ranks, forces)
//! ride in the same messages; the formation controller reads them.
//!
//! The node is one struct, [`Binc`], whose behaviour is spread over one
//! file per concept, in the paper's order:
//!
//! | module | what |
//! |---|---|
//! | [`params`](self::params) | parameters and the protocol variants |
//! | [`cluster`] | roles and the election, merge and overlap rules |
//! | `clustering` | rounds, joining, splitting, stepping down (IV-B-2/3) |
//! | `hello` | the fused HELLO: body, processing, neighbour information |
//! | `formation` | leader, social levels, group shape, F_m, follow tag (IV-C/D) |
//! | `chello` | C-HELLO between heads |
//! | `topology` | intra-cluster TC, HTC, the farewell HTC |
//! | `routing` | backbone kinds, route tables, next hop, cluster of a node (IV-B-4) |
//! | `forwarding` | the receive walk, duplicate set and MPR flooding |
//! | `message_set` | the message-set abstraction and BINC's set |
//! | `holsr` | the HOLSR-style set of the baselines |

mod chello;
pub mod cluster;
mod clustering;
mod formation;
mod forwarding;
mod hello;
mod holsr;
mod levels;
mod message_set;
pub mod params;
mod routing;
pub mod tier;
mod topology;

#[cfg(test)]
mod follow_tests;
#[cfg(test)]
mod tests;

use std::collections::BTreeMap;
use std::sync::Arc;

use binc_wire::MessageRepr;
use glam::DVec2;
use rand_pcg::Pcg64Mcg;

use self::cluster::Role;
use self::formation::Formation;
use self::hello::NeighbourInfo;
use self::message_set::MessageSet;
pub use self::params::{BincParams, Directory, Membership, Variant};
use self::routing::{Backbone, Routes};
use self::topology::{Advertised, Topology};
use crate::law::GroupLaw;
use crate::olsr::{DuplicateSet, Emitter, Neighbourhood};
use crate::{
    Channel, ClusterRole, ClusterView, Kinematics, NeighbourTable, NextHop, NodeId, Outgoing, Protocol, ProtocolStats,
    Received, RoutingSnapshot, SimTime,
};

/// When each periodic message is next due.
#[derive(Debug, Clone, Copy)]
struct Timers {
    hello: SimTime,
    tc: SimTime,
    c_hello: SimTime,
    htc: SimTime,
    cmn: SimTime,
    /// When the last HTC went out (for the triggered HTC's rate limit).
    last_htc: Option<SimTime>,
}

/// One BINC node.
#[derive(Debug, Clone)]
pub struct Binc {
    id: NodeId,
    params: BincParams,
    /// The messages it speaks.
    set: &'static dyn MessageSet,
    /// How its clusters are linked.
    backbone: Backbone,
    /// The law a head applies between formations.
    law: Arc<dyn GroupLaw>,
    emitter: Emitter,
    timers: Timers,
    /// Short-channel neighbourhood (RFC 3626 sections 4.2-4.3, 8), every node.
    short: Neighbourhood,
    /// Long-channel neighbourhood between heads.
    long: Neighbourhood,
    /// What each neighbour's last HELLO said of its clustering state.
    info: BTreeMap<NodeId, NeighbourInfo>,
    /// Neighbours' motion reports, for the controller.
    motion: NeighbourTable,
    role: Role,
    /// Own degree as sent in the last CMN (merging compares like with like).
    last_cmn_degree: u16,
    formation: Formation,
    topology: Topology,
    advertised: Advertised,
    /// A head that stepped down says so once on the backbone.
    farewell: Option<MessageRepr>,
    /// A head's clustering among the heads, with more than two levels.
    tier: Option<tier::Tier>,
    /// A tier head's view of the other tier clusters.
    tier_view: Option<levels::TierView>,
    /// What its TIER_HTC last said: bordering tier heads, heads, UAVs.
    tier_advertised: crate::olsr::AdvertisedSet<(Vec<NodeId>, Vec<NodeId>, Vec<NodeId>)>,
    routes: Routes,
    /// Duplicate set (RFC 3626 section 3.4).
    duplicates: DuplicateSet,
    stats: ProtocolStats,
}

/// A velocity or position as the f32 pair the wire carries.
fn f32x2(v: DVec2) -> [f32; 2] {
    [v.x as f32, v.y as f32]
}

/// A wire f32 pair as a vector.
fn dv(v: [f32; 2]) -> DVec2 {
    DVec2::new(f64::from(v[0]), f64::from(v[1]))
}

impl Binc {
    /// A new, unclustered node with its own random stream; as a head it
    /// computes its group force with `law`.
    pub fn new(id: NodeId, params: BincParams, rng: Pcg64Mcg, law: Arc<dyn GroupLaw>) -> Binc {
        let t = params.timing;
        let mut emitter = Emitter::new(id, rng, t.max_jitter, t.max_packet_bytes);
        let timers = Timers {
            hello: emitter.first(t.hello_interval),
            tc: emitter.first(t.tc_interval),
            c_hello: emitter.first(params.c_hello_interval),
            htc: emitter.first(params.htc_interval),
            cmn: emitter.first(params.cmn_interval),
            last_htc: None,
        };
        let start = SimTime::ZERO + params.election_delay;
        Binc {
            id,
            params,
            set: params.variant.message_set(),
            backbone: params.variant.backbone(),
            law,
            emitter,
            timers,
            short: Neighbourhood::default(),
            long: Neighbourhood::default(),
            info: BTreeMap::new(),
            motion: NeighbourTable::new(),
            role: Role::Unclustered { round: 1, since: start },
            last_cmn_degree: 0,
            formation: Formation::new(),
            topology: Topology::default(),
            advertised: Advertised::default(),
            farewell: None,
            tier: None,
            tier_view: None,
            tier_advertised: Default::default(),
            routes: Routes::default(),
            duplicates: DuplicateSet::default(),
            stats: ProtocolStats::default(),
        }
    }

    /// The node's role.
    pub fn role(&self) -> Role {
        self.role
    }

    fn my_head(&self) -> Option<NodeId> {
        self.role.head(self.id)
    }

    /// The neighbourhood of channel `ch`.
    fn neighbourhood(&self, ch: Channel) -> &Neighbourhood {
        match ch {
            Channel::Short => &self.short,
            Channel::Long => &self.long,
        }
    }

    fn neighbourhood_mut(&mut self, ch: Channel) -> &mut Neighbourhood {
        match ch {
            Channel::Short => &mut self.short,
            Channel::Long => &mut self.long,
        }
    }

    /// Drops expired state, once per HELLO interval.
    fn purge(&mut self, now: SimTime) {
        let hold = self.params.timing.neighb_hold;
        let mut changed = self.short.purge(now, hold);
        changed |= self.long.purge(now, hold);
        let top_hold = self.params.timing.top_hold;
        changed |= self.topology.intra.purge(now, top_hold);
        changed |= self.topology.heads.purge(now, top_hold);
        self.duplicates.purge(now, self.params.timing.dup_hold);
        self.info.retain(|_, i| i.expires >= now);
        self.topology.clusters.purge(now);
        self.formation.groups.retain(|_, g| g.expires >= now);
        self.motion.expire(now);
        self.routes.dirty |= changed;
    }
}

impl Protocol for Binc {
    fn on_timer(&mut self, now: SimTime, own: &Kinematics, out: &mut Vec<Outgoing>) {
        let set = self.set;
        let upper = self.backbone.channel();
        let mut msgs: [Vec<MessageRepr>; 2] = [Vec::new(), Vec::new()];
        if now >= self.timers.hello {
            self.purge(now);
            self.maintain(now);
            self.maintain_tier(now);
            self.purge_tier_view(now);
            msgs[Channel::Short.index()].extend(set.hello_round(self, now, own));
            self.timers.hello = self.emitter.next_after(now, self.params.timing.hello_interval);
            if self.htc_triggered(now) {
                self.timers.htc = now;
            }
        }
        if now >= self.timers.cmn {
            if self.role.is_head() {
                msgs[Channel::Short.index()].push(set.membership(self, now, own));
            }
            self.timers.cmn = self.emitter.next_after(now, self.params.cmn_interval);
        }
        if now >= self.timers.tc {
            msgs[Channel::Short.index()].extend(self.tc(now));
            self.timers.tc = self.emitter.next_after(now, self.params.timing.tc_interval);
        }
        if now >= self.timers.c_hello {
            if self.role.is_head() && upper == Channel::Long {
                msgs[Channel::Long.index()].push(set.head_hello(self, now, own));
                msgs[Channel::Long.index()].extend(self.tier_hello(now));
            }
            self.timers.c_hello = self.emitter.next_after(now, self.params.c_hello_interval);
        }
        if now >= self.timers.htc {
            if self.on_backbone(now) {
                msgs[upper.index()].push(self.htc(now));
                msgs[upper.index()].extend(self.tier_htc(now));
                self.timers.last_htc = Some(now);
            }
            self.timers.htc = self.emitter.next_after(now, self.params.htc_interval);
        }
        self.emitter.flush(now, msgs, out);
    }

    fn on_receive(&mut self, now: SimTime, rx: Received<'_>, _own: &Kinematics, out: &mut Vec<Outgoing>) {
        self.receive(now, rx);
        if let Some(bye) = self.farewell.take() {
            let mut msgs = [Vec::new(), Vec::new()];
            msgs[self.backbone.channel().index()].push(bye);
            self.emitter.flush(now, msgs, out);
        }
    }

    fn poll_at(&self) -> SimTime {
        let t = &self.timers;
        t.hello.min(t.tc).min(t.cmn).min(t.c_hello).min(t.htc).min(self.emitter.forward_at())
    }

    fn neighbours(&self) -> &NeighbourTable {
        &self.motion
    }

    fn long_channel_enabled(&self) -> bool {
        self.role.is_head() && self.backbone.channel() == Channel::Long
    }

    fn next_hop(&mut self, now: SimTime, dest: NodeId) -> Option<NextHop> {
        self.route(now, dest)
    }

    fn next_hop_via(&mut self, now: SimTime, dest: NodeId, via: &mut Option<NodeId>) -> Option<NextHop> {
        self.route_via(now, dest, via)
    }

    fn tier_head(&self) -> Option<NodeId> {
        Binc::tier_head(self)
    }

    fn tiered(&self) -> bool {
        self.tiered() && self.role.is_head()
    }

    fn no_route_cause(
        &mut self,
        now: SimTime,
        dest: NodeId,
        via: Option<NodeId>,
        dest_head: Option<NodeId>,
    ) -> Option<crate::NoRouteCause> {
        self.route_failure(now, dest, via, dest_head)
    }

    fn routing_snapshot(&mut self, now: SimTime) -> RoutingSnapshot {
        self.snapshot(now)
    }

    fn cluster(&self) -> Option<ClusterView> {
        let f = &self.formation;
        Some(match self.role {
            Role::Unclustered { since, .. } => ClusterView::unclustered(since),
            Role::Member { head, hops, last_cmn } => ClusterView {
                role: ClusterRole::Member,
                head: Some(head),
                hops,
                since: last_cmn,
                leader: f.leader,
                level: f.level,
                group_force: f.group_force,
                pattern: None,
            },
            Role::Head { since, .. } => ClusterView {
                role: ClusterRole::Head,
                head: Some(self.id),
                hops: 0,
                since,
                leader: f.leader,
                level: f.level,
                group_force: f.group_force,
                pattern: f.pattern,
            },
        })
    }

    fn formation_level(&self, n: NodeId, now: SimTime) -> Option<u8> {
        let head = self.my_head()?;
        self.info_of(n, now).filter(|i| i.head == Some(head)).map(|i| i.level)
    }

    /// Short: the cluster-level links of every node; long: a head's links
    /// to other heads, when the backbone is the long radio.
    fn symmetric_neighbours(&self, now: SimTime, channel: Channel, out: &mut Vec<NodeId>) {
        match channel {
            Channel::Short => out.extend(self.short.sym_neighbours(now).map(|(n, _)| n)),
            Channel::Long if self.long_channel_enabled() => out.extend(self.long.sym_neighbours(now).map(|(n, _)| n)),
            Channel::Long => {}
        }
    }

    fn stats(&self) -> ProtocolStats {
        self.stats
    }
}
