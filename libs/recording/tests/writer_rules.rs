//! What the writer refuses, and what it does with a topic or schema name seen twice.

mod common;

use std::collections::BTreeMap;

use temper_recording::foxglove::FoxgloveSchema;
use temper_recording::{ChannelId, ChannelKind, Compression, RecordingError, Writer, read};

fn writer(name: &str) -> (std::path::PathBuf, Writer) {
    let path = common::scratch(name);
    let w = Writer::create(&path, Compression::None, 1 << 16, &BTreeMap::new()).unwrap();
    (path, w)
}

const RAW: ChannelKind<'static> = ChannelKind::Raw {
    type_name: "temper::GripperCommand",
    fields: "header: Header\nclose: bool",
};

#[test]
fn raw_topics_live_under_raw_and_nothing_else_does() {
    let (_, mut w) = writer("rules-topics.mcap");
    let err = w.channel("gripper/command", RAW).unwrap_err();
    assert!(matches!(err, RecordingError::Topic { .. }), "{err}");
    assert!(err.to_string().contains("`gripper/command`"), "{err}");
    assert!(err.to_string().contains("raw/<path>"), "{err}");
    assert!(w.channel("raw/", RAW).is_err());
    let err = w
        .channel(
            "raw/arm/tool",
            ChannelKind::Foxglove(FoxgloveSchema::PoseInFrame),
        )
        .unwrap_err();
    assert!(
        err.to_string().contains("exact-bytes channels only"),
        "{err}"
    );
    assert!(
        w.channel("", ChannelKind::Foxglove(FoxgloveSchema::PoseInFrame))
            .is_err()
    );
    w.channel("raw/gripper/command", RAW).unwrap();
}

#[test]
fn a_topic_added_twice_keeps_its_channel_unless_its_kind_differs() {
    let (path, mut w) = writer("rules-twice.mcap");
    let a = w.channel("raw/gripper/command", RAW).unwrap();
    let b = w.channel("raw/gripper/command", RAW).unwrap();
    assert_eq!(a, b);
    let other = ChannelKind::Raw {
        type_name: "temper::ArmCommand",
        fields: "header: Header",
    };
    let err = w.channel("raw/gripper/command", other).unwrap_err();
    assert!(err.to_string().contains("temper::GripperCommand"), "{err}");
    w.write(a, 0, 10, 10, b"close").unwrap();
    w.finish().unwrap();
    let recording = read(&path).unwrap();
    assert_eq!(recording.messages.len(), 1);
}

#[test]
fn one_schema_name_cannot_carry_two_schemas() {
    let (_, mut w) = writer("rules-schema.mcap");
    w.channel("raw/gripper/command", RAW).unwrap();
    let changed = ChannelKind::Raw {
        type_name: "temper::GripperCommand",
        fields: "header: Header\nclose: bool\nforce: f32",
    };
    let err = w.channel("raw/gripper/command2", changed).unwrap_err();
    assert!(
        matches!(
            err,
            RecordingError::SchemaConflict {
                what: "schema text",
                ..
            }
        ),
        "{err}"
    );
    let json = ChannelKind::Json {
        schema_name: "temper::GripperCommand",
        json_schema: "{}",
    };
    let err = w.channel("gripper/command", json).unwrap_err();
    assert!(
        matches!(
            err,
            RecordingError::SchemaConflict {
                what: "encoding",
                ..
            }
        ),
        "{err}"
    );
}

#[test]
fn writing_to_a_channel_never_added_is_an_error() {
    let (path, mut w) = writer("rules-unknown.mcap");
    let err = w.write(ChannelId(42), 0, 1, 1, b"x").unwrap_err();
    assert!(
        matches!(err, RecordingError::UnknownChannel { channel: 42, .. }),
        "{err}"
    );
    assert!(
        err.to_string().contains(&path.display().to_string()),
        "{err}"
    );
    w.finish().unwrap();
}

#[test]
fn create_makes_folders_and_refuses_huge_chunks() {
    let dir = common::scratch("rules-folder");
    let _ = std::fs::remove_dir_all(&dir);
    let path = dir.join("rig-0").join("run.mcap");
    let w = Writer::create(&path, Compression::Lz4, 1024, &BTreeMap::new()).unwrap();
    // The header and the "temper" metadata are on disk before any message.
    let recording = read(&path).unwrap();
    assert!(recording.truncated);
    assert!(recording.metadata.contains_key("temper"));
    w.finish().unwrap();
    assert!(!read(&path).unwrap().truncated);

    let err = Writer::create(&path, Compression::Zstd, 1 << 40, &BTreeMap::new()).unwrap_err();
    assert!(matches!(err, RecordingError::ChunkSize { .. }), "{err}");
}

#[test]
fn a_writer_can_move_to_a_recorder_thread() {
    fn assert_send<T: Send>() {}
    assert_send::<Writer>();
    let (path, mut w) = writer("rules-thread.mcap");
    let id = w.channel("raw/gripper/command", RAW).unwrap();
    std::thread::spawn(move || {
        w.write(id, 0, 1, 1, b"open").unwrap();
        w.finish().unwrap();
    })
    .join()
    .unwrap();
    assert_eq!(read(&path).unwrap().messages[0].data, b"open");
}
