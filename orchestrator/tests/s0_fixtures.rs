//! The stored S0 reproduction fixtures (science §2.7): the paper's counts, valid files, pairs at
//! the presented object in the world frame, and byte-identical regeneration by `temper fixtures`.
//! No IPC: the pipeline runs in-process (`temper_orchestrator::tools::fixtures`).

use std::path::PathBuf;

use temper_grasp_planning::PairFixture;
use temper_orchestrator::tools::fixtures::{build, file_name, regeneration_command};
use temper_protocol::s0_world::{ObjectKind, PRESENT_AT};

fn fixture_path(kind: ObjectKind) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../fixtures")
        .join(file_name(kind))
}

#[test]
fn the_stored_fixtures_have_the_papers_counts_and_are_valid() {
    for (kind, count) in ObjectKind::ALL.into_iter().zip([84, 116, 92]) {
        let path = fixture_path(kind);
        // `load` validates: count = |pairs|, finite numbers, derived fields, no duplicates.
        let f = PairFixture::load(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        assert_eq!(f.object, kind, "{}", path.display());
        assert_eq!(f.count, count, "{}", path.display());
        assert_eq!(f.pairs.len(), count, "{}", path.display());
        assert_eq!(f.generated_by, regeneration_command(None));
        // World frame: every pair lies at the presented object (within 5 cm of PRESENT_AT,
        // between the table top and the object's top), not in perception's table frame, whose
        // origin is 15 cm away on the rig.
        let height = kind.spec().height();
        for (i, p) in f.pairs.iter().enumerate() {
            let m = p.midpoint;
            let off = ((m.x - PRESENT_AT[0]).powi(2) + (m.y - PRESENT_AT[1]).powi(2)).sqrt();
            assert!(off < 0.05, "{} pair {i}: midpoint {m:?}", kind.name());
            assert!(
                m.z > 0.0 && m.z < height + 0.01,
                "{} pair {i}: {m:?}",
                kind.name()
            );
        }
    }
}

/// Regenerating all three objects takes about 4 s in a debug build, so every file is checked.
#[test]
fn regenerating_gives_byte_identical_files() {
    for kind in ObjectKind::ALL {
        let path = fixture_path(kind);
        let stored =
            std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        let built = build(kind, &regeneration_command(None))
            .unwrap_or_else(|e| panic!("{}: {e}", kind.name()));
        let json = built.fixture.to_json().expect("a valid fixture") + "\n";
        assert!(
            json == stored,
            "{} differs from a fresh `temper fixtures` run; regenerate it (see fixtures/README.md)",
            path.display()
        );
    }
}
