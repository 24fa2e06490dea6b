//! The canonical bytes of a data-plane payload: what a recording keeps and a replay feeds back.
//!
//! A `#[repr(C)]` payload in shared memory has padding between some fields (a `u32` before an
//! `[f64; 4]`), and padding bytes are not values: two sends of equal messages may differ in
//! them. So a recording does not keep the memory image. It keeps every field in declaration
//! order, little-endian, with no padding ([`Wire::put`]); floats as their bit patterns, so a
//! NaN comes back as the same NaN. [`Wire::take`] reads that back into the payload, and two
//! payloads are equal exactly when their wire bytes are.
//!
//! [`Wire::json`] is the same message for people (a recording's viewable channel): field
//! names and numbers, a NaN as `null`, a [`crate::Reason`] as its text.
//! [`Wire::FIELDS`] names the fields and their types, the schema text of a recorded channel.

use serde_json::{Map, Value};

/// A wire buffer that ended early or held a value its type does not have.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum WireError {
    /// The bytes ended inside a field.
    #[error("{type_name}: the bytes end {missing} bytes short of its last field")]
    Short {
        /// The type being read.
        type_name: &'static str,
        /// Bytes missing.
        missing: usize,
    },
    /// Bytes were left after the payload.
    #[error("{type_name}: {trailing} bytes follow its {len} bytes")]
    Trailing {
        /// The type read.
        type_name: &'static str,
        /// Its wire length.
        len: usize,
        /// Bytes left over.
        trailing: usize,
    },
    /// A field held a value its type cannot have.
    #[error("{type_name}: {problem}")]
    Invalid {
        /// The type being read.
        type_name: &'static str,
        /// What is wrong.
        problem: String,
    },
}

/// A payload with canonical bytes (see the module docs).
pub trait Wire: Sized {
    /// The type's name in recordings (`temper::ScenePercept`).
    const NAME: &'static str;
    /// Its fields and their types in declaration order, each ended by `; ` (the recorded schema).
    const FIELDS: &'static str;
    /// Appends the wire bytes of `self`.
    fn put(&self, out: &mut Vec<u8>);
    /// Reads one value from the front of `input`, advancing it.
    fn take(input: &mut &[u8]) -> Result<Self, WireError>;
    /// The value as JSON, for people.
    fn json(&self) -> Value;
}

/// The wire bytes of `value`.
pub fn to_bytes<T: Wire>(value: &T) -> Vec<u8> {
    let mut out = Vec::new();
    value.put(&mut out);
    out
}

/// Exactly one `T` from `bytes`: trailing bytes are an error.
pub fn from_bytes<T: Wire>(bytes: &[u8]) -> Result<T, WireError> {
    let mut input = bytes;
    let value = T::take(&mut input)?;
    if !input.is_empty() {
        return Err(WireError::Trailing {
            type_name: T::NAME,
            len: bytes.len() - input.len(),
            trailing: input.len(),
        });
    }
    Ok(value)
}

/// The first `n` bytes of `input`, advancing it.
pub(crate) fn split<'a>(
    input: &mut &'a [u8],
    n: usize,
    type_name: &'static str,
) -> Result<&'a [u8], WireError> {
    if input.len() < n {
        return Err(WireError::Short {
            type_name,
            missing: n - input.len(),
        });
    }
    let (head, rest) = input.split_at(n);
    *input = rest;
    Ok(head)
}

macro_rules! wire_number {
    ($($t:ty),*) => {$(
        impl Wire for $t {
            const NAME: &'static str = stringify!($t);
            const FIELDS: &'static str = stringify!($t);
            fn put(&self, out: &mut Vec<u8>) {
                out.extend_from_slice(&self.to_le_bytes());
            }
            fn take(input: &mut &[u8]) -> Result<Self, WireError> {
                let bytes = split(input, size_of::<$t>(), Self::NAME)?;
                let mut a = [0; size_of::<$t>()];
                a.copy_from_slice(bytes);
                Ok(<$t>::from_le_bytes(a))
            }
            fn json(&self) -> Value {
                serde_json::json!(*self)
            }
        }
    )*};
}

wire_number!(u8, u16, u32, u64, i32, i64, f32, f64);

impl<T: Wire + Copy + Default, const N: usize> Wire for [T; N] {
    const NAME: &'static str = "array";
    const FIELDS: &'static str = "array";
    fn put(&self, out: &mut Vec<u8>) {
        for v in self {
            v.put(out);
        }
    }
    fn take(input: &mut &[u8]) -> Result<Self, WireError> {
        let mut a = [T::default(); N];
        for v in &mut a {
            *v = T::take(input)?;
        }
        Ok(a)
    }
    fn json(&self) -> Value {
        Value::Array(self.iter().map(Wire::json).collect())
    }
}

/// An object of `(name, value)` pairs in field order (the `json` of a struct).
pub fn object(fields: impl IntoIterator<Item = (&'static str, Value)>) -> Value {
    Value::Object(
        fields
            .into_iter()
            .map(|(k, v)| (k.to_string(), v))
            .collect::<Map<_, _>>(),
    )
}

/// Implements [`Wire`] for a payload struct: every field, in declaration order, with its
/// type. A field left out, or a type that differs, does not compile.
#[macro_export]
macro_rules! wire_struct {
    ($t:ident { $($f:ident: $ft:ty),* $(,)? }) => {
        impl $crate::wire::Wire for $t {
            const NAME: &'static str = concat!("temper::", stringify!($t));
            const FIELDS: &'static str = concat!($(stringify!($f), ": ", stringify!($ft), "; "),*);
            fn put(&self, out: &mut Vec<u8>) {
                let $t { $($f),* } = self;
                $($crate::wire::Wire::put($f, out);)*
            }
            fn take(input: &mut &[u8]) -> Result<Self, $crate::wire::WireError> {
                $(let $f: $ft = $crate::wire::Wire::take(input)?;)*
                Ok($t { $($f),* })
            }
            fn json(&self) -> serde_json::Value {
                let $t { $($f),* } = self;
                $crate::wire::object([$((stringify!($f), $crate::wire::Wire::json($f))),*])
            }
        }
    };
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Header;
    use crate::percept::{ObjectSummary, ScenePercept};

    fn percept() -> ScenePercept {
        ScenePercept {
            header: Header {
                seq: 7,
                stamp_ns: 11,
                trace_id: 99,
                sent: 3,
            },
            outcome: 1,
            table: [0.0, 0.0, 1.0, f64::NAN],
            camera_to_table: [1.0, 2.0, 3.0, 0.0, 0.0, 0.0, 1.0],
            count: 1,
            objects_total: 5,
            objects: [ObjectSummary {
                points: 40,
                edges: 8,
                ..ObjectSummary::default()
            }; crate::percept::MAX_OBJECTS],
            reason: crate::Reason::new("no table"),
        }
    }

    #[test]
    fn a_payload_round_trips_bit_for_bit_with_no_padding() {
        let p = percept();
        let bytes = to_bytes(&p);
        // Fields only: 4 u64 header, u32, 4+7 f64, 2 u32, 4 objects of 12 f64 + 2 u32, the reason.
        let expected = 32 + 4 + 88 + 8 + 4 * (96 + 8) + 2 + crate::text::REASON_CAPACITY;
        assert_eq!(bytes.len(), expected);
        let back: ScenePercept = from_bytes(&bytes).unwrap();
        assert_eq!(to_bytes(&back), bytes);
        assert!(back.table[3].is_nan());
        assert_eq!(back.reason.as_str(), "no table");
        assert_eq!(back.header, p.header);
    }

    #[test]
    fn short_trailing_and_invalid_bytes_are_refused_by_name() {
        let bytes = to_bytes(&percept());
        let e = from_bytes::<ScenePercept>(&bytes[..bytes.len() - 3]).unwrap_err();
        assert_eq!(
            e.to_string(),
            "temper::Reason: the bytes end 3 bytes short of its last field"
        );
        let mut long = bytes.clone();
        long.push(0);
        let e = from_bytes::<ScenePercept>(&long).unwrap_err();
        assert!(e.to_string().contains("1 bytes follow"), "{e}");
        // The reason's length field past its capacity.
        let mut bad = bytes.clone();
        let at = bytes.len() - crate::text::REASON_CAPACITY - 2;
        bad[at..at + 2].copy_from_slice(&500u16.to_le_bytes());
        let e = from_bytes::<ScenePercept>(&bad).unwrap_err();
        assert!(e.to_string().contains("500"), "{e}");
    }

    #[test]
    fn json_names_every_field_and_shows_nan_as_null() {
        let j = percept().json();
        assert_eq!(j["header"]["trace_id"], 99);
        assert_eq!(j["table"][3], Value::Null);
        assert_eq!(j["objects"][0]["edges"], 8);
        assert_eq!(j["reason"], "no table");
        assert!(
            ScenePercept::FIELDS.starts_with("header: Header; outcome: u32; table: [f64; 4]; "),
            "{}",
            ScenePercept::FIELDS
        );
        assert_eq!(ScenePercept::NAME, "temper::ScenePercept");
    }
}
