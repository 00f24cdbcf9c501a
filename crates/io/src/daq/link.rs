//! The byte link under the Modbus master: the [`Link`] trait and its serial-port
//! implementation [`SerialLink`] (the `serialport` crate without libudev), plus the
//! master's one exchange, [`Master::transact`]: send a request, collect the answer until
//! it is whole or the timeout passes, and parse it.

use std::io::{Read as _, Write as _};
use std::time::{Duration, Instant};

use super::modbus::{parse_response, Request, MAX_FRAME};
use super::DaqError;

/// A byte link to the DAQ.
pub trait Link: Send {
    /// Sends all of `bytes`.
    fn send(&mut self, bytes: &[u8]) -> std::io::Result<()>;
    /// Reads what has arrived into `buf`, waiting at most `timeout` for the first byte;
    /// `Ok(0)` when nothing arrived in time.
    fn recv(&mut self, buf: &mut [u8], timeout: Duration) -> std::io::Result<usize>;
    /// Drops bytes received and not read yet (a late answer of an earlier exchange).
    fn discard_input(&mut self) -> std::io::Result<()>;
}

/// A serial port (a real RS-232/RS-485 adapter or a pseudo-terminal), 8N1, no flow
/// control, opened exclusively.
pub struct SerialLink {
    port: serialport::TTYPort,
}

impl SerialLink {
    /// Opens `path` at `baud`.
    pub fn open(path: &str, baud: u32) -> Result<Self, DaqError> {
        let port = serialport::new(path, baud)
            .data_bits(serialport::DataBits::Eight)
            .parity(serialport::Parity::None)
            .stop_bits(serialport::StopBits::One)
            .flow_control(serialport::FlowControl::None)
            .timeout(Duration::from_millis(50))
            .open_native()
            .map_err(|e| DaqError::Open {
                port: path.to_string(),
                message: e.to_string(),
            })?;
        Ok(SerialLink { port })
    }
}

impl Link for SerialLink {
    fn send(&mut self, bytes: &[u8]) -> std::io::Result<()> {
        self.port.write_all(bytes)?;
        self.port.flush()
    }

    fn recv(&mut self, buf: &mut [u8], timeout: Duration) -> std::io::Result<usize> {
        use serialport::SerialPort as _;
        self.port
            .set_timeout(timeout.max(Duration::from_micros(100)))
            .map_err(std::io::Error::other)?;
        match self.port.read(buf) {
            Ok(n) => Ok(n),
            Err(e) if e.kind() == std::io::ErrorKind::TimedOut => Ok(0),
            Err(e) => Err(e),
        }
    }

    fn discard_input(&mut self) -> std::io::Result<()> {
        use serialport::SerialPort as _;
        self.port
            .clear(serialport::ClearBuffer::Input)
            .map_err(std::io::Error::other)
    }
}

/// The Modbus RTU master over a [`Link`]; its buffers are allocated once.
pub struct Master<L: Link> {
    link: L,
    slave: u8,
    timeout: Duration,
    rx: [u8; MAX_FRAME],
}

impl<L: Link> Master<L> {
    /// A master talking to `slave`, waiting `timeout` for each answer.
    pub fn new(link: L, slave: u8, timeout: Duration) -> Self {
        Master {
            link,
            slave,
            timeout,
            rx: [0; MAX_FRAME],
        }
    }

    /// The link, e.g. to discard stale input.
    pub fn link_mut(&mut self) -> &mut L {
        &mut self.link
    }

    /// One exchange: sends `req`, waits for the whole answer (at most the timeout) and
    /// decodes it into `out` (see [`parse_response`]). `what` names the exchange in errors.
    pub fn transact(
        &mut self,
        what: &'static str,
        req: &Request,
        out: &mut [u16],
    ) -> Result<usize, DaqError> {
        let frame = req.encode(self.slave);
        let timeout_ms = self.timeout.as_millis() as u64;
        let no_answer = |got: usize, expected: usize, cause: String| DaqError::NoAnswer {
            what,
            timeout_ms,
            got,
            expected,
            cause,
        };
        if let Err(e) = self.link.send(&frame) {
            return Err(no_answer(
                0,
                req.response_len(),
                format!("the request could not be sent: {e}"),
            ));
        }
        let deadline = Instant::now() + self.timeout;
        let mut got = 0;
        loop {
            let expected = req.expected_len(&self.rx[..got]);
            if got >= expected {
                break;
            }
            let now = Instant::now();
            if now >= deadline {
                return Err(no_answer(
                    got,
                    expected,
                    if got == 0 {
                        "nothing arrived".into()
                    } else {
                        format!("{got} of {expected} bytes arrived")
                    },
                ));
            }
            match self.link.recv(&mut self.rx[got..expected], deadline - now) {
                Ok(n) => got += n,
                Err(e) => {
                    return Err(no_answer(
                        got,
                        expected,
                        format!("the link failed after {got} bytes: {e}"),
                    ))
                }
            }
        }
        parse_response(req, self.slave, &self.rx[..got], out)
            .map_err(|error| DaqError::Frame { what, error })
    }
}
