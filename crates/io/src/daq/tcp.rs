//! Modbus TCP: the same register map and the same exchanges as the RTU path, carried in
//! TCP application data units (ADUs) instead of serial frames.
//!
//! An ADU is the 7-byte MBAP header (transaction id, protocol id 0, the length of what
//! follows, the unit id) and the RTU frame's PDU (function code and data), without the
//! CRC: TCP checks the bytes itself. The master's side, [`TcpLink`], is a [`Link`] that
//! turns each RTU request frame the [`super::link::Master`] sends into an ADU, and each
//! answering ADU back into an RTU frame with its CRC, so the master's checks (unit,
//! function, exception, byte count, echo) and its timeout are those of the serial path.
//! An answer whose transaction id is not the last request's (a late answer to an earlier
//! exchange) is dropped. The slave's side is [`serve_tcp`](super::serve::serve_tcp).
//!
//! Everything here uses fixed buffers: an exchange allocates nothing.

use std::io::{Read as _, Write as _};
use std::net::{TcpStream, ToSocketAddrs};
use std::time::{Duration, Instant};

use super::link::Link;
use super::modbus::{crc16, MAX_FRAME};
use super::DaqError;

/// Length of the MBAP header, bytes.
pub const MBAP_LEN: usize = 7;
/// The largest ADU: the MBAP header and a PDU of at most 253 bytes.
pub const MAX_ADU: usize = MBAP_LEN + 253;

/// Why an ADU was refused.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum AduError {
    /// The protocol id is not 0 (Modbus).
    #[error("protocol id {0} in the MBAP header, expected 0 (Modbus)")]
    Protocol(u16),
    /// The length field is 0, 1 (a unit id but no function) or beyond the largest PDU.
    #[error("length {0} in the MBAP header, expected 2 ..= 254 (unit id and PDU)")]
    Length(u16),
    /// An RTU frame too short to hold a unit, a function and a CRC.
    #[error("an RTU frame of {0} bytes has no PDU")]
    ShortFrame(usize),
}

/// The total length of the ADU whose first bytes are `head`, once its first 6 bytes are in
/// (`None` before); an error for a header no Modbus ADU has.
pub fn adu_len(head: &[u8]) -> Result<Option<usize>, AduError> {
    if head.len() < 6 {
        return Ok(None);
    }
    let protocol = u16::from_be_bytes([head[2], head[3]]);
    if protocol != 0 {
        return Err(AduError::Protocol(protocol));
    }
    let len = u16::from_be_bytes([head[4], head[5]]);
    if !(2..=254).contains(&len) {
        return Err(AduError::Length(len));
    }
    Ok(Some(6 + len as usize))
}

/// Writes the ADU of the RTU frame `rtu` (unit, PDU, CRC) with `transaction` into `out`;
/// returns its length. The CRC is not checked (the frame is our own).
pub fn rtu_to_adu(
    rtu: &[u8],
    transaction: u16,
    out: &mut [u8; MAX_ADU],
) -> Result<usize, AduError> {
    if rtu.len() < 4 || rtu.len() - 2 > 1 + 253 {
        return Err(AduError::ShortFrame(rtu.len()));
    }
    let unit_pdu = &rtu[..rtu.len() - 2];
    out[..2].copy_from_slice(&transaction.to_be_bytes());
    out[2..4].copy_from_slice(&[0, 0]);
    out[4..6].copy_from_slice(&(unit_pdu.len() as u16).to_be_bytes());
    out[6..6 + unit_pdu.len()].copy_from_slice(unit_pdu);
    Ok(6 + unit_pdu.len())
}

/// Writes the RTU frame (unit, PDU, CRC) of the whole ADU `adu` into `out`; returns the
/// transaction id and the frame's length.
pub fn adu_to_rtu(adu: &[u8], out: &mut [u8; MAX_FRAME]) -> Result<(u16, usize), AduError> {
    let total = adu_len(adu)?.ok_or(AduError::ShortFrame(adu.len()))?;
    let unit_pdu = &adu[6..total];
    let n = unit_pdu.len();
    out[..n].copy_from_slice(unit_pdu);
    let c = crc16(&out[..n]);
    out[n] = (c & 0xFF) as u8;
    out[n + 1] = (c >> 8) as u8;
    Ok((u16::from_be_bytes([adu[0], adu[1]]), n + 2))
}

/// A Modbus TCP connection to the DAQ, as a [`Link`] for the RTU master (module doc).
pub struct TcpLink {
    stream: TcpStream,
    transaction: u16,
    tx: [u8; MAX_ADU],
    rx: [u8; MAX_ADU],
    rx_len: usize,
    rtu: [u8; MAX_FRAME],
    rtu_len: usize,
    rtu_pos: usize,
}

impl TcpLink {
    /// Connects to `addr` (`HOST:PORT`), waiting at most `timeout`.
    pub fn connect(addr: &str, timeout: Duration) -> Result<Self, DaqError> {
        let open_err = |message: String| DaqError::Open {
            port: format!("tcp://{addr}"),
            message,
        };
        let mut last = None;
        let addrs = addr
            .to_socket_addrs()
            .map_err(|e| open_err(format!("{e} (expected HOST:PORT, e.g. 192.168.0.10:502)")))?;
        for a in addrs {
            match TcpStream::connect_timeout(&a, timeout) {
                Ok(stream) => {
                    stream
                        .set_nodelay(true)
                        .map_err(|e| open_err(e.to_string()))?;
                    return Ok(Self {
                        stream,
                        transaction: 0,
                        tx: [0; MAX_ADU],
                        rx: [0; MAX_ADU],
                        rx_len: 0,
                        rtu: [0; MAX_FRAME],
                        rtu_len: 0,
                        rtu_pos: 0,
                    });
                }
                Err(e) => last = Some(format!("{a}: {e}")),
            }
        }
        Err(open_err(last.unwrap_or_else(|| {
            "the name resolves to no address".into()
        })))
    }

    /// The transaction id of the last request sent.
    pub fn transaction(&self) -> u16 {
        self.transaction
    }
}

/// A peer that went away, said so whichever way the socket reports it.
fn closed(e: std::io::Error) -> std::io::Error {
    use std::io::ErrorKind::{BrokenPipe, ConnectionAborted, ConnectionReset};
    match e.kind() {
        ConnectionReset | ConnectionAborted | BrokenPipe => {
            std::io::Error::new(e.kind(), format!("the DAQ closed the TCP connection ({e})"))
        }
        _ => e,
    }
}

fn invalid(e: AduError) -> std::io::Error {
    std::io::Error::new(std::io::ErrorKind::InvalidData, e)
}

impl Link for TcpLink {
    fn send(&mut self, bytes: &[u8]) -> std::io::Result<()> {
        self.transaction = self.transaction.wrapping_add(1);
        let n = rtu_to_adu(bytes, self.transaction, &mut self.tx).map_err(invalid)?;
        self.stream.write_all(&self.tx[..n]).map_err(closed)
    }

    fn recv(&mut self, buf: &mut [u8], timeout: Duration) -> std::io::Result<usize> {
        let deadline = Instant::now() + timeout;
        while self.rtu_pos == self.rtu_len {
            // Assemble the next whole ADU, then keep it only if it answers the last request.
            let whole = adu_len(&self.rx[..self.rx_len]).map_err(invalid)?;
            if let Some(total) = whole.filter(|&t| self.rx_len >= t) {
                let (tid, n) = adu_to_rtu(&self.rx[..total], &mut self.rtu).map_err(invalid)?;
                self.rx.copy_within(total..self.rx_len, 0);
                self.rx_len -= total;
                if tid == self.transaction {
                    self.rtu_len = n;
                    self.rtu_pos = 0;
                }
                continue;
            }
            let now = Instant::now();
            if now >= deadline {
                return Ok(0);
            }
            self.stream
                .set_read_timeout(Some((deadline - now).max(Duration::from_micros(100))))?;
            let want = whole.unwrap_or(6).max(self.rx_len + 1).min(MAX_ADU);
            match self.stream.read(&mut self.rx[self.rx_len..want]) {
                Ok(0) => {
                    return Err(std::io::Error::new(
                        std::io::ErrorKind::ConnectionAborted,
                        "the DAQ closed the TCP connection",
                    ))
                }
                Ok(k) => self.rx_len += k,
                Err(e)
                    if matches!(
                        e.kind(),
                        std::io::ErrorKind::WouldBlock | std::io::ErrorKind::TimedOut
                    ) =>
                {
                    return Ok(0)
                }
                Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
                Err(e) => return Err(closed(e)),
            }
        }
        let n = buf.len().min(self.rtu_len - self.rtu_pos);
        buf[..n].copy_from_slice(&self.rtu[self.rtu_pos..self.rtu_pos + n]);
        self.rtu_pos += n;
        Ok(n)
    }

    fn discard_input(&mut self) -> std::io::Result<()> {
        self.rx_len = 0;
        self.rtu_len = 0;
        self.rtu_pos = 0;
        self.stream.set_nonblocking(true)?;
        let mut scratch = [0u8; 256];
        let r = loop {
            match self.stream.read(&mut scratch) {
                Ok(0) => break Ok(()),
                Ok(_) => {}
                Err(e) if e.kind() == std::io::ErrorKind::WouldBlock => break Ok(()),
                Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
                Err(e) => break Err(e),
            }
        };
        self.stream.set_nonblocking(false)?;
        r
    }
}

#[cfg(test)]
mod tests {
    use super::super::modbus::Request;
    use super::*;

    #[test]
    fn a_request_becomes_the_adu_of_the_modbus_tcp_specification() {
        // The specification's example: read 1 holding register at 0x0004 from unit 1,
        // transaction 1 -> 00 01 00 00 00 06 01 03 00 04 00 01.
        let rtu = Request::ReadHolding { start: 4, count: 1 }.encode(1);
        let mut adu = [0u8; MAX_ADU];
        let n = rtu_to_adu(&rtu, 1, &mut adu).unwrap();
        assert_eq!(
            &adu[..n],
            &[0x00, 0x01, 0x00, 0x00, 0x00, 0x06, 0x01, 0x03, 0x00, 0x04, 0x00, 0x01]
        );
        // And back: the same RTU frame, CRC and all.
        let mut back = [0u8; MAX_FRAME];
        assert_eq!(adu_to_rtu(&adu[..n], &mut back).unwrap(), (1, rtu.len()));
        assert_eq!(&back[..rtu.len()], &rtu[..]);
    }

    /// A one-shot server: answers the first request with the value `stale` under the
    /// previous transaction id, then with `value` under the request's own.
    fn late_answer_server(stale: u16, value: u16) -> (String, std::thread::JoinHandle<()>) {
        let l = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
        let addr = l.local_addr().unwrap().to_string();
        let h = std::thread::spawn(move || {
            let (mut s, _) = l.accept().unwrap();
            let mut req = [0u8; 12];
            s.read_exact(&mut req).unwrap();
            let tid = u16::from_be_bytes([req[0], req[1]]);
            let mut out = [0u8; MAX_ADU];
            for (t, v) in [(tid.wrapping_sub(1), stale), (tid, value)] {
                let mut rtu = Vec::new();
                super::super::modbus::encode_read_response(req[6], 0x04, &[v], &mut rtu);
                let n = rtu_to_adu(&rtu, t, &mut out).unwrap();
                s.write_all(&out[..n]).unwrap();
            }
        });
        (addr, h)
    }

    #[test]
    fn a_late_answer_to_an_earlier_transaction_is_dropped() {
        let (addr, h) = late_answer_server(111, 222);
        let link = TcpLink::connect(&addr, Duration::from_secs(5)).unwrap();
        let mut m = super::super::link::Master::new(link, 1, Duration::from_secs(5));
        let mut out = [0u16; 1];
        let req = Request::ReadInput { start: 0, count: 1 };
        assert_eq!(m.transact("a read", &req, &mut out).unwrap(), 1);
        assert_eq!(out, [222]);
        assert_eq!(m.link_mut().transaction(), 1);
        h.join().unwrap();
        // The server is gone: the next exchange fails at once, naming the closed connection.
        let e = m
            .transact("a read", &req, &mut out)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("closed the TCP connection") || e.contains("could not be sent"),
            "{e}"
        );
    }

    #[test]
    fn headers_no_modbus_adu_has_are_refused() {
        assert_eq!(adu_len(&[0, 1, 0, 0, 0]), Ok(None));
        assert_eq!(adu_len(&[0, 1, 0, 0, 0, 6]), Ok(Some(12)));
        assert_eq!(adu_len(&[0, 1, 0, 7, 0, 6]), Err(AduError::Protocol(7)));
        assert_eq!(adu_len(&[0, 1, 0, 0, 0, 1]), Err(AduError::Length(1)));
        assert_eq!(adu_len(&[0, 1, 0, 0, 1, 0]), Err(AduError::Length(256)));
        let mut out = [0u8; MAX_ADU];
        assert_eq!(
            rtu_to_adu(&[1, 3, 0], 1, &mut out),
            Err(AduError::ShortFrame(3))
        );
    }
}
