//! docs/equations.md lists every thesis equation the code cites: each
//! equation number cited in a comment of `crates/*/src` or in `docs/*.md`
//! ("eq 6.25", "eqs 6.23 and 6.24", "Eq. 7.7", "equation (4.15)", "eq B.13")
//! has a row in its table, and citations name single equations, never a
//! range ("eqs 6.3-6.8").

use std::collections::BTreeSet;
use std::fs;
use std::path::{Path, PathBuf};

/// What one line cites.
#[derive(Debug, Default, PartialEq)]
struct Citations {
    numbers: Vec<String>,
    /// "6.3-6.8" for each range citation.
    ranges: Vec<String>,
}

/// The words that introduce a citation (case-insensitive, whole words).
const CITING_WORDS: [&str; 6] = ["equations", "equation", "eqs.", "eqs", "eq.", "eq"];

fn is_word_char(c: char) -> bool {
    c.is_alphanumeric() || c == '_'
}

/// An equation number at the start of `s` ("6.25", "10.3", "B.13"): a
/// chapter 1-12 or appendix A-C, a dot, an index, and no further digit or
/// dot-digit (so "0.015" or "6.25.1" are not equations). Returns it and the
/// bytes it spans.
fn number_at(s: &str) -> Option<(String, usize)> {
    let bytes = s.as_bytes();
    let mut i = 0;
    if i < bytes.len() && (b'A'..=b'C').contains(&bytes[i]) {
        i += 1;
    } else {
        while i < bytes.len() && bytes[i].is_ascii_digit() {
            i += 1;
        }
        let chapter: u32 = s[..i].parse().ok()?;
        if !(1..=12).contains(&chapter) {
            return None;
        }
    }
    if bytes.get(i) != Some(&b'.') {
        return None;
    }
    let index_start = i + 1;
    let mut j = index_start;
    while j < bytes.len() && bytes[j].is_ascii_digit() {
        j += 1;
    }
    if j == index_start || j - index_start > 2 {
        return None;
    }
    if bytes.get(j) == Some(&b'.') && bytes.get(j + 1).is_some_and(u8::is_ascii_digit) {
        return None;
    }
    Some((s[..j].to_string(), j))
}

/// Skips spaces and one optional opening parenthesis.
fn skip_open(s: &str) -> &str {
    let s = s.trim_start_matches(' ');
    s.strip_prefix('(').unwrap_or(s)
}

/// The citations in one line of text.
fn citations(line: &str) -> Citations {
    let mut found = Citations::default();
    let lower = line.to_lowercase();
    // Lower-casing keeps byte offsets only for ASCII; work on the lowered
    // text throughout (appendix letters are compared upper-cased below).
    let text = lower.as_str();
    let mut start = 0;
    while let Some(offset) = text[start..].find("eq") {
        let at = start + offset;
        start = at + 2;
        if text[..at].chars().next_back().is_some_and(is_word_char) {
            continue;
        }
        let Some(word) = CITING_WORDS.iter().find(|w| text[at..].starts_with(**w)) else {
            continue;
        };
        let after_word = &text[at + word.len()..];
        if after_word.chars().next().is_some_and(is_word_char) {
            continue;
        }
        let mut rest = skip_open(after_word);
        let Some((first, len)) = number_at(&upper_appendix(rest)) else {
            continue;
        };
        found.numbers.push(first.clone());
        rest = &rest[len..];
        let mut previous = first;
        // Further numbers of the same citation: ", 6.23", " and 6.24", "-6.8".
        loop {
            let r = rest.trim_start_matches(')').trim_start_matches(' ');
            let (separator_is_range, after_separator) = if let Some(r) = r.strip_prefix(',') {
                (false, r)
            } else if let Some(r) = r.strip_prefix("and ") {
                (false, r)
            } else if let Some(r) = r.strip_prefix("or ") {
                (false, r)
            } else if let Some(r) = r.strip_prefix("to ") {
                (true, r)
            } else if let Some(r) = ["-", "–", "—", "..."].iter().find_map(|d| r.strip_prefix(d)) {
                (true, r)
            } else {
                break;
            };
            let next_text = skip_open(after_separator);
            let next_text = next_text
                .strip_prefix("eqs ")
                .or_else(|| next_text.strip_prefix("eq "))
                .unwrap_or(next_text);
            let Some((next, len)) = number_at(&upper_appendix(next_text)) else {
                break;
            };
            if separator_is_range {
                found.ranges.push(format!("{previous}-{next}"));
            }
            found.numbers.push(next.clone());
            previous = next;
            rest = &next_text[len..];
        }
    }
    found
}

/// `s` with a leading appendix letter upper-cased ("b.13" → "B.13"), the
/// rest unchanged (same byte length: ASCII only).
fn upper_appendix(s: &str) -> String {
    let mut out = s.to_string();
    if let Some(first) = out.get(..1)
        && matches!(first, "a" | "b" | "c")
        && out.as_bytes().get(1) == Some(&b'.')
    {
        out.replace_range(..1, &first.to_uppercase());
    }
    out
}

/// The equation numbers of docs/equations.md's table: the first cell of
/// every row ("| 6.25 | …").
fn listed(table: &str) -> BTreeSet<String> {
    table
        .lines()
        .filter_map(|line| line.strip_prefix('|'))
        .filter_map(|row| row.split('|').next())
        .filter_map(|cell| number_at(cell.trim()).filter(|(_, len)| *len == cell.trim().len()))
        .map(|(number, _)| number)
        .collect()
}

fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    let Ok(entries) = fs::read_dir(dir) else { return };
    for entry in entries.flatten() {
        let path = entry.path();
        if path.is_dir() {
            rust_files(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
}

/// Every `.rs` file under `crates/*/src` and every `docs/*.md` but the table itself.
fn scanned_files(root: &Path) -> Vec<PathBuf> {
    let mut files = Vec::new();
    for krate in fs::read_dir(root.join("crates")).expect("crates/").flatten() {
        rust_files(&krate.path().join("src"), &mut files);
    }
    for doc in fs::read_dir(root.join("docs")).expect("docs/").flatten() {
        let path = doc.path();
        if path.extension().is_some_and(|e| e == "md")
            && path.file_name().is_some_and(|n| n != "equations.md")
        {
            files.push(path);
        }
    }
    files.sort();
    files
}

/// The problems of the tree at `root`: one line per missing equation or range.
fn problems(root: &Path) -> Vec<String> {
    let table = fs::read_to_string(root.join("docs/equations.md")).expect("docs/equations.md");
    let listed = listed(&table);
    let mut problems = Vec::new();
    for path in scanned_files(root) {
        let text = fs::read_to_string(&path).unwrap();
        let shown = path.strip_prefix(root).unwrap_or(&path).display().to_string();
        for (i, line) in text.lines().enumerate() {
            let cited = citations(line);
            for number in cited.numbers.iter().filter(|n| !listed.contains(*n)) {
                problems.push(format!(
                    "{shown}:{}: eq {number} is not in docs/equations.md",
                    i + 1
                ));
            }
            for range in &cited.ranges {
                problems.push(format!(
                    "{shown}:{}: range citation {range}: cite the single equations",
                    i + 1
                ));
            }
        }
    }
    problems
}

#[test]
fn every_cited_equation_has_a_row_and_no_citation_is_a_range() {
    let problems = problems(&workspace_root());
    assert!(
        problems.is_empty(),
        "{} problems:\n{}",
        problems.len(),
        problems.join("\n")
    );
}

#[test]
fn the_table_lists_rows_once() {
    let table = fs::read_to_string(workspace_root().join("docs/equations.md")).unwrap();
    let mut seen = BTreeSet::new();
    let mut twice = Vec::new();
    for line in table.lines().filter_map(|l| l.strip_prefix('|')) {
        let cell = line.split('|').next().unwrap_or("").trim();
        if let Some((number, _)) = number_at(cell).filter(|(_, len)| *len == cell.len())
            && !seen.insert(number.clone())
        {
            twice.push(number);
        }
    }
    assert!(twice.is_empty(), "listed twice: {twice:?}");
    assert!(seen.len() > 100, "only {} rows", seen.len());
}

#[test]
fn the_scanner_reads_every_citation_form() {
    let cases: [(&str, &[&str], &[&str]); 12] = [
        ("dynamics (eq 6.25)", &["6.25"], &[]),
        ("eqs 6.23 and 6.24", &["6.23", "6.24"], &[]),
        ("Eq. 7.7 and the", &["7.7"], &[]),
        ("equation (4.15) is", &["4.15"], &[]),
        ("Eq 8.14: specific force", &["8.14"], &[]),
        ("eqs 6.3, 6.23 and 6.24", &["6.3", "6.23", "6.24"], &[]),
        ("eqs 6.3-6.8 of", &["6.3", "6.8"], &["6.3-6.8"]),
        ("eqs B.5–B.6", &["B.5", "B.6"], &["B.5-B.6"]),
        (
            "eqs 10.20, 10.35-10.36)",
            &["10.20", "10.35", "10.36"],
            &["10.35-10.36"],
        ),
        ("frequency 6.3 Hz, equal 4.2", &[], &[]),
        ("eq 7.7, 0.015 rad/s", &["7.7"], &[]),
        ("eq c.3 and §6.4", &["C.3"], &[]),
    ];
    for (line, numbers, ranges) in cases {
        let cited = citations(line);
        assert_eq!(cited.numbers, numbers.to_vec(), "numbers of {line:?}");
        assert_eq!(cited.ranges, ranges.to_vec(), "ranges of {line:?}");
    }
}

/// The check fails, naming the file and line, when a cited equation loses
/// its row or a range comes back.
#[test]
fn a_missing_row_or_a_range_is_named_with_file_and_line() {
    let scratch = std::env::temp_dir().join(format!("flexarm-equations-doc-{}", std::process::id()));
    let _ = fs::remove_dir_all(&scratch);
    fs::create_dir_all(scratch.join("crates/demo/src")).unwrap();
    fs::create_dir_all(scratch.join("docs")).unwrap();
    fs::write(
        scratch.join("docs/equations.md"),
        "| eq | what it is | code item |\n|---|---|---|\n| 6.25 | equations of motion | `x` |\n",
    )
    .unwrap();
    fs::write(
        scratch.join("crates/demo/src/lib.rs"),
        "//! dynamics (eq 6.25)\n//! sensors (eq 8.14)\n//! the reduced model (eqs 6.23-6.25)\n",
    )
    .unwrap();
    let found = problems(&scratch);
    let _ = fs::remove_dir_all(&scratch);
    assert_eq!(
        found,
        [
            "crates/demo/src/lib.rs:2: eq 8.14 is not in docs/equations.md",
            "crates/demo/src/lib.rs:3: eq 6.23 is not in docs/equations.md",
            "crates/demo/src/lib.rs:3: range citation 6.23-6.25: cite the single equations",
        ]
    );
}
