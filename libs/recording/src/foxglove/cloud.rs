//! Point clouds as `foxglove.PointCloud`: written as packed FLOAT32 x, y, z; read back from
//! any stride with FLOAT32 or FLOAT64 x, y, z fields.

use super::messages::{
    PackedElementField, PointCloud, Pose, Timestamp, base64, decode_error, from_json, to_json,
    unbase64,
};
use super::{FLOAT32, FLOAT64};
use crate::error::RecordingError;

const WHAT: &str = "foxglove.PointCloud";

/// A cloud as foxglove.PointCloud with FLOAT32 x,y,z fields (stride 12) in `frame_id`, at `pose` ([x,y,z, qx,qy,qz,qw], f64).
pub fn point_cloud(stamp_ns: u64, frame_id: &str, pose: [f64; 7], points: &[[f32; 3]]) -> Vec<u8> {
    let mut data = Vec::with_capacity(points.len() * 12);
    for point in points {
        for v in point {
            data.extend_from_slice(&v.to_le_bytes());
        }
    }
    let field = |name: &str, offset| PackedElementField {
        name: name.to_owned(),
        offset,
        numeric_type: FLOAT32,
    };
    to_json(&PointCloud {
        timestamp: Timestamp::from_ns(stamp_ns),
        frame_id: frame_id.to_owned(),
        pose: Pose::from_array(pose),
        point_stride: 12,
        fields: vec![field("x", 0), field("y", 4), field("z", 8)],
        data: base64(&data),
    })
}

/// A cloud read back from a `foxglove.PointCloud`.
#[derive(Debug, Clone, PartialEq)]
pub struct DecodedCloud {
    /// Its stamp (ns).
    pub stamp_ns: u64,
    /// Its frame.
    pub frame_id: String,
    /// Its origin in that frame, `[x, y, z, qx, qy, qz, qw]`.
    pub pose: [f64; 7],
    /// Its points (FLOAT64 fields narrowed to f32).
    pub points: Vec<[f32; 3]>,
}

/// Reads a `foxglove.PointCloud`'s x, y, z fields (by offset, FLOAT32 or FLOAT64, any stride).
pub fn decode_point_cloud(json: &[u8]) -> Result<DecodedCloud, RecordingError> {
    let cloud: PointCloud = from_json(json, WHAT)?;
    let stamp_ns = cloud.timestamp.to_ns(WHAT)?;
    let stride = cloud.point_stride as usize;
    if stride == 0 {
        return Err(decode_error(WHAT, "point_stride is 0".to_owned()));
    }
    let axis = |name: &str| -> Result<(usize, u8), RecordingError> {
        let Some(field) = cloud.fields.iter().find(|f| f.name == name) else {
            return Err(decode_error(WHAT, format!("it has no field `{name}`")));
        };
        let size = match field.numeric_type {
            FLOAT32 => 4,
            FLOAT64 => 8,
            other => {
                return Err(decode_error(
                    WHAT,
                    format!(
                        "field `{name}` has type {other}, not FLOAT32 ({FLOAT32}) or FLOAT64 ({FLOAT64})"
                    ),
                ));
            }
        };
        let offset = field.offset as usize;
        if offset + size > stride {
            return Err(decode_error(
                WHAT,
                format!("field `{name}` at offset {offset} does not fit in point_stride {stride}"),
            ));
        }
        Ok((offset, field.numeric_type))
    };
    let axes = [axis("x")?, axis("y")?, axis("z")?];
    let data = unbase64(&cloud.data, WHAT)?;
    if data.len() % stride != 0 {
        return Err(decode_error(
            WHAT,
            format!(
                "data has {} bytes, not a whole number of {stride}-byte points",
                data.len()
            ),
        ));
    }
    let points = data
        .chunks_exact(stride)
        .map(|point| axes.map(|(offset, numeric_type)| value(point, offset, numeric_type)))
        .collect();
    Ok(DecodedCloud {
        stamp_ns,
        frame_id: cloud.frame_id,
        pose: cloud.pose.to_array(),
        points,
    })
}

/// The value at `offset` of `point` (checked to fit by the caller; NaN if it does not).
fn value(point: &[u8], offset: usize, numeric_type: u8) -> f32 {
    let bytes = |n: usize| point.get(offset..offset + n);
    if numeric_type == FLOAT64 {
        match bytes(8).and_then(|b| <[u8; 8]>::try_from(b).ok()) {
            Some(b) => f64::from_le_bytes(b) as f32,
            None => f32::NAN,
        }
    } else {
        match bytes(4).and_then(|b| <[u8; 4]>::try_from(b).ok()) {
            Some(b) => f32::from_le_bytes(b),
            None => f32::NAN,
        }
    }
}
