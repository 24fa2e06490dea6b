//! Structured fuzzing: headers assembled from random PCD lines (plausible and implausible
//! values, any order, repeats and gaps) over random bodies, so the validation paths past the
//! first line are reached too. Nothing may panic; whatever parses has the shape it claims.

use rand::{Rng, RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::*;

const KEYWORDS: [&str; 10] = [
    "VERSION",
    "FIELDS",
    "SIZE",
    "TYPE",
    "COUNT",
    "WIDTH",
    "HEIGHT",
    "VIEWPOINT",
    "POINTS",
    "DATA",
];
const WORDS: [&str; 22] = [
    "0.7",
    ".7",
    "x",
    "y",
    "z",
    "rgb",
    "_",
    "4",
    "8",
    "1",
    "2",
    "0",
    "3",
    "F",
    "U",
    "I",
    "ascii",
    "binary",
    "binary_compressed",
    "nan",
    "-1",
    "18446744073709551615",
];

fn random_line(rng: &mut ChaCha8Rng) -> String {
    let keyword = KEYWORDS[rng.random_range(0..KEYWORDS.len())];
    let n = rng.random_range(0..8);
    let values: Vec<&str> = (0..n)
        .map(|_| WORDS[rng.random_range(0..WORDS.len())])
        .collect();
    format!("{keyword} {}\n", values.join(" "))
}

/// A header that is usually valid: the good lines with one line replaced, dropped or repeated.
fn mutated_header(rng: &mut ChaCha8Rng, w: usize, h: usize, data: &str) -> String {
    let mut lines: Vec<String> = [
        "VERSION 0.7".to_string(),
        "FIELDS x y z".into(),
        "SIZE 4 4 4".into(),
        "TYPE F F F".into(),
        "COUNT 1 1 1".into(),
        format!("WIDTH {w}"),
        format!("HEIGHT {h}"),
        "VIEWPOINT 0 0 0 1 0 0 0".into(),
        format!("POINTS {}", w * h),
    ]
    .into_iter()
    .map(|l| l + "\n")
    .collect();
    let at = rng.random_range(0..lines.len());
    match rng.random_range(0..4) {
        0 => lines[at] = random_line(rng),
        1 => {
            lines.remove(at);
        }
        2 => {
            let l = lines[at].clone();
            lines.insert(at, l);
        }
        _ => {
            let other = rng.random_range(0..lines.len());
            lines.swap(at, other);
        }
    }
    lines.concat() + &format!("DATA {data}\n")
}

#[test]
fn random_headers_over_random_bodies_never_panic() {
    let mut rng = ChaCha8Rng::seed_from_u64(2024);
    let mut parsed = 0;
    for i in 0..4000 {
        let (w, h) = (rng.random_range(0..5), rng.random_range(0..4));
        let data = ["ascii", "binary", "binary_compressed"][i % 3];
        let header = if i % 2 == 0 {
            (0..rng.random_range(0..12))
                .map(|_| random_line(&mut rng))
                .collect::<String>()
        } else {
            mutated_header(&mut rng, w, h, data)
        };
        let mut bytes = header.into_bytes();
        let body_len = match rng.random_range(0..3) {
            0 => w * h * 12,
            1 => w * h * 12 + 8,
            _ => rng.random_range(0..80),
        };
        let mut body = vec![0u8; body_len];
        if rng.random_bool(0.5) {
            rng.fill_bytes(&mut body);
        }
        bytes.extend_from_slice(&body);
        if let Ok(p) = read_pcd(&bytes) {
            parsed += 1;
            assert_eq!(p.cloud.points().len(), p.cloud.width() * p.cloud.height());
        }
    }
    // The mutations keep many headers valid, so the body readers are exercised too.
    assert!(parsed > 100, "only {parsed} files parsed");
}
