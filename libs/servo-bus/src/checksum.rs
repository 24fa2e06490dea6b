//! The two integrity checks: Protocol 1.0's inverted byte sum and Protocol 2.0's CRC-16.

/// science §5.6: `CHK = ~(ID + LEN + INSTR + ΣPARAMS) & 0xFF`, over the bytes after `FF FF`.
pub fn checksum_v1(bytes: &[u8]) -> u8 {
    !bytes.iter().fold(0u8, |acc, b| acc.wrapping_add(*b))
}

/// Protocol 2.0's CRC-16 (polynomial 0x8005, initial 0, not reflected; CRC-16/BUYPASS),
/// over the whole packet from the header up to the CRC, stuffed bytes included.
pub fn crc16(bytes: &[u8]) -> u16 {
    let mut crc: u16 = 0;
    for &b in bytes {
        crc ^= u16::from(b) << 8;
        for _ in 0..8 {
            crc = if crc & 0x8000 != 0 {
                (crc << 1) ^ 0x8005
            } else {
                crc << 1
            };
        }
    }
    crc
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn known_values() {
        // The standard check value of CRC-16/BUYPASS.
        assert_eq!(crc16(b"123456789"), 0xFEE8);
        // Robotis' Protocol 2.0 ping of id 1: FF FF FD 00 01 03 00 01, CRC 0x4E19.
        assert_eq!(
            crc16(&[0xFF, 0xFF, 0xFD, 0x00, 0x01, 0x03, 0x00, 0x01]),
            0x4E19
        );
        // Protocol 1.0 ping of id 1: FF FF 01 02 01 FB.
        assert_eq!(checksum_v1(&[0x01, 0x02, 0x01]), 0xFB);
    }
}
