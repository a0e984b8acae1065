//! What the CLI test suites share: running the binary, scratch folders and
//! robot files edited from the thesis'.

// Each suite uses the part it needs.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// Runs `flexarm args` to the end.
pub fn flexarm(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_flexarm"))
        .args(args)
        .output()
        .expect("flexarm runs")
}

/// An empty folder of this test process under the system's temporary folder.
pub fn scratch_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("flexarm-cli-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// The thesis robot file with one text replaced, written to `dir/name`; its path.
pub fn robot_file(dir: &Path, name: &str, from: &str, to: &str) -> String {
    let text = String::from_utf8(flexarm(&["robot", "--show", "thesis"]).stdout).unwrap();
    assert!(text.contains(from), "{from:?} not in the thesis robot file");
    let path = dir.join(name);
    std::fs::write(&path, text.replacen(from, to, 1)).unwrap();
    path.to_str().unwrap().to_string()
}

/// A JSON file a command wrote, parsed.
pub fn read_json(path: impl AsRef<Path>) -> serde_json::Value {
    let path = path.as_ref();
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}
