//! Faults the emulator injects on request: a corrupted checksum, a dropped reply, error bits
//! in the status (overload, overheating, angle limit), a stuck servo that ignores its goals.

/// Protocol 1.0 error bit 0: input voltage.
pub const ERR_INPUT_VOLTAGE: u8 = 0x01;
/// Protocol 1.0 error bit 1: angle limit (a goal outside the servo's CW/CCW limits).
pub const ERR_ANGLE_LIMIT: u8 = 0x02;
/// Protocol 1.0 error bit 2: overheating.
pub const ERR_OVERHEATING: u8 = 0x04;
/// Protocol 1.0 error bit 3: a value outside its register's range.
pub const ERR_RANGE: u8 = 0x08;
/// Protocol 1.0 error bit 4: the servo received a packet with a bad checksum.
pub const ERR_CHECKSUM: u8 = 0x10;
/// Protocol 1.0 error bit 5: overload (the load exceeds the torque limit).
pub const ERR_OVERLOAD: u8 = 0x20;
/// Protocol 1.0 error bit 6: an undefined instruction.
pub const ERR_INSTRUCTION: u8 = 0x40;
/// Protocol 2.0 status: the alert bit (a hardware error is latched).
pub const ALERT_V2: u8 = 0x80;

/// What goes wrong.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FaultKind {
    /// The status packet's checksum (or CRC) is wrong.
    CorruptChecksum,
    /// The servo does not answer.
    DropReply,
    /// The status carries these 1.0 error bits (on 2.0: the alert bit, and the bits in the
    /// hardware error status register).
    ErrorBits(u8),
    /// The servo takes its goals but does not move.
    Stuck,
}

/// One injected fault: which servo (`None`: every servo), what, how many times (`None`:
/// until cleared).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Injection {
    /// The servo, or every servo.
    pub id: Option<u8>,
    /// The fault.
    pub kind: FaultKind,
    /// How many times it takes effect before it lapses; `None` until cleared.
    pub times: Option<u32>,
}

impl Injection {
    /// `kind` on servo `id` until cleared.
    pub fn on(id: u8, kind: FaultKind) -> Self {
        Self {
            id: Some(id),
            kind,
            times: None,
        }
    }

    /// `kind` on servo `id`, the next `times` times only.
    pub fn times(id: u8, kind: FaultKind, times: u32) -> Self {
        Self {
            id: Some(id),
            kind,
            times: Some(times),
        }
    }
}

/// The faults in force.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Faults {
    list: Vec<Injection>,
}

impl Faults {
    /// Adds a fault.
    pub fn inject(&mut self, injection: Injection) {
        self.list.push(injection);
    }

    /// Removes every fault.
    pub fn clear(&mut self) {
        self.list.clear();
    }

    /// Whether any fault is in force.
    pub fn is_empty(&self) -> bool {
        self.list.is_empty()
    }

    /// Whether a fault matching `want` is in force for `id`; one use of it is counted.
    pub fn take(&mut self, id: u8, want: impl Fn(FaultKind) -> bool) -> Option<FaultKind> {
        let i = self
            .list
            .iter()
            .position(|f| f.id.is_none_or(|x| x == id) && want(f.kind))?;
        let f = self.list.get_mut(i)?;
        let kind = f.kind;
        if let Some(n) = f.times.as_mut() {
            *n = n.saturating_sub(1);
            if *n == 0 {
                self.list.remove(i);
            }
        }
        Some(kind)
    }

    /// The error bits injected for `id`'s next status (each injection counted once).
    pub fn take_error_bits(&mut self, id: u8) -> u8 {
        let mut bits = 0;
        while let Some(FaultKind::ErrorBits(b)) = self.take(
            id,
            |k| matches!(k, FaultKind::ErrorBits(b) if b & !bits != 0),
        ) {
            bits |= b;
        }
        bits
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counted_faults_lapse_and_others_stay() {
        let mut f = Faults::default();
        f.inject(Injection::times(1, FaultKind::DropReply, 2));
        f.inject(Injection::on(2, FaultKind::Stuck));
        let drop = |k| k == FaultKind::DropReply;
        assert_eq!(f.take(2, drop), None);
        assert_eq!(f.take(1, drop), Some(FaultKind::DropReply));
        assert_eq!(f.take(1, drop), Some(FaultKind::DropReply));
        assert_eq!(f.take(1, drop), None);
        for _ in 0..3 {
            assert_eq!(f.take(2, |k| k == FaultKind::Stuck), Some(FaultKind::Stuck));
        }
        f.inject(Injection {
            id: None,
            kind: FaultKind::ErrorBits(ERR_OVERLOAD),
            times: None,
        });
        f.inject(Injection::times(
            7,
            FaultKind::ErrorBits(ERR_OVERHEATING),
            1,
        ));
        assert_eq!(f.take_error_bits(7), ERR_OVERLOAD | ERR_OVERHEATING);
        assert_eq!(f.take_error_bits(7), ERR_OVERLOAD);
        f.clear();
        assert!(f.is_empty());
    }
}
