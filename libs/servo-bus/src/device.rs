//! The device side of a bus: servos with control tables answering instruction packets, as a
//! chain of Dynamixels does. What a goal does to the servos is a [`ServoModel`]'s: ideal
//! servos here, the simulated rig's world in the simulator.

use std::collections::BTreeMap;

use crate::faults::{ALERT_V2, ERR_INSTRUCTION, ERR_RANGE, FaultKind, Faults};
use crate::instruction::{Instruction, InstructionError};
use crate::packet::{Frame, encode_status};
use crate::protocol::{BROADCAST_ID, Protocol};
use crate::table::{Addresses, LayoutError, MAX_GOAL, MX28_MODEL, TABLE_SIZE, le_value};

/// What a servo reports about itself.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Present {
    /// Present position, counts.
    pub position: u16,
    /// Present load, raw (0–1023 CCW, 1024–2047 CW).
    pub load: u16,
    /// Error bits the servo itself raises (1.0 layout).
    pub error: u8,
}

/// The physics behind the servos: what goals do, and what the servos then report.
pub trait ServoModel: Send {
    /// Whether a servo with this id is on the bus.
    fn has(&self, id: u8) -> bool;
    /// Goals written together (one WRITE, or one SYNC_WRITE): the servos move.
    fn move_to(&mut self, goals: &[(u8, u16)]);
    /// What servo `id` reports now.
    fn present(&mut self, id: u8) -> Present;
    /// The device clock, ns (the emulator's [`Addresses::clock`] register).
    fn clock_ns(&self) -> u64 {
        0
    }
}

/// Servos that reach every goal at once, with no load: the bus's own tests.
#[derive(Debug, Clone, Default)]
pub struct IdealServos {
    servos: BTreeMap<u8, Present>,
    moves: u64,
}

impl IdealServos {
    /// Servos `ids`, each at `position`.
    pub fn new(ids: &[u8], position: u16) -> Self {
        Self {
            servos: ids
                .iter()
                .map(|id| {
                    let p = Present {
                        position,
                        ..Present::default()
                    };
                    (*id, p)
                })
                .collect(),
            moves: 0,
        }
    }

    /// Sets what servo `id` reports as its load.
    pub fn set_load(&mut self, id: u8, load: u16) {
        if let Some(s) = self.servos.get_mut(&id) {
            s.load = load;
        }
    }
}

impl ServoModel for IdealServos {
    fn has(&self, id: u8) -> bool {
        self.servos.contains_key(&id)
    }
    fn move_to(&mut self, goals: &[(u8, u16)]) {
        self.moves += 1;
        for (id, goal) in goals {
            if let Some(s) = self.servos.get_mut(id) {
                s.position = *goal;
            }
        }
    }
    fn present(&mut self, id: u8) -> Present {
        self.servos.get(&id).copied().unwrap_or_default()
    }
    /// One ms per move: enough for tests to see the clock advance.
    fn clock_ns(&self) -> u64 {
        self.moves * 1_000_000
    }
}

/// What the device heard: instruction packets (counted before any fault), and bad ones.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Heard {
    /// Instruction packets framed and checked.
    pub packets: u64,
    /// Goal writes among them (WRITE or SYNC_WRITE covering goal position).
    pub goal_writes: u64,
    /// Packets that failed their checksum or could not be parsed.
    pub bad: u64,
}

/// A bus of servos with control tables around a [`ServoModel`].
pub struct Device<M> {
    protocol: Protocol,
    addr: Addresses,
    model: M,
    tables: BTreeMap<u8, Vec<u8>>,
    faults: Faults,
    heard: Heard,
}

impl<M: ServoModel> Device<M> {
    /// A bus speaking `protocol` with the register layout `addr` for the servos of `model`.
    pub fn new(protocol: Protocol, addr: Addresses, model: M) -> Result<Self, LayoutError> {
        addr.check(TABLE_SIZE)?;
        Ok(Self {
            protocol,
            addr,
            model,
            tables: BTreeMap::new(),
            faults: Faults::default(),
            heard: Heard::default(),
        })
    }

    /// The protocol spoken.
    pub fn protocol(&self) -> Protocol {
        self.protocol
    }

    /// The faults in force, to inject or clear.
    pub fn faults_mut(&mut self) -> &mut Faults {
        &mut self.faults
    }

    /// The model.
    pub fn model(&self) -> &M {
        &self.model
    }

    /// The model, to change what it reports.
    pub fn model_mut(&mut self) -> &mut M {
        &mut self.model
    }

    /// What the device heard so far.
    pub fn heard(&self) -> Heard {
        self.heard
    }

    /// Counts a packet that failed framing (checksum, length).
    pub fn heard_bad(&mut self) {
        self.heard.bad += 1;
    }

    /// Torque enable of servo `id` as its table holds it.
    pub fn torque(&self, id: u8) -> Option<bool> {
        let t = self.tables.get(&id)?;
        t.get(usize::from(self.addr.torque_enable)).map(|b| *b != 0)
    }

    fn table(&mut self, id: u8) -> &mut Vec<u8> {
        self.tables.entry(id).or_insert_with(|| {
            let mut t = vec![0u8; TABLE_SIZE];
            t[0..2].copy_from_slice(&MX28_MODEL.to_le_bytes());
            t[3] = id;
            t
        })
    }

    /// Serves one framed instruction packet; returns the status packets to send, in order.
    pub fn handle(&mut self, frame: &Frame) -> Vec<Vec<u8>> {
        self.heard.packets += 1;
        let known = frame.id != BROADCAST_ID && self.model.has(frame.id);
        let ins = match Instruction::parse(frame) {
            Ok(i) => i,
            Err(e) => {
                self.heard.bad += 1;
                tracing::debug!("servo bus: {e}");
                return match (known, e) {
                    (true, InstructionError::Unknown(_) | InstructionError::Malformed { .. }) => {
                        self.reply(frame.id, ERR_INSTRUCTION, &[])
                    }
                    _ => Vec::new(),
                };
            }
        };
        match ins {
            Instruction::SyncWrite { addr, entries, .. } => {
                let mut goals = Vec::with_capacity(entries.len());
                for (id, data) in &entries {
                    if self.model.has(*id)
                        && let Ok(Some(g)) = self.write(*id, addr, data)
                    {
                        goals.push(g);
                    }
                }
                self.move_to(&goals);
                Vec::new()
            }
            Instruction::SyncRead { addr, len, ids } if frame.id == BROADCAST_ID => {
                let mut out = Vec::new();
                for id in ids {
                    if self.model.has(id) {
                        out.extend(self.read(id, addr, len));
                    }
                }
                out
            }
            _ if !known => Vec::new(),
            Instruction::Ping => {
                let params = match self.protocol {
                    Protocol::V1 => Vec::new(),
                    Protocol::V2 => {
                        let mut p = MX28_MODEL.to_le_bytes().to_vec();
                        p.push(1);
                        p
                    }
                };
                self.reply(frame.id, 0, &params)
            }
            Instruction::Read { addr, len } => self.read(frame.id, addr, len),
            Instruction::Write { addr, data } => match self.write(frame.id, addr, &data) {
                Ok(goal) => {
                    if let Some(g) = goal {
                        self.move_to(&[g]);
                    }
                    self.reply(frame.id, 0, &[])
                }
                Err(bits) => self.reply(frame.id, bits, &[]),
            },
            Instruction::SyncRead { .. } => Vec::new(),
        }
    }

    /// Moves the servos that are not stuck.
    fn move_to(&mut self, goals: &[(u8, u16)]) {
        let moving: Vec<(u8, u16)> = goals
            .iter()
            .copied()
            .filter(|(id, _)| self.faults.take(*id, |k| k == FaultKind::Stuck).is_none())
            .collect();
        if !moving.is_empty() {
            self.model.move_to(&moving);
        }
    }

    /// Writes `data` at `addr` of servo `id`; the goal it sets, if any; error bits on refusal.
    fn write(&mut self, id: u8, addr: u16, data: &[u8]) -> Result<Option<(u8, u16)>, u8> {
        let start = usize::from(addr);
        let end = start + data.len();
        if end > TABLE_SIZE {
            return Err(ERR_RANGE);
        }
        let goal_at = usize::from(self.addr.goal_position);
        let width = usize::from(self.addr.position_bytes);
        let torque_at = usize::from(self.addr.torque_enable);
        let covers_goal = start <= goal_at && goal_at + width <= end;
        let goal = if covers_goal {
            let g = le_value(&data[goal_at - start..goal_at - start + width]);
            if g > u64::from(MAX_GOAL) {
                return Err(ERR_RANGE);
            }
            Some(g as u16)
        } else {
            None
        };
        let t = self.table(id);
        t[start..end].copy_from_slice(data);
        if goal.is_some() {
            // An MX-28 switches its torque on when it takes a goal.
            if let Some(b) = t.get_mut(torque_at) {
                *b = 1;
            }
            self.heard.goal_writes += 1;
        }
        Ok(goal.map(|g| (id, g)))
    }

    /// Answers a READ of servo `id`, present registers refreshed from the model.
    fn read(&mut self, id: u8, addr: u16, len: u16) -> Vec<Vec<u8>> {
        let (start, end) = (usize::from(addr), usize::from(addr) + usize::from(len));
        if len == 0 || end > TABLE_SIZE {
            return self.reply(id, ERR_RANGE, &[]);
        }
        let present = self.model.present(id);
        let clock = self.model.clock_ns();
        let a = self.addr;
        let width = usize::from(a.position_bytes);
        let t = self.table(id);
        let pos = u32::from(present.position).to_le_bytes();
        let p = usize::from(a.present_position);
        t[p..p + width].copy_from_slice(&pos[..width]);
        let l = usize::from(a.present_load);
        t[l..l + 2].copy_from_slice(&present.load.to_le_bytes());
        if let Some(c) = a.clock {
            let c = usize::from(c);
            t[c..c + 8].copy_from_slice(&clock.to_le_bytes());
        }
        let data = t[start..end].to_vec();
        self.reply(id, present.error, &data)
    }

    /// The status packet of servo `id`, with the faults in force applied.
    fn reply(&mut self, id: u8, error: u8, params: &[u8]) -> Vec<Vec<u8>> {
        let injected = self.faults.take_error_bits(id);
        let bits = error | injected;
        let error = match self.protocol {
            Protocol::V1 => bits,
            Protocol::V2 => {
                // 2.0: the alert bit says a hardware error is latched; the register names it.
                if let Some(h) = self.addr.hardware_error {
                    let h = usize::from(h);
                    self.table(id)[h] = bits & !(ERR_RANGE | ERR_INSTRUCTION);
                }
                match bits {
                    0 => 0,
                    b if b & ERR_INSTRUCTION != 0 => 2,
                    b if b & ERR_RANGE != 0 => 4,
                    _ => ALERT_V2,
                }
            }
        };
        if self
            .faults
            .take(id, |k| k == FaultKind::DropReply)
            .is_some()
        {
            return Vec::new();
        }
        let Ok(mut packet) = encode_status(self.protocol, id, error, params) else {
            tracing::warn!(
                "servo {id}: a status of {} bytes does not fit",
                params.len()
            );
            return Vec::new();
        };
        if self
            .faults
            .take(id, |k| k == FaultKind::CorruptChecksum)
            .is_some()
            && let Some(last) = packet.last_mut()
        {
            *last ^= 0xFF;
        }
        vec![packet]
    }
}

#[cfg(test)]
#[path = "device_tests.rs"]
mod tests;
