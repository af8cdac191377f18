//! The BEACON message as protocols use it: building one from the node's own
//! state, and folding a received one into the neighbour table. Shared by
//! every protocol that carries control data in its own message.

use binc_wire::{BeaconRepr, MessageBody, MessageRepr, addr_to_node, decode_vtime};
use glam::DVec2;

use crate::{Kinematics, NeighbourReport, NeighbourTable, NodeId, SimDuration, SimTime, seq_newer};

/// The body of a BEACON reporting `own` (control data: position and
/// velocity, as f32).
pub fn beacon_body(own: &Kinematics) -> MessageBody {
    MessageBody::Beacon(BeaconRepr {
        position: [own.position.x as f32, own.position.y as f32],
        velocity: [own.velocity.x as f32, own.velocity.y as f32],
    })
}

/// What became of a received BEACON.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BeaconOutcome {
    /// Stored as the newest report of its originator.
    Stored,
    /// Not newer than the valid report already held.
    Stale,
    /// Our own, or from an address that is no node.
    Ignored,
}

impl NeighbourTable {
    /// Folds a received BEACON into the table, valid for its Vtime from
    /// `now`; a report is replaced only by a newer sequence number (or once
    /// it has expired).
    pub fn accept_beacon(&mut self, now: SimTime, me: NodeId, m: &MessageRepr, b: &BeaconRepr) -> BeaconOutcome {
        self.accept_report(now, me, m, b.position, b.velocity)
    }

    /// Folds the position and velocity carried by any message (a BEACON, a
    /// fused HELLO) into the table, valid for the message's Vtime.
    pub fn accept_report(
        &mut self,
        now: SimTime,
        me: NodeId,
        m: &MessageRepr,
        position: [f32; 2],
        velocity: [f32; 2],
    ) -> BeaconOutcome {
        let Some(from) = addr_to_node(m.originator) else { return BeaconOutcome::Ignored };
        if from == me {
            return BeaconOutcome::Ignored;
        }
        let report = NeighbourReport {
            position: DVec2::new(f64::from(position[0]), f64::from(position[1])),
            velocity: DVec2::new(f64::from(velocity[0]), f64::from(velocity[1])),
            heard_at: now,
            expires_at: now + SimDuration::from_secs_f64(decode_vtime(m.vtime)),
            sequence: m.sequence,
        };
        let stored = self.upsert(from, |old| match old {
            Some(old) if old.is_valid(now) && !seq_newer(m.sequence, old.sequence) => None,
            _ => Some(report),
        });
        if stored { BeaconOutcome::Stored } else { BeaconOutcome::Stale }
    }
}
