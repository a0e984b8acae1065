//! What every TOML file a user writes (robot files, experiment files) has in
//! common: errors that name the file, the line, the dotted key and the
//! reason, and range checks on numbers.

use serde::de::DeserializeOwned;
use thiserror::Error;

/// A file that could not be accepted: where, which key, and why.
#[derive(Debug, Clone, PartialEq, Error)]
#[error("{source_name}{}: {key}: {reason}", line.map(|l| format!(":{l}")).unwrap_or_default())]
pub struct FileError {
    /// The file name (or embedded name) the text came from.
    pub source_name: String,
    /// 1-based line of the offending key, when it can be located.
    pub line: Option<usize>,
    /// Dotted key path, e.g. `joints.elbow.inertia_kg_m2`.
    pub key: String,
    /// What is wrong with it.
    pub reason: String,
}

impl FileError {
    /// An error about `key` (dotted), located in `text` when possible.
    pub fn at_key(source_name: &str, text: &str, key: String, reason: String) -> Self {
        FileError {
            source_name: source_name.to_string(),
            line: line_of_key(text, &key),
            key,
            reason,
        }
    }
}

/// Deserialises `text`; syntax, unknown-key, missing-key and type errors
/// carry toml's line and the key it names.
pub fn parse<T: DeserializeOwned>(source_name: &str, text: &str) -> Result<T, FileError> {
    toml::from_str(text).map_err(|e| FileError {
        source_name: source_name.to_string(),
        line: e.span().map(|s| line_of_offset(text, s.start)),
        key: key_from_message(e.message()),
        reason: e.message().trim().to_string(),
    })
}

/// The admissible range of a number.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Bound {
    Finite,
    NonNegative,
    Positive,
}

impl Bound {
    /// `Err(reason)` when `v` is outside the range (or not finite).
    pub fn check(self, v: f64) -> Result<(), String> {
        if !v.is_finite() {
            return Err(format!("must be a finite number, got {v}"));
        }
        match self {
            Bound::Positive if v <= 0.0 => Err(format!("must be positive, got {v}")),
            Bound::NonNegative if v < 0.0 => Err(format!("must not be negative, got {v}")),
            _ => Ok(()),
        }
    }
}

fn line_of_offset(text: &str, offset: usize) -> usize {
    text[..offset.min(text.len())].matches('\n').count() + 1
}

/// The key a serde/toml message names in backticks, e.g. "missing field `tip_mass_kg`".
fn key_from_message(message: &str) -> String {
    message
        .split('`')
        .nth(1)
        .map(str::to_string)
        .unwrap_or_else(|| "(syntax)".to_string())
}

/// Finds the line of a dotted key (`joints.elbow.inertia_kg_m2`) by following
/// table headers; good for the plain layout these files use.
fn line_of_key(text: &str, dotted: &str) -> Option<usize> {
    let (table, key) = match dotted.rsplit_once('.') {
        Some((t, k)) => (t, k),
        None => ("", dotted),
    };
    let mut current = String::new();
    for (i, raw) in text.lines().enumerate() {
        let line = raw.split('#').next().unwrap_or("").trim();
        if let Some(header) = line.strip_prefix('[').and_then(|l| l.strip_suffix(']')) {
            current = header.trim().to_string();
            continue;
        }
        if let Some((k, _)) = line.split_once('=')
            && current == table
            && k.trim() == key
        {
            return Some(i + 1);
        }
    }
    None
}
