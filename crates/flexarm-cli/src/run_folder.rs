//! The set of files a command writes into its output folder, as one
//! transaction: the files are written into a staging folder unique to the
//! process (`OUT/.flexarm-staging-…`), and moved into place at the end
//! under an exclusive lock on `OUT/.flexarm.lock`, so that runs into the
//! same folder, concurrent or interrupted, never leave a mixture of files.
//!
//! Each command keeps a manifest of the files of its last run,
//! `OUT/.flexarm-run-COMMAND.json`: files of that run that the new one does
//! not produce are removed (compare's `runs/CASE/` differ with the chosen
//! controllers); files the manifest does not list, such as the user's, are
//! never touched. A folder keeps one command's run: a folder holding
//! another command's manifest is refused before any work is done (and
//! again under the lock), so `compare` into a `simulate` folder cannot leave
//! simulate's files beside its own or overwrite its `summary.json`. While the files are moved
//! in, the new manifest stands as `OUT/.flexarm-run-COMMAND.incomplete.json`,
//! renamed to the manifest last, so a folder cut off in that moment (a
//! power loss; Ctrl-C waits for the move to end) is marked incomplete, and
//! the next run removes what that one left. Ctrl-C before the move removes
//! the staging folder and leaves the folder as it was.

use crate::interrupt;
use crate::output::{ensure_replaceable, non_regular_kind, unique_suffix};
use anyhow::{Context, bail};
use serde::{Deserialize, Serialize};
use std::collections::BTreeSet;
use std::path::{Component, Path, PathBuf};

/// The manifest of a run: which command wrote which files (relative to the folder).
#[derive(Serialize, Deserialize)]
struct Manifest {
    command: String,
    run: String,
    files: Vec<String>,
}

/// A run's output folder being written: files go into [`RunFolder::dir`]
/// and appear in the folder only on [`RunFolder::commit`]. Dropped without
/// a commit (an error), it removes what was written and leaves the folder as
/// it was.
pub struct RunFolder {
    out: PathBuf,
    command: &'static str,
    run: String,
    staging: PathBuf,
}

impl RunFolder {
    /// Starts the run of `command` into the folder `out`, created if missing.
    pub fn begin(out: &Path, command: &'static str) -> anyhow::Result<Self> {
        if let Some(meta) = std::fs::metadata(out).ok().filter(|m| !m.is_dir()) {
            let kind = non_regular_kind(&meta).unwrap_or("regular file");
            bail!("{} is a {kind}, not a directory to write into", out.display());
        }
        std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
        refuse_other_commands(out, command)?;
        let run = unique_suffix();
        let staging = out.join(format!(".flexarm-staging-{run}"));
        interrupt::register(&staging)?;
        if let Err(err) = std::fs::create_dir(&staging) {
            interrupt::unregister(&staging);
            return Err(err).with_context(|| format!("creating {}", staging.display()));
        }
        Ok(RunFolder {
            out: out.to_path_buf(),
            command,
            run,
            staging,
        })
    }

    /// The staging folder to write the run's files into (subfolders allowed).
    pub fn dir(&self) -> &Path {
        &self.staging
    }

    /// Where `written`, a path under [`RunFolder::dir`], is after the commit.
    pub fn final_path(&self, written: &Path) -> PathBuf {
        written
            .strip_prefix(&self.staging)
            .map_or_else(|_| written.to_path_buf(), |rel| self.out.join(rel))
    }

    /// Moves every file written into place, removes the files of this
    /// command's previous run that this one did not write, and records the
    /// new manifest. Refuses, before moving anything, if a target is not a
    /// regular file or lies under something that is not a folder.
    pub fn commit(self) -> anyhow::Result<()> {
        let mut files = Vec::new();
        collect_files(&self.staging, Path::new(""), &mut files)?;
        files.sort();
        let _lock = lock(&self.out)?;
        refuse_other_commands(&self.out, self.command)?;

        let manifest_path = self.out.join(format!(".flexarm-run-{}.json", self.command));
        let pending_path = self
            .out
            .join(format!(".flexarm-run-{}.incomplete.json", self.command));
        let mut previous = BTreeSet::new();
        for path in [&manifest_path, &pending_path] {
            if let Some(manifest) = read_manifest(path)? {
                previous.extend(manifest.files);
            }
        }
        ensure_replaceable(&manifest_path)?;
        ensure_replaceable(&pending_path)?;
        for rel in &files {
            ensure_target(&self.out, rel)?;
        }

        let manifest = Manifest {
            command: self.command.into(),
            run: self.run.clone(),
            files: files.iter().map(|f| f.to_string_lossy().into_owned()).collect(),
        };
        let staged_manifest = self.staging.join(".flexarm-manifest.json");
        let text = serde_json::to_string_pretty(&manifest)?;
        std::fs::write(&staged_manifest, text)
            .with_context(|| format!("writing {}", staged_manifest.display()))?;

        // From here to the end a signal waits: the move is short and must not be cut.
        let mut deferred = interrupt::defer();
        rename(&staged_manifest, &pending_path)?;
        for rel in &files {
            let target = self.out.join(rel);
            if let Some(parent) = target.parent() {
                std::fs::create_dir_all(parent).with_context(|| format!("creating {}", parent.display()))?;
            }
            rename(&self.staging.join(rel), &target)?;
        }
        for stale in previous.iter().filter(|f| !manifest.files.contains(f)) {
            remove_stale(&self.out, stale)?;
        }
        rename(&pending_path, &manifest_path)?;
        let _ = std::fs::remove_dir_all(&self.staging);
        deferred.retain(|p| *p != self.staging);
        Ok(())
    }
}

impl Drop for RunFolder {
    /// Removes the staging folder (already gone after a commit).
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.staging);
        interrupt::unregister(&self.staging);
    }
}

/// Takes the exclusive lock on `out/.flexarm.lock`, waiting (and saying so)
/// while another run holds it; it is released when the returned file is
/// dropped or the process ends.
/// `Err` when `out` holds the manifest (complete or not) of a command other
/// than `command`: its files and this run's would mix.
fn refuse_other_commands(out: &Path, command: &str) -> anyhow::Result<()> {
    let entries = std::fs::read_dir(out).with_context(|| format!("reading {}", out.display()))?;
    for entry in entries {
        let name = entry?.file_name().to_string_lossy().into_owned();
        let Some(other) = name
            .strip_prefix(".flexarm-run-")
            .and_then(|n| n.strip_suffix(".json"))
            .map(|n| n.trim_end_matches(".incomplete"))
        else {
            continue;
        };
        if other != command {
            bail!(
                "{} holds the files of a `{other}` run ({name}); a folder keeps one command's run: \
                 choose another --out for `{command}`, or remove that run's files",
                out.display()
            );
        }
    }
    Ok(())
}

fn lock(out: &Path) -> anyhow::Result<std::fs::File> {
    let path = out.join(".flexarm.lock");
    ensure_replaceable(&path)?;
    let file = std::fs::OpenOptions::new()
        .create(true)
        .truncate(false)
        .write(true)
        .open(&path)
        .with_context(|| format!("opening {}", path.display()))?;
    let locked = match file.try_lock() {
        Err(std::fs::TryLockError::WouldBlock) => {
            eprintln!("waiting for another run to finish writing into {}", out.display());
            file.lock()
        }
        Err(std::fs::TryLockError::Error(err)) => Err(err),
        Ok(()) => Ok(()),
    };
    locked.with_context(|| format!("locking {}", path.display()))?;
    Ok(file)
}

/// `std::fs::rename` with an error naming the target.
fn rename(from: &Path, to: &Path) -> anyhow::Result<()> {
    std::fs::rename(from, to).with_context(|| format!("moving {} into place", to.display()))
}

/// The files (all entries but folders) under `dir`, relative to the staging
/// folder (`rel` is `dir`'s path there).
fn collect_files(dir: &Path, rel: &Path, files: &mut Vec<PathBuf>) -> anyhow::Result<()> {
    let entries = std::fs::read_dir(dir).with_context(|| format!("reading {}", dir.display()))?;
    for entry in entries {
        let entry = entry.with_context(|| format!("reading {}", dir.display()))?;
        let rel = rel.join(entry.file_name());
        let file_type = entry
            .file_type()
            .with_context(|| format!("reading {}", entry.path().display()))?;
        if file_type.is_dir() {
            collect_files(&entry.path(), &rel, files)?;
        } else {
            files.push(rel);
        }
    }
    Ok(())
}

/// Refuses the target `out/rel` if it is not a regular file or if a folder on
/// its way from `out` is something else (a file, a symbolic link).
fn ensure_target(out: &Path, rel: &Path) -> anyhow::Result<()> {
    let mut path = out.to_path_buf();
    if let Some(parent) = rel.parent() {
        for part in parent.components() {
            path.push(part);
            match std::fs::symlink_metadata(&path) {
                Ok(meta) if !meta.is_dir() => bail!(
                    "{} is a {}, not a directory: refusing to write into it",
                    path.display(),
                    non_regular_kind(&meta).unwrap_or("regular file")
                ),
                _ => {}
            }
        }
    }
    ensure_replaceable(&out.join(rel))
}

/// The manifest at `path`, if there is one; an unreadable one is an error
/// (it may list files the next run must remove).
fn read_manifest(path: &Path) -> anyhow::Result<Option<Manifest>> {
    let text = match std::fs::read_to_string(path) {
        Ok(text) => text,
        Err(err) if err.kind() == std::io::ErrorKind::NotFound => return Ok(None),
        Err(err) => return Err(err).with_context(|| format!("reading {}", path.display())),
    };
    let manifest: Manifest = serde_json::from_str(&text).with_context(|| {
        format!(
            "{}: not a flexarm run manifest (remove it to write into this folder)",
            path.display()
        )
    })?;
    if let Some(bad) = manifest.files.iter().find(|f| !is_plain_relative(Path::new(f))) {
        bail!("{}: file {bad:?} is not a path inside the folder", path.display());
    }
    Ok(Some(manifest))
}

/// A relative path of plain names only (no `..`, no root).
fn is_plain_relative(path: &Path) -> bool {
    path.components().all(|c| matches!(c, Component::Normal(_)))
}

/// Removes `out/rel` if it is still a regular file, then the folders it
/// leaves empty up to `out`.
fn remove_stale(out: &Path, rel: &str) -> anyhow::Result<()> {
    let path = out.join(rel);
    match std::fs::symlink_metadata(&path) {
        Ok(meta) if meta.is_file() => {
            std::fs::remove_file(&path)
                .with_context(|| format!("removing {} of the previous run", path.display()))?;
        }
        _ => return Ok(()),
    }
    let mut dir = path.parent();
    while let Some(d) = dir.filter(|d| *d != out) {
        if std::fs::remove_dir(d).is_err() {
            break;
        }
        dir = d.parent();
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("flexarm-run-folder-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    /// A run of `command` writing `files` (relative path, content).
    fn run(out: &Path, command: &'static str, files: &[(&str, &str)]) -> anyhow::Result<()> {
        let folder = RunFolder::begin(out, command)?;
        for (rel, text) in files {
            let path = folder.dir().join(rel);
            std::fs::create_dir_all(path.parent().unwrap())?;
            std::fs::write(path, text)?;
        }
        folder.commit()
    }

    fn names(dir: &Path) -> Vec<String> {
        let mut names: Vec<String> = std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        names.sort();
        names
    }

    /// Another command's run in the folder (its manifest, complete or not)
    /// refuses the new run before anything is written, naming both.
    #[test]
    fn a_folder_holding_another_commands_run_is_refused() {
        let out = scratch("other");
        run(&out, "simulate", &[("summary.json", "simulate's")]).unwrap();
        let err = run(&out, "compare", &[("summary.json", "compare's")]).unwrap_err();
        let text = err.to_string();
        assert!(
            text.contains("a `simulate` run") && text.contains("for `compare`"),
            "{text}"
        );
        assert_eq!(
            std::fs::read_to_string(out.join("summary.json")).unwrap(),
            "simulate's"
        );
        assert_eq!(
            names(&out),
            [".flexarm-run-simulate.json", ".flexarm.lock", "summary.json"]
        );
        let pending = scratch("other-pending");
        std::fs::write(pending.join(".flexarm-run-observe.incomplete.json"), "{}").unwrap();
        assert!(run(&pending, "simulate", &[("a.csv", "1")]).is_err());
    }

    #[test]
    fn a_new_run_removes_only_its_commands_previous_files() {
        let out = scratch("stale");
        std::fs::write(out.join("notes.txt"), "the user's").unwrap();
        run(
            &out,
            "compare",
            &[("summary.json", "1"), ("runs/pd/run.csv", "1")],
        )
        .unwrap();
        run(
            &out,
            "compare",
            &[("summary.json", "2"), ("runs/mrac/run.csv", "2")],
        )
        .unwrap();
        assert_eq!(std::fs::read_to_string(out.join("summary.json")).unwrap(), "2");
        assert_eq!(
            names(&out.join("runs")),
            ["mrac"],
            "the previous run's case folder is gone"
        );
        assert_eq!(
            std::fs::read_to_string(out.join("notes.txt")).unwrap(),
            "the user's"
        );
        let manifest: Manifest =
            serde_json::from_str(&std::fs::read_to_string(out.join(".flexarm-run-compare.json")).unwrap())
                .unwrap();
        assert_eq!(manifest.files, ["runs/mrac/run.csv", "summary.json"]);
        assert!(
            names(&out)
                .iter()
                .all(|n| !n.contains("staging") && !n.contains("incomplete"))
        );
    }

    #[test]
    fn an_incomplete_run_is_cleaned_by_the_next() {
        let out = scratch("incomplete");
        run(&out, "compare", &[("a.csv", "1")]).unwrap();
        // A run cut off while moving in: its pending manifest and one file are there.
        std::fs::write(out.join("b.csv"), "cut").unwrap();
        let pending = r#"{"command": "compare", "run": "x", "files": ["a.csv", "b.csv"]}"#;
        std::fs::write(out.join(".flexarm-run-compare.incomplete.json"), pending).unwrap();
        run(&out, "compare", &[("c.csv", "3")]).unwrap();
        assert_eq!(
            names(&out),
            [".flexarm-run-compare.json", ".flexarm.lock", "c.csv"]
        );
    }

    #[test]
    fn a_refused_target_leaves_the_folder_as_it_was() {
        let out = scratch("refused");
        run(&out, "compare", &[("a.csv", "1"), ("runs/x.csv", "1")]).unwrap();
        std::fs::remove_dir_all(out.join("runs")).unwrap();
        std::fs::write(out.join("runs"), "a file where a folder goes").unwrap();
        let err = run(&out, "compare", &[("a.csv", "2"), ("runs/x.csv", "2")]).unwrap_err();
        assert!(
            format!("{err:#}").contains("runs is a regular file, not a directory"),
            "{err:#}"
        );
        assert_eq!(std::fs::read_to_string(out.join("a.csv")).unwrap(), "1");
        assert_eq!(
            names(&out),
            [".flexarm-run-compare.json", ".flexarm.lock", "a.csv", "runs"]
        );
    }

    #[test]
    fn an_output_folder_that_is_a_file_is_refused() {
        let out = scratch("file").join("results");
        std::fs::write(&out, "precious").unwrap();
        let err = RunFolder::begin(&out, "compare").err().unwrap();
        assert!(
            format!("{err:#}").ends_with("results is a regular file, not a directory to write into"),
            "{err:#}"
        );
        assert_eq!(std::fs::read_to_string(&out).unwrap(), "precious");
    }

    #[test]
    fn a_manifest_pointing_outside_the_folder_is_refused() {
        let out = scratch("outside");
        let bad = r#"{"command": "compare", "run": "x", "files": ["../victim.txt"]}"#;
        std::fs::write(out.join(".flexarm-run-compare.json"), bad).unwrap();
        let err = run(&out, "compare", &[("a.csv", "1")]).unwrap_err();
        assert!(
            format!("{err:#}").contains("not a path inside the folder"),
            "{err:#}"
        );
        assert!(!out.join("a.csv").exists());
    }
}
