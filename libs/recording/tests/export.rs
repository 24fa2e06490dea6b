//! export_csv: a JSON channel's numbers as a table, and the errors that name the topics.

mod common;

use std::collections::BTreeMap;

use temper_recording::foxglove::FoxgloveSchema;
use temper_recording::{
    ChannelKind, Compression, Recording, RecordingError, Writer, export_csv, read,
};

/// The recording, written to a file of `test`'s own (the tests run in parallel).
fn recording(test: &str) -> Recording {
    let path = common::scratch(&format!("export-{test}.mcap"));
    let mut w = Writer::create(&path, Compression::Zstd, 1 << 20, &BTreeMap::new()).unwrap();
    let trial = w
        .channel(
            "learner/trial",
            ChannelKind::Json {
                schema_name: "temper.Trial",
                json_schema: r#"{"type":"object"}"#,
            },
        )
        .unwrap();
    let raw = w
        .channel(
            "raw/learner/trial",
            ChannelKind::Raw {
                type_name: "temper::Trial",
                fields: "trial: u32",
            },
        )
        .unwrap();
    let pose = w
        .channel(
            "arm/tool",
            ChannelKind::Foxglove(FoxgloveSchema::PoseInFrame),
        )
        .unwrap();
    let messages = [
        // Keys not in alphabetical order: the columns keep the document's order.
        r#"{"trial": 1, "success": true, "position": [0.5, -1.25, 3], "q": {"pick": 0.1, "skip": -2}, "method": "M1", "note": null}"#,
        // No "q.skip", an extra field, and a string where a number was.
        r#"{"trial": 2, "success": false, "position": [0.25, 1e-9, -4], "q": {"pick": 0.30000000000000004}, "extra": 5}"#,
        r#"{"trial": 3, "success": true, "position": "lost", "q": {"pick": 18446744073709551615, "skip": -9223372036854775808}}"#,
    ];
    for (i, m) in messages.iter().enumerate() {
        let t = 1_000 * (i as u64 + 1);
        w.write(trial, i as u32, t, t, m.as_bytes()).unwrap();
        w.write(raw, i as u32, t, t, &[i as u8]).unwrap();
    }
    w.write(pose, 0, 5_000, 5_000, b"{}").unwrap();
    w.finish().unwrap();
    read(&path).unwrap()
}

#[test]
fn numbers_and_booleans_become_columns_in_document_order() {
    let mut out = Vec::new();
    let rows = export_csv(&recording("columns"), "learner/trial", &mut out).unwrap();
    assert_eq!(rows, 3);
    let text = String::from_utf8(out).unwrap();
    let want = "\
log_time_ns,trial,success,position.0,position.1,position.2,q.pick,q.skip
1000,1,1,0.5,-1.25,3,0.1,-2
2000,2,0,0.25,1e-9,-4,0.30000000000000004,
3000,3,1,,,,18446744073709551615,-9223372036854775808
";
    assert_eq!(text, want);
}

#[test]
fn an_unknown_topic_lists_the_topics() {
    let err = export_csv(&recording("unknown"), "learner/trials", Vec::new()).unwrap_err();
    assert!(matches!(err, RecordingError::UnknownTopic { .. }), "{err}");
    let text = err.to_string();
    assert!(text.contains("`learner/trials`"), "{text}");
    assert!(
        text.contains("arm/tool, learner/trial, raw/learner/trial"),
        "{text}"
    );
}

#[test]
fn a_raw_channel_is_not_json() {
    let err = export_csv(&recording("raw"), "raw/learner/trial", Vec::new()).unwrap_err();
    assert!(matches!(err, RecordingError::NotJson { .. }), "{err}");
    let text = err.to_string();
    assert!(
        text.contains("`raw/learner/trial` is not a JSON channel"),
        "{text}"
    );
    assert!(text.contains("temper-wire"), "{text}");
    assert!(
        text.contains("the JSON channels are: arm/tool, learner/trial"),
        "{text}"
    );
}

#[test]
fn a_message_that_is_not_json_is_named() {
    let mut recording = recording("not-json");
    let bad = recording
        .messages
        .iter_mut()
        .filter(|m| m.topic == "learner/trial")
        .nth(1)
        .unwrap();
    bad.data = b"{\"trial\": 2,".to_vec();
    let err = export_csv(&recording, "learner/trial", Vec::new()).unwrap_err();
    assert!(matches!(err, RecordingError::Decode { .. }), "{err}");
    assert!(
        err.to_string()
            .contains("message 1 (sequence 1) of topic `learner/trial`"),
        "{err}"
    );
}
