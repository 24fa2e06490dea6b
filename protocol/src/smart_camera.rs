//! The S1 smart-camera datagram (science §4.4): ASCII `x,y,d\n`, decimal mm in the camera frame;
//! `0,0,0\n` means no coin (the Nothing state). One parser for every source.

/// The datagram a camera sends to ask an on-request smart camera for one reading.
pub const TRIGGER: &[u8] = b"READ\n";

/// Largest datagram we accept.
pub const MAX_DATAGRAM: usize = 128;

/// One reading of the smart camera.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Reading {
    /// The OK state: a coin at (x, y) mm with diameter d mm.
    Coin {
        /// x, mm.
        x_mm: f32,
        /// y, mm.
        y_mm: f32,
        /// Diameter, mm.
        diameter_mm: f32,
    },
    /// The Nothing state (all zeros): no coin on the table.
    NoCoin,
}

/// Why a datagram was not a reading.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DatagramError {
    /// Longer than [`MAX_DATAGRAM`].
    #[error("datagram of {0} bytes is longer than {MAX_DATAGRAM}")]
    TooLong(usize),
    /// Not UTF-8 text.
    #[error("datagram is not ASCII text")]
    NotText,
    /// Not three comma-separated fields.
    #[error("expected 3 comma-separated fields `x,y,d`, found {0}")]
    FieldCount(usize),
    /// A field is not a decimal number.
    #[error("field {field} (`{text}`) is not a decimal number")]
    NotANumber {
        /// 1-based field index.
        field: usize,
        /// The field's text (cut to 16 characters).
        text: String,
    },
    /// A field is NaN or infinite.
    #[error("field {0} is not finite")]
    NotFinite(usize),
    /// A negative or zero diameter with a position.
    #[error("diameter {0} mm is not positive")]
    BadDiameter(f32),
}

/// Parses one datagram.
pub fn parse(datagram: &[u8]) -> Result<Reading, DatagramError> {
    if datagram.len() > MAX_DATAGRAM {
        return Err(DatagramError::TooLong(datagram.len()));
    }
    let text = core::str::from_utf8(datagram).map_err(|_| DatagramError::NotText)?;
    let text = text.strip_suffix('\n').unwrap_or(text);
    let text = text.strip_suffix('\r').unwrap_or(text);
    let fields: Vec<&str> = text.split(',').collect();
    if fields.len() != 3 {
        return Err(DatagramError::FieldCount(fields.len()));
    }
    let mut v = [0f32; 3];
    for (i, f) in fields.iter().enumerate() {
        let t = f.trim();
        v[i] = t.parse::<f32>().map_err(|_| DatagramError::NotANumber {
            field: i + 1,
            text: t.chars().take(16).collect(),
        })?;
        if !v[i].is_finite() {
            return Err(DatagramError::NotFinite(i + 1));
        }
    }
    if v == [0.0; 3] {
        return Ok(Reading::NoCoin);
    }
    if v[2] <= 0.0 {
        return Err(DatagramError::BadDiameter(v[2]));
    }
    Ok(Reading::Coin {
        x_mm: v[0],
        y_mm: v[1],
        diameter_mm: v[2],
    })
}

/// Formats a reading as the smart camera sends it.
pub fn format(reading: &Reading) -> String {
    match reading {
        Reading::Coin {
            x_mm,
            y_mm,
            diameter_mm,
        } => format!("{x_mm:.1},{y_mm:.1},{diameter_mm:.1}\n"),
        Reading::NoCoin => "0,0,0\n".to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_valid_and_zero_datagrams() {
        assert_eq!(
            parse(b"12.5,-3,28.4\n").unwrap(),
            Reading::Coin {
                x_mm: 12.5,
                y_mm: -3.0,
                diameter_mm: 28.4
            }
        );
        assert_eq!(
            parse(b"1,2,3\r\n").unwrap(),
            Reading::Coin {
                x_mm: 1.0,
                y_mm: 2.0,
                diameter_mm: 3.0
            }
        );
        assert_eq!(parse(b"0,0,0\n").unwrap(), Reading::NoCoin);
        assert_eq!(parse(b"0.0,0.0,0.0").unwrap(), Reading::NoCoin);
        let r = Reading::Coin {
            x_mm: 4.0,
            y_mm: 5.5,
            diameter_mm: 27.0,
        };
        assert_eq!(parse(format(&r).as_bytes()).unwrap(), r);
        assert_eq!(
            parse(format(&Reading::NoCoin).as_bytes()).unwrap(),
            Reading::NoCoin
        );
    }

    #[test]
    fn rejects_malformed_datagrams_with_a_reason() {
        assert_eq!(parse(b"1,2\n"), Err(DatagramError::FieldCount(2)));
        assert_eq!(parse(b""), Err(DatagramError::FieldCount(1)));
        assert_eq!(parse(b"1,2,3,4"), Err(DatagramError::FieldCount(4)));
        assert!(matches!(
            parse(b"1,abc,3"),
            Err(DatagramError::NotANumber { field: 2, .. })
        ));
        assert_eq!(parse(b"1,2,NaN"), Err(DatagramError::NotFinite(3)));
        assert_eq!(parse(b"inf,2,3"), Err(DatagramError::NotFinite(1)));
        assert_eq!(parse(b"1,2,-3"), Err(DatagramError::BadDiameter(-3.0)));
        assert_eq!(parse(&[0xff, 0xfe, b',']), Err(DatagramError::NotText));
        assert_eq!(parse(&[b'1'; 200]), Err(DatagramError::TooLong(200)));
        assert_eq!(parse(TRIGGER), Err(DatagramError::FieldCount(1)));
    }
}
