//! PCD data sections: ascii, binary (array of structs) and binary_compressed (LZF over
//! field-major planes).

use super::PcdError;
use super::header::Header;
use crate::lzf;

/// Parses ascii data; `first_line` is the number of header lines before it (for messages).
pub(super) fn read_ascii(
    h: &Header,
    body: &[u8],
    first_line: usize,
) -> Result<Vec<[f32; 3]>, PcdError> {
    // A value takes at least 2 bytes (one digit and a separator): no allocation beyond that.
    let mut points = Vec::with_capacity(h.points.min(body.len() / (2 * h.tokens.max(1))));
    let xyz_tokens = h.xyz.map(|f| h.token_index[f]);
    for (line_no, line) in (first_line + 1..).zip(body.split(|&b| b == b'\n')) {
        let point = points.len();
        let text = std::str::from_utf8(line).map_err(|_| PcdError::AsciiNotFloat {
            point,
            line: line_no,
            value: "non-text bytes".into(),
        })?;
        let mut values = text.split_ascii_whitespace().peekable();
        if values.peek().is_none() {
            continue;
        }
        if point == h.points {
            return Err(PcdError::TrailingData {
                extra: body.len() - offset_of(body, line),
            });
        }
        let tokens: Vec<&str> = values.collect();
        if tokens.len() != h.tokens {
            return Err(PcdError::AsciiValueCount {
                point,
                line: line_no,
                expected: h.tokens,
                got: tokens.len(),
            });
        }
        let mut p = [0.0f32; 3];
        for (v, &t) in p.iter_mut().zip(&xyz_tokens) {
            *v = parse_float(tokens[t]).ok_or_else(|| PcdError::AsciiNotFloat {
                point,
                line: line_no,
                value: tokens[t].chars().take(40).collect(),
            })?;
        }
        points.push(p);
    }
    if points.len() != h.points {
        return Err(PcdError::Truncated {
            section: "ascii points",
            expected: h.points,
            got: points.len(),
        });
    }
    Ok(points)
}

/// Byte offset of `line` (a subslice) in `body`.
fn offset_of(body: &[u8], line: &[u8]) -> usize {
    (line.as_ptr() as usize).saturating_sub(body.as_ptr() as usize)
}

/// PCL writes `nan` (and C libraries `-nan`); every NaN becomes the canonical `f32::NAN`.
fn parse_float(token: &str) -> Option<f32> {
    let v: f32 = token.parse().ok()?;
    Some(if v.is_nan() { f32::NAN } else { v })
}

/// Parses binary data: points of `point_bytes` one after the other, little-endian.
pub(super) fn read_binary(h: &Header, body: &[u8]) -> Result<Vec<[f32; 3]>, PcdError> {
    let expected = h.data_bytes()?;
    check_length("bytes of binary points", expected, body)?;
    let body = &body[..expected];
    let offsets = h.xyz.map(|f| h.offsets[f]);
    // point_bytes > 0: x, y and z are in every point.
    Ok(body
        .chunks_exact(h.point_bytes)
        .map(|point| offsets.map(|o| f32_at(point, o)))
        .collect())
}

/// Parses binary_compressed data: sizes, then LZF over field-major planes.
pub(super) fn read_compressed(h: &Header, body: &[u8]) -> Result<Vec<[f32; 3]>, PcdError> {
    let expected = h.data_bytes()?;
    if body.len() < 8 {
        return Err(PcdError::Truncated {
            section: "bytes of binary_compressed sizes",
            expected: 8,
            got: body.len(),
        });
    }
    let compressed = u32_at(body, 0) as usize;
    let stored = u32_at(body, 4) as usize;
    if stored != expected {
        return Err(PcdError::UncompressedSize { stored, expected });
    }
    let stream = &body[8..];
    check_length("bytes of binary_compressed stream", compressed, stream)?;
    let data = lzf::decompress(&stream[..compressed], expected)?;
    // Each field is one plane of points × SIZE × COUNT bytes, in FIELDS order.
    let planes = h.xyz.map(|f| h.offsets[f] * h.points);
    Ok((0..h.points)
        .map(|i| planes.map(|start| f32_at(&data, start + 4 * i)))
        .collect())
}

/// `data` must hold `expected` bytes; older PCL writers pad files with zeros (up to a page),
/// so trailing zero bytes are accepted and anything else after the data is an error.
fn check_length(section: &'static str, expected: usize, data: &[u8]) -> Result<(), PcdError> {
    if data.len() < expected {
        return Err(PcdError::Truncated {
            section,
            expected,
            got: data.len(),
        });
    }
    let tail = &data[expected..];
    if tail.iter().any(|&b| b != 0) {
        return Err(PcdError::TrailingData { extra: tail.len() });
    }
    Ok(())
}

/// The little-endian f32 at `at`; callers have checked the length.
fn f32_at(bytes: &[u8], at: usize) -> f32 {
    let mut b = [0u8; 4];
    b.copy_from_slice(&bytes[at..at + 4]);
    f32::from_le_bytes(b)
}

fn u32_at(bytes: &[u8], at: usize) -> u32 {
    let mut b = [0u8; 4];
    b.copy_from_slice(&bytes[at..at + 4]);
    u32::from_le_bytes(b)
}

/// One `x y z` line per point, PCL style (`nan` for NaN, single spaces, no trailing space).
pub(super) fn write_ascii(points: &[[f32; 3]], out: &mut Vec<u8>) {
    use std::io::Write as _;
    for p in points {
        let [x, y, z] = p.map(Ascii);
        // Writing into a Vec cannot fail.
        let _ = writeln!(out, "{x} {y} {z}");
    }
}

/// Formats a float as PCL's reader expects; Rust's `Display` is the shortest string that
/// parses back to the same bits.
struct Ascii(f32);

impl std::fmt::Display for Ascii {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if self.0.is_nan() {
            f.write_str("nan")
        } else {
            write!(f, "{}", self.0)
        }
    }
}

pub(super) fn write_binary(points: &[[f32; 3]], out: &mut Vec<u8>) {
    out.reserve(points.len() * 12);
    for p in points {
        for v in p {
            out.extend_from_slice(&v.to_le_bytes());
        }
    }
}

pub(super) fn write_compressed(points: &[[f32; 3]], out: &mut Vec<u8>) -> Result<(), PcdError> {
    let bytes = points.len().checked_mul(12).ok_or(PcdError::TooLarge)?;
    // PCL's writer refuses data whose 1.5× bound does not fit its u32 sizes.
    if bytes / 2 * 3 > u32::MAX as usize {
        return Err(PcdError::TooLarge);
    }
    let mut planes = Vec::with_capacity(bytes);
    for axis in 0..3 {
        for p in points {
            planes.extend_from_slice(&p[axis].to_le_bytes());
        }
    }
    let packed = lzf::compress(&planes);
    let packed_len = u32::try_from(packed.len()).map_err(|_| PcdError::TooLarge)?;
    out.extend_from_slice(&packed_len.to_le_bytes());
    out.extend_from_slice(&(bytes as u32).to_le_bytes());
    out.extend_from_slice(&packed);
    Ok(())
}
