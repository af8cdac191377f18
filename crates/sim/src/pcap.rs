//! Packet capture: every transmitted frame as an IPv4/UDP datagram, so that
//! Wireshark and tshark dissect it. RFC 3626 packets go from port 698 to
//! port 698 of 255.255.255.255; data packets from port 5001 to port 5001 of
//! the next hop. Addresses are the nodes' main addresses, timestamps the
//! simulated time.

use std::fs::File;
use std::io::{self, BufWriter};
use std::path::{Path, PathBuf};
use std::time::Duration;

use binc_wire::node_to_addr;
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
}

impl PcapTap {
    /// Starts a capture that will end up at `path`.
    pub fn create(path: &Path) -> io::Result<PcapTap> {
        let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_else(|| "capture".into());
        let tmp = path.with_file_name(format!(".{name}.tmp-{}", std::process::id()));
        let header = PcapHeader { datalink: DataLink::IPV4, ..PcapHeader::default() };
        let writer = PcapWriter::with_header(BufWriter::new(File::create(&tmp)?), header).map_err(io::Error::other)?;
        Ok(PcapTap { writer, tmp, path: path.to_path_buf(), buf: Vec::new() })
    }

    fn error(&self, source: io::Error) -> SimError {
        SimError::Tap { path: Some(self.path.clone()), source }
    }
}

/// An IPv4 header + UDP header + payload.
pub fn ipv4_udp(src: [u8; 4], dst: [u8; 4], port: u16, payload: &[u8], out: &mut Vec<u8>) {
    let total = 20 + 8 + payload.len();
    out.clear();
    out.extend_from_slice(&[0x45, 0x00]);
    out.extend_from_slice(&(total as u16).to_be_bytes());
    out.extend_from_slice(&[0, 0, 0x40, 0x00, 1, 17, 0, 0]); // id 0, DF, TTL 1, UDP
    out.extend_from_slice(&src);
    out.extend_from_slice(&dst);
    let mut sum: u32 = out.chunks_exact(2).map(|w| u32::from(u16::from_be_bytes([w[0], w[1]]))).sum();
    while sum > 0xffff {
        sum = (sum & 0xffff) + (sum >> 16);
    }
    out[10..12].copy_from_slice(&(!(sum as u16)).to_be_bytes());
    out.extend_from_slice(&port.to_be_bytes());
    out.extend_from_slice(&port.to_be_bytes());
    out.extend_from_slice(&((8 + payload.len()) as u16).to_be_bytes());
    out.extend_from_slice(&[0, 0]); // no UDP checksum (allowed over IPv4)
    out.extend_from_slice(payload);
}

impl PacketTap for PcapTap {
    fn frame(&mut self, rec: &TxRecord<'_>) -> Result<(), SimError> {
        let src = node_to_addr(rec.sender).octets();
        let (dst, port) = match (rec.kind, rec.target) {
            (FrameKind::Data, Some(t)) => (node_to_addr(t).octets(), DATA_PORT),
            (FrameKind::Data, None) => ([255; 4], DATA_PORT),
            (FrameKind::Protocol, _) => ([255; 4], OLSR_PORT),
        };
        ipv4_udp(src, dst, port, rec.bytes, &mut self.buf);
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
    use super::*;

    #[test]
    fn ipv4_header_checksum_verifies() {
        let mut out = Vec::new();
        ipv4_udp([10, 0, 0, 1], [255; 4], OLSR_PORT, &[1, 2, 3, 4], &mut out);
        assert_eq!(out.len(), 32);
        let sum: u32 = out[..20].chunks_exact(2).map(|w| u32::from(u16::from_be_bytes([w[0], w[1]]))).sum();
        let folded = (sum & 0xffff) + (sum >> 16);
        assert_eq!(folded, 0xffff, "one's complement sum of a valid header");
        assert_eq!(&out[20..22], &698u16.to_be_bytes());
        assert_eq!(&out[24..26], &12u16.to_be_bytes());
    }
}
