//! IEEE 802.11 DCF (`radio.mac = "csma"`), for both channels: physical
//! carrier sense within `carrier_sense_factor` times a channel's range,
//! DIFS, a backoff of [0, CW] slots that counts down only while the medium
//! has been idle for DIFS and freezes while it is busy, binary exponential
//! growth of CW from CW_min to CW_max on every failed unicast try, a post-
//! transmission backoff after every frame, broadcast frames sent once
//! without acknowledgement, unicast frames acknowledged after SIFS (the ACK
//! occupies the medium and can collide) and retried up to the retry limit,
//! duplicate retransmissions recognised by the receiver, and a bounded
//! interface queue.
//!
//! Carrier sense is counted, not searched: a transmission marks every
//! interface within carrier-sense range busy when it starts and idle when
//! it ends (found with the spatial grid, so a frame costs O(nodes in
//! carrier-sense range)), and an interface's access is one scheduled event
//! that a busy medium cancels. Two interfaces whose backoffs end in the same
//! slot both transmit (sensing takes longer than zero), as in 802.11.
//!
//! docs/model.md (Medium access) lists the defaults and the simplifications.

use binc_proto::{Channel, SimDuration, SimTime};
use rand::RngExt;

use super::frame::{Frame, FrameKind};
use super::{Event, Simulation};
use crate::event::EventClass;

/// The DCF state of one interface.
#[derive(Debug, Default)]
pub(super) struct Dcf {
    /// Transmissions on air within carrier-sense range, its own included.
    busy: u32,
    /// While the medium is idle: when backoff slots start to count (DIFS
    /// after it went idle).
    count_from: SimTime,
    /// Backoff slots left as of `count_from` (0: none pending).
    slots: u32,
    /// The contention window, slots (0 before first use: CW_min).
    cw: u32,
    /// When the pending access is due, if one is scheduled.
    access_at: Option<SimTime>,
    /// Tags the pending access and ACK timeout: an event with another tag
    /// is stale.
    tag: u32,
    /// The unicast frame sent and waiting for its ACK.
    awaiting: Option<Frame>,
    /// Retries of the frame in service so far.
    retries: u8,
    /// The interface's next MAC sequence number.
    next_seq: u16,
    /// The sequence number of the last unicast frame taken from each
    /// transmitter (802.11's duplicate cache; a transmitter retries a frame
    /// before it sends another, so the last one is enough).
    last_taken: Vec<(u32, u16)>,
}

impl Dcf {
    /// Backoff slots left at `t` if the medium has been idle since before
    /// `count_from` (a partly elapsed slot does not count).
    fn slots_at(&self, t: SimTime, slot: u64) -> u32 {
        let elapsed = t.0.saturating_sub(self.count_from.0) / slot;
        self.slots.saturating_sub(u32::try_from(elapsed).unwrap_or(u32::MAX))
    }

    /// The frame sent and waiting for its ACK, if any.
    pub fn awaited(&self) -> Option<&Frame> {
        self.awaiting.as_ref()
    }
}

impl Simulation {
    fn dcf(&mut self, i: u32, c: usize) -> &mut Dcf {
        &mut self.medium.ifaces[i as usize][c].dcf
    }

    fn slot(&self) -> u64 {
        u64::from(self.cfg.radio.dcf.slot_us)
    }

    pub(super) fn sifs(&self) -> SimDuration {
        SimDuration(u64::from(self.cfg.radio.dcf.sifs_us))
    }

    fn difs(&self) -> SimDuration {
        self.sifs() + SimDuration(2 * self.slot())
    }

    fn cw_min(&self) -> u32 {
        self.cfg.radio.dcf.cw_min
    }

    /// The PLCP preamble and header every frame carries on air.
    pub(super) fn preamble(&self) -> SimDuration {
        SimDuration(u64::from(self.cfg.radio.dcf.preamble_us))
    }

    /// A fresh backoff: uniform in [0, CW] slots, from the node's MAC
    /// stream.
    fn draw_backoff(&mut self, i: u32, c: usize) {
        let cw = self.dcf(i, c).cw.max(self.cw_min());
        let slots = self.medium.mac_rng[i as usize].random_range(0..=cw);
        let d = self.dcf(i, c);
        d.cw = cw;
        d.slots = slots;
    }

    /// After a frame is queued: a frame that finds the medium busy (and no
    /// backoff pending) draws one, then the interface contends.
    pub(super) fn mac_kick(&mut self, i: u32, c: usize, t: SimTime) {
        let d = &self.medium.ifaces[i as usize][c].dcf;
        if d.busy > 0 && d.slots == 0 && d.access_at.is_none() && d.awaiting.is_none() {
            self.draw_backoff(i, c);
        }
        self.contend(i, c, t);
    }

    /// Schedules the access of the frame at the head of the queue, if the
    /// interface is free to contend and the medium is idle: DIFS after the
    /// medium went idle, plus the backoff slots left.
    fn contend(&mut self, i: u32, c: usize, t: SimTime) {
        let slot = self.slot();
        let iface = &mut self.medium.ifaces[i as usize][c];
        let d = &mut iface.dcf;
        let free = iface.sending.is_none() && d.awaiting.is_none() && d.access_at.is_none();
        if iface.queue.is_empty() || !free || d.busy > 0 {
            return;
        }
        let at = SimTime(d.count_from.0 + u64::from(d.slots) * slot).max(t);
        d.access_at = Some(at);
        d.tag = d.tag.wrapping_add(1);
        let tag = d.tag;
        self.queue.push(at, EventClass::Timer, Event::MacAccess(i, c as u8, tag));
    }

    /// The backoff of interface (i, c) ran out: its head frame goes on air.
    pub(super) fn on_mac_access(&mut self, i: u32, c: usize, tag: u32, t: SimTime) {
        let d = self.dcf(i, c);
        if d.tag != tag || d.access_at != Some(t) {
            return; // cancelled by a busy medium
        }
        d.access_at = None;
        d.slots = 0;
        self.start_tx(i, Channel::ALL[c], t);
    }

    /// A transmission within carrier-sense range of (j, c) starts at `t`.
    /// The first one freezes the backoff, unless the access is due in this
    /// very slot.
    pub(super) fn sense_start(&mut self, j: u32, c: usize, t: SimTime) {
        let slot = self.slot();
        let d = self.dcf(j, c);
        d.busy += 1;
        if d.busy > 1 {
            return;
        }
        match d.access_at {
            Some(at) if at <= t => {} // same slot: it transmits too
            _ => {
                d.slots = d.slots_at(t, slot);
                if d.access_at.take().is_some() {
                    d.tag = d.tag.wrapping_add(1);
                }
            }
        }
    }

    /// A transmission within carrier-sense range of (j, c) ends at `t`; if
    /// it was the last, the medium is idle and slots count again after
    /// DIFS.
    pub(super) fn sense_end(&mut self, j: u32, c: usize, t: SimTime) {
        let difs = self.difs();
        let d = self.dcf(j, c);
        d.busy -= 1;
        if d.busy == 0 {
            d.count_from = t + difs;
            self.contend(j, c, t);
        }
    }

    /// The MAC sequence number of a frame going on air for the first time.
    pub(super) fn mac_sequence(&mut self, i: u32, c: usize) -> u16 {
        let d = self.dcf(i, c);
        // 0 marks a frame not yet sent: the count wraps from 65535 to 1.
        d.next_seq = d.next_seq.checked_add(1).unwrap_or(1);
        d.next_seq
    }

    /// Interface (i, c) is done with its frame (a broadcast sent, a unicast
    /// acknowledged or given up): CW goes back to CW_min and a
    /// post-transmission backoff is drawn.
    pub(super) fn frame_done(&mut self, i: u32, c: usize) {
        let cw_min = self.cw_min();
        let d = self.dcf(i, c);
        d.cw = cw_min;
        d.retries = 0;
        self.draw_backoff(i, c);
    }

    /// Interface (i, c) finished sending unicast `frame` at `t`: it waits
    /// for the ACK for SIFS, the ACK's airtime and a slot.
    pub(super) fn await_ack(&mut self, i: u32, c: usize, frame: Frame, t: SimTime) {
        let wait = self.sifs() + self.ack_airtime(c) + SimDuration(self.slot());
        let d = self.dcf(i, c);
        d.awaiting = Some(frame);
        d.tag = d.tag.wrapping_add(1);
        let tag = d.tag;
        self.queue.push(t + wait, EventClass::Timer, Event::AckTimeout(i, c as u8, tag));
    }

    /// Airtime of an ACK on channel c.
    pub(super) fn ack_airtime(&self, c: usize) -> SimDuration {
        self.preamble() + self.medium.channels[c].mac_airtime(self.cfg.radio.dcf.ack_bytes as usize)
    }

    /// Receiver j took unicast frame (sender, seq) intact: whether it is new
    /// (not a retransmission of the last one taken from that sender).
    pub(super) fn take_unicast(&mut self, j: u32, c: usize, sender: u32, seq: u16) -> bool {
        let d = self.dcf(j, c);
        match d.last_taken.iter_mut().find(|(s, _)| *s == sender) {
            Some((_, last)) if *last == seq => false,
            Some((_, last)) => {
                *last = seq;
                true
            }
            None => {
                d.last_taken.push((sender, seq));
                true
            }
        }
    }

    /// An ACK from `from` reached `i` intact at `t`: if `i` was waiting for
    /// it, the frame is done.
    pub(super) fn on_ack(&mut self, i: u32, c: usize, from: u32, t: SimTime) {
        let d = self.dcf(i, c);
        if d.awaiting.as_ref().is_none_or(|f| f.target != Some(from)) {
            return;
        }
        d.awaiting = None;
        d.tag = d.tag.wrapping_add(1); // the timeout is stale
        self.recorder.net.mac.acked += 1;
        self.frame_done(i, c);
        self.contend(i, c, t);
    }

    /// No ACK came: the frame is retried with a doubled window, or dropped
    /// once the retry limit is spent.
    pub(super) fn on_ack_timeout(&mut self, i: u32, c: usize, tag: u32, t: SimTime) {
        let (cw_min, cw_max, limit) = (self.cw_min(), self.cfg.radio.dcf.cw_max, self.cfg.radio.dcf.retry_limit);
        let d = self.dcf(i, c);
        if d.tag != tag {
            return;
        }
        let Some(frame) = d.awaiting.take() else { return };
        self.recorder.net.mac.ack_timeouts += 1;
        let d = self.dcf(i, c);
        if d.retries >= limit {
            let mac = &mut self.recorder.net.mac;
            mac.retry_limit_drops += 1;
            if frame.taken {
                mac.retry_limit_drops_delivered += 1;
            } else {
                self.traffic.data.dropped_link += 1;
            }
            self.frame_done(i, c);
        } else {
            d.retries += 1;
            d.cw = (2 * d.cw.max(cw_min) + 1).min(cw_max);
            self.medium.ifaces[i as usize][c].queue.push_front(frame);
            self.draw_backoff(i, c);
        }
        self.contend(i, c, t);
    }

    /// SIFS after taking a unicast frame, `j` acknowledges it to `to`,
    /// without sensing the medium.
    pub(super) fn on_ack_send(&mut self, j: u32, c: usize, to: u32, t: SimTime) {
        let channel = Channel::ALL[c];
        if self.medium.ifaces[j as usize][c].sending.is_some() || !self.medium.on[c][j as usize] {
            return;
        }
        self.recorder.net.mac.acks_sent += 1;
        self.transmit(j, channel, Frame::new(FrameKind::Ack, Vec::new(), Some(to), 0), 0, t);
    }
}
