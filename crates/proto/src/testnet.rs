//! A two-channel test network for driving protocol instances directly,
//! sans IO: every packet is delivered instantly and losslessly along a
//! scripted set of links per channel. A long-channel link carries packets
//! only while both ends had their long radio on at the start of the
//! instant, as in the simulator (which switches radios between steps).
//! Packets a node sends while receiving (a forward, a farewell) are
//! delivered in the same instant, in FIFO order.

use std::collections::{BTreeSet, VecDeque};

use binc_wire::PacketRepr;

use crate::{Channel, Kinematics, NodeId, Outgoing, Protocol, Received, SimDuration, SimTime};

/// Time `s` seconds after the start.
pub(crate) fn secs(s: f64) -> SimTime {
    SimTime::ZERO + SimDuration::from_secs_f64(s)
}

/// Scripted links: unordered node pairs per channel.
#[derive(Debug, Clone, Default)]
pub(crate) struct Links {
    short: BTreeSet<(NodeId, NodeId)>,
    long: BTreeSet<(NodeId, NodeId)>,
    /// Short-channel links that carry packets one way only: (from, to).
    one_way: BTreeSet<(NodeId, NodeId)>,
    /// Long-channel links that carry packets one way only: (from, to).
    long_one_way: BTreeSet<(NodeId, NodeId)>,
}

impl Links {
    /// Short-channel links along `pairs`, no long-channel links.
    pub(crate) fn short(pairs: &[(NodeId, NodeId)]) -> Links {
        let mut l = Links::default();
        for &(a, b) in pairs {
            l.short.insert((a.min(b), a.max(b)));
        }
        l
    }

    /// Adds long-channel links along `pairs`.
    pub(crate) fn with_long(mut self, pairs: &[(NodeId, NodeId)]) -> Links {
        for &(a, b) in pairs {
            self.long.insert((a.min(b), a.max(b)));
        }
        self
    }

    /// Adds short-channel links that carry packets only from the first
    /// node of each pair to the second (a fading link heard one way).
    pub(crate) fn with_one_way(mut self, pairs: &[(NodeId, NodeId)]) -> Links {
        self.one_way.extend(pairs.iter().copied());
        self
    }

    /// Adds long-channel links that carry packets only from the first
    /// node of each pair to the second.
    pub(crate) fn with_long_one_way(mut self, pairs: &[(NodeId, NodeId)]) -> Links {
        self.long_one_way.extend(pairs.iter().copied());
        self
    }

    /// Whether a packet `a` sends on `ch` reaches `b`.
    fn linked(&self, ch: Channel, a: NodeId, b: NodeId) -> bool {
        let set = match ch {
            Channel::Short => &self.short,
            Channel::Long => &self.long,
        };
        let one_way = match ch {
            Channel::Short => &self.one_way,
            Channel::Long => &self.long_one_way,
        };
        set.contains(&(a.min(b), a.max(b))) || one_way.contains(&(a, b))
    }
}

/// One packet the network carried.
#[derive(Debug, Clone)]
pub(crate) struct Sent {
    /// When it was sent.
    pub at: SimTime,
    /// Its transmitter.
    pub from: NodeId,
    /// Its radio.
    pub channel: Channel,
    /// The packet, parsed.
    pub packet: PacketRepr,
}

/// Protocol instances on scripted links.
pub(crate) struct TestNet<P: Protocol> {
    /// The nodes, by id.
    pub nodes: Vec<P>,
    /// Each node's own kinematics (its sensor reading), by id.
    pub kinematics: Vec<Kinematics>,
    /// The current time.
    pub now: SimTime,
    /// Every packet sent, in order.
    pub log: Vec<Sent>,
    /// Whose long radio is on in this instant.
    long_on: Vec<bool>,
}

impl<P: Protocol> TestNet<P> {
    /// A network of `nodes`, all at rest at the origin.
    pub(crate) fn new(nodes: Vec<P>) -> TestNet<P> {
        let kinematics = vec![Kinematics::default(); nodes.len()];
        let long_on = vec![false; nodes.len()];
        TestNet { nodes, kinematics, now: SimTime::ZERO, log: Vec::new(), long_on }
    }

    /// Runs every timer before `end` seconds over `links`.
    pub(crate) fn run(&mut self, end: f64, links: &Links) {
        let end = secs(end);
        loop {
            let next = self.nodes.iter().map(|n| n.poll_at()).min().unwrap_or(SimTime::NEVER);
            if next >= end {
                self.now = end;
                return;
            }
            self.now = next;
            self.switch_radios();
            for i in 0..self.nodes.len() {
                if self.nodes[i].poll_at() <= self.now {
                    let mut out = Vec::new();
                    self.nodes[i].on_timer(self.now, &self.kinematics[i], &mut out);
                    self.deliver(i as NodeId, out, links);
                }
            }
        }
    }

    /// Sends `bytes` from `from` on `channel` now, as if `from` had.
    pub(crate) fn inject(&mut self, from: NodeId, channel: Channel, bytes: Vec<u8>, links: &Links) {
        self.switch_radios();
        self.deliver(from, vec![Outgoing { channel, bytes }], links);
    }

    fn switch_radios(&mut self) {
        for (on, n) in self.long_on.iter_mut().zip(&self.nodes) {
            *on = n.long_channel_enabled();
        }
    }

    fn deliver(&mut self, from: NodeId, out: Vec<Outgoing>, links: &Links) {
        let mut queue: VecDeque<(NodeId, Outgoing)> = out.into_iter().map(|o| (from, o)).collect();
        while let Some((i, o)) = queue.pop_front() {
            let packet = PacketRepr::parse_bytes(&o.bytes).expect("own packets parse");
            self.log.push(Sent { at: self.now, from: i, channel: o.channel, packet });
            let radio = |n: NodeId| o.channel == Channel::Short || self.long_on[n as usize];
            if !radio(i) {
                continue;
            }
            for j in 0..self.nodes.len() as NodeId {
                if j == i || !links.linked(o.channel, i, j) || !radio(j) {
                    continue;
                }
                let rx = Received { channel: o.channel, source: i, bytes: &o.bytes };
                let mut answer = Vec::new();
                self.nodes[j as usize].on_receive(self.now, rx, &self.kinematics[j as usize], &mut answer);
                queue.extend(answer.into_iter().map(|a| (j, a)));
            }
        }
    }

    /// The messages of type `t` sent, with their transmitter.
    pub(crate) fn messages(&self, t: u8) -> impl Iterator<Item = (NodeId, &binc_wire::MessageRepr)> {
        self.log
            .iter()
            .flat_map(move |s| s.packet.messages.iter().filter(move |m| m.msg_type() == t).map(move |m| (s.from, m)))
    }
}
