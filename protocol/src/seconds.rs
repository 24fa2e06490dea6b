//! Durations in config files: one type that parses, bounds and converts once.
//!
//! Every `*_s` field of an experiment file and of an actor's `--config` is a [`Seconds`] (or a
//! [`SecondsOrZero`] where 0 means "none"). A value that is not finite, not positive, or beyond
//! [`MAX_SECONDS`] is refused when the file is read, with the bound in the message, so no later
//! `Duration` conversion can panic or wrap. Both serialize as the plain number they were read
//! from, so a canonical config (and the run id hashed from it) is unchanged.

use std::fmt;
use std::time::Duration;

use serde::{Deserialize, Serialize};

/// The longest duration a config may name: 10⁶ s, about 11.6 days.
pub const MAX_SECONDS: f64 = 1.0e6;

/// Values a positive [`Seconds`] field refuses, as JSON or TOML numbers, each with a piece of
/// the message that says its bound: what every config's tests feed its duration fields.
pub const OUT_OF_BOUNDS: [(&str, &str); 3] = [
    ("1e20", "beyond the bound of 1000000 s"),
    ("0", "must be more than 0 s"),
    ("-1", "must be more than 0 s"),
];

/// How `T`'s JSON parse fails to refuse an [`OUT_OF_BOUNDS`] value at any of `paths` (dotted:
/// `settle.timeout_s`) by naming its bound, one `path = value: what it said` each; empty when it
/// refuses them all as it should. What every config's tests run on its duration fields.
pub fn out_of_bounds_accepted<T: serde::de::DeserializeOwned>(paths: &[&str]) -> Vec<String> {
    let mut failures = Vec::new();
    for path in paths {
        for (value, bound) in OUT_OF_BOUNDS {
            let json = path.rsplit('.').fold(value.to_string(), |inner, key| {
                format!("{{\"{key}\":{inner}}}")
            });
            match serde_json::from_str::<T>(&json) {
                Ok(_) => failures.push(format!("{path} = {value}: accepted")),
                Err(e) if !e.to_string().contains(bound) => {
                    failures.push(format!("{path} = {value}: {e}"))
                }
                Err(_) => {}
            }
        }
    }
    failures
}

/// A value that is no duration a config may hold.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum SecondsError {
    /// Not a finite number.
    #[error("{0} is not a finite number of seconds")]
    NotFinite(f64),
    /// Zero or negative where a positive duration is needed.
    #[error("{0} s must be more than 0 s")]
    NotPositive(f64),
    /// Negative where zero ("none") is allowed.
    #[error("{0} s must be at least 0 s (0: none)")]
    Negative(f64),
    /// Beyond [`MAX_SECONDS`].
    #[error("{0} s is beyond the bound of {MAX_SECONDS} s (about 11.6 days)")]
    TooLong(f64),
}

fn check(secs: f64, zero_ok: bool) -> Result<f64, SecondsError> {
    if !secs.is_finite() {
        Err(SecondsError::NotFinite(secs))
    } else if secs > MAX_SECONDS {
        Err(SecondsError::TooLong(secs))
    } else if zero_ok && secs < 0.0 {
        Err(SecondsError::Negative(secs))
    } else if !zero_ok && secs <= 0.0 {
        Err(SecondsError::NotPositive(secs))
    } else {
        Ok(secs)
    }
}

/// A positive, finite duration of at most [`MAX_SECONDS`], as a config writes it.
#[derive(Clone, Copy, PartialEq, PartialOrd, Serialize, Deserialize)]
#[serde(try_from = "f64", into = "f64")]
pub struct Seconds(f64);

impl Seconds {
    /// The longest: [`MAX_SECONDS`].
    pub const MAX: Seconds = Seconds(MAX_SECONDS);

    /// `secs` if it is a positive, finite duration within the bound.
    pub fn new(secs: f64) -> Result<Self, SecondsError> {
        check(secs, false).map(Seconds)
    }

    /// A constant default; a value out of range fails the build where it is evaluated as a
    /// constant, and panics otherwise (only for literals written in code).
    pub const fn lit(secs: f64) -> Self {
        assert!(
            secs > 0.0 && secs <= MAX_SECONDS,
            "Seconds::lit out of range"
        );
        Seconds(secs)
    }

    /// The number as written.
    pub const fn get(self) -> f64 {
        self.0
    }

    /// As a [`Duration`]; cannot fail (the value is bounded).
    pub fn duration(self) -> Duration {
        Duration::from_secs_f64(self.0)
    }
}

impl TryFrom<f64> for Seconds {
    type Error = SecondsError;
    fn try_from(secs: f64) -> Result<Self, SecondsError> {
        Seconds::new(secs)
    }
}

impl From<Seconds> for f64 {
    fn from(s: Seconds) -> f64 {
        s.0
    }
}

impl From<Seconds> for Duration {
    fn from(s: Seconds) -> Duration {
        s.duration()
    }
}

impl fmt::Debug for Seconds {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{} s", self.0)
    }
}

impl fmt::Display for Seconds {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{} s", self.0)
    }
}

/// A finite duration from 0 to [`MAX_SECONDS`], where 0 means "none" (no quantum, no backoff).
#[derive(Clone, Copy, PartialEq, PartialOrd, Default, Serialize, Deserialize)]
#[serde(try_from = "f64", into = "f64")]
pub struct SecondsOrZero(f64);

impl SecondsOrZero {
    /// None: 0 s.
    pub const ZERO: SecondsOrZero = SecondsOrZero(0.0);

    /// `secs` if it is a finite duration from 0 to the bound.
    pub fn new(secs: f64) -> Result<Self, SecondsError> {
        check(secs, true).map(SecondsOrZero)
    }

    /// A constant default (see [`Seconds::lit`]).
    pub const fn lit(secs: f64) -> Self {
        assert!(
            secs >= 0.0 && secs <= MAX_SECONDS,
            "SecondsOrZero::lit out of range"
        );
        SecondsOrZero(secs)
    }

    /// The number as written.
    pub const fn get(self) -> f64 {
        self.0
    }

    /// As a [`Duration`] (zero for none); cannot fail.
    pub fn duration(self) -> Duration {
        Duration::from_secs_f64(self.0)
    }

    /// The positive duration, or `None` for 0.
    pub fn positive(self) -> Option<Seconds> {
        (self.0 > 0.0).then_some(Seconds(self.0))
    }
}

impl TryFrom<f64> for SecondsOrZero {
    type Error = SecondsError;
    fn try_from(secs: f64) -> Result<Self, SecondsError> {
        SecondsOrZero::new(secs)
    }
}

impl From<SecondsOrZero> for f64 {
    fn from(s: SecondsOrZero) -> f64 {
        s.0
    }
}

impl From<Seconds> for SecondsOrZero {
    fn from(s: Seconds) -> SecondsOrZero {
        SecondsOrZero(s.0)
    }
}

impl fmt::Debug for SecondsOrZero {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{} s", self.0)
    }
}

impl fmt::Display for SecondsOrZero {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{} s", self.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_shared_bounds_check_names_what_a_config_accepts_or_misnames() {
        #[derive(Deserialize)]
        #[allow(dead_code)]
        struct Bounded {
            #[serde(default = "one")]
            t: Seconds,
        }
        fn one() -> Seconds {
            Seconds::lit(1.0)
        }
        #[derive(Deserialize)]
        #[allow(dead_code)]
        struct Plain {
            #[serde(default)]
            inner: Inner,
        }
        #[derive(Deserialize, Default)]
        #[allow(dead_code)]
        struct Inner {
            #[serde(default)]
            t: f64,
        }
        assert_eq!(
            out_of_bounds_accepted::<Bounded>(&["t"]),
            Vec::<String>::new()
        );
        let accepted = out_of_bounds_accepted::<Plain>(&["inner.t"]);
        assert_eq!(accepted.len(), OUT_OF_BOUNDS.len(), "{accepted:?}");
        assert!(
            accepted[0].starts_with("inner.t = 1e20: accepted"),
            "{accepted:?}"
        );
    }

    #[derive(Debug, Deserialize, Serialize)]
    struct Cfg {
        t: Seconds,
        z: SecondsOrZero,
    }

    #[test]
    fn a_value_in_range_converts_once_and_serializes_as_written() {
        let c: Cfg = serde_json::from_str(r#"{"t":2.5,"z":0}"#).unwrap();
        assert_eq!(c.t.duration(), Duration::from_millis(2500));
        assert_eq!(c.z.duration(), Duration::ZERO);
        assert_eq!(c.z.positive(), None);
        assert_eq!(serde_json::to_string(&c).unwrap(), r#"{"t":2.5,"z":0.0}"#);
        assert_eq!(Seconds::MAX.duration(), Duration::from_secs(1_000_000));
    }

    #[test]
    fn every_bad_value_is_refused_naming_the_bound() {
        for (json, needle) in [
            (r#"{"t":1e20,"z":0}"#, "beyond the bound of 1000000 s"),
            (r#"{"t":0,"z":0}"#, "must be more than 0 s"),
            (r#"{"t":-1,"z":0}"#, "must be more than 0 s"),
            (r#"{"t":1,"z":-1}"#, "must be at least 0 s"),
            (r#"{"t":1,"z":1e7}"#, "beyond the bound"),
        ] {
            let e = serde_json::from_str::<Cfg>(json).unwrap_err().to_string();
            assert!(e.contains(needle), "{json}: {e}");
        }
        assert!(matches!(
            Seconds::new(f64::NAN),
            Err(SecondsError::NotFinite(_))
        ));
        assert!(matches!(
            Seconds::new(f64::INFINITY),
            Err(SecondsError::NotFinite(_))
        ));
        assert!(matches!(
            SecondsOrZero::new(f64::NAN),
            Err(SecondsError::NotFinite(_))
        ));
    }
}
