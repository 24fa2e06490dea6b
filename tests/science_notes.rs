//! The repository's citations of its science notes (`docs/science.md`) are honest: every cited
//! section exists, nothing cites the external design notes any more, and the notes' own section
//! numbers are unique and in order. Pure file reading: no IPC, no processes.

use std::collections::BTreeSet;
use std::fs;
use std::path::{Path, PathBuf};

/// The notes, relative to the repository root.
const NOTES: &str = "docs/science.md";

/// Folders whose `.rs` files are searched for citations (missing ones are skipped).
const SOURCE_DIRS: &[&str] = &[
    "protocol",
    "actors",
    "libs",
    "orchestrator",
    "bench",
    "src",
    "tests",
    "benches",
];

/// Single files searched as well.
const SOURCE_FILES: &[&str] = &["README.md"];

/// Folders never searched.
const SKIPPED_DIRS: &[&str] = &["target", ".git"];

/// A citation of the notes: this word, a space and the section sign, then a number. Spelled in
/// two pieces so this file does not cite anything itself.
const CITATION: &str = concat!("scien", "ce §");

/// A citation of the external design notes, which must not remain.
const EXTERNAL: &str = concat!("SPE", "C §");

/// A section number: `N` (a `##` heading) or `N.M` (a `###` heading).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
struct Section {
    top: u32,
    sub: Option<u32>,
}

impl std::fmt::Display for Section {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self.sub {
            Some(sub) => write!(f, "§{}.{sub}", self.top),
            None => write!(f, "§{}", self.top),
        }
    }
}

/// One heading of the notes that carries a section number.
#[derive(Debug, Clone, Copy)]
struct Heading {
    line: usize,
    level: usize,
    section: Section,
}

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn read(path: &Path) -> String {
    fs::read_to_string(path).unwrap_or_else(|e| panic!("cannot read {}: {e}", path.display()))
}

/// The leading decimal digits of `s` as a number, and the rest.
fn leading_number(s: &str) -> Option<(u32, &str)> {
    let end = s.find(|c: char| !c.is_ascii_digit()).unwrap_or(s.len());
    let n = s[..end].parse().ok()?;
    Some((n, &s[end..]))
}

/// `N` or `N.M` at the start of `s` (a `.` not followed by a digit ends the number, as at the
/// end of a sentence), and the rest.
fn section_at(s: &str) -> Option<(Section, &str)> {
    let (top, rest) = leading_number(s)?;
    if let Some(after_dot) = rest.strip_prefix('.')
        && let Some((sub, rest)) = leading_number(after_dot)
    {
        return Some((
            Section {
                top,
                sub: Some(sub),
            },
            rest,
        ));
    }
    Some((Section { top, sub: None }, rest))
}

/// The numbered headings of the notes: `## §N …` and `### §N.M …`, outside code fences.
fn headings(notes: &str) -> Vec<Heading> {
    let mut out = Vec::new();
    let mut in_fence = false;
    for (i, line) in notes.lines().enumerate() {
        if line.trim_start().starts_with("```") {
            in_fence = !in_fence;
            continue;
        }
        if in_fence {
            continue;
        }
        let level = line.chars().take_while(|&c| c == '#').count();
        if !(2..=3).contains(&level) {
            continue;
        }
        let Some(text) = line[level..].trim_start().strip_prefix('§') else {
            continue;
        };
        if let Some((section, _)) = section_at(text) {
            out.push(Heading {
                line: i + 1,
                level,
                section,
            });
        }
    }
    out
}

/// The sections one citation names: the first number, and any continuation such as a range
/// (`§1–3`) or a list (`§2/§5`, `§3.2, §3.4`); a range of whole sections names every section
/// in it.
fn cited_sections(after_sign: &str) -> Vec<Section> {
    let Some((first, mut rest)) = section_at(after_sign) else {
        return Vec::new();
    };
    let mut out = vec![first];
    loop {
        let (is_range, tail) = if let Some(t) = rest.strip_prefix('–') {
            (true, t)
        } else if let Some(t) = rest.strip_prefix('-') {
            (true, t)
        } else if let Some(t) = rest.strip_prefix('/') {
            (false, t)
        } else if let Some(t) = rest.strip_prefix(", ") {
            (false, t)
        } else {
            break;
        };
        let tail = tail.strip_prefix('§').unwrap_or(tail);
        let Some((next, after)) = section_at(tail) else {
            break;
        };
        let last = *out.last().unwrap_or(&first);
        if is_range && last.sub.is_none() && next.sub.is_none() {
            out.extend((last.top + 1..next.top).map(|top| Section { top, sub: None }));
        }
        out.push(next);
        rest = after;
    }
    out
}

/// Every byte offset in `line` where `needle` starts, ASCII case-insensitively
/// (`to_ascii_lowercase` keeps byte offsets).
fn find_all(line: &str, needle: &str) -> Vec<usize> {
    let hay = line.to_ascii_lowercase();
    let needle = needle.to_ascii_lowercase();
    hay.match_indices(&needle).map(|(i, _)| i).collect()
}

/// The files searched: `.rs` files under [`SOURCE_DIRS`] and the [`SOURCE_FILES`], sorted.
fn searched_files() -> Vec<PathBuf> {
    let root = root();
    let mut files = Vec::new();
    for dir in SOURCE_DIRS {
        collect_rs(&root.join(dir), &mut files);
    }
    for file in SOURCE_FILES {
        let path = root.join(file);
        if path.is_file() {
            files.push(path);
        }
    }
    files.sort();
    files
}

fn collect_rs(dir: &Path, out: &mut Vec<PathBuf>) {
    let Ok(entries) = fs::read_dir(dir) else {
        return;
    };
    for entry in entries.flatten() {
        let path = entry.path();
        let Ok(kind) = entry.file_type() else {
            continue;
        };
        let name = entry.file_name();
        if kind.is_dir() {
            if !SKIPPED_DIRS.iter().any(|s| name == *s) {
                collect_rs(&path, out);
            }
        } else if kind.is_file() && path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
}

/// `path` relative to the repository root, for messages.
fn shown(path: &Path) -> String {
    path.strip_prefix(root())
        .unwrap_or(path)
        .display()
        .to_string()
}

#[test]
fn every_science_citation_points_at_a_section() {
    let notes = read(&root().join(NOTES));
    let known: BTreeSet<Section> = headings(&notes).iter().map(|h| h.section).collect();
    let mut citations = 0;
    let mut missing = Vec::new();
    for file in searched_files() {
        let text = read(&file);
        for (i, line) in text.lines().enumerate() {
            for at in find_all(line, CITATION) {
                let sections = cited_sections(&line[at + CITATION.len()..]);
                if sections.is_empty() {
                    missing.push(format!(
                        "{}:{}: a citation without a section number: {}",
                        shown(&file),
                        i + 1,
                        line.trim()
                    ));
                }
                for section in sections {
                    citations += 1;
                    if !known.contains(&section) {
                        missing.push(format!(
                            "{}:{}: {section} is not a section of {NOTES}: {}",
                            shown(&file),
                            i + 1,
                            line.trim()
                        ));
                    }
                }
            }
        }
    }
    assert!(
        missing.is_empty(),
        "{} of {citations} cited sections do not exist:\n{}",
        missing.len(),
        missing.join("\n")
    );
}

#[test]
fn no_citation_points_outside_the_repo() {
    let mut outside = Vec::new();
    for file in searched_files() {
        let text = read(&file);
        for (i, line) in text.lines().enumerate() {
            if line.contains(EXTERNAL) {
                outside.push(format!("{}:{}: {}", shown(&file), i + 1, line.trim()));
            }
        }
    }
    assert!(
        outside.is_empty(),
        "{} lines cite the external design notes instead of {NOTES}:\n{}",
        outside.len(),
        outside.join("\n")
    );
}

#[test]
fn science_sections_are_unique_and_in_order() {
    let notes = read(&root().join(NOTES));
    let headings = headings(&notes);
    let mut problems = Vec::new();
    let mut seen = BTreeSet::new();
    let mut top = 0;
    let mut sub = 0;
    for h in &headings {
        let s = h.section;
        if !seen.insert(s) {
            problems.push(format!("line {}: {s} appears twice", h.line));
        }
        match (h.level, s.sub) {
            (2, None) => {
                if s.top != top + 1 {
                    problems.push(format!("line {}: {s} follows §{top}", h.line));
                }
                top = s.top;
                sub = 0;
            }
            (3, Some(m)) => {
                if s.top != top {
                    problems.push(format!("line {}: {s} lies under §{top}", h.line));
                } else if m != sub + 1 {
                    problems.push(format!("line {}: {s} follows §{top}.{sub}", h.line));
                }
                sub = m;
            }
            _ => problems.push(format!(
                "line {}: {s} on a level-{} heading (## takes §N, ### takes §N.M)",
                h.line, h.level
            )),
        }
    }
    // The citations of the papers' five parts are rewritten mechanically: all five must exist.
    for n in 1..=5 {
        if !seen.contains(&Section { top: n, sub: None }) {
            problems.push(format!("§{n} has no heading"));
        }
    }
    assert!(
        problems.is_empty(),
        "section numbering of {NOTES}:\n{}",
        problems.join("\n")
    );
}

#[test]
fn citations_are_parsed_as_written() {
    let s = |top, sub| Section { top, sub };
    assert_eq!(cited_sections("3.4: the leak"), vec![s(3, Some(4))]);
    assert_eq!(cited_sections("3. End"), vec![s(3, None)]);
    assert_eq!(cited_sections("12"), vec![s(12, None)]);
    assert_eq!(
        cited_sections("1–3 apply"),
        vec![s(1, None), s(2, None), s(3, None)]
    );
    assert_eq!(cited_sections("2/§5 reach"), vec![s(2, None), s(5, None)]);
    assert_eq!(
        cited_sections("3.2, §3.4"),
        vec![s(3, Some(2)), s(3, Some(4))]
    );
    assert_eq!(cited_sections("4 - see"), vec![s(4, None)]);
    assert!(cited_sections("x").is_empty());
    let line = concat!("// Scien", "ce §4.2 and scien", "ce §5");
    assert_eq!(find_all(line, CITATION).len(), 2);
    let notes = "# t\n## §1 A\n### §1.1 B\n```\n## §9 not a heading\n```\n## §2 C\n";
    let found: Vec<Section> = headings(notes).iter().map(|h| h.section).collect();
    assert_eq!(found, vec![s(1, None), s(1, Some(1)), s(2, None)]);
}
