//! The fixture pair source: each object's stored pair set (`<dir>/<object>.pairs.json`), read
//! once on first use and kept.
//!
//! The files are in the world frame of `s0_world` with table → world = identity (see
//! `fixtures/README.md`), which is the table frame of a [`temper_protocol::s0_trial`] reply, so
//! the pairs go out as stored.

use std::path::{Path, PathBuf};

use temper_protocol::s0_world::ObjectKind;

use crate::{FixtureError, PairFixture};

/// Why an object's stored pairs cannot be served. Each names the file and the problem first
/// and the folder last, so a cut at a reason's capacity loses the least useful part.
#[derive(Debug, thiserror::Error)]
pub enum FixtureSourceError {
    /// The file cannot be read, or is no valid fixture.
    #[error("fixture {name}: {} (in {})", unreadable(.error), .dir.display())]
    Unreadable {
        /// The file's name.
        name: String,
        /// The folder it was read from.
        dir: PathBuf,
        /// Why (boxed: a fixture error is large, and this path is cold).
        error: Box<FixtureError>,
    },
    /// The file holds another object's pairs.
    #[error("fixture {name}: holds the pairs of {}, not {} (in {})", .holds.name(), .wanted.name(), .dir.display())]
    OtherObject {
        /// The file's name.
        name: String,
        /// The folder it was read from.
        dir: PathBuf,
        /// The object it holds.
        holds: ObjectKind,
        /// The object asked for.
        wanted: ObjectKind,
    },
    /// The file holds no pairs.
    #[error("fixture {name}: holds no pairs (in {})", .dir.display())]
    Empty {
        /// The file's name.
        name: String,
        /// The folder it was read from.
        dir: PathBuf,
    },
    /// A loaded fixture went missing from the cache (not expected).
    #[error("fixture cache lost its entry")]
    CacheLost,
}

/// A fixture error as a reason: an I/O error without the path (the reason names the file).
fn unreadable(e: &FixtureError) -> String {
    match e {
        FixtureError::Io { source, .. } => source.to_string(),
        other => other.to_string(),
    }
}

/// The file name of `kind`'s fixture: `<object>.pairs.json`.
pub fn fixture_file_name(kind: ObjectKind) -> String {
    format!("{}.pairs.json", kind.name())
}

/// Loads fixtures from one folder, each at most once successfully.
///
/// A file that fails to load is not kept: the next request reads it again, so fixing a file
/// on disk needs no restart. A loaded file is kept for the actor's life (the pair indices of a
/// run must not change under the learner).
#[derive(Debug)]
pub struct FixtureSource {
    dir: PathBuf,
    loaded: [Option<PairFixture>; 3],
}

impl FixtureSource {
    /// A source reading from `dir`.
    pub fn new(dir: impl Into<PathBuf>) -> Self {
        Self {
            dir: dir.into(),
            loaded: [None, None, None],
        }
    }

    /// The folder read from.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// `kind`'s fixture, or why not, naming the file and what is wrong with it.
    pub fn pairs(&mut self, kind: ObjectKind) -> Result<&PairFixture, FixtureSourceError> {
        let slot = match kind {
            ObjectKind::Cube => 0,
            ObjectKind::Pin => 1,
            ObjectKind::Ball => 2,
        };
        if self.loaded[slot].is_none() {
            let fixture = load(&self.dir, kind)?;
            tracing::info!(
                object = kind.name(),
                pairs = fixture.count,
                "fixture loaded from {}",
                self.dir.display()
            );
            self.loaded[slot] = Some(fixture);
        }
        // Set just above when it was empty.
        self.loaded[slot]
            .as_ref()
            .ok_or(FixtureSourceError::CacheLost)
    }
}

/// Reads and checks one fixture.
fn load(dir: &Path, kind: ObjectKind) -> Result<PairFixture, FixtureSourceError> {
    let name = fixture_file_name(kind);
    let path = dir.join(&name);
    let fixture = PairFixture::load(&path).map_err(|error| {
        tracing::warn!("cannot load fixture {}: {error}", path.display());
        FixtureSourceError::Unreadable {
            name: name.clone(),
            dir: dir.to_path_buf(),
            error: Box::new(error),
        }
    })?;
    if fixture.object != kind {
        tracing::warn!(
            "fixture {} holds the pairs of {}",
            path.display(),
            fixture.object.name()
        );
        return Err(FixtureSourceError::OtherObject {
            name,
            dir: dir.to_path_buf(),
            holds: fixture.object,
            wanted: kind,
        });
    }
    if fixture.pairs.is_empty() {
        return Err(FixtureSourceError::Empty {
            name,
            dir: dir.to_path_buf(),
        });
    }
    Ok(fixture)
}

#[cfg(test)]
pub(crate) mod tests {
    use nalgebra::Point3;

    use super::*;
    use crate::{GraspPair, Reference};

    /// A fresh, empty folder for one test.
    pub(crate) fn temp_dir(tag: &str) -> PathBuf {
        let dir =
            std::env::temp_dir().join(format!("temper-grasp-source-{tag}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    /// A valid fixture of `n` distinct pairs of `kind`.
    pub(crate) fn fixture(kind: ObjectKind, n: usize) -> PairFixture {
        let pairs = (0..n)
            .map(|k| {
                let y = k as f64 * 1e-4 - 0.02;
                GraspPair::new(
                    Point3::new(0.28, y, 0.025),
                    Point3::new(0.32, y, 0.025),
                    Reference::Centre,
                )
            })
            .collect();
        PairFixture::new(kind, pairs, "test")
    }

    #[test]
    fn a_stored_fixture_is_loaded_once_and_kept() {
        let dir = temp_dir("once");
        fixture(ObjectKind::Pin, 5)
            .save(&dir.join("pin.pairs.json"))
            .unwrap();
        let mut source = FixtureSource::new(&dir);
        assert_eq!(source.pairs(ObjectKind::Pin).unwrap().pairs.len(), 5);
        // Kept: a later change on disk does not renumber the pairs of a running learner.
        std::fs::remove_file(dir.join("pin.pairs.json")).unwrap();
        assert_eq!(source.pairs(ObjectKind::Pin).unwrap().count, 5);
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn missing_corrupt_and_mislabelled_files_are_named() {
        let dir = temp_dir("bad");
        let mut source = FixtureSource::new(&dir);
        let e = source.pairs(ObjectKind::Cube).unwrap_err().to_string();
        assert!(e.starts_with("fixture cube.pairs.json: "), "{e}");
        assert!(e.contains("No such file"), "{e}");

        std::fs::write(dir.join("ball.pairs.json"), "{ not json").unwrap();
        let e = source.pairs(ObjectKind::Ball).unwrap_err().to_string();
        assert!(
            e.starts_with("fixture ball.pairs.json: fixture JSON"),
            "{e}"
        );

        fixture(ObjectKind::Cube, 2)
            .save(&dir.join("pin.pairs.json"))
            .unwrap();
        let e = source.pairs(ObjectKind::Pin).unwrap_err();
        assert!(
            matches!(
                e,
                FixtureSourceError::OtherObject {
                    holds: ObjectKind::Cube,
                    wanted: ObjectKind::Pin,
                    ..
                }
            ),
            "{e}"
        );
        let e = e.to_string();
        assert!(
            e.starts_with("fixture pin.pairs.json: holds the pairs of cube, not pin (in "),
            "{e}"
        );

        // A file that failed is read again: fixing it on disk is enough.
        fixture(ObjectKind::Ball, 3)
            .save(&dir.join("ball.pairs.json"))
            .unwrap();
        assert_eq!(source.pairs(ObjectKind::Ball).unwrap().count, 3);
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn the_repository_fixtures_load_with_the_paper_counts() {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures");
        let mut source = FixtureSource::new(dir);
        for kind in ObjectKind::ALL {
            let f = source.pairs(kind).unwrap();
            assert_eq!(f.count, crate::paper_pair_count(kind), "{}", kind.name());
        }
    }
}
