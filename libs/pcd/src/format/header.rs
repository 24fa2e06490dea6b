//! The PCD v0.7 header: parsing (tolerant of comments, blank lines and extra fields) and PCL's
//! exact header style for writing.

use std::fmt::Write as _;

use super::{DataEncoding, PcdError};

/// One FIELDS entry with its SIZE, TYPE and COUNT.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(super) struct Field {
    pub name: String,
    pub size: usize,
    pub ty: char,
    pub count: usize,
}

impl Field {
    /// Bytes per point.
    pub fn bytes(&self) -> usize {
        self.size * self.count
    }
}

/// A parsed, validated header.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct Header {
    pub fields: Vec<Field>,
    pub width: usize,
    pub height: usize,
    pub viewpoint: [f64; 7],
    pub points: usize,
    pub data: DataEncoding,
    /// Index of x, y, z in `fields`.
    pub xyz: [usize; 3],
    /// Bytes per point (Σ SIZE × COUNT), checked for overflow.
    pub point_bytes: usize,
    /// Byte offset of each field inside a point (binary) or of its plane per point (compressed).
    pub offsets: Vec<usize>,
    /// Whitespace-separated values per point (Σ COUNT) and the token index of each field.
    pub tokens: usize,
    pub token_index: Vec<usize>,
}

impl Header {
    /// `points × point_bytes`, the body size of binary data (and uncompressed size of
    /// binary_compressed).
    pub fn data_bytes(&self) -> Result<usize, PcdError> {
        self.points
            .checked_mul(self.point_bytes)
            .ok_or(PcdError::TooLarge)
    }
}

/// Fields as read, before validation.
#[derive(Default)]
struct Raw {
    version: Option<String>,
    names: Option<Vec<String>>,
    sizes: Option<Vec<usize>>,
    types: Option<Vec<char>>,
    counts: Option<Vec<usize>>,
    width: Option<usize>,
    height: Option<usize>,
    viewpoint: Option<[f64; 7]>,
    points: Option<usize>,
}

/// Parses the header at the start of `bytes`; returns it and the offset of the first data byte
/// (just past the DATA line's newline).
pub(super) fn parse(bytes: &[u8]) -> Result<(Header, usize), PcdError> {
    let mut raw = Raw::default();
    let mut pos = 0;
    let mut line_no = 0;
    while pos < bytes.len() {
        line_no += 1;
        let end = bytes[pos..]
            .iter()
            .position(|&b| b == b'\n')
            .map_or(bytes.len(), |i| pos + i);
        let next = (end + 1).min(bytes.len());
        let text = std::str::from_utf8(&bytes[pos..end])
            .map_err(|_| PcdError::NotText { line: line_no })?;
        pos = next;
        let text = text.trim();
        if text.is_empty() || text.starts_with('#') {
            continue;
        }
        let mut words = text.split_ascii_whitespace();
        let keyword = words.next().unwrap_or_default();
        let values: Vec<&str> = words.collect();
        let dup = || PcdError::DuplicateField {
            line: line_no,
            keyword: keyword.to_string(),
        };
        match keyword {
            "VERSION" => set(&mut raw.version, values.join(" "), dup)?,
            "FIELDS" => set(
                &mut raw.names,
                values.iter().map(|s| s.to_string()).collect(),
                dup,
            )?,
            "SIZE" => set(&mut raw.sizes, numbers(line_no, keyword, &values)?, dup)?,
            "TYPE" => set(&mut raw.types, types(line_no, &values)?, dup)?,
            "COUNT" => set(&mut raw.counts, numbers(line_no, keyword, &values)?, dup)?,
            "WIDTH" => set(&mut raw.width, single(line_no, keyword, &values)?, dup)?,
            "HEIGHT" => set(&mut raw.height, single(line_no, keyword, &values)?, dup)?,
            "POINTS" => set(&mut raw.points, single(line_no, keyword, &values)?, dup)?,
            "VIEWPOINT" => set(&mut raw.viewpoint, viewpoint(line_no, &values)?, dup)?,
            "DATA" => {
                let data = match values.as_slice() {
                    ["ascii"] => DataEncoding::Ascii,
                    ["binary"] => DataEncoding::Binary,
                    ["binary_compressed"] => DataEncoding::BinaryCompressed,
                    _ => return Err(PcdError::UnsupportedData(values.join(" "))),
                };
                return Ok((validate(raw, data)?, pos));
            }
            _ => {
                return Err(PcdError::UnexpectedLine {
                    line: line_no,
                    text: clip(text),
                });
            }
        }
    }
    Err(PcdError::MissingField("DATA"))
}

fn set<T>(slot: &mut Option<T>, value: T, dup: impl FnOnce() -> PcdError) -> Result<(), PcdError> {
    if slot.is_some() {
        return Err(dup());
    }
    *slot = Some(value);
    Ok(())
}

fn bad_value(line: usize, keyword: &str, value: &str) -> PcdError {
    PcdError::BadValue {
        line,
        keyword: keyword.to_string(),
        value: clip(value),
    }
}

fn numbers(line: usize, keyword: &str, values: &[&str]) -> Result<Vec<usize>, PcdError> {
    values
        .iter()
        .map(|v| v.parse::<usize>().map_err(|_| bad_value(line, keyword, v)))
        .collect()
}

fn single(line: usize, keyword: &str, values: &[&str]) -> Result<usize, PcdError> {
    match values {
        [v] => v.parse().map_err(|_| bad_value(line, keyword, v)),
        _ => Err(bad_value(line, keyword, &values.join(" "))),
    }
}

fn types(line: usize, values: &[&str]) -> Result<Vec<char>, PcdError> {
    values
        .iter()
        .map(|v| match *v {
            "I" | "U" | "F" => Ok(v.chars().next().unwrap_or('?')),
            _ => Err(bad_value(line, "TYPE", v)),
        })
        .collect()
}

fn viewpoint(line: usize, values: &[&str]) -> Result<[f64; 7], PcdError> {
    let mut vp = [0.0; 7];
    if values.len() != 7 {
        return Err(bad_value(line, "VIEWPOINT", &values.join(" ")));
    }
    for (slot, v) in vp.iter_mut().zip(values) {
        *slot = v
            .parse()
            .ok()
            .filter(|x: &f64| x.is_finite())
            .ok_or_else(|| bad_value(line, "VIEWPOINT", v))?;
    }
    Ok(vp)
}

/// Keeps error messages short when a "header line" is really binary junk.
fn clip(s: &str) -> String {
    s.chars().take(60).collect()
}

fn validate(raw: Raw, data: DataEncoding) -> Result<Header, PcdError> {
    let version = raw.version.ok_or(PcdError::MissingField("VERSION"))?;
    if version != "0.7" && version != ".7" {
        return Err(PcdError::UnsupportedVersion(version));
    }
    let names = raw.names.ok_or(PcdError::MissingField("FIELDS"))?;
    let sizes = raw.sizes.ok_or(PcdError::MissingField("SIZE"))?;
    let types = raw.types.ok_or(PcdError::MissingField("TYPE"))?;
    // COUNT and VIEWPOINT are optional in PCL's reader too (defaults: 1 each, identity).
    let counts = raw.counts.unwrap_or_else(|| vec![1; names.len()]);
    let width = raw.width.ok_or(PcdError::MissingField("WIDTH"))?;
    let height = raw.height.ok_or(PcdError::MissingField("HEIGHT"))?;
    let points = raw.points.ok_or(PcdError::MissingField("POINTS"))?;
    let viewpoint = raw.viewpoint.unwrap_or([0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0]);
    for (keyword, got) in [
        ("SIZE", sizes.len()),
        ("TYPE", types.len()),
        ("COUNT", counts.len()),
    ] {
        if got != names.len() {
            return Err(PcdError::FieldCountMismatch {
                keyword,
                fields: names.len(),
                got,
            });
        }
    }
    if width.checked_mul(height) != Some(points) {
        return Err(PcdError::PointsMismatch {
            points,
            width,
            height,
        });
    }
    let fields: Vec<Field> = (0..names.len())
        .map(|i| Field {
            name: names[i].clone(),
            size: sizes[i],
            ty: types[i],
            count: counts[i],
        })
        .collect();
    for f in &fields {
        let size_ok = match f.ty {
            'F' => matches!(f.size, 4 | 8),
            _ => matches!(f.size, 1 | 2 | 4 | 8),
        };
        if !size_ok || f.count == 0 {
            return Err(PcdError::UnsupportedType {
                field: f.name.clone(),
                ty: f.ty,
                size: f.size,
                count: f.count,
            });
        }
    }
    let mut xyz = [0; 3];
    for (slot, axis) in xyz.iter_mut().zip(["x", "y", "z"]) {
        let mut found = fields.iter().enumerate().filter(|(_, f)| f.name == axis);
        let (i, f) = found.next().ok_or(PcdError::MissingField(axis))?;
        if found.next().is_some() {
            return Err(PcdError::DuplicateFieldName(axis));
        }
        if (f.ty, f.size, f.count) != ('F', 4, 1) {
            return Err(PcdError::XyzNotFloat32 {
                field: axis,
                ty: f.ty,
                size: f.size,
                count: f.count,
            });
        }
        *slot = i;
    }
    let mut offsets = Vec::with_capacity(fields.len());
    let mut token_index = Vec::with_capacity(fields.len());
    let (mut point_bytes, mut tokens) = (0usize, 0usize);
    for f in &fields {
        offsets.push(point_bytes);
        token_index.push(tokens);
        point_bytes = point_bytes
            .checked_add(f.bytes())
            .ok_or(PcdError::TooLarge)?;
        tokens = tokens.checked_add(f.count).ok_or(PcdError::TooLarge)?;
    }
    Ok(Header {
        fields,
        width,
        height,
        viewpoint,
        points,
        data,
        xyz,
        point_bytes,
        offsets,
        tokens,
        token_index,
    })
}

/// The header PCL's `PCDWriter` writes for `pcl::PointXYZ` (identity viewpoint), ending with
/// the DATA line.
pub(super) fn write(width: usize, height: usize, data: DataEncoding) -> String {
    let mut s = String::from(
        "# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\n",
    );
    // Writing to a String cannot fail.
    let _ = write!(
        s,
        "WIDTH {width}\nHEIGHT {height}\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS {}\nDATA {}\n",
        width * height,
        data.keyword()
    );
    s
}
