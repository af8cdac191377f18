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

pub mod cluster;
#[cfg(test)]
mod follow_tests;

use std::collections::{BTreeMap, BTreeSet};

use binc_wire::{
    BincHelloRepr, CHelloRepr, CmnRepr, FollowTag, GroupEntry, HelloEntry, HtcRepr, LinkCode, MemberEntry, MessageBody,
    MessageRepr, TcRepr, addr_to_node, decode_vtime, encode_vtime, msg_type, node_to_addr, state_bits, willingness,
};
use glam::DVec2;
use rand_pcg::Pcg64Mcg;

use binc_control::starling::{ChangeId, Pattern};

use self::cluster::{Role, steps_down, switches_to, wins_election};
use crate::olsr::state::{DuplicateSet, Neighbourhood, TopologySet};
use crate::olsr::{Emitter, routes_from};
use crate::{
    Channel, ClusterRole, ClusterView, Kinematics, NeighbourTable, NextHop, NodeId, Outgoing, Protocol, ProtocolStats,
    Received, Route, RoutingSnapshot, SimDuration, SimTime,
};

/// Timing and options of BINC networking (Table I defaults).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BincParams {
    /// T_HELLO. Default 2 s.
    pub hello_interval: SimDuration,
    /// T_C-HELLO. Default 2 s.
    pub c_hello_interval: SimDuration,
    /// T_TC. Default 5 s.
    pub tc_interval: SimDuration,
    /// T_HTC. Default 5 s.
    pub htc_interval: SimDuration,
    /// T_CMN. Default 2 s.
    pub cmn_interval: SimDuration,
    /// T_MWT, MAX_WAITING_TIME. Default 10 s.
    pub max_waiting_time: SimDuration,
    /// Vtime of HELLO, C-HELLO and CMN. Default 6 s.
    pub neighb_hold: SimDuration,
    /// Vtime of TC and HTC. Default 15 s.
    pub top_hold: SimDuration,
    /// DUP_HOLD_TIME. Default 30 s.
    pub dup_hold: SimDuration,
    /// MAXJITTER. Default 0.5 s.
    pub max_jitter: SimDuration,
    /// Willingness. Default 3.
    pub willingness: u8,
    /// When the first clustering round starts: enough HELLO rounds for
    /// 2-hop degrees to be known. Default 6 s (3 x T_HELLO).
    pub election_delay: SimDuration,
    /// Largest packet, bytes. Default 1472.
    pub max_packet_bytes: usize,
    /// Which message set the hierarchy speaks. Default BINC's fused one.
    pub variant: Variant,
    /// The mission's destination, m: the formation's forward direction
    /// while it has no velocity yet (for naming the leader). Default none.
    pub destination: Option<DVec2>,
    /// The starling-like law a head applies to compute its group force F_m
    /// (Table I radii and alpha).
    pub starling: binc_control::starling::StarlingParams,
    /// A head keeps its current leader until another member is this much
    /// further forward, m (hysteresis: position reports are up to a HELLO
    /// period old). Default 20.
    pub leader_margin_m: f64,
}

/// The message sets that run on the same two-level hierarchy.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Variant {
    /// BINC: fused HELLO, C-HELLO, CMN (control data inside).
    #[default]
    Binc,
    /// HOLSR-style baseline: plain RFC 3626 HELLO on both channels, the
    /// clustering fields in a CLUSTER_STATE message, a CIA instead of the
    /// CMN, no group data between heads, and position and velocity in a
    /// BEACON of their own.
    Holsr,
    /// CLSR-style baseline: the HOLSR-style message set on the short
    /// channel only; heads and gateways form a backbone that floods the
    /// HTCs and carries the traffic between clusters.
    Clsr,
}

impl Default for BincParams {
    fn default() -> Self {
        let s = SimDuration::from_secs_f64;
        BincParams {
            hello_interval: s(2.0),
            c_hello_interval: s(2.0),
            tc_interval: s(5.0),
            htc_interval: s(5.0),
            cmn_interval: s(2.0),
            max_waiting_time: s(10.0),
            neighb_hold: s(6.0),
            top_hold: s(15.0),
            dup_hold: s(30.0),
            max_jitter: s(0.5),
            willingness: willingness::DEFAULT,
            election_delay: s(6.0),
            max_packet_bytes: 1472,
            variant: Variant::Binc,
            destination: None,
            starling: binc_control::starling::StarlingParams::default(),
            leader_margin_m: 20.0,
        }
    }
}

/// What a node learnt from a neighbour's last BINC HELLO.
#[derive(Debug, Clone, PartialEq)]
struct NeighbourInfo {
    degree: u16,
    state: u8,
    head: Option<NodeId>,
    /// Its social level (255: unassigned or not reported).
    level: u8,
    expires: SimTime,
    /// The neighbour's own neighbours: (id, flags, degree, position).
    entries: Vec<(NodeId, u8, u16, [f32; 2])>,
}

/// A neighbouring group as its head's C-HELLO describes it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GroupInfo {
    /// Group centre, m.
    pub center: DVec2,
    /// Equivalent radius, m.
    pub radius: f64,
    /// Group velocity, m/s.
    pub velocity: DVec2,
    /// UAVs in the group.
    pub members: u16,
    /// The group velocity of the C-HELLO before (for the velocity-change
    /// indicator A_mk).
    pub previous_velocity: Option<DVec2>,
    /// The velocity change the group's velocity shows (its own
    /// identification sequence number, or the change it copies).
    pub change: ChangeId,
    /// When the C-HELLO was heard.
    pub heard_at: SimTime,
    /// When this report expires.
    pub expires: SimTime,
}

/// One BINC node.
#[derive(Debug, Clone)]
pub struct Binc {
    id: NodeId,
    params: BincParams,
    emitter: Emitter,
    short: Neighbourhood,
    long: Neighbourhood,
    info: BTreeMap<NodeId, NeighbourInfo>,
    motion: NeighbourTable,
    role: Role,
    intra: TopologySet,
    head_graph: TopologySet,
    /// HTC member lists by originating head: (ANSN, expiry, members). A
    /// newer HTC replaces its head's list.
    htc_members: BTreeMap<NodeId, (u16, SimTime, Vec<NodeId>)>,
    /// Destination -> its cluster head, rebuilt from `htc_members`.
    cluster_of: BTreeMap<NodeId, NodeId>,
    cluster_of_dirty: bool,
    /// Own degree as sent in the last CMN (merging compares like with like).
    last_cmn_degree: u16,
    /// The formation leader (named by the head, learnt from its CMN).
    leader: Option<NodeId>,
    /// Own social level: hops from the leader inside the cluster (255
    /// unassigned).
    level: u8,
    /// The group force F_m: computed by a head, learnt from its CMN by a
    /// member.
    group_force: DVec2,
    /// Velocity changes of neighbouring groups already followed.
    follow_memory: binc_control::starling::FollowMemory,
    /// A head's velocity-identification sequence number: counts the
    /// changes of its formation velocity that began in its own group.
    velocity_seq: u16,
    /// The formation velocity at the last C-HELLO (to spot a change).
    tagged_velocity: Option<DVec2>,
    /// The neighbour's change being copied (local following), if any.
    followed: Option<ChangeId>,
    /// Until when the copied change stays advertised: the turn it causes
    /// reaches the C-HELLO only after F_m went out in a CMN and the leader's
    /// next HELLO reported its new velocity (2 T_CMN + T_HELLO); without
    /// the hold the turn would be tagged as a change of this group's own.
    followed_until: SimTime,
    /// The pattern of the last F_m.
    pattern: Option<Pattern>,
    groups: BTreeMap<NodeId, GroupInfo>,
    duplicates: DuplicateSet,
    next_hello: SimTime,
    next_tc: SimTime,
    next_chello: SimTime,
    next_htc: SimTime,
    next_cmn: SimTime,
    tc_ansn: u16,
    tc_advertised: BTreeSet<NodeId>,
    tc_empty_until: SimTime,
    htc_ansn: u16,
    htc_advertised: BTreeSet<NodeId>,
    htc_members_sent: Vec<NodeId>,
    /// A head that stepped down says so once on the long channel.
    farewell: Option<MessageRepr>,
    intra_routes: BTreeMap<NodeId, Route>,
    head_routes: BTreeMap<NodeId, Route>,
    routes_dirty: bool,
    routes_valid_until: SimTime,
    stats: ProtocolStats,
}

/// Whether the direction of a velocity changed from `a` to `b` by more
/// than about 2.6 degrees (1 - cos > 1e-3), or it started or stopped.
fn turned(a: DVec2, b: DVec2) -> bool {
    match (a.try_normalize(), b.try_normalize()) {
        (Some(a), Some(b)) => 1.0 - a.dot(b) > 1e-3,
        (None, None) => false,
        _ => true,
    }
}

fn f32x2(v: DVec2) -> [f32; 2] {
    [v.x as f32, v.y as f32]
}

fn dv(v: [f32; 2]) -> DVec2 {
    DVec2::new(f64::from(v[0]), f64::from(v[1]))
}

impl Binc {
    /// A new, unclustered node with its own random stream.
    pub fn new(id: NodeId, params: BincParams, rng: Pcg64Mcg) -> Binc {
        let mut emitter = Emitter::new(rng, params.max_jitter, params.max_packet_bytes);
        let next_hello = emitter.first(params.hello_interval);
        let next_tc = emitter.first(params.tc_interval);
        let next_chello = emitter.first(params.c_hello_interval);
        let next_htc = emitter.first(params.htc_interval);
        let next_cmn = emitter.first(params.cmn_interval);
        Binc {
            id,
            params,
            emitter,
            short: Neighbourhood::default(),
            long: Neighbourhood::default(),
            info: BTreeMap::new(),
            motion: NeighbourTable::new(),
            role: Role::Unclustered {
                round: 1,
                since: SimTime::ZERO + params.election_delay,
                lost_at: SimTime::ZERO + params.election_delay,
            },
            intra: TopologySet::default(),
            head_graph: TopologySet::default(),
            htc_members: BTreeMap::new(),
            cluster_of: BTreeMap::new(),
            cluster_of_dirty: false,
            last_cmn_degree: 0,
            leader: None,
            level: u8::MAX,
            group_force: DVec2::ZERO,
            follow_memory: binc_control::starling::FollowMemory::default(),
            velocity_seq: 0,
            tagged_velocity: None,
            followed: None,
            followed_until: SimTime::ZERO,
            pattern: None,
            groups: BTreeMap::new(),
            duplicates: DuplicateSet::default(),
            next_hello,
            next_tc,
            next_chello,
            next_htc,
            next_cmn,
            tc_ansn: 0,
            tc_advertised: BTreeSet::new(),
            tc_empty_until: SimTime::ZERO,
            htc_ansn: 0,
            htc_advertised: BTreeSet::new(),
            htc_members_sent: Vec::new(),
            farewell: None,
            intra_routes: BTreeMap::new(),
            head_routes: BTreeMap::new(),
            routes_dirty: false,
            routes_valid_until: SimTime::NEVER,
            stats: ProtocolStats::default(),
        }
    }

    /// The node's role.
    pub fn role(&self) -> Role {
        self.role
    }

    /// Neighbouring groups heard on the long channel (heads only).
    pub fn groups(&self) -> &BTreeMap<NodeId, GroupInfo> {
        &self.groups
    }

    fn my_head(&self) -> Option<NodeId> {
        self.role.head(self.id)
    }

    /// The channel of the inter-cluster layer: the long one, or for the
    /// single-radio CLSR baseline the short one.
    fn upper(&self) -> Channel {
        if self.params.variant == Variant::Clsr { Channel::Short } else { Channel::Long }
    }

    /// Whether the node carries inter-cluster routing: heads, and in the
    /// CLSR baseline also gateways (members with a symmetric neighbour in
    /// another cluster).
    fn on_backbone(&self, now: SimTime) -> bool {
        match self.role {
            Role::Head { .. } => true,
            Role::Member { head, .. } if self.params.variant == Variant::Clsr => self
                .short
                .sym_neighbours(now)
                .any(|(n, _)| self.info_of(n, now).and_then(|i| i.head).is_some_and(|h| h != head)),
            _ => false,
        }
    }

    /// Whether the node keeps the inter-cluster topology and member lists:
    /// heads; in the CLSR baseline every node (link-state routing inside
    /// and between clusters, on one consistent view), while only the
    /// backbone relays.
    fn knows_backbone(&self, now: SimTime) -> bool {
        self.params.variant == Variant::Clsr || self.on_backbone(now)
    }

    fn upper_nb(&self) -> &Neighbourhood {
        match self.upper() {
            Channel::Short => &self.short,
            Channel::Long => &self.long,
        }
    }

    fn info_of(&self, n: NodeId, now: SimTime) -> Option<&NeighbourInfo> {
        self.info.get(&n).filter(|i| i.expires >= now)
    }

    fn is_unclustered_neighbour(&self, n: NodeId, now: SimTime) -> bool {
        self.info_of(n, now).is_some_and(|i| i.state & state_bits::CLUSTERED == 0)
    }

    /// The degree this node advertises: symmetric neighbours, or, in the
    /// clustering rounds after the first, its unclustered symmetric
    /// neighbours only.
    fn advertised_degree(&self, now: SimTime) -> u16 {
        let n = match self.role {
            Role::Unclustered { round, .. } if round >= 2 => {
                self.short.sym_neighbours(now).filter(|(n, _)| self.is_unclustered_neighbour(*n, now)).count()
            }
            _ => self.short.degree(now),
        };
        u16::try_from(n).unwrap_or(u16::MAX)
    }

    fn state_bits(&self) -> u8 {
        match self.role {
            Role::Unclustered { .. } => 0,
            Role::Member { .. } => state_bits::CLUSTERED,
            Role::Head { .. } => state_bits::CLUSTERED | state_bits::HEAD,
        }
    }

    fn become_member(&mut self, head: NodeId, hops: u8, now: SimTime) {
        if self.role.is_head() {
            // Stepping down: one last, empty HTC tells the other heads that
            // this cluster is gone; then the long channel and what it
            // taught go.
            self.htc_ansn = self.htc_ansn.wrapping_add(1);
            self.htc_advertised.clear();
            self.htc_members_sent.clear();
            let body = HtcRepr { ansn: self.htc_ansn, heads: Vec::new(), members: Vec::new() };
            let hold = self.params.top_hold;
            self.farewell = Some(self.header(msg_type::HTC, 255, hold, MessageBody::Htc(body)));
            self.long = Neighbourhood::default();
            if self.params.variant != Variant::Clsr {
                // Only heads keep the inter-cluster view, except in CLSR,
                // where every node does.
                self.head_graph = TopologySet::default();
                self.htc_members.clear();
                self.cluster_of.clear();
            }
            self.groups.clear();
        }
        self.role = Role::Member { head, hops, last_cmn: now };
        self.level = u8::MAX;
        self.leader = None;
        self.group_force = DVec2::ZERO;
        self.pattern = None;
        self.followed = None;
        self.routes_dirty = true;
    }

    /// The follow tag a head advertises: its own sequence number and the
    /// change it copies. Other nodes send an empty tag.
    fn follow_tag(&self) -> FollowTag {
        if !self.role.is_head() {
            return FollowTag::default();
        }
        let (group, seq) =
            self.followed.map_or((std::net::Ipv4Addr::UNSPECIFIED, 0), |c| (node_to_addr(c.origin), c.seq));
        FollowTag { velocity_seq: self.velocity_seq, followed_group: group, followed_seq: seq }
    }

    /// The formation velocity V_m: the leader's, as its HELLO reported it.
    fn formation_velocity(&self, own: &Kinematics) -> DVec2 {
        self.leader.filter(|l| *l != self.id).and_then(|l| self.motion.get(l)).map_or(own.velocity, |r| r.velocity)
    }

    // ---- IV-B-2/3: rounds, election and splitting -------------------------

    fn maintain(&mut self, now: SimTime) {
        match self.role {
            Role::Member { last_cmn, .. } if now > last_cmn + self.params.max_waiting_time => {
                // Splitting: no CMN for MAX_WAITING_TIME starts a new
                // head-selection round that ignores clustered neighbours.
                self.role = Role::Unclustered { round: 2, since: now, lost_at: now };
                self.routes_dirty = true;
            }
            Role::Unclustered { round, since, lost_at } if now >= since => {
                // Round 1 compares with the whole 2-hop neighbourhood; the
                // later rounds ignore clustered nodes (IV-B-2).
                let degree = self.advertised_degree(now);
                let counts = |flags: u8| round == 1 || flags & state_bits::CLUSTERED == 0;
                let mut candidates: Vec<(NodeId, u16)> = Vec::new();
                for (n, _) in self.short.sym_neighbours(now) {
                    let Some(i) = self.info_of(n, now) else { continue };
                    if counts(i.state) {
                        candidates.push((n, i.degree));
                    }
                    for &(z, flags, d, _) in &i.entries {
                        if counts(flags) {
                            candidates.push((z, d));
                        }
                    }
                }
                if wins_election(self.id, degree, candidates) {
                    self.role = Role::Head { round, since: now };
                    self.next_cmn = now;
                    self.next_chello = now;
                    self.routes_dirty = true;
                } else if now >= since + self.params.max_waiting_time {
                    self.role = Role::Unclustered { round: round.saturating_add(1), since: now, lost_at };
                }
            }
            _ => {}
        }
    }

    // ---- message generation ------------------------------------------------

    fn header(&mut self, t: u8, ttl: u8, vtime: SimDuration, body: MessageBody) -> MessageRepr {
        MessageRepr {
            msg_type: t,
            vtime: encode_vtime(vtime.as_secs_f64()),
            originator: node_to_addr(self.id),
            ttl,
            hop_count: 0,
            sequence: self.emitter.next_seq(),
            body,
        }
    }

    fn hello(&mut self, now: SimTime, own: &Kinematics) -> MessageRepr {
        let body = self.hello_body(now, own);
        let hold = self.params.neighb_hold;
        self.header(msg_type::BINC_HELLO, 1, hold, MessageBody::BincHello(body))
    }

    /// The body of the node's HELLO (its link sensing entries recomputed).
    fn hello_body(&mut self, now: SimTime, own: &Kinematics) -> BincHelloRepr {
        let my_head = self.my_head();
        let links = self.short.hello_entries(self.id, now, true);
        let entries = links
            .iter()
            .map(|&(n, code)| {
                let (mut flags, degree, head) =
                    self.info_of(n, now).map_or((0, 0, None), |i| (i.state & 0x03, i.degree, i.head));
                if head.is_some() && head == my_head {
                    flags |= state_bits::SAME_CLUSTER;
                }
                let position = self.motion.get(n).map_or([0.0; 2], |r| f32x2(r.position_at(now)));
                HelloEntry { neighbour: node_to_addr(n), code, flags, degree, position }
            })
            .collect();
        let (round, hops) = match self.role {
            Role::Unclustered { round, .. } => (round, u8::MAX),
            Role::Member { hops, .. } => (0, hops),
            Role::Head { round, .. } => (round, 0),
        };
        BincHelloRepr {
            degree: self.advertised_degree(now),
            state: self.state_bits(),
            round,
            willingness: self.params.willingness,
            hops_to_head: hops,
            social_level: self.level,
            head: my_head.map_or(std::net::Ipv4Addr::UNSPECIFIED, node_to_addr),
            leader: self.leader.map_or(std::net::Ipv4Addr::UNSPECIFIED, node_to_addr),
            follow: self.follow_tag(),
            position: f32x2(own.position),
            velocity: f32x2(own.velocity),
            entries,
        }
    }

    /// The head's members and their hops: 1-hop symmetric neighbours that
    /// name it as head, and the neighbours those report in the same cluster.
    fn members(&self, now: SimTime) -> BTreeMap<NodeId, u8> {
        let mut m = BTreeMap::new();
        for (n, _) in self.short.sym_neighbours(now) {
            let Some(i) = self.info_of(n, now).filter(|i| i.head == Some(self.id)) else { continue };
            m.insert(n, 1);
            for &(z, flags, _, _) in &i.entries {
                if flags & state_bits::SAME_CLUSTER != 0 && z != self.id {
                    m.entry(z).or_insert(2);
                }
            }
        }
        m
    }

    /// Where a member is, from its own HELLO (1 hop) or as a 1-hop member
    /// reported it (2 hops).
    fn member_position(&self, n: NodeId, hops: u8, now: SimTime) -> Option<DVec2> {
        if hops == 1 {
            self.motion.get(n).map(|r| r.position_at(now))
        } else {
            self.info.values().flat_map(|i| i.entries.iter()).find(|e| e.0 == n).map(|e| dv(e.3))
        }
    }

    /// Names the formation leader, the member furthest forward along the
    /// formation velocity (the leader's, or toward the destination while it
    /// is zero; ties to the lower id), and the social levels: hops from the
    /// leader over the cluster links the head knows (at most 4). Returns
    /// the members' levels.
    fn name_leader(&mut self, now: SimTime, own: &Kinematics, members: &BTreeMap<NodeId, u8>) -> BTreeMap<NodeId, u8> {
        let velocity_of =
            |n: NodeId| if n == self.id { Some(own.velocity) } else { self.motion.get(n).map(|r| r.velocity) };
        let forward = self
            .leader
            .and_then(velocity_of)
            .and_then(|v| v.try_normalize())
            .or_else(|| self.params.destination.and_then(|d| (d - own.position).try_normalize()));
        let mut leader = self.id;
        if let Some(dir) = forward {
            let ahead = |n: NodeId| {
                if n == self.id {
                    Some(own.position.dot(dir))
                } else {
                    members.get(&n).and_then(|&h| self.member_position(n, h, now)).map(|p| p.dot(dir))
                }
            };
            let mut best = own.position.dot(dir);
            for &n in members.keys() {
                if let Some(x) = ahead(n) {
                    if x > best || (x == best && n < leader) {
                        best = x;
                        leader = n;
                    }
                }
            }
            // The current leader stays while it is still in the cluster and
            // not clearly behind the best candidate.
            if let Some(current) = self.leader.filter(|l| *l != leader) {
                if ahead(current).is_some_and(|x| x >= best - self.params.leader_margin_m) {
                    leader = current;
                }
            }
        }
        self.leader = Some(leader);
        // The cluster graph as the head knows it: its links to 1-hop
        // members, and theirs to members they report in the same cluster.
        let mut adj: BTreeMap<NodeId, Vec<NodeId>> = BTreeMap::new();
        for (&n, &hops) in members {
            if hops != 1 {
                continue;
            }
            adj.entry(self.id).or_default().push(n);
            adj.entry(n).or_default().push(self.id);
            for &(z, flags, _, _) in self.info_of(n, now).map(|i| i.entries.as_slice()).unwrap_or(&[]) {
                if flags & state_bits::SAME_CLUSTER != 0 && members.contains_key(&z) {
                    adj.entry(n).or_default().push(z);
                    adj.entry(z).or_default().push(n);
                }
            }
        }
        let mut level: BTreeMap<NodeId, u8> = BTreeMap::from([(leader, 0)]);
        let mut queue = std::collections::VecDeque::from([leader]);
        while let Some(a) = queue.pop_front() {
            let d = level[&a];
            for &b in adj.get(&a).map(Vec::as_slice).unwrap_or(&[]) {
                if let std::collections::btree_map::Entry::Vacant(e) = level.entry(b) {
                    e.insert(d.saturating_add(1));
                    queue.push_back(b);
                }
            }
        }
        self.level = level.get(&self.id).copied().unwrap_or(u8::MAX);
        level
    }

    fn cmn(&mut self, now: SimTime, own: &Kinematics) -> MessageRepr {
        let body = self.cmn_body(now, own);
        let hold = self.params.neighb_hold;
        self.header(msg_type::CMN, 2, hold, MessageBody::Cmn(body))
    }

    /// The body of a head's CMN (naming the leader and levels on the way).
    fn cmn_body(&mut self, now: SimTime, own: &Kinematics) -> CmnRepr {
        let Role::Head { round, .. } = self.role else { unreachable!("only heads send CMN") };
        let members = self.members(now);
        // Leaders, levels and F_m are BINC's; the baselines' CIA carries
        // none of them.
        let levels = if self.params.variant == Variant::Binc {
            let levels = self.name_leader(now, own, &members);
            self.group_force = self.compute_group_force(now, own, &members);
            levels
        } else {
            BTreeMap::new()
        };
        let members = members
            .into_iter()
            .map(|(n, hops)| MemberEntry {
                member: node_to_addr(n),
                hops,
                rank: levels.get(&n).copied().unwrap_or(u8::MAX),
            })
            .collect();
        let degree = u16::try_from(self.short.degree(now)).unwrap_or(u16::MAX);
        self.last_cmn_degree = degree;
        CmnRepr { force: f32x2(self.group_force), degree, round, members }
    }

    /// F_m = F^N + F^P of the starling-like law (IV-D) over the groups
    /// heard in C-HELLOs, with this group's centre, radius and the leader's
    /// velocity. Evasion uses the obstacle the head's own sensor sees.
    fn compute_group_force(&mut self, now: SimTime, own: &Kinematics, members: &BTreeMap<NodeId, u8>) -> DVec2 {
        use binc_control::starling::{Group, starling_force};
        let (center, radius, _) = self.group_shape(now, own, members);
        let velocity = self.formation_velocity(own);
        let me = Group { id: self.id, center, radius, velocity };
        let live = self.groups.iter().filter(|(_, g)| g.expires >= now);
        // A group's centre is extrapolated from its C-HELLO: P + V * age.
        let others: Vec<Group> = live
            .clone()
            .map(|(&id, g)| {
                let center = g.center + g.velocity * now.saturating_since(g.heard_at).as_secs_f64();
                Group { id, center, radius: g.radius, velocity: g.velocity }
            })
            .collect();
        let previous: BTreeMap<u32, DVec2> =
            live.clone().filter_map(|(&id, g)| g.previous_velocity.map(|v| (id, v))).collect();
        let changes: BTreeMap<u32, ChangeId> = live.map(|(&id, g)| (id, g.change)).collect();
        let heading = velocity
            .try_normalize()
            .or_else(|| self.params.destination.and_then(|d| (d - center).try_normalize()))
            .unwrap_or(DVec2::ZERO);
        let p = self.params.starling;
        let hazards = own.hazard.as_slice();
        let out = starling_force(&p, &me, heading, &others, &previous, &changes, hazards, &mut self.follow_memory);
        self.pattern = Some(out.pattern);
        // A copied change stays advertised while the turn it causes plays
        // out (see `followed_until`).
        self.followed = match out.pattern {
            Pattern::LocalFollowing(_) => {
                let hold = 2 * self.params.cmn_interval.0 + self.params.hello_interval.0;
                self.followed_until = now + SimDuration(hold);
                out.followed
            }
            _ if now < self.followed_until => self.followed,
            _ => None,
        };
        out.force
    }

    /// The group's centre and radius (equations for P_m and R_m) from the
    /// positions members reported in their HELLOs.
    fn group_shape(&self, now: SimTime, own: &Kinematics, members: &BTreeMap<NodeId, u8>) -> (DVec2, f64, u16) {
        let mut pts = vec![own.position];
        pts.extend(members.iter().filter_map(|(&n, &hops)| self.member_position(n, hops, now)));
        let center = pts.iter().copied().sum::<DVec2>() / pts.len() as f64;
        let radius = pts.iter().map(|p| p.distance(center)).fold(0.0, f64::max);
        (center, radius, u16::try_from(pts.len()).unwrap_or(u16::MAX))
    }

    fn c_hello(&mut self, now: SimTime, own: &Kinematics) -> MessageRepr {
        let members = self.members(now);
        let (center, radius, members) = self.group_shape(now, own, &members);
        let links = self.long.hello_entries(self.id, now, true);
        let groups = links
            .iter()
            .map(|&(h, code)| {
                let g = self.groups.get(&h).copied();
                GroupEntry {
                    head: node_to_addr(h),
                    code,
                    members: g.map_or(0, |g| g.members),
                    center: g.map_or([0.0; 2], |g| f32x2(g.center)),
                    radius: g.map_or(0.0, |g| g.radius as f32),
                    velocity: g.map_or([0.0; 2], |g| f32x2(g.velocity)),
                }
            })
            .collect();
        // A change of the formation velocity that began here (not copied
        // from a neighbour) gets a new identification sequence number.
        let velocity = self.formation_velocity(own);
        if self.followed.is_none() && self.tagged_velocity.is_some_and(|v| turned(v, velocity)) {
            self.velocity_seq = self.velocity_seq.wrapping_add(1);
        }
        self.tagged_velocity = Some(velocity);
        let body = CHelloRepr {
            center: f32x2(center),
            radius: radius as f32,
            velocity: f32x2(velocity),
            leader: self.leader.map_or(std::net::Ipv4Addr::UNSPECIFIED, node_to_addr),
            follow: self.follow_tag(),
            degree: u16::try_from(self.short.degree(now)).unwrap_or(u16::MAX),
            members,
            groups,
        };
        let hold = self.params.neighb_hold;
        self.header(msg_type::C_HELLO, 1, hold, MessageBody::CHello(body))
    }

    /// Intra-cluster TC: the MPR selectors of the node's own cluster.
    fn tc(&mut self, now: SimTime) -> Option<MessageRepr> {
        let head = self.my_head();
        let selectors: BTreeSet<NodeId> = self
            .short
            .selectors(now)
            .filter(|s| head.is_some() && self.info_of(*s, now).is_some_and(|i| i.head == head))
            .collect();
        if selectors != self.tc_advertised {
            self.tc_ansn = self.tc_ansn.wrapping_add(1);
            if selectors.is_empty() {
                self.tc_empty_until = now + self.params.top_hold;
            }
            self.tc_advertised = selectors;
        }
        if self.tc_advertised.is_empty() && now >= self.tc_empty_until {
            return None;
        }
        let body =
            TcRepr { ansn: self.tc_ansn, advertised: self.tc_advertised.iter().copied().map(node_to_addr).collect() };
        let hold = self.params.top_hold;
        Some(self.header(msg_type::TC, 255, hold, MessageBody::Tc(body)))
    }

    fn htc(&mut self, now: SimTime) -> MessageRepr {
        // Over the head graph: the long-channel MPR selectors (as a TC).
        // Over the CLSR backbone: every symmetric link of the backbone node.
        let selectors: BTreeSet<NodeId> = match self.params.variant {
            Variant::Clsr => self.short.sym_neighbours(now).map(|(n, _)| n).collect(),
            _ => self.long.selectors(now).collect(),
        };
        let members: Vec<NodeId> = self.members(now).into_keys().collect();
        if selectors != self.htc_advertised || members != self.htc_members_sent {
            self.htc_ansn = self.htc_ansn.wrapping_add(1);
            self.htc_advertised = selectors;
            self.htc_members_sent = members;
        }
        let body = HtcRepr {
            ansn: self.htc_ansn,
            heads: self.htc_advertised.iter().copied().map(node_to_addr).collect(),
            members: self.htc_members_sent.iter().copied().map(node_to_addr).collect(),
        };
        let hold = self.params.top_hold;
        self.header(msg_type::HTC, 255, hold, MessageBody::Htc(body))
    }

    // ---- message processing ------------------------------------------------

    fn on_hello(&mut self, now: SimTime, from: NodeId, m: &MessageRepr, h: &BincHelloRepr) {
        let mut links = Vec::with_capacity(h.entries.len());
        let mut entries = Vec::with_capacity(h.entries.len());
        for e in &h.entries {
            let Some(n) = addr_to_node(e.neighbour) else { continue };
            if e.code.is_valid() {
                links.push((n, e.code));
            }
            if n != self.id && e.code.link_type() == binc_wire::LinkType::Sym {
                entries.push((n, e.flags, e.degree, e.position));
            }
        }
        self.sense(Channel::Short, now, from, m.vtime, h.willingness, &links);
        self.record_info(now, from, m.vtime, (h.degree, h.state, h.head, h.social_level), entries);
        self.motion.accept_report(now, self.id, m, h.position, h.velocity);
    }

    /// Link sensing, 2-hop set and MPR selectors of one channel.
    fn sense(&mut self, ch: Channel, now: SimTime, from: NodeId, vtime: u8, will: u8, links: &[(NodeId, LinkCode)]) {
        let validity = SimDuration::from_secs_f64(decode_vtime(vtime));
        let hold = self.params.neighb_hold;
        let nb = match ch {
            Channel::Short => &mut self.short,
            Channel::Long => &mut self.long,
        };
        self.routes_dirty |= nb.process_hello(self.id, now, from, validity, hold, will, links);
    }

    /// What a neighbour said of its own clustering state and neighbours.
    fn record_info(
        &mut self,
        now: SimTime,
        from: NodeId,
        vtime: u8,
        (degree, state, head, level): (u16, u8, std::net::Ipv4Addr, u8),
        entries: Vec<(NodeId, u8, u16, [f32; 2])>,
    ) {
        let validity = SimDuration::from_secs_f64(decode_vtime(vtime));
        let head = if state & state_bits::CLUSTERED != 0 { addr_to_node(head) } else { None };
        let info = NeighbourInfo { degree, state, head, level, expires: now + validity, entries };
        if self.info.insert(from, info).is_none_or(|old| old.head != head) {
            self.routes_dirty = true;
        }
    }

    // ---- the HOLSR-style message set ----------------------------------------

    /// A plain RFC 3626 HELLO on `ch` from that channel's neighbourhood.
    fn plain_hello(&mut self, ch: Channel, now: SimTime) -> MessageRepr {
        let nb = match ch {
            Channel::Short => &mut self.short,
            Channel::Long => &mut self.long,
        };
        let entries = nb.hello_entries(self.id, now, true);
        let body = binc_wire::HelloRepr {
            htime: encode_vtime(self.params.hello_interval.as_secs_f64()),
            willingness: self.params.willingness,
            blocks: crate::olsr::link_blocks(&entries),
        };
        let hold = self.params.neighb_hold;
        self.header(msg_type::HELLO, 1, hold, MessageBody::Hello(body))
    }

    /// The HOLSR-style pair for one HELLO interval: a plain HELLO and the
    /// CLUSTER_STATE, from one computation of the link entries.
    fn plain_hello_and_state(&mut self, now: SimTime, own: &Kinematics) -> [MessageRepr; 2] {
        let h = self.hello_body(now, own);
        let links: Vec<(NodeId, LinkCode)> =
            h.entries.iter().filter_map(|e| addr_to_node(e.neighbour).map(|n| (n, e.code))).collect();
        let hello = binc_wire::HelloRepr {
            htime: encode_vtime(self.params.hello_interval.as_secs_f64()),
            willingness: self.params.willingness,
            blocks: crate::olsr::link_blocks(&links),
        };
        let state = binc_wire::ClusterStateRepr {
            degree: h.degree,
            state: h.state,
            round: h.round,
            hops_to_head: h.hops_to_head,
            head: h.head,
            entries: h
                .entries
                .iter()
                .filter(|e| e.code.link_type() == binc_wire::LinkType::Sym)
                .map(|e| (e.neighbour, e.flags, e.degree))
                .collect(),
        };
        let hold = self.params.neighb_hold;
        [
            self.header(msg_type::HELLO, 1, hold, MessageBody::Hello(hello)),
            self.header(msg_type::CLUSTER_STATE, 1, hold, MessageBody::ClusterState(state)),
        ]
    }

    fn cia(&mut self, now: SimTime, own: &Kinematics) -> MessageRepr {
        let c = self.cmn_body(now, own);
        let body = binc_wire::CiaRepr {
            degree: c.degree,
            round: c.round,
            members: c.members.iter().map(|m| (m.member, m.hops)).collect(),
        };
        let hold = self.params.neighb_hold;
        self.header(msg_type::CIA, 2, hold, MessageBody::Cia(body))
    }

    fn on_chello(&mut self, now: SimTime, from: NodeId, m: &MessageRepr, c: &CHelloRepr) {
        if !self.role.is_head() {
            return;
        }
        let validity = SimDuration::from_secs_f64(decode_vtime(m.vtime));
        let links: Vec<(NodeId, LinkCode)> = c
            .groups
            .iter()
            .filter(|g| g.code.is_valid())
            .filter_map(|g| addr_to_node(g.head).map(|h| (h, g.code)))
            .collect();
        let hold = self.params.neighb_hold;
        self.routes_dirty |= self.long.process_hello(self.id, now, from, validity, hold, willingness::DEFAULT, &links);
        let previous_velocity = self.groups.get(&from).filter(|g| g.expires >= now).map(|g| g.velocity);
        self.groups.insert(
            from,
            GroupInfo {
                center: dv(c.center),
                radius: f64::from(c.radius),
                velocity: dv(c.velocity),
                members: c.members,
                previous_velocity,
                change: match addr_to_node(c.follow.followed_group) {
                    Some(origin) => ChangeId { origin, seq: c.follow.followed_seq },
                    None => ChangeId { origin: from, seq: c.follow.velocity_seq },
                },
                heard_at: now,
                expires: now + validity,
            },
        );
    }

    fn on_cmn(
        &mut self,
        now: SimTime,
        head: NodeId,
        m: &MessageRepr,
        head_degree: u16,
        ranks: &[MemberEntry],
        force: Option<[f32; 2]>,
    ) {
        // A head that is a symmetric neighbour is 1 hop away even when a
        // relayed copy of its CMN arrived first.
        let hops = if self.short.is_sym_neighbour(head, now) { 1 } else { m.hop_count.saturating_add(1) };
        if hops > 2 {
            return;
        }
        match self.role {
            Role::Unclustered { .. } => self.become_member(head, hops, now),
            Role::Member { head: h, .. } if h == head => self.role = Role::Member { head, hops, last_cmn: now },
            Role::Member { hops: current, .. } => {
                if switches_to(current, hops) {
                    self.become_member(head, hops, now);
                }
            }
            Role::Head { .. } => {
                if steps_down(self.id, self.last_cmn_degree, head, head_degree) {
                    self.become_member(head, hops, now);
                }
            }
        }
        // The levels and the leader come from the own head's CMN: the leader
        // is the member at level 0, or the head itself.
        if let Some(f) = force.filter(|_| self.role.head(self.id) == Some(head) && head != self.id) {
            self.group_force = dv(f);
        }
        if self.role.head(self.id) == Some(head) && !ranks.is_empty() {
            let me = node_to_addr(self.id);
            self.level = ranks.iter().find(|r| r.member == me).map_or(u8::MAX, |r| r.rank);
            let leader = ranks.iter().find(|r| r.rank == 0).and_then(|r| addr_to_node(r.member));
            self.leader = Some(leader.unwrap_or(head));
        }
    }

    fn same_cluster(&self, n: NodeId, now: SimTime) -> bool {
        let head = self.my_head();
        head.is_some() && (n == head.unwrap_or(NodeId::MAX) || self.info_of(n, now).is_some_and(|i| i.head == head))
    }

    /// Flooding through the MPRs of `channel`'s neighbourhood (RFC 3626
    /// section 3.4.1). Intra-cluster TCs only cross nodes of one cluster.
    fn consider_forwarding(&mut self, now: SimTime, rx: &Received<'_>, origin: NodeId, m: &MessageRepr) {
        let nb = match rx.channel {
            Channel::Short => &self.short,
            Channel::Long => &self.long,
        };
        if !nb.is_sym_neighbour(rx.source, now) {
            return;
        }
        if m.msg_type == msg_type::TC && !self.same_cluster(rx.source, now) {
            return;
        }
        // The CLSR backbone floods HTCs: every backbone node relays the
        // first copy, and so do the sender's MPRs, which join the backbone
        // where a gateway is 2 hops from its head; elsewhere the MPR rule.
        let relay = nb.is_selector(rx.source, now)
            || (m.msg_type == msg_type::HTC && self.params.variant == Variant::Clsr && self.on_backbone(now));
        if self.duplicates.consider(now, origin, m.sequence, relay, m.ttl, self.params.dup_hold) {
            let mut copy = m.clone();
            copy.ttl -= 1;
            copy.hop_count = copy.hop_count.saturating_add(1);
            self.emitter.forward(now, rx.channel, copy);
        }
    }

    /// Processes every message of a received packet.
    fn receive(&mut self, now: SimTime, rx: Received<'_>) {
        for m in crate::received_messages(self.id, rx.bytes) {
            let Ok((origin, m)) = m else {
                self.stats.rx_malformed += 1;
                return;
            };
            match (&m.body, rx.channel) {
                // One-hop messages come from their originator, or not at all.
                (MessageBody::BincHello(h), Channel::Short) if origin == rx.source => self.on_hello(now, origin, &m, h),
                (MessageBody::CHello(c), Channel::Long) if origin == rx.source => self.on_chello(now, origin, &m, c),
                (MessageBody::Hello(h), ch) if origin == rx.source && (ch == Channel::Short || self.role.is_head()) => {
                    let links = crate::olsr::hello_entries(h);
                    self.sense(ch, now, origin, m.vtime, h.willingness, &links);
                }
                (MessageBody::ClusterState(c), Channel::Short) if origin == rx.source => {
                    let entries = c
                        .entries
                        .iter()
                        .filter_map(|(a, f, d)| {
                            addr_to_node(*a).filter(|n| *n != self.id).map(|n| (n, *f, *d, [0.0; 2]))
                        })
                        .collect();
                    self.record_info(now, origin, m.vtime, (c.degree, c.state, c.head, u8::MAX), entries);
                }
                (MessageBody::Beacon(b), Channel::Short) => {
                    self.motion.accept_beacon(now, self.id, &m, b);
                }
                (
                    MessageBody::BincHello(_)
                    | MessageBody::CHello(_)
                    | MessageBody::Hello(_)
                    | MessageBody::ClusterState(_)
                    | MessageBody::Beacon(_),
                    _,
                ) => {}
                (body, _) => {
                    if self.duplicates.seen(now, origin, m.sequence) {
                        self.stats.rx_stale += 1;
                    } else {
                        match body {
                            MessageBody::Cmn(c) if rx.channel == Channel::Short => {
                                self.on_cmn(now, origin, &m, c.degree, &c.members, Some(c.force))
                            }
                            MessageBody::Cia(c) if rx.channel == Channel::Short => {
                                self.on_cmn(now, origin, &m, c.degree, &[], None)
                            }
                            MessageBody::Tc(tc)
                                if rx.channel == Channel::Short
                                    && self.short.is_sym_neighbour(rx.source, now)
                                    && self.same_cluster(rx.source, now) =>
                            {
                                let v = SimDuration::from_secs_f64(decode_vtime(m.vtime));
                                let adv = tc.advertised.iter().filter_map(|a| addr_to_node(*a));
                                self.routes_dirty |= self.intra.process_tc(now, origin, tc.ansn, adv, v);
                            }
                            MessageBody::Htc(h)
                                if rx.channel == self.upper()
                                    && self.knows_backbone(now)
                                    && self.upper_nb().is_sym_neighbour(rx.source, now) =>
                            {
                                let v = SimDuration::from_secs_f64(decode_vtime(m.vtime));
                                let adv = h.heads.iter().filter_map(|a| addr_to_node(*a));
                                self.routes_dirty |= self.head_graph.process_tc(now, origin, h.ansn, adv, v);
                                let newer = self
                                    .htc_members
                                    .get(&origin)
                                    .is_none_or(|(ansn, t, _)| *t < now || !crate::seq_newer(*ansn, h.ansn));
                                if newer {
                                    let members = h.members.iter().filter_map(|a| addr_to_node(*a)).collect();
                                    self.htc_members.insert(origin, (h.ansn, now + v, members));
                                    self.cluster_of_dirty = true;
                                }
                            }
                            _ => {}
                        }
                    }
                    self.consider_forwarding(now, &rx, origin, &m);
                }
            }
        }
    }

    fn refresh_routes(&mut self, now: SimTime) {
        if self.cluster_of_dirty {
            self.cluster_of.clear();
            for (&head, (_, t, members)) in &self.htc_members {
                if *t >= now {
                    for &m in members {
                        self.cluster_of.insert(m, head);
                    }
                    self.cluster_of.insert(head, head);
                }
            }
            self.cluster_of_dirty = false;
        }
        if !self.routes_dirty && now <= self.routes_valid_until {
            return;
        }
        let (intra, a) = routes_from(self.id, now, &self.short, self.intra.edges(now));
        let (heads, b) = if self.knows_backbone(now) {
            // A CLSR HTC lists symmetric links: usable both ways.
            let both = self.params.variant == Variant::Clsr;
            let edges = self.head_graph.edges(now);
            let reversed = self.head_graph.edges(now).filter(move |_| both).map(|((a, b), t)| ((b, a), t));
            routes_from(self.id, now, self.upper_nb(), edges.chain(reversed))
        } else {
            (BTreeMap::new(), SimTime::NEVER)
        };
        self.intra_routes = intra;
        self.head_routes = heads;
        self.routes_dirty = false;
        self.routes_valid_until = a.min(b);
    }

    fn purge(&mut self, now: SimTime) {
        let mut changed = self.short.purge(now);
        changed |= self.long.purge(now);
        changed |= self.intra.purge(now);
        changed |= self.head_graph.purge(now);
        self.duplicates.purge(now);
        self.info.retain(|_, i| i.expires >= now);
        let before = self.htc_members.len();
        self.htc_members.retain(|_, (_, t, _)| *t >= now);
        self.cluster_of_dirty |= before != self.htc_members.len();
        self.groups.retain(|_, g| g.expires >= now);
        self.motion.expire(now);
        self.routes_dirty |= changed;
    }
}

impl Protocol for Binc {
    fn on_timer(&mut self, now: SimTime, own: &Kinematics, out: &mut Vec<Outgoing>) {
        let mut short = Vec::new();
        let mut long = Vec::new();
        let holsr = self.params.variant != Variant::Binc;
        if now >= self.next_hello {
            self.purge(now);
            self.maintain(now);
            if holsr {
                short.extend(self.plain_hello_and_state(now, own));
                let seq = self.emitter.next_seq();
                short.push(crate::motion::beacon_message(self.id, seq, self.params.neighb_hold, own));
            } else {
                short.push(self.hello(now, own));
            }
            self.next_hello = self.emitter.next_after(now, self.params.hello_interval);
        }
        if now >= self.next_cmn {
            if self.role.is_head() {
                short.push(if holsr { self.cia(now, own) } else { self.cmn(now, own) });
            }
            self.next_cmn = self.emitter.next_after(now, self.params.cmn_interval);
        }
        if now >= self.next_tc {
            short.extend(self.tc(now));
            self.next_tc = self.emitter.next_after(now, self.params.tc_interval);
        }
        if now >= self.next_chello {
            if self.role.is_head() && self.upper() == Channel::Long {
                long.push(if holsr { self.plain_hello(Channel::Long, now) } else { self.c_hello(now, own) });
            }
            self.next_chello = self.emitter.next_after(now, self.params.c_hello_interval);
        }
        if now >= self.next_htc {
            if self.on_backbone(now) {
                let m = self.htc(now);
                if self.upper() == Channel::Short { short.push(m) } else { long.push(m) }
            }
            self.next_htc = self.emitter.next_after(now, self.params.htc_interval);
        }
        self.emitter.flush(now, [short, long], out);
    }

    fn on_receive(&mut self, now: SimTime, rx: Received<'_>, _own: &Kinematics, out: &mut Vec<Outgoing>) {
        self.receive(now, rx);
        if let Some(bye) = self.farewell.take() {
            let mut msgs = [Vec::new(), Vec::new()];
            msgs[self.upper().index()].push(bye);
            self.emitter.flush(now, msgs, out);
        }
    }

    fn poll_at(&self) -> SimTime {
        self.next_hello
            .min(self.next_tc)
            .min(self.next_cmn)
            .min(self.next_chello)
            .min(self.next_htc)
            .min(self.emitter.forward_at())
    }

    fn neighbours(&self) -> &NeighbourTable {
        &self.motion
    }

    fn long_channel_enabled(&self) -> bool {
        self.role.is_head() && self.upper() == Channel::Long
    }

    /// Hierarchical routing (IV-B-4): inside the cluster (and the 2-hop
    /// neighbourhood) directly; a member sends everything else to its head;
    /// a head looks the destination's cluster up in the HTC member lists
    /// and routes to its head over the long channel.
    fn next_hop(&mut self, now: SimTime, dest: NodeId) -> Option<NextHop> {
        self.refresh_routes(now);
        if let Some(r) = self.intra_routes.get(&dest) {
            return Some(NextHop { node: r.next_hop, channel: Channel::Short });
        }
        if self.knows_backbone(now) {
            let upper = self.upper();
            let hop = self
                .cluster_of
                .get(&dest)
                .and_then(|t| self.head_routes.get(t))
                .map(|r| NextHop { node: r.next_hop, channel: upper });
            if hop.is_some() || self.role.is_head() {
                return hop;
            }
        }
        match self.role {
            Role::Unclustered { .. } => None,
            Role::Member { head, .. } => {
                // A head that stepped down says so in its HELLO: while the
                // member waits out MAX_WAITING_TIME, traffic goes to the
                // head its old head now names, not back through it.
                let stepped_down = self.info_of(head, now).filter(|i| i.state & state_bits::HEAD == 0);
                let via = match stepped_down.and_then(|i| i.head) {
                    Some(h) if self.intra_routes.contains_key(&h) => h,
                    _ if stepped_down.is_some() => return None,
                    _ => head,
                };
                self.intra_routes.get(&via).map(|r| NextHop { node: r.next_hop, channel: Channel::Short })
            }
            Role::Head { .. } => None,
        }
    }

    fn routing_snapshot(&mut self, now: SimTime) -> RoutingSnapshot {
        self.refresh_routes(now);
        let mut routes: BTreeMap<NodeId, Route> = self.intra_routes.clone();
        if self.knows_backbone(now) {
            for (&dest, &head) in &self.cluster_of {
                if routes.contains_key(&dest) || dest == self.id {
                    continue;
                }
                if let Some(r) = self.head_routes.get(&head) {
                    let hops = if dest == head { r.hops } else { r.hops + 1 };
                    routes.insert(dest, Route { destination: dest, next_hop: r.next_hop, hops });
                }
            }
        }
        let mprs = self.short.compute_mprs(self.id, now, true).into_iter().collect();
        RoutingSnapshot { mprs, routes: routes.into_values().collect() }
    }

    fn cluster(&self) -> Option<ClusterView> {
        Some(match self.role {
            Role::Unclustered { since, .. } => ClusterView::unclustered(since),
            Role::Member { head, hops, last_cmn } => ClusterView {
                role: ClusterRole::Member,
                head: Some(head),
                hops,
                since: last_cmn,
                leader: self.leader,
                level: self.level,
                group_force: self.group_force,
                pattern: None,
            },
            Role::Head { since, .. } => ClusterView {
                role: ClusterRole::Head,
                head: Some(self.id),
                hops: 0,
                since,
                leader: self.leader,
                level: self.level,
                group_force: self.group_force,
                pattern: self.pattern,
            },
        })
    }

    fn formation_level(&self, n: NodeId, now: SimTime) -> Option<u8> {
        let head = self.my_head()?;
        self.info_of(n, now).filter(|i| i.head == Some(head)).map(|i| i.level)
    }

    fn stats(&self) -> ProtocolStats {
        self.stats
    }
}
