//! Packet capture: every transmitted frame as an IPv4/UDP datagram, so that
//! Wireshark and tshark dissect it. RFC 3626 packets go from port 698 to
//! port 698 of 255.255.255.255; data packets from port 5001 to port 5001 of
//! the next hop. Addresses are the nodes' main addresses, except that with
//! flat OLSR on both radios a long-radio frame goes between the nodes'
//! second-interface addresses; timestamps are the simulated time.

use std::fs::File;
use std::io::{self, BufWriter};
use std::net::Ipv4Addr;
use std::path::{Path, PathBuf};
use std::time::Duration;

use binc_proto::Channel;
use binc_wire::ip::Ipv4UdpRepr;
use binc_wire::{node_to_addr, second_iface_addr};
use pcap_file::DataLink;
use pcap_file::pcap::{PcapHeader, PcapPacket, PcapWriter};

use crate::engine::{FrameKind, PacketTap, SimError, TxRecord};

/// UDP port of OLSR (RFC 3626 section 3.1).
pub const OLSR_PORT: u16 = 698;
/// UDP port of binc data packets.
pub const DATA_PORT: u16 = 5001;

/// Writes a pcap file under a temporary name, renamed on `finish`.
pub struct PcapTap {
    writer: PcapWriter<BufWriter<File>>,
    tmp: PathBuf,
    path: PathBuf,
    buf: Vec<u8>,
    second_ifaces: bool,
}

impl PcapTap {
    /// Starts a capture that will end up at `path`.
    pub fn create(path: &Path) -> io::Result<PcapTap> {
        let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_else(|| "capture".into());
        let tmp = path.with_file_name(format!(".{name}.tmp-{}", crate::output::temporary_suffix()));
        let header = PcapHeader { datalink: DataLink::IPV4, ..PcapHeader::default() };
        let writer = PcapWriter::with_header(BufWriter::new(File::create(&tmp)?), header).map_err(io::Error::other)?;
        Ok(PcapTap { writer, tmp, path: path.to_path_buf(), buf: Vec::new(), second_ifaces: false })
    }

    /// Long-radio frames carry the nodes' second-interface addresses (flat
    /// OLSR on both radios).
    pub fn with_second_interfaces(mut self, on: bool) -> PcapTap {
        self.second_ifaces = on;
        self
    }

    fn error(&self, source: io::Error) -> SimError {
        SimError::Tap { path: Some(self.path.clone()), source }
    }
}

/// The IPv4/UDP datagram of a transmitted frame, into `out`: one hop
/// (TTL 1) from the sender to the next hop or to 255.255.255.255, between
/// second-interface addresses on the long radio with `second_ifaces`.
pub fn datagram(rec: &TxRecord<'_>, second_ifaces: bool, out: &mut Vec<u8>) -> binc_wire::Result<()> {
    let addr = if second_ifaces && rec.channel == Channel::Long { second_iface_addr } else { node_to_addr };
    let (dst, port) = match (rec.kind, rec.target) {
        (FrameKind::Data, Some(t)) => (addr(t), DATA_PORT),
        (FrameKind::Data, None) => (Ipv4Addr::BROADCAST, DATA_PORT),
        // The engine never taps an ACK (it carries no IP datagram).
        (FrameKind::Protocol | FrameKind::Ack, _) => (Ipv4Addr::BROADCAST, OLSR_PORT),
    };
    let repr = Ipv4UdpRepr {
        src: addr(rec.sender),
        dst,
        src_port: port,
        dst_port: port,
        payload_len: rec.bytes.len(),
        ttl: 1,
    };
    repr.emit_datagram(rec.bytes, out)
}

impl PacketTap for PcapTap {
    fn frame(&mut self, rec: &TxRecord<'_>) -> Result<(), SimError> {
        datagram(rec, self.second_ifaces, &mut self.buf).map_err(|e| self.error(io::Error::other(e)))?;
        let ts = Duration::from_micros(rec.time.0);
        let len = u32::try_from(self.buf.len()).expect("a datagram is shorter than 64 KiB");
        self.writer.write_packet(&PcapPacket::new(ts, len, &self.buf)).map_err(|e| self.error(io::Error::other(e)))?;
        Ok(())
    }

    fn finish(self: Box<Self>) -> Result<(), SimError> {
        let PcapTap { writer, tmp, path, .. } = *self;
        let fail = |source| SimError::Tap { path: Some(path.clone()), source };
        let mut w = writer.into_writer();
        io::Write::flush(&mut w).map_err(fail)?;
        drop(w);
        std::fs::rename(&tmp, &path).map_err(fail)
    }
}

#[cfg(test)]
mod tests {
    use binc_proto::{Channel, SimTime};

    use super::*;

    #[test]
    fn frames_become_the_same_datagrams_as_before() {
        // Bytes of the hand-built header this module wrote before the
        // headers moved to binc_wire::ip: a data frame from node 2 to
        // node 5 with a 3-byte payload.
        let rec = TxRecord {
            time: SimTime(1),
            sender: 2,
            channel: Channel::Short,
            kind: FrameKind::Data,
            target: Some(5),
            bytes: &[1, 2, 3],
        };
        let mut out = Vec::new();
        datagram(&rec, false, &mut out).unwrap();
        let want: [u8; 31] = [
            0x45, 0x00, 0x00, 0x1f, 0x00, 0x00, 0x40, 0x00, 0x01, 0x11, 0x65, 0xc6, 10, 0, 0, 3, 10, 0, 0, 6, 0x13,
            0x89, 0x13, 0x89, 0x00, 0x0b, 0x00, 0x00, 1, 2, 3,
        ];
        assert_eq!(out, want);
        let olsr = TxRecord { kind: FrameKind::Protocol, target: None, ..rec };
        datagram(&olsr, false, &mut out).unwrap();
        assert_eq!(&out[16..20], &[255; 4]);
        assert_eq!(&out[20..24], &[0x02, 0xba, 0x02, 0xba]);
    }
}
