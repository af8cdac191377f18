//! Message generation: HELLO (section 6.2, and the HELLO body and link
//! blocks every protocol sends), MID (section 5.2) and TC (section 9.3).

use std::collections::{BTreeMap, BTreeSet};
use std::net::Ipv4Addr;

use binc_wire::{
    HelloRepr, LinkBlock, LinkCode, MessageBody, MessageRepr, MidRepr, TcRepr, encode_vtime, node_to_addr,
};

use super::Olsr;
use super::emitter::ttl;
use super::interfaces::{self, SecondInterface};
use super::timing::OlsrTiming;
use crate::{Channel, NodeId, SimTime};

/// The body of an RFC 3626 HELLO (section 6.1) with `entries`, from the
/// node's timing (Htime, willingness).
pub fn plain_hello_body(t: &OlsrTiming, entries: &[(NodeId, LinkCode)]) -> MessageBody {
    MessageBody::Hello(HelloRepr {
        htime: encode_vtime(t.hello_interval.as_secs_f64()),
        willingness: t.willingness,
        blocks: link_blocks(entries),
    })
}

/// The link blocks of a HELLO: one block per link code, codes and addresses
/// in increasing order.
pub fn link_blocks(entries: &[(NodeId, LinkCode)]) -> Vec<LinkBlock> {
    link_blocks_of(entries.iter().map(|&(n, code)| (node_to_addr(n), code)))
}

/// [`link_blocks`] of (interface address, link code) entries.
pub fn link_blocks_of(entries: impl Iterator<Item = (Ipv4Addr, LinkCode)>) -> Vec<LinkBlock> {
    let mut blocks: BTreeMap<LinkCode, Vec<Ipv4Addr>> = BTreeMap::new();
    for (a, code) in entries {
        blocks.entry(code).or_default().push(a);
    }
    blocks
        .into_iter()
        .map(|(code, mut addrs)| {
            addrs.sort_unstable();
            LinkBlock { code, addrs }
        })
        .collect()
}

impl Olsr {
    // ---- section 6.2: HELLO generation ------------------------------------

    pub(super) fn hello_message(&mut self, now: SimTime) -> MessageRepr {
        let t = self.params.timing;
        let entries = self.repo.nb.hello_entries(self.id, now, self.params.remove_redundant_mprs);
        self.emitter.message(ttl::ONE_HOP, t.neighb_hold, plain_hello_body(&t, &entries))
    }

    /// With two interfaces, the HELLO of each (section 6.2), from the MPR
    /// set over both.
    pub(super) fn hello_messages(&mut self, now: SimTime, s: &SecondInterface) -> [MessageRepr; 2] {
        let t = self.params.timing;
        let nbs = [&self.repo.nb, &s.nb];
        let mprs = interfaces::joint_mprs(self.id, now, nbs, self.params.remove_redundant_mprs);
        Channel::ALL.map(|c| {
            let entries = interfaces::iface_hello_entries(now, c, nbs, &mprs);
            let body = MessageBody::Hello(HelloRepr {
                htime: encode_vtime(t.hello_interval.as_secs_f64()),
                willingness: t.willingness,
                blocks: link_blocks_of(entries.into_iter()),
            });
            self.emitter.message(ttl::ONE_HOP, t.neighb_hold, body)
        })
    }

    // ---- section 5.2: MID generation --------------------------------------

    /// The MID declaring the second interface, flooded like a TC
    /// (MID_INTERVAL = TC_INTERVAL, MID_HOLD_TIME = TOP_HOLD_TIME).
    pub(super) fn mid_message(&mut self) -> MessageRepr {
        let body = MessageBody::Mid(MidRepr { interfaces: vec![interfaces::iface_addr(self.id, Channel::Long)] });
        self.emitter.message(ttl::NETWORK, self.params.timing.top_hold, body)
    }

    // ---- section 9.3: TC generation ---------------------------------------

    pub(super) fn tc_message(&mut self, now: SimTime) -> Option<MessageRepr> {
        let mut selectors: BTreeSet<NodeId> = self.repo.nb.selectors(now).collect();
        if let Some(s) = &self.second {
            selectors.extend(s.nb.selectors(now));
        }
        let hold = self.params.timing.top_hold;
        let empty = selectors.is_empty();
        self.advertised.update(now, selectors, empty, hold);
        if !self.advertised.must_send(now, self.advertised.content().is_empty()) {
            return None;
        }
        let body = TcRepr {
            ansn: self.advertised.ansn(),
            advertised: self.advertised.content().iter().copied().map(node_to_addr).collect(),
        };
        Some(self.emitter.message(ttl::NETWORK, hold, MessageBody::Tc(body)))
    }
}
