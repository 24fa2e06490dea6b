//! A bounded UTF-8 text that fits in a zero-copy message (error reasons).

#[cfg(feature = "ipc")]
use iceoryx2::prelude::ZeroCopySend;

/// Capacity of a [`Reason`] in bytes.
pub const REASON_CAPACITY: usize = 118;

/// A short human-readable reason, truncated at a character boundary to [`REASON_CAPACITY`].
#[derive(Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "ipc", derive(ZeroCopySend), type_name("temper::Reason"))]
#[repr(C)]
pub struct Reason {
    len: u16,
    bytes: [u8; REASON_CAPACITY],
}

impl Reason {
    /// The empty reason.
    pub const EMPTY: Reason = Reason {
        len: 0,
        bytes: [0; REASON_CAPACITY],
    };

    /// A reason holding `text`, cut at the last character boundary that fits.
    pub fn new(text: &str) -> Self {
        let mut end = text.len().min(REASON_CAPACITY);
        while !text.is_char_boundary(end) {
            end -= 1;
        }
        let mut bytes = [0; REASON_CAPACITY];
        bytes[..end].copy_from_slice(&text.as_bytes()[..end]);
        Reason {
            len: end as u16,
            bytes,
        }
    }

    /// The text; a peer that wrote invalid UTF-8 gets its valid prefix shown.
    pub fn as_str(&self) -> &str {
        let raw = &self.bytes[..(self.len as usize).min(REASON_CAPACITY)];
        match core::str::from_utf8(raw) {
            Ok(s) => s,
            Err(e) => core::str::from_utf8(&raw[..e.valid_up_to()]).unwrap_or_default(),
        }
    }

    /// True when no reason is set.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }
}

impl Default for Reason {
    fn default() -> Self {
        Self::EMPTY
    }
}

impl core::fmt::Debug for Reason {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        write!(f, "{:?}", self.as_str())
    }
}

/// On the wire: the length (`u16`), then all [`REASON_CAPACITY`] bytes; a length past the
/// capacity is refused.
impl crate::wire::Wire for Reason {
    const NAME: &'static str = "temper::Reason";
    const FIELDS: &'static str = "len: u16; bytes: [u8; 118]; ";
    fn put(&self, out: &mut Vec<u8>) {
        out.extend_from_slice(&self.len.to_le_bytes());
        out.extend_from_slice(&self.bytes);
    }
    fn take(input: &mut &[u8]) -> Result<Self, crate::wire::WireError> {
        let len = u16::take(input)?;
        if len as usize > REASON_CAPACITY {
            return Err(crate::wire::WireError::Invalid {
                type_name: Self::NAME,
                problem: format!("length {len} past its capacity of {REASON_CAPACITY} bytes"),
            });
        }
        let mut bytes = [0; REASON_CAPACITY];
        bytes.copy_from_slice(crate::wire::split(input, REASON_CAPACITY, Self::NAME)?);
        Ok(Reason { len, bytes })
    }
    fn json(&self) -> serde_json::Value {
        serde_json::Value::String(self.as_str().into())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keeps_short_text_and_cuts_long_text_at_a_char_boundary() {
        assert_eq!(Reason::new("over the limit").as_str(), "over the limit");
        let long = "é".repeat(100); // 200 bytes
        let r = Reason::new(&long);
        assert_eq!(r.as_str().len(), 118);
        assert!(r.as_str().chars().all(|c| c == 'é'));
        assert!(Reason::EMPTY.is_empty());
    }
}
