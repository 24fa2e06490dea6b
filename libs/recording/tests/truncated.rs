//! Files cut off mid-write, damaged, or not MCAP at all.

mod common;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use temper_recording::{ChannelKind, Compression, RecordingError, Writer, info, read};

const KIND: ChannelKind<'static> = ChannelKind::Raw {
    type_name: "temper::Joints",
    fields: "q: [f64; 7]",
};

/// Bytes at the end of a compressed chunk that carry no record data (lz4's end mark).
const LAST_FRAME_BYTES: usize = 4;

/// Writes `groups` groups of `per_group` messages, flushing after each; returns the path and
/// every payload in order.
fn write_groups(
    name: &str,
    compression: Compression,
    chunk_size: u64,
    groups: u32,
    per_group: u32,
) -> (PathBuf, Vec<Vec<u8>>) {
    let path = common::scratch(name);
    let mut w = Writer::create(&path, compression, chunk_size, &BTreeMap::new()).unwrap();
    let joints = w.channel("raw/arm/joints", KIND).unwrap();
    let mut payloads = Vec::new();
    for g in 0..groups {
        for k in 0..per_group {
            let i = g * per_group + k;
            let data = common::bytes(u64::from(i) + 100, 30 + (i as usize % 7));
            w.write(joints, i, u64::from(i) * 1_000, u64::from(i) * 1_000, &data)
                .unwrap();
            payloads.push(data);
        }
        w.flush().unwrap();
    }
    w.finish().unwrap();
    (path, payloads)
}

/// The first `cut` bytes of `bytes`, as a file.
fn cut_file(bytes: &[u8], cut: usize, name: &str) -> PathBuf {
    let path = common::scratch(name);
    std::fs::write(&path, &bytes[..cut]).unwrap();
    path
}

/// (end offset of the chunk, messages in it), per chunk, from the complete file's index.
fn chunk_ends(bytes: &[u8]) -> Vec<(usize, usize)> {
    let summary = mcap::Summary::read(bytes).unwrap().unwrap();
    summary
        .chunk_indexes
        .iter()
        .map(|chunk| {
            let end = (chunk.chunk_start_offset + chunk.chunk_length) as usize;
            // A chunk closed by size can hold only the Schema and Channel records.
            let messages = if chunk.message_index_offsets.is_empty() {
                0
            } else {
                let indexes = summary.read_message_indexes(bytes, chunk).unwrap();
                indexes.values().map(Vec::len).sum()
            };
            (end, messages)
        })
        .collect()
}

fn check_every_cut(path: &Path, payloads: &[Vec<u8>], name: &str) {
    let bytes = std::fs::read(path).unwrap();
    let chunks = chunk_ends(&bytes);
    assert!(
        chunks.len() >= 3,
        "the test needs several chunks, got {}",
        chunks.len()
    );
    assert_eq!(chunks.iter().map(|c| c.1).sum::<usize>(), payloads.len());
    for cut in 0..=bytes.len() {
        let cut_path = cut_file(&bytes, cut, name);
        let recording = read(&cut_path).unwrap_or_else(|e| panic!("cut at {cut}: {e}"));
        let complete: usize = chunks.iter().filter(|c| c.0 <= cut).map(|c| c.1).sum();
        let got: Vec<&[u8]> = recording
            .messages
            .iter()
            .map(|m| m.data.as_slice())
            .collect();
        // The chunk the cut falls in yields nothing, unless only its compressed frame's last
        // bytes are gone (lz4's 4-byte end mark): then its records are all there, their CRC
        // checks out, and they are kept. Never part of a chunk.
        let next = chunks.iter().find(|c| c.0 > cut);
        let want = match next {
            Some(&(end, messages)) if got.len() > complete && cut + LAST_FRAME_BYTES >= end => {
                complete + messages
            }
            _ => complete,
        };
        let want: Vec<&[u8]> = payloads[..want].iter().map(Vec::as_slice).collect();
        assert_eq!(got, want, "cut at {cut} of {}", bytes.len());
        for (i, m) in recording.messages.iter().enumerate() {
            assert_eq!(m.sequence, i as u32);
            assert_eq!(m.log_time_ns, i as u64 * 1_000);
        }
        assert_eq!(recording.truncated, cut < bytes.len(), "cut at {cut}");
        let info = info(&cut_path).unwrap();
        assert_eq!(info.truncated, recording.truncated);
        let counted: u64 = info.channels.iter().map(|c| c.messages).sum();
        assert_eq!(counted, recording.messages.len() as u64);
        if recording.truncated {
            assert!(
                info.to_string()
                    .contains("truncated: readable up to the last complete chunk")
            );
        }
    }
}

#[test]
fn every_cut_of_a_one_chunk_per_flush_file_keeps_the_complete_chunks() {
    for (compression, name) in [
        (Compression::Zstd, "zstd"),
        (Compression::Lz4, "lz4"),
        (Compression::None, "none"),
    ] {
        let (path, payloads) =
            write_groups(&format!("groups-{name}.mcap"), compression, 1 << 20, 4, 5);
        check_every_cut(&path, &payloads, &format!("groups-{name}-cut.mcap"));
    }
}

#[test]
fn every_cut_of_a_small_chunk_file_keeps_the_complete_chunks() {
    for (compression, name) in [(Compression::Zstd, "zstd"), (Compression::None, "none")] {
        let (path, payloads) = write_groups(&format!("small-{name}.mcap"), compression, 100, 3, 8);
        let chunks = chunk_ends(&std::fs::read(&path).unwrap());
        assert!(chunks.len() > 3, "100-byte chunks split the groups");
        check_every_cut(&path, &payloads, &format!("small-{name}-cut.mcap"));
    }
}

#[test]
fn a_crash_after_flush_loses_nothing_before_it() {
    let path = common::scratch("crash.mcap");
    let mut w = Writer::create(&path, Compression::Zstd, 1 << 20, &BTreeMap::new()).unwrap();
    let joints = w.channel("raw/arm/joints", KIND).unwrap();
    for i in 0..10u32 {
        w.write(
            joints,
            i,
            u64::from(i),
            u64::from(i),
            &common::bytes(u64::from(i), 40),
        )
        .unwrap();
    }
    w.flush().unwrap();
    for i in 10..15u32 {
        w.write(
            joints,
            i,
            u64::from(i),
            u64::from(i),
            &common::bytes(u64::from(i), 40),
        )
        .unwrap();
    }
    // The process dies: nothing more reaches the file, and no summary is written.
    std::mem::forget(w);
    let recording = read(&path).unwrap();
    assert!(recording.truncated);
    let sequences: Vec<u32> = recording.messages.iter().map(|m| m.sequence).collect();
    assert_eq!(sequences, (0..10).collect::<Vec<_>>());
    assert_eq!(recording.messages[3].data, common::bytes(3, 40));
}

#[test]
fn a_file_that_is_not_mcap_is_an_error_naming_it() {
    let path = common::scratch("not-mcap.txt");
    std::fs::write(&path, "trial,method,success\n1,M1,true\n").unwrap();
    for err in [
        read(&path).unwrap_err(),
        info(&path).map(|_| ()).unwrap_err(),
    ] {
        assert!(matches!(err, RecordingError::NotMcap { .. }), "{err}");
        assert!(err.to_string().contains("not-mcap.txt"), "{err}");
    }
    let missing = common::scratch("missing.mcap");
    let err = read(&missing).unwrap_err();
    assert!(matches!(err, RecordingError::Io { .. }), "{err}");
    assert!(err.to_string().contains("missing.mcap"), "{err}");
    // Part of the magic and then nothing: a file cut off before its first flush.
    let stub = common::scratch("stub.mcap");
    std::fs::write(&stub, &mcap::MAGIC[..3]).unwrap();
    let recording = read(&stub).unwrap();
    assert!(recording.truncated && recording.messages.is_empty());
}

#[test]
fn a_damaged_chunk_is_an_error_and_no_byte_flip_panics() {
    for (compression, name) in [(Compression::None, "none"), (Compression::Zstd, "zstd")] {
        let (path, payloads) =
            write_groups(&format!("damaged-{name}.mcap"), compression, 1 << 20, 2, 4);
        let bytes = std::fs::read(&path).unwrap();
        let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
        let chunk = &summary.chunk_indexes[0];
        // The last byte of the first chunk's (compressed) records.
        let inside = (chunk.chunk_start_offset + chunk.chunk_length - 1) as usize;
        let mut damaged = bytes.clone();
        damaged[inside] ^= 0x40;
        let damaged_path = common::scratch(&format!("damaged-{name}-flip.mcap"));
        std::fs::write(&damaged_path, &damaged).unwrap();
        let err = read(&damaged_path).unwrap_err();
        assert!(matches!(err, RecordingError::Corrupt { .. }), "{err}");
        assert!(err.to_string().contains("damaged"), "{err}");

        // Any single flipped byte: an answer or an error, never a panic, and (chunk CRCs cover
        // every message byte) never a wrong payload.
        for at in 0..bytes.len() {
            let mut flipped = bytes.clone();
            flipped[at] ^= 0xff;
            std::fs::write(&damaged_path, &flipped).unwrap();
            if let Ok(recording) = read(&damaged_path) {
                for m in &recording.messages {
                    assert_eq!(m.topic, "raw/arm/joints", "flip at {at}");
                    assert_eq!(
                        Some(&m.data),
                        payloads.get(m.sequence as usize),
                        "flip at {at}"
                    );
                }
            }
        }
    }
}
