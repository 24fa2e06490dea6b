//! Depth frames as `foxglove.RawImage`: written as `32FC1` (m), read back from `32FC1` or
//! `16UC1` (mm, 0 = no return).

use super::messages::{RawImage, Timestamp, base64, decode_error, from_json, to_json, unbase64};
use crate::error::RecordingError;

const WHAT: &str = "foxglove.RawImage";

/// A depth frame as foxglove.RawImage: `depth_m` row-major, width×height, encoding "32FC1" (m, NaN = no return).
///
/// `depth_m` should hold width × height values; missing ones are written as NaN and extra ones
/// dropped, so the message always matches its width and height.
pub fn raw_image(
    stamp_ns: u64,
    frame_id: &str,
    width: u32,
    height: u32,
    depth_m: &[f32],
) -> Vec<u8> {
    let pixels = width as usize * height as usize;
    let mut data = Vec::with_capacity(pixels * 4);
    for i in 0..pixels {
        let v = depth_m.get(i).copied().unwrap_or(f32::NAN);
        data.extend_from_slice(&v.to_le_bytes());
    }
    to_json(&RawImage {
        timestamp: Timestamp::from_ns(stamp_ns),
        frame_id: frame_id.to_owned(),
        width,
        height,
        encoding: "32FC1".to_owned(),
        step: width.saturating_mul(4),
        data: base64(&data),
    })
}

/// A depth frame read back from a `foxglove.RawImage`.
#[derive(Debug, Clone, PartialEq)]
pub struct DecodedImage {
    /// Its stamp (ns).
    pub stamp_ns: u64,
    /// Its frame.
    pub frame_id: String,
    /// Pixels per row.
    pub width: u32,
    /// Rows.
    pub height: u32,
    /// The encoding it was stored in (`32FC1` or `16UC1`).
    pub encoding: String,
    /// Depth in m, row-major, NaN = no return.
    pub data: Vec<f32>,
}

/// Reads a `foxglove.RawImage` depth frame: `32FC1` bit for bit, `16UC1` mm as m (0 = NaN).
pub fn decode_raw_image(json: &[u8]) -> Result<DecodedImage, RecordingError> {
    let image: RawImage = from_json(json, WHAT)?;
    let stamp_ns = image.timestamp.to_ns(WHAT)?;
    let bytes_per_pixel: usize = match image.encoding.as_str() {
        "32FC1" => 4,
        "16UC1" => 2,
        other => {
            return Err(decode_error(
                WHAT,
                format!("encoding `{other}` is not a depth encoding (32FC1 or 16UC1)"),
            ));
        }
    };
    let data = unbase64(&image.data, WHAT)?;
    let (width, height, step) = (
        image.width as usize,
        image.height as usize,
        image.step as usize,
    );
    let row_bytes = width
        .checked_mul(bytes_per_pixel)
        .ok_or_else(|| decode_error(WHAT, format!("width {width} is too large")))?;
    if step < row_bytes {
        return Err(decode_error(
            WHAT,
            format!(
                "step {step} is shorter than a row of {width} {} pixels",
                image.encoding
            ),
        ));
    }
    if step.checked_mul(height) != Some(data.len()) {
        return Err(decode_error(
            WHAT,
            format!(
                "data has {} bytes, not step {step} × height {height}",
                data.len()
            ),
        ));
    }
    // Every row is inside `data` now, so the pixel count is bounded by the data's size.
    let mut depth = Vec::with_capacity(width * height);
    for row in data.chunks_exact(step.max(1)).take(height) {
        for pixel in row[..row_bytes].chunks_exact(bytes_per_pixel) {
            depth.push(match *pixel {
                [a, b, c, d] => f32::from_le_bytes([a, b, c, d]),
                [a, b] => match u16::from_le_bytes([a, b]) {
                    0 => f32::NAN,
                    mm => f32::from(mm) / 1000.0,
                },
                _ => f32::NAN,
            });
        }
    }
    Ok(DecodedImage {
        stamp_ns,
        frame_id: image.frame_id,
        width: image.width,
        height: image.height,
        encoding: image.encoding,
        data: depth,
    })
}
