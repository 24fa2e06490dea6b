//! Control-table layout: where a servo keeps torque enable, goal and present position, present
//! load (MX-28 Protocol 1.0 defaults, science §4.1), and the emulator's extra registers.

use serde::{Deserialize, Serialize};

/// Bytes of an emulated control table (MX-28's ends at 73; X series' RAM starts at 64).
pub const TABLE_SIZE: usize = 256;
/// The largest goal position a servo takes (12-bit encoder: 0–4095).
pub const MAX_GOAL: u32 = 4095;
/// MX-28's model number (control-table address 0, 2 bytes), which a 2.0 ping returns.
pub const MX28_MODEL: u16 = 29;
/// Where the emulator keeps its device clock by default: 8 bytes, ns, little endian, past
/// every register an MX-28 or an X-series servo has below [`TABLE_SIZE`].
pub const EMULATOR_CLOCK_ADDRESS: u16 = 248;

/// Register addresses of one servo model. Addresses are 16-bit for Protocol 2.0; the host
/// client (rustypot) addresses the first 256 bytes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Addresses {
    /// Torque enable, 1 byte (MX-28: 24).
    pub torque_enable: u16,
    /// Goal position (MX-28: 30).
    pub goal_position: u16,
    /// Present position (MX-28: 36).
    pub present_position: u16,
    /// Present load, 2 bytes: 0–1023 CCW, 1024–2047 CW, ≈ 0.1 % torque per unit (MX-28: 40).
    pub present_load: u16,
    /// Width of goal and present position: 2 (MX-28) or 4 (X series).
    pub position_bytes: u8,
    /// Protocol 2.0's hardware error status, 1 byte (X series: 70), read to name the
    /// condition behind a status packet's alert bit; `None` on 1.0, whose error byte names it.
    pub hardware_error: Option<u16>,
    /// A device clock, 8 bytes of ns: the emulator's simulated time
    /// ([`EMULATOR_CLOCK_ADDRESS`]). Real servos have none: leave it `None` and the host
    /// uses its monotonic clock.
    pub clock: Option<u16>,
}

impl Default for Addresses {
    fn default() -> Self {
        Self::MX28_V1
    }
}

impl Addresses {
    /// science §4.1: MX-28, Protocol 1.0.
    pub const MX28_V1: Addresses = Addresses {
        torque_enable: 24,
        goal_position: 30,
        present_position: 36,
        present_load: 40,
        position_bytes: 2,
        hardware_error: None,
        clock: None,
    };

    /// X series (XM430 and kin), Protocol 2.0: present load is present current (126).
    pub const X_SERIES_V2: Addresses = Addresses {
        torque_enable: 64,
        goal_position: 116,
        present_position: 132,
        present_load: 126,
        position_bytes: 4,
        hardware_error: Some(70),
        clock: None,
    };

    /// These addresses with the emulator's clock register.
    pub fn with_clock(self) -> Self {
        Self {
            clock: Some(EMULATOR_CLOCK_ADDRESS),
            ..self
        }
    }

    /// Each register as (name, address, width), for checks.
    pub fn registers(&self) -> Vec<(&'static str, u16, usize)> {
        let pos = usize::from(self.position_bytes);
        let mut r = vec![
            ("torque_enable", self.torque_enable, 1),
            ("goal_position", self.goal_position, pos),
            ("present_position", self.present_position, pos),
            ("present_load", self.present_load, 2),
        ];
        if let Some(a) = self.hardware_error {
            r.push(("hardware_error", a, 1));
        }
        if let Some(a) = self.clock {
            r.push(("clock", a, 8));
        }
        r
    }

    /// Checks the layout against a table of `limit` bytes.
    pub fn check(&self, limit: usize) -> Result<(), LayoutError> {
        self.problem(limit).map_or(Ok(()), |p| Err(LayoutError(p)))
    }

    /// Why these addresses cannot describe a table of `limit` bytes, if they cannot.
    pub fn problem(&self, limit: usize) -> Option<String> {
        if !matches!(self.position_bytes, 2 | 4) {
            return Some(format!(
                "position_bytes must be 2 or 4, is {}",
                self.position_bytes
            ));
        }
        let regs = self.registers();
        for (name, addr, width) in &regs {
            if usize::from(*addr) + width > limit {
                return Some(format!(
                    "{name} at {addr} (+{width} bytes) lies outside the {limit}-byte table"
                ));
            }
        }
        for (i, (a, x, wa)) in regs.iter().enumerate() {
            for (b, y, wb) in regs.iter().skip(i + 1) {
                let (x, y) = (usize::from(*x), usize::from(*y));
                if x < y + wb && y < x + wa {
                    return Some(format!("{a} and {b} overlap"));
                }
            }
        }
        None
    }
}

/// A register layout that does not fit the control table.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("control-table addresses: {0}")]
pub struct LayoutError(pub String);

/// Little-endian unsigned value of `bytes` (1–8 of them).
pub fn le_value(bytes: &[u8]) -> u64 {
    bytes
        .iter()
        .rev()
        .fold(0u64, |acc, b| (acc << 8) | u64::from(*b))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn layouts_are_checked() {
        assert_eq!(Addresses::MX28_V1.problem(TABLE_SIZE), None);
        assert_eq!(
            Addresses::X_SERIES_V2.with_clock().problem(TABLE_SIZE),
            None
        );
        let bad = Addresses {
            present_load: 37,
            ..Addresses::MX28_V1
        };
        assert_eq!(
            bad.problem(TABLE_SIZE).as_deref(),
            Some("present_position and present_load overlap")
        );
        let far = Addresses {
            goal_position: 255,
            ..Addresses::MX28_V1
        };
        assert!(
            far.problem(TABLE_SIZE)
                .is_some_and(|p| p.contains("outside"))
        );
        assert_eq!(le_value(&[0x34, 0x12]), 0x1234);
        let json = r#"{"goal_position":31}"#;
        let a: Addresses = serde_json::from_str(json).unwrap_or_default();
        assert_eq!((a.goal_position, a.present_load), (31, 40));
    }
}
