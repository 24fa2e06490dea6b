//! The Foxglove messages: exact round trips through JSON, the 16UC1 reading, and the schemas.

use base64::Engine as _;
use base64::engine::general_purpose::STANDARD;
use serde_json::{Value, json};
use temper_recording::RecordingError;
use temper_recording::foxglove::{
    self, DecodedCloud, DecodedImage, FoxgloveSchema, decode_point_cloud, decode_raw_image,
};

/// A 64×48 depth frame with odd values and NaNs of several bit patterns.
fn depth_frame() -> Vec<f32> {
    (0..64 * 48)
        .map(|p: u32| match p % 97 {
            0 => f32::NAN,
            1 => f32::from_bits(0x7fc0_0001), // a quiet NaN with a payload
            2 => f32::from_bits(0xffc0_0000), // a negative NaN
            3 => f32::INFINITY,
            _ => 0.3 + (p as f32).sqrt() * 0.0123,
        })
        .collect()
}

#[test]
fn a_depth_frame_comes_back_bit_for_bit() {
    let depth = depth_frame();
    let stamp = 1_700_000_000_123_456_789;
    let json = foxglove::raw_image(stamp, "camera_optical", 64, 48, &depth);
    let DecodedImage {
        stamp_ns,
        frame_id,
        width,
        height,
        encoding,
        data,
    } = decode_raw_image(&json).unwrap();
    assert_eq!(stamp_ns, stamp);
    assert_eq!(frame_id, "camera_optical");
    assert_eq!((width, height), (64, 48));
    assert_eq!(encoding, "32FC1");
    let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    assert_eq!(bits(&data), bits(&depth));

    let message: Value = serde_json::from_slice(&json).unwrap();
    assert_eq!(message["step"], 256);
    assert_eq!(
        message["timestamp"],
        json!({"sec": 1_700_000_000u32, "nsec": 123_456_789})
    );
}

#[test]
fn a_short_depth_buffer_is_padded_with_nan() {
    let json = foxglove::raw_image(0, "cam", 2, 2, &[1.0, 2.0, 3.0]);
    let image = decode_raw_image(&json).unwrap();
    assert_eq!(&image.data[..3], &[1.0, 2.0, 3.0]);
    assert!(image.data[3].is_nan());
}

#[test]
fn a_16uc1_frame_decodes_to_metres() {
    let mm: [u16; 6] = [0, 1, 500, 1234, 65535, 0];
    // Rows of 3 pixels, padded to a step of 8 bytes.
    let mut data = Vec::new();
    for row in mm.chunks(3) {
        for v in row {
            data.extend_from_slice(&v.to_le_bytes());
        }
        data.extend_from_slice(&[0xee, 0xee]);
    }
    let message = json!({
        "timestamp": {"sec": 3, "nsec": 5},
        "frame_id": "cam",
        "width": 3, "height": 2, "encoding": "16UC1", "step": 8,
        "data": STANDARD.encode(&data),
    });
    let image = decode_raw_image(message.to_string().as_bytes()).unwrap();
    assert_eq!(image.stamp_ns, 3_000_000_005);
    assert_eq!(image.encoding, "16UC1");
    assert_eq!(image.data.len(), 6);
    for (got, mm) in image.data.iter().zip(mm) {
        if mm == 0 {
            assert!(got.is_nan());
        } else {
            assert_eq!(*got, f32::from(mm) / 1000.0);
        }
    }
    assert_eq!(image.data[3], 1.234);
}

#[test]
fn bad_images_are_refused_with_the_reason() {
    let good = json!({
        "timestamp": {"sec": 0, "nsec": 0}, "frame_id": "cam",
        "width": 2, "height": 1, "encoding": "32FC1", "step": 8,
        "data": STANDARD.encode([0u8; 8]),
    });
    decode_raw_image(good.to_string().as_bytes()).unwrap();
    let with = |key: &str, value: Value| {
        let mut m = good.clone();
        m[key] = value;
        decode_raw_image(m.to_string().as_bytes())
            .unwrap_err()
            .to_string()
    };
    assert!(with("encoding", json!("rgb8")).contains("rgb8"));
    assert!(with("step", json!(4)).contains("step 4"));
    assert!(with("height", json!(2)).contains("8 bytes"));
    assert!(with("data", json!("not base64!")).contains("base64"));
    assert!(with("timestamp", json!({"sec": 0, "nsec": 1_000_000_000u32})).contains("nsec"));
    let mut missing = good.clone();
    missing.as_object_mut().unwrap().remove("step");
    let err = decode_raw_image(missing.to_string().as_bytes()).unwrap_err();
    assert!(matches!(err, RecordingError::Decode { .. }));
    assert!(
        err.to_string().contains("foxglove.RawImage") && err.to_string().contains("step"),
        "{err}"
    );
}

#[test]
fn a_cloud_comes_back_exactly() {
    let points = vec![
        [0.1, -0.2, 0.95],
        [f32::NAN, f32::NAN, f32::NAN],
        [1e-7, 3.4e38, -0.0],
    ];
    let pose = [0.5, -0.25, 1.125, 0.1, 0.2, 0.3, 0.927_361_849_549_570_4];
    let json = foxglove::point_cloud(42, "camera_optical", pose, &points);
    let DecodedCloud {
        stamp_ns,
        frame_id,
        pose: got_pose,
        points: got,
    } = decode_point_cloud(&json).unwrap();
    assert_eq!(stamp_ns, 42);
    assert_eq!(frame_id, "camera_optical");
    assert_eq!(got_pose, pose);
    let bits = |v: &[[f32; 3]]| v.iter().flatten().map(|x| x.to_bits()).collect::<Vec<_>>();
    assert_eq!(bits(&got), bits(&points));

    let message: Value = serde_json::from_slice(&json).unwrap();
    assert_eq!(message["point_stride"], 12);
    assert_eq!(
        message["fields"],
        json!([
            {"name": "x", "offset": 0, "type": 7},
            {"name": "y", "offset": 4, "type": 7},
            {"name": "z", "offset": 8, "type": 7},
        ])
    );
}

#[test]
fn a_float64_cloud_with_extra_fields_is_read_by_offset() {
    // Stride 32: intensity (f32) first, then z, x, y as f64, then 4 bytes of padding.
    let points = [[1.5f64, -2.25, 3.0], [0.125, 0.0, -7.5]];
    let mut data = Vec::new();
    for [x, y, z] in points {
        data.extend_from_slice(&9.0f32.to_le_bytes());
        data.extend_from_slice(&z.to_le_bytes());
        data.extend_from_slice(&x.to_le_bytes());
        data.extend_from_slice(&y.to_le_bytes());
        data.extend_from_slice(&[0; 4]);
    }
    let message = json!({
        "timestamp": {"sec": 1, "nsec": 0}, "frame_id": "base",
        "pose": {"position": {"x": 0, "y": 0, "z": 0}, "orientation": {"x": 0, "y": 0, "z": 0, "w": 1}},
        "point_stride": 32,
        "fields": [
            {"name": "intensity", "offset": 0, "type": 7},
            {"name": "z", "offset": 4, "type": 8},
            {"name": "x", "offset": 12, "type": 8},
            {"name": "y", "offset": 20, "type": 8},
        ],
        "data": STANDARD.encode(&data),
    });
    let cloud = decode_point_cloud(message.to_string().as_bytes()).unwrap();
    assert_eq!(cloud.points, vec![[1.5, -2.25, 3.0], [0.125, 0.0, -7.5]]);
    assert_eq!(cloud.pose, [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0]);

    let mut bad = message.clone();
    bad["fields"][1]["type"] = json!(foxglove::UINT16);
    let err = decode_point_cloud(bad.to_string().as_bytes())
        .unwrap_err()
        .to_string();
    assert!(err.contains("field `z` has type 3"), "{err}");
    let mut bad = message.clone();
    bad["fields"][3]["offset"] = json!(28);
    let err = decode_point_cloud(bad.to_string().as_bytes())
        .unwrap_err()
        .to_string();
    assert!(err.contains("does not fit"), "{err}");
    let mut bad = message.clone();
    bad["fields"].as_array_mut().unwrap().remove(2);
    let err = decode_point_cloud(bad.to_string().as_bytes())
        .unwrap_err()
        .to_string();
    assert!(err.contains("no field `x`"), "{err}");
    let mut bad = message;
    bad["point_stride"] = json!(30);
    let err = decode_point_cloud(bad.to_string().as_bytes())
        .unwrap_err()
        .to_string();
    assert!(err.contains("whole number"), "{err}");
}

#[test]
fn poses_and_transforms_have_foxglove_shapes() {
    let pose = [
        0.3,
        -0.1,
        0.2,
        0.0,
        0.0,
        0.382_683_432_365_089_8,
        0.923_879_532_511_286_7,
    ];
    let message: Value =
        serde_json::from_slice(&foxglove::pose_in_frame(2_500_000_000, "base", pose)).unwrap();
    assert_eq!(
        message,
        json!({
            "timestamp": {"sec": 2, "nsec": 500_000_000},
            "frame_id": "base",
            "pose": {
                "position": {"x": 0.3, "y": -0.1, "z": 0.2},
                "orientation": {"x": 0.0, "y": 0.0, "z": 0.382_683_432_365_089_8, "w": 0.923_879_532_511_286_7},
            },
        })
    );
    let message: Value =
        serde_json::from_slice(&foxglove::frame_transform(7, "base", "camera", pose)).unwrap();
    assert_eq!(message["parent_frame_id"], "base");
    assert_eq!(message["child_frame_id"], "camera");
    assert_eq!(
        message["translation"],
        json!({"x": 0.3, "y": -0.1, "z": 0.2})
    );
    assert_eq!(message["rotation"]["w"].as_f64(), Some(pose[6]));
    assert_eq!(message["timestamp"], json!({"sec": 0, "nsec": 7}));
}

#[test]
fn each_schema_is_json_naming_its_required_fields() {
    let required = |s: FoxgloveSchema| -> Vec<&'static str> {
        match s {
            FoxgloveSchema::RawImage => {
                vec![
                    "timestamp",
                    "frame_id",
                    "width",
                    "height",
                    "encoding",
                    "step",
                    "data",
                ]
            }
            FoxgloveSchema::PointCloud => {
                vec![
                    "timestamp",
                    "frame_id",
                    "pose",
                    "point_stride",
                    "fields",
                    "data",
                ]
            }
            FoxgloveSchema::PoseInFrame => vec!["timestamp", "frame_id", "pose"],
            FoxgloveSchema::FrameTransform => vec![
                "timestamp",
                "parent_frame_id",
                "child_frame_id",
                "translation",
                "rotation",
            ],
        }
    };
    for schema in FoxgloveSchema::ALL {
        let text = foxglove::json_schema(schema);
        let value: Value = serde_json::from_str(text)
            .unwrap_or_else(|e| panic!("{} is not JSON: {e}", schema.name()));
        assert_eq!(value["title"], schema.name());
        assert_eq!(value["type"], "object");
        let names: Vec<&str> = value["required"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_str().unwrap())
            .collect();
        assert_eq!(names, required(schema), "{}", schema.name());
        for name in names {
            assert!(
                value["properties"][name].is_object(),
                "{}: {name}",
                schema.name()
            );
        }
        assert_eq!(
            value["properties"]["timestamp"]["required"],
            json!(["sec", "nsec"])
        );
        // Every message this crate writes names exactly the schema's properties.
        let properties: Vec<&String> = value["properties"].as_object().unwrap().keys().collect();
        let sample = match schema {
            FoxgloveSchema::RawImage => foxglove::raw_image(0, "f", 1, 1, &[1.0]),
            FoxgloveSchema::PointCloud => foxglove::point_cloud(0, "f", [0.0; 7], &[]),
            FoxgloveSchema::PoseInFrame => foxglove::pose_in_frame(0, "f", [0.0; 7]),
            FoxgloveSchema::FrameTransform => foxglove::frame_transform(0, "a", "b", [0.0; 7]),
        };
        let sample: Value = serde_json::from_slice(&sample).unwrap();
        let keys: Vec<&String> = sample.as_object().unwrap().keys().collect();
        assert_eq!(sorted(keys), sorted(properties), "{}", schema.name());
    }
    let cloud: Value =
        serde_json::from_str(foxglove::json_schema(FoxgloveSchema::PointCloud)).unwrap();
    let types = &cloud["properties"]["fields"]["items"]["properties"]["type"]["oneOf"];
    assert_eq!(types[7], json!({"title": "FLOAT32", "const": 7}));
    assert_eq!(types[8], json!({"title": "FLOAT64", "const": 8}));
    assert_eq!(types[3], json!({"title": "UINT16", "const": 3}));
}

fn sorted(mut v: Vec<&String>) -> Vec<&String> {
    v.sort();
    v
}
