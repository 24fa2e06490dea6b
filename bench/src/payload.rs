//! The payload every path carries: written by the sender, read in full by the receiver.
//!
//! The sender fills every byte of request `seq` with [`fill_byte`]`(seq)`; the receiver sums
//! every byte ([`checksum`]) and sends the sum back; the sender checks it against
//! [`expected_checksum`]. A transport that skipped, truncated or reused a payload fails the
//! run instead of looking fast.

/// Size of every reply's payload (and of the small-message requests), bytes.
pub const REPLY_BYTES: usize = 64;

/// The byte that fills request (or reply) `seq`: never 0, so an unwritten buffer is caught.
pub fn fill_byte(seq: u64) -> u8 {
    (seq % 255) as u8 + 1
}

/// Writes the pattern of `seq` into every byte of `buf`.
pub fn fill(buf: &mut [u8], seq: u64) {
    buf.fill(fill_byte(seq));
}

/// The sum of every byte: reads the whole payload.
pub fn checksum(buf: &[u8]) -> u64 {
    // Summing in u32 lanes of 64 KiB chunks lets the compiler vectorise without overflow.
    buf.chunks(1 << 16)
        .map(|c| u64::from(c.iter().map(|&b| u32::from(b)).sum::<u32>()))
        .sum()
}

/// The checksum a receiver must report for a `len`-byte payload of `seq`.
pub fn expected_checksum(len: usize, seq: u64) -> u64 {
    len as u64 * u64::from(fill_byte(seq))
}

/// The page a hand-off touches once: 4 KiB, the x86-64 and aarch64 Linux base page.
pub const PAGE_BYTES: usize = 4096;

/// The offsets a hand-off writes and reads: the first byte of every page of a `len`-byte
/// payload, so each page's first cache line moves between the cores and nothing else does.
pub fn touched(len: usize) -> impl Iterator<Item = usize> {
    (0..len).step_by(PAGE_BYTES)
}

/// The sum of the touched bytes only ([`touched`]): what a hand-off receiver reads.
pub fn touched_checksum(buf: &[u8]) -> u64 {
    touched(buf.len())
        .filter_map(|i| buf.get(i))
        .map(|&b| u64::from(b))
        .sum()
}

/// The [`touched_checksum`] a receiver must report for a `len`-byte hand-off of `seq`.
pub fn expected_touched_checksum(len: usize, seq: u64) -> u64 {
    touched(len).count() as u64 * u64::from(fill_byte(seq))
}

/// How a reply differs from its request.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum Mismatch {
    /// It echoes another request's seq.
    #[error("echoes request {0}")]
    Seq(u64),
    /// Its checksum is not the request's.
    #[error("checksum {got}, expected {want} for {len} bytes")]
    Checksum {
        /// The reply's checksum.
        got: u64,
        /// The request's.
        want: u64,
        /// The request's payload, bytes.
        len: usize,
    },
}

/// Checks a reply's echoed seq and checksum; `Err` says what differs.
pub fn verify(seq: u64, len: usize, got_seq: u64, got_checksum: u64) -> Result<(), Mismatch> {
    if got_seq != seq {
        return Err(Mismatch::Seq(got_seq));
    }
    let want = expected_checksum(len, seq);
    if got_checksum != want {
        return Err(Mismatch::Checksum {
            got: got_checksum,
            want,
            len,
        });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_filled_buffer_sums_to_the_expected_checksum() {
        for (len, seq) in [(0, 1), (64, 7), (3_686_400, 254), (70_000, 255)] {
            let mut buf = vec![0u8; len];
            fill(&mut buf, seq);
            assert_eq!(checksum(&buf), expected_checksum(len, seq));
            assert!(verify(seq, len, seq, checksum(&buf)).is_ok());
        }
    }

    #[test]
    fn a_hand_off_touches_the_first_byte_of_every_page() {
        assert_eq!(touched(1).collect::<Vec<_>>(), [0]);
        assert_eq!(touched(PAGE_BYTES + 1).collect::<Vec<_>>(), [0, PAGE_BYTES]);
        assert_eq!(touched(3_686_400).count(), 900);
        let mut buf = vec![0u8; 3 * PAGE_BYTES];
        for i in touched(buf.len()) {
            buf[i] = fill_byte(9);
        }
        assert_eq!(
            touched_checksum(&buf),
            expected_touched_checksum(buf.len(), 9)
        );
        // A page whose byte was not written is caught.
        buf[PAGE_BYTES] = 0;
        assert_ne!(
            touched_checksum(&buf),
            expected_touched_checksum(buf.len(), 9)
        );
    }

    #[test]
    fn the_fill_byte_is_never_zero() {
        assert!((0..1000).all(|s| fill_byte(s) != 0));
    }

    #[test]
    fn a_stale_or_partly_written_payload_fails_verification() {
        let mut buf = vec![0u8; 100];
        fill(&mut buf, 3);
        assert_eq!(
            verify(4, 100, 3, checksum(&buf)),
            Err(Mismatch::Seq(3)),
            "stale seq"
        );
        buf[99] = 0;
        assert!(
            verify(3, 100, 3, checksum(&buf)).is_err(),
            "one byte unwritten"
        );
    }
}
