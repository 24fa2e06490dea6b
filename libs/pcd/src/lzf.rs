//! LZF compression in liblzf's format, the codec of PCD `DATA binary_compressed`.
//!
//! The crates.io `lzf` crate is deprecated, so this is our own implementation of the format
//! (Marc Lehmann's liblzf, which PCL ships as `pcl::lzfCompress` / `pcl::lzfDecompress`).
//! A stream is a sequence of chunks, each starting with a control byte `ctrl`:
//!
//! | ctrl | chunk | meaning |
//! |---|---|---|
//! | `000LLLLL` | ctrl, then L+1 bytes | literal run of 1..=32 bytes |
//! | `LLLooooo oooooooo` (L in 1..=6) | 2 bytes | copy L+2 bytes from `offset` back |
//! | `111ooooo LLLLLLLL oooooooo` | 3 bytes | copy 7+L+2 bytes (9..=264) from `offset` back |
//!
//! with `offset = ((ctrl & 0x1f) << 8) + last byte + 1` (1..=8192) counted back from the
//! current end of the output. A copy may overlap its own output (a run of one byte is a copy
//! with offset 1), so it proceeds byte by byte.
//!
//! [`decompress`] checks every bound: a corrupt stream is an [`LzfError`], never a panic or a
//! read outside the buffers. [`compress`] is a greedy single-pass compressor with a hash of the
//! next three bytes, the same scheme as liblzf; its output need not be byte-identical to
//! liblzf's, only decodable by any LZF decoder.

use thiserror::Error;

/// Longest literal run one control byte can announce.
const MAX_LITERAL: usize = 1 << 5;
/// Farthest back a copy can reach (13 bits of offset, plus one).
const MAX_OFFSET: usize = 1 << 13;
/// Longest copy: 7 + 255 in the length fields, plus the implicit 2.
const MAX_COPY: usize = (1 << 8) + (1 << 3);
/// Bits of the compressor's hash table index (liblzf's HLOG; PCL uses 16).
const HASH_BITS: u32 = 16;

/// Why an LZF stream could not be decoded.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum LzfError {
    /// A literal run or a copy's length/offset bytes run past the end of the input.
    #[error(
        "LZF stream truncated: chunk at input byte {at} needs {needed} bytes, {available} left"
    )]
    Truncated {
        /// Input offset of the control byte.
        at: usize,
        /// Bytes the chunk needs after its control byte.
        needed: usize,
        /// Bytes left after the control byte.
        available: usize,
    },
    /// A copy reaches back before the start of the output.
    #[error(
        "LZF back-reference at input byte {at} reaches {offset} bytes back, only {written} written"
    )]
    BadBackReference {
        /// Input offset of the control byte.
        at: usize,
        /// How far back it reaches.
        offset: usize,
        /// Bytes of output so far.
        written: usize,
    },
    /// The stream decodes to more bytes than expected.
    #[error("LZF stream decodes past the expected {expected} bytes (chunk at input byte {at})")]
    TooLong {
        /// The expected decompressed size.
        expected: usize,
        /// Input offset of the offending control byte.
        at: usize,
    },
    /// The stream ends before producing the expected number of bytes.
    #[error("LZF stream decodes to {got} bytes, expected {expected}")]
    TooShort {
        /// Bytes produced.
        got: usize,
        /// The expected decompressed size.
        expected: usize,
    },
}

/// Decodes an LZF stream that must decompress to exactly `expected_len` bytes.
///
/// The output grows only as the input proves it, so a lying `expected_len` cannot make this
/// allocate more than the stream really holds (at most ~88× its length).
pub fn decompress(input: &[u8], expected_len: usize) -> Result<Vec<u8>, LzfError> {
    // 3 input bytes expand to at most MAX_COPY output bytes.
    let mut out =
        Vec::with_capacity(expected_len.min(input.len().saturating_mul(MAX_COPY / 3 + 1)));
    let mut ip = 0;
    while ip < input.len() {
        let at = ip;
        let ctrl = usize::from(input[ip]);
        ip += 1;
        if ctrl < MAX_LITERAL {
            let len = ctrl + 1;
            let available = input.len() - ip;
            if len > available {
                return Err(LzfError::Truncated {
                    at,
                    needed: len,
                    available,
                });
            }
            if out.len() + len > expected_len {
                return Err(LzfError::TooLong {
                    expected: expected_len,
                    at,
                });
            }
            out.extend_from_slice(&input[ip..ip + len]);
            ip += len;
        } else {
            let mut len = ctrl >> 5;
            let needed = if len == 7 { 2 } else { 1 };
            let available = input.len() - ip;
            if needed > available {
                return Err(LzfError::Truncated {
                    at,
                    needed,
                    available,
                });
            }
            if len == 7 {
                len += usize::from(input[ip]);
                ip += 1;
            }
            let offset = ((ctrl & 0x1f) << 8) + usize::from(input[ip]) + 1;
            ip += 1;
            let len = len + 2;
            if offset > out.len() {
                return Err(LzfError::BadBackReference {
                    at,
                    offset,
                    written: out.len(),
                });
            }
            if out.len() + len > expected_len {
                return Err(LzfError::TooLong {
                    expected: expected_len,
                    at,
                });
            }
            let start = out.len() - offset;
            if offset >= len {
                out.extend_from_within(start..start + len);
            } else {
                // Overlapping copy: each byte may be one this copy just wrote.
                for k in 0..len {
                    let b = out[start + k];
                    out.push(b);
                }
            }
        }
    }
    if out.len() != expected_len {
        return Err(LzfError::TooShort {
            got: out.len(),
            expected: expected_len,
        });
    }
    Ok(out)
}

/// Compresses `input` into an LZF stream; an empty input gives an empty stream.
///
/// Incompressible data grows by one control byte per 32 bytes.
pub fn compress(input: &[u8]) -> Vec<u8> {
    let n = input.len();
    let mut out = Vec::with_capacity(n + n / MAX_LITERAL + 1);
    // Position + 1 of the last occurrence of each 3-byte hash; 0 = none.
    let mut table = vec![0usize; 1 << HASH_BITS];
    let mut literal_start = 0;
    let mut ip = 0;
    while ip + 2 < n {
        let slot = hash3(&input[ip..ip + 3]);
        let candidate = table[slot];
        table[slot] = ip + 1;
        let matched = candidate
            .checked_sub(1)
            .filter(|&r| ip - r <= MAX_OFFSET && input[r..r + 3] == input[ip..ip + 3]);
        let Some(r) = matched else {
            ip += 1;
            continue;
        };
        let max_len = MAX_COPY.min(n - ip);
        let mut len = 3;
        while len < max_len && input[r + len] == input[ip + len] {
            len += 1;
        }
        push_literals(&mut out, &input[literal_start..ip]);
        let offset = ip - r - 1;
        let coded = len - 2;
        // offset < 8192, so offset >> 8 fits the 5 low bits; coded - 7 ≤ 255.
        let high = (offset >> 8) as u8;
        if coded < 7 {
            out.push(high | ((coded as u8) << 5));
        } else {
            out.push(high | (7 << 5));
            out.push((coded - 7) as u8);
        }
        out.push((offset & 0xff) as u8);
        // Remember the positions inside the match so later data can refer to them.
        for p in ip + 1..(ip + len).min(n.saturating_sub(2)) {
            table[hash3(&input[p..p + 3])] = p + 1;
        }
        ip += len;
        literal_start = ip;
    }
    push_literals(&mut out, &input[literal_start..]);
    out
}

/// Appends `bytes` as literal runs of at most 32 bytes.
fn push_literals(out: &mut Vec<u8>, bytes: &[u8]) {
    for run in bytes.chunks(MAX_LITERAL) {
        out.push((run.len() - 1) as u8);
        out.extend_from_slice(run);
    }
}

/// Multiplicative hash of three bytes into the table.
fn hash3(b: &[u8]) -> usize {
    let v = u32::from(b[0]) << 16 | u32::from(b[1]) << 8 | u32::from(b[2]);
    (v.wrapping_mul(2_654_435_761) >> (32 - HASH_BITS)) as usize
}

#[cfg(test)]
mod tests;
