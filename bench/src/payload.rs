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

/// Checks a reply's echoed seq and checksum; `Err` says what differs.
pub fn verify(seq: u64, len: usize, got_seq: u64, got_checksum: u64) -> Result<(), String> {
    if got_seq != seq {
        return Err(format!("echoes request {got_seq}"));
    }
    let want = expected_checksum(len, seq);
    if got_checksum != want {
        return Err(format!(
            "checksum {got_checksum}, expected {want} for {len} bytes"
        ));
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
    fn the_fill_byte_is_never_zero() {
        assert!((0..1000).all(|s| fill_byte(s) != 0));
    }

    #[test]
    fn a_stale_or_partly_written_payload_fails_verification() {
        let mut buf = vec![0u8; 100];
        fill(&mut buf, 3);
        assert!(verify(4, 100, 3, checksum(&buf)).is_err(), "stale seq");
        buf[99] = 0;
        assert!(
            verify(3, 100, 3, checksum(&buf)).is_err(),
            "one byte unwritten"
        );
    }
}
