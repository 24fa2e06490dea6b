//! The host side of a bus: a client over `serialport`, with rustypot's Protocol 1.0 and 2.0
//! READ, WRITE and SYNC_WRITE, and our own PING (rustypot's `ping` answers a bare bool, which
//! cannot tell a lost reply from a corrupted one). Every failure is a [`BusFault`]; a lost or
//! garbled reply is tried again at most [`BusConfig::retries`] (≤ 1) times.

use std::collections::BTreeMap;
use std::io::{Read, Write};
use std::time::{Duration, Instant};

use rustypot::{CommunicationErrorKind, DynamixelProtocolHandler};
use serialport::{ClearBuffer, SerialPort};

use crate::bus_fault::{BusFault, Op};
use crate::config::BusConfig;
use crate::decoder::{Decoder, FrameError};
use crate::faults::ALERT_V2;
use crate::packet::encode;
use crate::protocol::{PING, Protocol};
use crate::table::le_value;

/// A servo's present position and load.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct ServoState {
    /// Present position, counts.
    pub position: u16,
    /// Present load, raw (0–1023 CCW, 1024–2047 CW).
    pub load: u16,
}

/// The magnitude of a raw load (science §4.1: 0–1023 CCW, 1024–2047 CW).
pub fn load_magnitude(raw: u16) -> u16 {
    raw % 1024
}

/// A client of one Dynamixel bus.
pub struct BusClient {
    port: Box<dyn SerialPort>,
    dph: DynamixelProtocolHandler,
    cfg: BusConfig,
    limits: BTreeMap<u8, [u16; 2]>,
    epoch: Instant,
}

impl BusClient {
    /// Opens the configured port.
    pub fn open(cfg: &BusConfig) -> Result<Self, BusFault> {
        cfg.validate()
            .map_err(|e| BusFault::Request(e.to_string()))?;
        let port = serialport::new(&cfg.port, cfg.baud)
            .timeout(cfg.reply_timeout())
            .open()
            .map_err(|e| BusFault::Port {
                port: cfg.port.clone(),
                detail: e.to_string(),
            })?;
        Self::with_port(port, cfg)
    }

    /// A client on an open port (the emulator's end of a pseudo-terminal, in tests).
    pub fn with_port(mut port: Box<dyn SerialPort>, cfg: &BusConfig) -> Result<Self, BusFault> {
        cfg.validate()
            .map_err(|e| BusFault::Request(e.to_string()))?;
        port.set_timeout(cfg.reply_timeout())
            .map_err(|e| BusFault::Port {
                port: cfg.port.clone(),
                detail: e.to_string(),
            })?;
        let dph = match cfg.protocol {
            Protocol::V1 => DynamixelProtocolHandler::v1(),
            Protocol::V2 => DynamixelProtocolHandler::v2(),
        };
        Ok(Self {
            port,
            dph,
            cfg: cfg.clone(),
            limits: BTreeMap::new(),
            epoch: Instant::now(),
        })
    }

    /// The configuration.
    pub fn config(&self) -> &BusConfig {
        &self.cfg
    }

    /// Sets servo `id`'s hard goal limits, counts: goals outside are refused before sending.
    pub fn set_limits(&mut self, id: u8, min: u16, max: u16) {
        self.limits.insert(id, [min.min(max), max.max(min)]);
    }

    /// Refuses a goal outside servo `id`'s hard limits.
    pub fn check_goal(&self, id: u8, goal: u16) -> Result<(), BusFault> {
        match self.limits.get(&id) {
            Some(&[min, max]) if !(min..=max).contains(&goal) => {
                Err(BusFault::OutsideLimits { id, goal, min, max })
            }
            _ => Ok(()),
        }
    }

    /// Pings servo `id`.
    pub fn ping(&mut self, id: u8) -> Result<(), BusFault> {
        self.retrying(|c| c.ping_once(id))
    }

    /// Reads servo `id`'s present position and load (one READ when the registers are close).
    pub fn read_state(&mut self, id: u8) -> Result<ServoState, BusFault> {
        let a = self.cfg.addresses;
        let width = usize::from(a.position_bytes);
        let (pos, load) = (a.present_position, a.present_load);
        let lo = pos.min(load);
        let hi = (pos + width as u16).max(load + 2);
        let (position, load) = if hi - lo <= 16 {
            let data = self.read(id, lo, (hi - lo) as u8)?;
            let p = usize::from(pos - lo);
            let l = usize::from(load - lo);
            (le_value(&data[p..p + width]), le_value(&data[l..l + 2]))
        } else {
            let p = self.read(id, pos, width as u8)?;
            let l = self.read(id, load, 2)?;
            (le_value(&p), le_value(&l))
        };
        let position = u16::try_from(position).map_err(|_| BusFault::Garbled {
            id,
            op: Op::Read,
            detail: format!("present position {position} is out of range"),
        })?;
        Ok(ServoState {
            position,
            load: load as u16,
        })
    }

    /// Reads the servos `ids` one after the other.
    pub fn read_states(&mut self, ids: &[u8]) -> Result<Vec<ServoState>, BusFault> {
        ids.iter().map(|id| self.read_state(*id)).collect()
    }

    /// Writes servo `id`'s goal (a WRITE, answered), within its limits.
    pub fn write_goal(&mut self, id: u8, goal: u16) -> Result<(), BusFault> {
        self.check_goal(id, goal)?;
        let data = self.position_bytes(goal);
        let addr = self.cfg.addresses.goal_position;
        self.write(id, addr, &data)
    }

    /// Writes every servo's goal in one SYNC_WRITE (no reply), all within their limits.
    pub fn sync_write_goals(&mut self, ids: &[u8], goals: &[u16]) -> Result<(), BusFault> {
        check_request(ids, goals.len())?;
        for (id, goal) in ids.iter().zip(goals) {
            self.check_goal(*id, *goal)?;
        }
        let data: Vec<Vec<u8>> = goals.iter().map(|g| self.position_bytes(*g)).collect();
        let addr = self.cfg.addresses.goal_position;
        self.sync_write(ids, addr, &data)
    }

    /// Switches the torque of `ids` on or off in one SYNC_WRITE (no reply).
    pub fn set_torque(&mut self, ids: &[u8], on: bool) -> Result<(), BusFault> {
        check_request(ids, ids.len())?;
        let data = vec![vec![u8::from(on)]; ids.len()];
        let addr = self.cfg.addresses.torque_enable;
        self.sync_write(ids, addr, &data)
    }

    /// Reads servo `id`'s torque enable back (a SYNC_WRITE of it has no reply to trust).
    pub fn read_torque(&mut self, id: u8) -> Result<bool, BusFault> {
        let addr = self.cfg.addresses.torque_enable;
        Ok(self.read(id, addr, 1)?.first().is_some_and(|b| *b != 0))
    }

    /// The device's clock, ns: the clock register of servo `id` when configured (the
    /// emulator's simulated time), else the host's monotonic time since this client opened.
    pub fn device_time_ns(&mut self, id: u8) -> Result<u64, BusFault> {
        match self.cfg.addresses.clock {
            Some(addr) => Ok(le_value(&self.read(id, addr, 8)?)),
            None => Ok(u64::try_from(self.epoch.elapsed().as_nanos()).unwrap_or(u64::MAX)),
        }
    }

    /// Writes the goals (one WRITE for one servo, else one SYNC_WRITE) and waits until every
    /// servo is at its goal or stopped; returns their states. A servo that stopped short with
    /// no load is [`BusFault::Stuck`]; one still moving `planned` + `settle.timeout_s` after
    /// the write is [`BusFault::Unsettled`]. Limits are checked before any byte is sent.
    pub fn move_and_settle(
        &mut self,
        ids: &[u8],
        goals: &[u16],
        planned: Duration,
    ) -> Result<Vec<ServoState>, BusFault> {
        check_request(ids, goals.len())?;
        for (id, goal) in ids.iter().zip(goals) {
            self.check_goal(*id, *goal)?;
        }
        match (ids, goals) {
            ([id], [goal]) => self.write_goal(*id, *goal)?,
            _ => self.sync_write_goals(ids, goals)?,
        }
        let s = self.cfg.settle;
        let waited = planned + s.timeout_s.duration();
        let deadline = Instant::now() + waited;
        let mut last: Option<Vec<ServoState>> = None;
        loop {
            let now = self.read_states(ids)?;
            let at_goal = |k: usize| now[k].position.abs_diff(goals[k]) <= s.tolerance_counts;
            let still = |k: usize| {
                last.as_ref()
                    .is_some_and(|l| l[k].position.abs_diff(now[k].position) <= 1)
            };
            if (0..ids.len()).all(|k| at_goal(k) || still(k)) {
                for k in (0..ids.len()).filter(|k| !at_goal(*k)) {
                    if load_magnitude(now[k].load) < s.stall_load {
                        return Err(BusFault::Stuck {
                            id: ids[k],
                            goal: goals[k],
                            position: now[k].position,
                            load: now[k].load,
                        });
                    }
                }
                return Ok(now);
            }
            if Instant::now() >= deadline {
                let k = (0..ids.len()).find(|k| !at_goal(*k)).unwrap_or(0);
                return Err(BusFault::Unsettled {
                    id: ids[k],
                    goal: goals[k],
                    position: now[k].position,
                    waited,
                });
            }
            last = Some(now);
            std::thread::sleep(Duration::from_millis(s.poll_ms));
        }
    }

    fn position_bytes(&self, goal: u16) -> Vec<u8> {
        let bytes = u32::from(goal).to_le_bytes();
        bytes[..usize::from(self.cfg.addresses.position_bytes)].to_vec()
    }

    /// One try, and one more after a transient fault when configured.
    fn retrying<T>(
        &mut self,
        mut op: impl FnMut(&mut Self) -> Result<T, BusFault>,
    ) -> Result<T, BusFault> {
        match op(self) {
            Err(f) if f.is_transient() && self.cfg.retries > 0 => {
                tracing::warn!("{f}: trying once more");
                op(self)
            }
            r => r,
        }
    }

    fn read(&mut self, id: u8, addr: u16, len: u8) -> Result<Vec<u8>, BusFault> {
        let a = addr8(addr)?;
        let data = self.retrying(|c| {
            let r = c.dph.read_with_error(c.port.as_mut(), id, a, len);
            let (data, status) = r.map_err(|e| c.fault(e.as_ref(), id, Op::Read))?;
            c.check_status(id, Op::Read, status.byte())?;
            Ok(data)
        })?;
        if data.len() != usize::from(len) {
            return Err(BusFault::Garbled {
                id,
                op: Op::Read,
                detail: format!("{} bytes where {len} were asked for", data.len()),
            });
        }
        Ok(data)
    }

    fn write(&mut self, id: u8, addr: u16, data: &[u8]) -> Result<(), BusFault> {
        let a = addr8(addr)?;
        self.retrying(|c| {
            let r = c.dph.write_with_error(c.port.as_mut(), id, a, data);
            let status = r.map_err(|e| c.fault(e.as_ref(), id, Op::Write))?;
            c.check_status(id, Op::Write, status.byte())
        })
    }

    fn sync_write(&mut self, ids: &[u8], addr: u16, data: &[Vec<u8>]) -> Result<(), BusFault> {
        let a = addr8(addr)?;
        let first = ids.first().copied().unwrap_or(0);
        // No reply comes, so there is nothing to retry on.
        self.dph
            .sync_write(self.port.as_mut(), ids, a, data)
            .map_err(|e| self.fault(e.as_ref(), first, Op::SyncWrite))
    }

    fn ping_once(&mut self, id: u8) -> Result<(), BusFault> {
        let p = self.cfg.protocol;
        let packet = encode(p, id, PING, &[]).map_err(|e| BusFault::Request(e.to_string()))?;
        let timeout = self.cfg.reply_timeout();
        // Stale bytes of an earlier reply would be read as this one's.
        let _ = self.port.clear(ClearBuffer::Input);
        self.port
            .write_all(&packet)
            .map_err(|e| self.port_fault(&e.to_string()))?;
        let deadline = Instant::now() + timeout;
        let mut dec = Decoder::new(p);
        let mut buf = [0u8; 64];
        let result = loop {
            if let Some(r) = dec.next_frame() {
                break match r {
                    Ok(frame) => match frame.status() {
                        Ok(st) if st.id == id => self.check_status(id, Op::Ping, st.error),
                        Ok(st) => Err(BusFault::Garbled {
                            id,
                            op: Op::Ping,
                            detail: format!("answered by id {}", st.id),
                        }),
                        Err(e) => Err(BusFault::Garbled {
                            id,
                            op: Op::Ping,
                            detail: e.to_string(),
                        }),
                    },
                    Err(FrameError::Checksum { .. }) => {
                        Err(BusFault::Checksum { id, op: Op::Ping })
                    }
                    Err(e) => Err(BusFault::Garbled {
                        id,
                        op: Op::Ping,
                        detail: e.to_string(),
                    }),
                };
            }
            let left = deadline.saturating_duration_since(Instant::now());
            if left.is_zero() {
                break Err(BusFault::Timeout {
                    id,
                    op: Op::Ping,
                    waited: timeout,
                });
            }
            let _ = self.port.set_timeout(left);
            match self.port.read(&mut buf) {
                Ok(n) => dec.push(&buf[..n.min(buf.len())]),
                Err(e) if e.kind() == std::io::ErrorKind::TimedOut => {}
                Err(e) => break Err(self.port_fault(&e.to_string())),
            }
        };
        let _ = self.port.set_timeout(timeout);
        result
    }

    /// The fault a status packet's error byte means, if any.
    fn check_status(&mut self, id: u8, op: Op, error: u8) -> Result<(), BusFault> {
        match self.cfg.protocol {
            Protocol::V1 if error != 0 => Err(BusFault::ServoError { id, bits: error }),
            Protocol::V2 if error & ALERT_V2 != 0 => {
                // The alert names nothing: the hardware error status register does.
                let named = self.cfg.addresses.hardware_error.and_then(|h| {
                    let a = addr8(h).ok()?;
                    let (data, _) = self
                        .dph
                        .read_with_error(self.port.as_mut(), id, a, 1)
                        .ok()?;
                    data.first().copied().filter(|b| *b != 0)
                });
                Err(BusFault::ServoError {
                    id,
                    bits: named.unwrap_or(ALERT_V2),
                })
            }
            Protocol::V2 if error != 0 => Err(BusFault::Refused {
                id,
                op,
                code: error & 0x7F,
            }),
            _ => Ok(()),
        }
    }

    fn port_fault(&self, detail: &str) -> BusFault {
        BusFault::Port {
            port: self.cfg.port.clone(),
            detail: detail.to_string(),
        }
    }

    /// What a rustypot error means.
    fn fault(&self, e: &(dyn std::error::Error + 'static), id: u8, op: Op) -> BusFault {
        let waited = self.cfg.reply_timeout();
        if let Some(k) = e.downcast_ref::<CommunicationErrorKind>() {
            return match k {
                CommunicationErrorKind::ChecksumError => BusFault::Checksum { id, op },
                CommunicationErrorKind::TimeoutError => BusFault::Timeout { id, op, waited },
                CommunicationErrorKind::ParsingError => BusFault::Garbled {
                    id,
                    op,
                    detail: "not a status packet of this servo".into(),
                },
                CommunicationErrorKind::IncorrectId(_, got) => BusFault::Garbled {
                    id,
                    op,
                    detail: format!("answered by id {got}"),
                },
                CommunicationErrorKind::Unsupported => {
                    BusFault::Request(format!("{op} is not supported on this protocol"))
                }
            };
        }
        let timed_out = match (
            e.downcast_ref::<std::io::Error>(),
            e.downcast_ref::<serialport::Error>(),
        ) {
            (Some(io), _) => io.kind() == std::io::ErrorKind::TimedOut,
            (_, Some(se)) => se.kind() == serialport::ErrorKind::Io(std::io::ErrorKind::TimedOut),
            _ => false,
        };
        if timed_out {
            BusFault::Timeout { id, op, waited }
        } else {
            self.port_fault(&e.to_string())
        }
    }
}

/// rustypot addresses the first 256 bytes.
fn addr8(addr: u16) -> Result<u8, BusFault> {
    u8::try_from(addr).map_err(|_| BusFault::Request(format!("address {addr} is above 255")))
}

fn check_request(ids: &[u8], values: usize) -> Result<(), BusFault> {
    if ids.is_empty() {
        return Err(BusFault::Request("no servo ids".into()));
    }
    if ids.len() != values {
        return Err(BusFault::Request(format!(
            "{} ids but {values} values",
            ids.len()
        )));
    }
    if ids.len() > 32 {
        return Err(BusFault::Request(format!(
            "{} servos in one write",
            ids.len()
        )));
    }
    Ok(())
}
