use rand::{Rng, RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::*;

fn error_of(text: &str) -> String {
    match read_pcd(text.as_bytes()) {
        Ok(_) => panic!("accepted:\n{text}"),
        Err(e) => e.to_string(),
    }
}

const GOOD: &str = "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 2\nHEIGHT 1\n\
                    VIEWPOINT 0 0 0 1 0 0 0\nPOINTS 2\nDATA ascii\n1 2 3\n4 5 6\n";

#[test]
fn header_errors_name_the_problem() {
    assert!(read_pcd(GOOD.as_bytes()).is_ok());
    for key in [
        "VERSION", "FIELDS", "SIZE", "TYPE", "WIDTH", "HEIGHT", "POINTS",
    ] {
        let text: String = GOOD
            .lines()
            .filter(|l| !l.starts_with(key))
            .map(|l| format!("{l}\n"))
            .collect();
        let msg = error_of(&text);
        assert!(msg.contains(&format!("missing {key}")), "{key}: {msg}");
    }
    let no_data = GOOD.split("DATA").next().unwrap();
    assert!(error_of(no_data).contains("missing DATA"));
    // COUNT and VIEWPOINT may be missing.
    let lax: String = GOOD
        .lines()
        .filter(|l| !l.starts_with("COUNT") && !l.starts_with("VIEWPOINT"))
        .map(|l| format!("{l}\n"))
        .collect();
    assert!(read_pcd(lax.as_bytes()).is_ok());
    let cases = [
        (
            GOOD.replace("SIZE 4 4 4", "SIZE 4 8 4"),
            "field y must be TYPE F SIZE 4 COUNT 1, found TYPE F SIZE 8",
        ),
        (
            GOOD.replace("TYPE F F F", "TYPE F F U"),
            "field z must be TYPE F SIZE 4",
        ),
        (
            GOOD.replace("COUNT 1 1 1", "COUNT 1 2 1"),
            "field y must be",
        ),
        (GOOD.replace("FIELDS x y z", "FIELDS x y w"), "missing z"),
        (
            GOOD.replace("FIELDS x y z", "FIELDS x y z x"),
            "FIELDS has 4",
        ),
        (
            GOOD.replace(
                "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1",
                "FIELDS x y z q\nSIZE 4 4 4 2\nTYPE F F F F\nCOUNT 1 1 1 1",
            ),
            "q: TYPE F SIZE 2",
        ),
        (
            GOOD.replace(
                "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1",
                "FIELDS x y z q\nSIZE 4 4 4 3\nTYPE F F F U\nCOUNT 1 1 1 1",
            ),
            "not a supported type",
        ),
        (
            GOOD.replace(
                "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1",
                "FIELDS x y z x\nSIZE 4 4 4 4\nTYPE F F F F\nCOUNT 1 1 1 1",
            ),
            "names x twice",
        ),
        (
            GOOD.replace("TYPE F F F", "TYPE F F D"),
            "bad TYPE value \"D\"",
        ),
        (
            GOOD.replace("SIZE 4 4 4", "SIZE 4 4"),
            "SIZE has 2 entries, FIELDS has 3",
        ),
        (GOOD.replace("WIDTH 2", "WIDTH two"), "bad WIDTH value"),
        (
            GOOD.replace("POINTS 2", "POINTS 3"),
            "POINTS 3 is not WIDTH 2 × HEIGHT 1",
        ),
        (
            GOOD.replace("VERSION 0.7", "VERSION 0.6"),
            "VERSION \"0.6\" is not supported",
        ),
        (
            GOOD.replace("DATA ascii", "DATA binary_lz4"),
            "DATA \"binary_lz4\" is not supported",
        ),
        (
            GOOD.replace("VIEWPOINT 0 0 0 1 0 0 0", "VIEWPOINT 0 0 0 1"),
            "bad VIEWPOINT value",
        ),
        (
            GOOD.replace("HEIGHT 1", "HEIGHT 1\nHEIGHT 1"),
            "repeats HEIGHT",
        ),
        (
            GOOD.replace("HEIGHT 1", "COLOR red"),
            "not a header field: \"COLOR red\"",
        ),
        (
            GOOD.replace("4 5 6\n", ""),
            "needs 2 ascii points, file has 1",
        ),
        (
            GOOD.replace("4 5 6", "4 5"),
            "point 1 (line 12) has 2 values, expected 3",
        ),
        (
            GOOD.replace("4 5 6", "4 five 6"),
            "point 1 (line 12): \"five\" is not a float",
        ),
        (format!("{GOOD}7 8 9\n"), "after its data"),
    ];
    for (text, want) in cases {
        let msg = error_of(&text);
        assert!(msg.contains(want), "wanted {want:?}, got {msg:?}");
    }
    assert!(matches!(
        read_pcd(b"VERSION 0.7\n\xff\xfe\n"),
        Err(PcdError::NotText { line: 2 })
    ));
}

#[test]
fn binary_errors_name_the_problem() {
    let cloud = awkward_cloud();
    let bin = write_pcd(cloud.view(), DataEncoding::Binary).unwrap();
    let msg = read_pcd(&bin[..bin.len() - 1]).unwrap_err().to_string();
    assert!(
        msg.contains("needs 2304 bytes of binary points, file has 2303"),
        "{msg}"
    );
    let mut long = bin.clone();
    long.extend_from_slice(&[0; 4000]);
    assert!(
        read_pcd(&long).is_ok(),
        "zero padding as older PCL writes it"
    );
    long.push(1);
    assert!(matches!(
        read_pcd(&long),
        Err(PcdError::TrailingData { extra: 4001 })
    ));

    let cmp = write_pcd(cloud.view(), DataEncoding::BinaryCompressed).unwrap();
    let start = cmp
        .windows(18)
        .position(|w| w == b"binary_compressed\n")
        .unwrap()
        + 18;
    assert!(matches!(
        read_pcd(&cmp[..start + 5]),
        Err(PcdError::Truncated {
            section: "bytes of binary_compressed sizes",
            ..
        })
    ));
    assert!(matches!(
        read_pcd(&cmp[..cmp.len() - 1]),
        Err(PcdError::Truncated {
            section: "bytes of binary_compressed stream",
            ..
        })
    ));
    let mut padded = cmp.clone();
    padded.extend_from_slice(&[0; 3901]);
    assert_eq!(bits(&read_pcd(&padded).unwrap().cloud), bits(&cloud));
    padded.push(b'x');
    assert!(matches!(
        read_pcd(&padded),
        Err(PcdError::TrailingData { extra: 3902 })
    ));
    let mut wrong = cmp.clone();
    wrong[start + 4] ^= 4;
    assert!(matches!(
        read_pcd(&wrong),
        Err(PcdError::UncompressedSize { expected: 2304, .. })
    ));
    // A back-reference into nothing: the first chunk becomes a copy.
    let mut corrupt = cmp.clone();
    corrupt[start + 8] = 0x20;
    assert!(matches!(read_pcd(&corrupt), Err(PcdError::Lzf(_))));
}

#[test]
fn huge_claims_do_not_allocate() {
    // 10^10 points claimed, no data behind them: an error, not an allocation failure.
    for data in ["ascii", "binary", "binary_compressed"] {
        let text = format!(
            "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 100000\nHEIGHT 100000\nPOINTS 10000000000\nDATA {data}\n"
        );
        let mut bytes = text.into_bytes();
        bytes.extend_from_slice(&[0x10, 0, 0, 0, 0x00, 0x10, 0, 0, 0x05, 1, 2, 3, 4, 5, 6]);
        assert!(read_pcd(&bytes).is_err(), "{data}");
    }
    let text = "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 18446744073709551615\nHEIGHT 2\nPOINTS 1\nDATA binary\n";
    assert!(matches!(
        read_pcd(text.as_bytes()),
        Err(PcdError::PointsMismatch { .. })
    ));
}

#[test]
fn random_bytes_and_truncations_never_panic() {
    let mut rng = ChaCha8Rng::seed_from_u64(12345);
    let cloud = awkward_cloud();
    let files: Vec<Vec<u8>> = ENCODINGS
        .iter()
        .map(|&e| write_pcd(cloud.view(), e).unwrap())
        .collect();
    for _ in 0..3000 {
        let mut junk = vec![0u8; rng.random_range(0..400)];
        rng.fill_bytes(&mut junk);
        let _ = read_pcd(&junk);
        // A valid header followed by junk.
        let file = &files[rng.random_range(0..files.len())];
        let header_end = file.len().min(190);
        let mut mixed = file[..rng.random_range(0..header_end)].to_vec();
        mixed.extend_from_slice(&junk);
        let _ = read_pcd(&mixed);
        // Truncations always fail; single-byte corruptions fail or decode to the right shape.
        // Every file ends in "nan nan nan\n" or binary data, so only dropping the final newline
        // of the ascii file could leave a valid file.
        let cut = rng.random_range(0..file.len() - 1);
        assert!(
            read_pcd(&file[..cut]).is_err(),
            "truncated at {cut} accepted"
        );
        let mut flipped = file.clone();
        let at = rng.random_range(0..flipped.len());
        flipped[at] = rng.random();
        if let Ok(p) = read_pcd(&flipped) {
            assert_eq!(p.cloud.points().len(), p.cloud.width() * p.cloud.height());
        }
    }
}
