//! temper-servo-bus: the Dynamixel wire protocol (1.0 and 2.0, science §5.6) for both ends of a
//! servo bus, so the drivers' Dynamixel backends and the simulator's emulated bus speak the
//! same bytes.
//!
//! - Device side (the emulator's engine): [`Decoder`] frames a byte stream and resynchronises
//!   on the next header after noise or a bad packet; [`Instruction`] reads PING, READ, WRITE,
//!   SYNC_WRITE (and 2.0 SYNC_READ); [`Device`] answers from emulated control tables
//!   ([`Addresses`], MX-28 Protocol 1.0 defaults, science §4.1) around a [`ServoModel`], with
//!   injectable [`Faults`] (corrupted checksum, dropped reply, error bits, stuck servo).
//!   [`EmulatedBus`] serves one on a pseudo-terminal, or on one per host when several drive
//!   the same bus ([`EmulatedBus::add_port`]).
//! - Host side: [`BusClient`] over a serial port, mapping every failure to a [`BusFault`]
//!   with its reason, at most one retry, and goals refused outside hard limits before any
//!   byte is sent.
//!
//! Dependencies: `serialport` (default features off: no libudev; its `TTYPort::pair` gives
//! the emulator's pseudo-terminal), `rustypot` (Pollen Robotics' Protocol 1.0 and 2.0 client,
//! the host's READ, WRITE and SYNC_WRITE), `thiserror` (error enums), `serde` (the typed bus
//! configuration), `tracing` (logs).

#![warn(missing_docs)]

mod bus_fault;
mod checksum;
mod client;
mod config;
mod decoder;
mod device;
mod emulator;
mod faults;
mod instruction;
mod packet;
mod protocol;
mod table;

pub use bus_fault::{BusFault, Op, describe};
pub use checksum::{checksum_v1, crc16};
pub use client::{BusClient, ServoState, load_magnitude};
pub use config::{BusConfig, BusConfigError, Settle};
pub use decoder::{Decoder, FrameError};
pub use device::{Device, Heard, IdealServos, Present, ServoModel};
pub use emulator::{EmulatedBus, EmulatorError};
pub use faults::{
    ALERT_V2, ERR_ANGLE_LIMIT, ERR_CHECKSUM, ERR_INPUT_VOLTAGE, ERR_INSTRUCTION, ERR_OVERHEATING,
    ERR_OVERLOAD, ERR_RANGE, FaultKind, Faults, Injection,
};
pub use instruction::{Instruction, InstructionError};
pub use packet::{Frame, NotAStatus, PacketError, Status, encode, encode_status, stuff, unstuff};
pub use protocol::{BROADCAST_ID, PING, Protocol, READ, SYNC_READ, SYNC_WRITE, WRITE};
pub use table::{Addresses, EMULATOR_CLOCK_ADDRESS, LayoutError, MAX_GOAL, TABLE_SIZE, le_value};
