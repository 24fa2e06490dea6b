//! Write a recording with every kind of channel, read it back, and sum it up.

mod common;

use std::collections::BTreeMap;
use std::f64::consts::FRAC_1_SQRT_2;

use temper_recording::foxglove::{self, FoxgloveSchema};
use temper_recording::{ChannelKind, Compression, Message, Recording, Writer, info, read};

const DEPTH_FIELDS: &str = "header: Header\nwidth: u32\nheight: u32\ndepth_m: [f32]";
const PERCEPT_FIELDS: &str = "header: Header\nobject: Option<Blob>\ntable_z: f32";

fn run_metadata() -> BTreeMap<String, String> {
    BTreeMap::from([
        ("run".to_owned(), "s0/m2/obj1/seed7".to_owned()),
        ("rig".to_owned(), "sim-0".to_owned()),
    ])
}

/// Writes the test recording and returns what it wrote, in write order.
fn write_recording(compression: Compression, name: &str) -> (std::path::PathBuf, Vec<Message>) {
    let path = common::scratch(name);
    let mut w = Writer::create(&path, compression, 4096, &run_metadata()).unwrap();
    let raw_depth = ("raw/camera/depth", "temper::DepthFrame", DEPTH_FIELDS);
    let raw_percept_a = (
        "raw/perception/percept",
        "temper::ScenePercept",
        PERCEPT_FIELDS,
    );
    let raw_percept_b = (
        "raw/learner/percept",
        "temper::ScenePercept",
        PERCEPT_FIELDS,
    );
    let mut channels = Vec::new();
    for (topic, type_name, fields) in [raw_depth, raw_percept_a, raw_percept_b] {
        let id = w
            .channel(topic, ChannelKind::Raw { type_name, fields })
            .unwrap();
        channels.push((id, topic, type_name, "temper-wire"));
    }
    let trial = w
        .channel(
            "learner/trial",
            ChannelKind::Json {
                schema_name: "temper.Trial",
                json_schema: r#"{"type":"object"}"#,
            },
        )
        .unwrap();
    channels.push((trial, "learner/trial", "temper.Trial", "json"));
    for (topic, schema) in [
        ("camera/depth", FoxgloveSchema::RawImage),
        ("perception/cloud", FoxgloveSchema::PointCloud),
        ("arm/tool", FoxgloveSchema::PoseInFrame),
        ("tf/camera", FoxgloveSchema::FrameTransform),
    ] {
        let id = w.channel(topic, ChannelKind::Foxglove(schema)).unwrap();
        channels.push((id, topic, schema.name(), "json"));
    }

    let mut written = Vec::new();
    let mut last_bytes = w.bytes_written();
    for i in 0..40u32 {
        let (id, topic, schema_name, encoding) = channels[i as usize % channels.len()];
        let t = 1_000_000_000 + u64::from(i) * 33_000_000;
        let data = match topic {
            "learner/trial" => serde_json::to_vec(&serde_json::json!({
                "trial": i, "success": i % 3 == 0, "omega": 0.25 * f64::from(i)
            }))
            .unwrap(),
            "camera/depth" => {
                let depth: Vec<f32> = (0..64 * 48).map(|p| 0.5 + p as f32 * 1e-4).collect();
                foxglove::raw_image(t, "camera_optical", 64, 48, &depth)
            }
            "perception/cloud" => foxglove::point_cloud(
                t,
                "camera_optical",
                [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0],
                &[[0.1, 0.2, 0.9], [f32::NAN, 0.0, 1.0]],
            ),
            "arm/tool" => foxglove::pose_in_frame(t, "base", [0.3, -0.1, 0.2, 0.0, 0.0, 0.0, 1.0]),
            "tf/camera" => foxglove::frame_transform(
                t,
                "base",
                "camera",
                [0.5, 0.0, 0.8, 0.0, FRAC_1_SQRT_2, 0.0, FRAC_1_SQRT_2],
            ),
            // An empty payload is a payload too.
            _ if i == 1 => Vec::new(),
            _ => common::bytes(u64::from(i), 17 + i as usize * 11),
        };
        let sequence = i / channels.len() as u32;
        w.write(id, sequence, t, t - 5_000, &data).unwrap();
        written.push(Message {
            topic: topic.to_owned(),
            schema_name: schema_name.to_owned(),
            message_encoding: encoding.to_owned(),
            sequence,
            log_time_ns: t,
            publish_time_ns: t - 5_000,
            data,
        });
        assert!(w.bytes_written() >= last_bytes, "bytes_written went down");
        last_bytes = w.bytes_written();
        if i == 19 {
            w.flush().unwrap();
            let on_disk = std::fs::metadata(&path).unwrap().len();
            assert_eq!(
                on_disk,
                w.bytes_written(),
                "after flush every byte is in the file"
            );
        }
    }
    let lost = BTreeMap::from([("raw/camera/depth".to_owned(), "2".to_owned())]);
    w.metadata("temper.lost", &lost).unwrap();
    w.finish().unwrap();
    (path, written)
}

fn check_round_trip(compression: Compression, mcap_name: &str) {
    let (path, written) = write_recording(compression, &format!("roundtrip-{mcap_name}.mcap"));
    let Recording {
        messages,
        metadata,
        truncated,
    } = read(&path).unwrap();
    assert!(!truncated);
    assert_eq!(messages.len(), written.len());
    for (got, want) in messages.iter().zip(&written) {
        assert_eq!(got, want);
    }
    assert_eq!(metadata["temper"], run_metadata());
    assert_eq!(metadata["temper.lost"]["raw/camera/depth"], "2");
    assert_eq!(metadata.len(), 2);

    // The file is what it claims: chunks compressed as asked, one schema per schema name.
    let bytes = std::fs::read(&path).unwrap();
    let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
    assert!(
        summary.chunk_indexes.len() > 2,
        "4 KiB chunks and a flush make several chunks"
    );
    for chunk in &summary.chunk_indexes {
        assert_eq!(chunk.compression, mcap_name);
    }
    assert_eq!(
        summary.schemas.len(),
        7,
        "the two ScenePercept channels share a schema"
    );
    assert_eq!(summary.channels.len(), 8);

    let info = info(&path).unwrap();
    assert!(!info.truncated);
    assert_eq!(info.file_bytes, bytes.len() as u64);
    assert_eq!(info.start_ns, Some(written[0].log_time_ns));
    assert_eq!(info.end_ns, Some(written[written.len() - 1].log_time_ns));
    assert_eq!(info.metadata, metadata);
    assert_eq!(info.channels.len(), 8);
    for channel in &info.channels {
        let mine: Vec<&Message> = written
            .iter()
            .filter(|m| m.topic == channel.topic)
            .collect();
        assert_eq!(channel.messages, mine.len() as u64, "{}", channel.topic);
        assert_eq!(channel.schema_name, mine[0].schema_name);
        assert_eq!(channel.message_encoding, mine[0].message_encoding);
        assert_eq!(channel.first_ns, Some(mine[0].log_time_ns));
        assert_eq!(channel.last_ns, Some(mine[mine.len() - 1].log_time_ns));
        let bytes: usize = mine.iter().map(|m| m.data.len()).sum();
        assert_eq!(channel.bytes, bytes as u64);
    }
    let table = info.to_string();
    for topic in [
        "raw/camera/depth",
        "camera/depth",
        "tf/camera",
        "foxglove.PointCloud",
    ] {
        assert!(table.contains(topic), "{table}");
    }
    assert!(table.contains("span: 1.287 s"), "{table}");
    assert!(!table.contains("truncated"), "{table}");
}

#[test]
fn zstd_round_trip() {
    check_round_trip(Compression::Zstd, "zstd");
}

#[test]
fn lz4_round_trip() {
    check_round_trip(Compression::Lz4, "lz4");
}

#[test]
fn uncompressed_round_trip() {
    check_round_trip(Compression::None, "");
}

#[test]
fn channels_without_messages_are_listed() {
    let path = common::scratch("empty-channel.mcap");
    let mut w = Writer::create(&path, Compression::Zstd, 1 << 20, &BTreeMap::new()).unwrap();
    w.channel(
        "arm/tool",
        ChannelKind::Foxglove(FoxgloveSchema::PoseInFrame),
    )
    .unwrap();
    w.finish().unwrap();
    let info = info(&path).unwrap();
    assert_eq!(info.channels.len(), 1);
    assert_eq!(info.channels[0].messages, 0);
    assert_eq!(info.channels[0].first_ns, None);
    assert_eq!((info.start_ns, info.end_ns), (None, None));
    assert!(info.to_string().contains("span: no messages"));
    let recording = read(&path).unwrap();
    assert!(recording.messages.is_empty());
    assert_eq!(recording.metadata["temper"], BTreeMap::new());
}

#[test]
fn compression_names_in_config() {
    #[derive(serde::Deserialize)]
    struct Config {
        compression: Compression,
    }
    for (text, want) in [
        (r#"{"compression":"none"}"#, Compression::None),
        (r#"{"compression":"lz4"}"#, Compression::Lz4),
        (r#"{"compression":"zstd"}"#, Compression::Zstd),
    ] {
        let config: Config = serde_json::from_str(text).unwrap();
        assert_eq!(config.compression, want);
    }
    assert!(serde_json::from_str::<Config>(r#"{"compression":"Zstd"}"#).is_err());
    assert_eq!(Compression::default(), Compression::Zstd);
}
