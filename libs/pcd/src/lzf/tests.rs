use rand::{Rng, RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::*;

fn round_trip(data: &[u8]) {
    let packed = compress(data);
    assert_eq!(
        decompress(&packed, data.len()).as_deref(),
        Ok(data),
        "len {}",
        data.len()
    );
}

#[test]
fn known_vectors_decode() {
    // Hand-assembled: literal "a", then a copy of 9 bytes from 1 back (7 + 0 + 2).
    assert_eq!(
        decompress(&[0x00, b'a', 0xE0, 0x00, 0x00], 10).unwrap(),
        b"aaaaaaaaaa"
    );
    // Literal "abc", then copy 3 from 3 back (L = 1, offset 2 + 1): "abcabc".
    assert_eq!(
        decompress(&[0x02, b'a', b'b', b'c', 0x20, 0x02], 6).unwrap(),
        b"abcabc"
    );
    // Extended copy: ctrl 0xE0, length byte 255 → 7 + 255 + 2 = 264 bytes.
    let mut v = vec![0x00, b'z', 0xE0, 0xFF, 0x00];
    let out = decompress(&v, 265).unwrap();
    assert_eq!(out, vec![b'z'; 265]);
    // The largest offset (8192): ctrl low bits 0x1f, offset byte 0xff.
    let lit: Vec<u8> = (0..8192u32).map(|i| (i * 7 % 251) as u8).collect();
    v.clear();
    push_literals(&mut v, &lit);
    v.extend_from_slice(&[0x3F, 0xFF]); // copy 3 from 8192 back
    let out = decompress(&v, 8195).unwrap();
    assert_eq!(&out[8192..], &lit[..3]);
}

#[test]
fn vectors_from_pcl_lzf_decode() {
    // Produced by PCL's io/src/lzf.cpp (liblzf 3.x, HLOG 16) compiled standalone;
    // inputs: 40 × "temper ", and the bytes 0..=99 then 0..=99 again.
    let temper: Vec<u8> = b"temper ".repeat(40);
    let pcl_temper = [
        0x07, 0x74, 0x65, 0x6d, 0x70, 0x65, 0x72, 0x20, 0x74, 0xe0, 0xff, 0x06, 0x81, 0x09, 0x01,
        0x72, 0x20,
    ];
    assert_eq!(decompress(&pcl_temper, temper.len()).unwrap(), temper);
    let ramp: Vec<u8> = (0..100u8).chain(0..100u8).collect();
    // Literal runs 0..32, 32..64, 64..96, then 96..100 and 0 (liblzf never refers back
    // to position 0), a copy of 97 from 100 back, and the literals 98, 99.
    let mut pcl_ramp = vec![0x1f];
    pcl_ramp.extend(0..32u8);
    pcl_ramp.push(0x1f);
    pcl_ramp.extend(32..64u8);
    pcl_ramp.push(0x1f);
    pcl_ramp.extend(64..96u8);
    pcl_ramp.extend([0x04, 0x60, 0x61, 0x62, 0x63, 0x00]);
    pcl_ramp.extend([0xe0, 0x58, 0x63, 0x01, 0x62, 0x63]);
    assert_eq!(decompress(&pcl_ramp, ramp.len()).unwrap(), ramp);
}

#[test]
fn compressor_output_has_the_expected_form() {
    // One literal, one extended copy: the shortest encoding of a run.
    assert_eq!(compress(b"aaaaaaaaaa"), vec![0x00, b'a', 0xE0, 0x00, 0x00]);
    assert_eq!(compress(b""), Vec::<u8>::new());
    assert_eq!(compress(b"ab"), vec![0x01, b'a', b'b']);
    // Incompressible data: literal runs of 32 with one control byte each.
    let noise: Vec<u8> = (0..64u32).map(|i| (i * 97 + 13) as u8).collect();
    let packed = compress(&noise);
    assert_eq!(packed.len(), 66);
    assert_eq!((packed[0], packed[33]), (31, 31));
}

#[test]
fn round_trips_many_shapes() {
    round_trip(b"");
    round_trip(b"x");
    round_trip(b"xyz");
    round_trip(&[0u8; 100_000]);
    round_trip(&b"the table, the cube, the pin, the ball; ".repeat(500));
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    for len in [
        1usize, 2, 3, 4, 31, 32, 33, 263, 264, 265, 8191, 8192, 8193, 20_000,
    ] {
        let noise: Vec<u8> = (0..len).map(|_| rng.random()).collect();
        round_trip(&noise);
        // Low-entropy data with long-range repeats exercises far offsets.
        let low: Vec<u8> = (0..len).map(|_| rng.random_range(0..3u8)).collect();
        round_trip(&low);
    }
    // Float planes like PCD's: a smooth ramp of f32 with NaN gaps.
    let mut floats = Vec::new();
    for i in 0..30_000u32 {
        let v = if i % 640 < 20 {
            f32::NAN
        } else {
            0.8 + i as f32 * 1e-5
        };
        floats.extend_from_slice(&v.to_le_bytes());
    }
    round_trip(&floats);
    assert!(compress(&floats).len() < floats.len());
}

#[test]
fn corrupt_streams_are_errors() {
    assert!(matches!(
        decompress(&[0x05, 1, 2], 6),
        Err(LzfError::Truncated {
            at: 0,
            needed: 6,
            ..
        })
    ));
    assert!(matches!(
        decompress(&[0x00, 1, 0x20], 4),
        Err(LzfError::Truncated { at: 2, .. })
    ));
    assert!(matches!(
        decompress(&[0x00, 1, 0xE0, 3], 20),
        Err(LzfError::Truncated {
            at: 2,
            needed: 2,
            ..
        })
    ));
    assert!(matches!(
        decompress(&[0x00, 1, 0x20, 0x01], 5),
        Err(LzfError::BadBackReference {
            offset: 2,
            written: 1,
            ..
        })
    ));
    assert!(matches!(
        decompress(&[0x20, 0x00], 3),
        Err(LzfError::BadBackReference { at: 0, .. })
    ));
    assert!(matches!(
        decompress(&[0x01, 1, 2], 1),
        Err(LzfError::TooLong { expected: 1, at: 0 })
    ));
    assert!(matches!(
        decompress(&[0x00, 1, 0x20, 0x00], 3),
        Err(LzfError::TooLong { .. })
    ));
    assert_eq!(
        decompress(&[0x01, 1, 2], 5),
        Err(LzfError::TooShort {
            got: 2,
            expected: 5
        })
    );
    assert_eq!(
        decompress(&[], 1),
        Err(LzfError::TooShort {
            got: 0,
            expected: 1
        })
    );
    assert_eq!(decompress(&[], 0), Ok(Vec::new()));
}

#[test]
fn random_and_truncated_streams_never_panic() {
    let mut rng = ChaCha8Rng::seed_from_u64(12345);
    let valid = compress(&b"organized point cloud ".repeat(64));
    for _ in 0..5000 {
        let len = rng.random_range(0..200);
        let mut junk = vec![0u8; len];
        rng.fill_bytes(&mut junk);
        let expected = rng.random_range(0..2000);
        if let Ok(out) = decompress(&junk, expected) {
            assert_eq!(out.len(), expected);
        }
        let cut = rng.random_range(0..valid.len());
        assert!(decompress(&valid[..cut], 22 * 64).is_err());
        let mut flipped = valid.clone();
        let i = rng.random_range(0..flipped.len());
        flipped[i] ^= 1 << rng.random_range(0..8);
        let _ = decompress(&flipped, 22 * 64);
    }
}
