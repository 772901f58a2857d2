//! The wall between design and rig: identification and design see only experiment data, never
//! the virtual rig's parameters (`docs/domain.md`; `lab` module doc). This test reads every Rust file
//! under the library's `src/identify/` and `src/design/` (and `src/identify.rs`,
//! `src/design.rs`), and the command-line crate's `identify*` and `design*` command files, and
//! fails if one refers to the `lab` module, or if it found too few files to be a real scan.

use std::fs;
use std::path::{Path, PathBuf};

/// The ways a file inside the crate can reach the rig.
const FORBIDDEN: [&str; 4] = ["crate::lab", "servolab::lab", "super::lab", "lab::"];

/// The forbidden references in `text`, as (line number, line).
fn rig_references(text: &str) -> Vec<(usize, String)> {
    text.lines()
        .enumerate()
        .filter(|(_, line)| {
            let code = line.split("//").next().unwrap_or("");
            FORBIDDEN.iter().any(|f| contains_path(code, f))
        })
        .map(|(i, line)| (i + 1, line.trim().to_string()))
        .collect()
}

/// True if `code` contains `path` not as the tail of a longer identifier (`catalab::` is fine).
fn contains_path(code: &str, path: &str) -> bool {
    code.match_indices(path).any(|(i, _)| {
        code[..i]
            .chars()
            .next_back()
            .is_none_or(|c| !(c.is_alphanumeric() || c == '_'))
    })
}

fn rust_files(root: &Path, out: &mut Vec<PathBuf>) {
    let Ok(entries) = fs::read_dir(root) else {
        return;
    };
    for entry in entries.flatten() {
        let path = entry.path();
        if path.is_dir() {
            rust_files(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
}

#[test]
fn identification_and_design_never_refer_to_the_rig() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut files = Vec::new();
    for stage in ["identify", "design"] {
        rust_files(&src.join(stage), &mut files);
        let single = src.join(format!("{stage}.rs"));
        if single.exists() {
            files.push(single);
        }
    }
    let commands = Path::new(env!("CARGO_MANIFEST_DIR")).join("../servolab-cli/src/commands");
    let mut cli = Vec::new();
    rust_files(&commands, &mut cli);
    files.extend(cli.into_iter().filter(|f| {
        f.strip_prefix(&commands)
            .ok()
            .and_then(|rel| rel.components().next())
            .is_some_and(|c| {
                let name = c.as_os_str().to_string_lossy();
                name.starts_with("identify") || name.starts_with("design")
            })
    }));
    // The scan must have read the stages it guards: a moved folder must not make it pass empty.
    let library = files.iter().filter(|f| f.starts_with(&src)).count();
    let commands_read = files.len() - library;
    assert!(
        library >= 10 && commands_read >= 2,
        "the scan read {library} library and {commands_read} command files; it expects the \
         identify and design stages (update the paths if they moved)"
    );
    let mut violations = Vec::new();
    for file in &files {
        let text = fs::read_to_string(file).unwrap();
        for (line, code) in rig_references(&text) {
            violations.push(format!("{}:{line}: {code}", file.display()));
        }
    }
    assert!(
        violations.is_empty(),
        "identification and design must see only experiment data, never the virtual rig \
         (move the code or pass data instead):\n{}",
        violations.join("\n")
    );
}

/// The scanner itself: it catches every way of naming the rig and ignores comments and
/// lookalike identifiers.
#[test]
fn the_scanner_finds_rig_references() {
    for bad in [
        "use crate::lab::rig::RigParameters;",
        "let p = servolab::lab::rig::RigParameters::default();",
        "use super::lab;",
        "    let g = lab::dynamics::linear_model(&p);",
        "use crate::{data, lab::rig};",
    ] {
        assert_eq!(rig_references(bad).len(), 1, "{bad}");
    }
    for fine in [
        "use crate::data::ExperimentSet; // not crate::lab",
        "let catalab::x = 1;",
        "use crate::closed_loop;",
    ] {
        assert!(rig_references(fine).is_empty(), "{fine}");
    }
}
