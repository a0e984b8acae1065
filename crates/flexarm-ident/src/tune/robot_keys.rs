//! Numbers of a robot file addressed by their dotted key, as the error
//! messages and docs/robot-file.md name them: `link2.bending_rigidity_n_m2`,
//! `joints.base.inertia_kg_m2`, `arm.joints[1].link.bending_rigidity_y_n_m2`.
//! Working on the file's table rather than on a typed spec makes every
//! number of either kind of robot file tunable.

use thiserror::Error;
use toml::{Table, Value};

/// A key that does not address a number of the file.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
#[error("key {key:?}: {reason}")]
pub struct KeyError {
    pub key: String,
    pub reason: String,
}

/// One step of a key path: a table entry, optionally indexed into an array.
fn segments(key: &str) -> Result<Vec<(&str, Option<usize>)>, KeyError> {
    let bad = |reason: &str| KeyError {
        key: key.to_string(),
        reason: reason.to_string(),
    };
    key.split('.')
        .map(|segment| match segment.split_once('[') {
            None if !segment.is_empty() => Ok((segment, None)),
            None => Err(bad("an empty segment (two dots, or a dot at an end)")),
            Some((name, rest)) => {
                let index = rest
                    .strip_suffix(']')
                    .and_then(|i| i.parse::<usize>().ok())
                    .ok_or_else(|| bad("an index must be a whole number in brackets, as joints[1]"))?;
                Ok((name, Some(index)))
            }
        })
        .collect()
}

/// The value at `key`, mutable.
fn slot<'a>(table: &'a mut Table, key: &str) -> Result<&'a mut Value, KeyError> {
    let path = segments(key)?;
    let missing = |what: String| KeyError {
        key: key.to_string(),
        reason: what,
    };
    let index_into =
        |value: &'a mut Value, name: &str, index: Option<usize>| -> Result<&'a mut Value, KeyError> {
            match (index, value) {
                (None, value) => Ok(value),
                (Some(i), Value::Array(items)) => {
                    let len = items.len();
                    items
                        .get_mut(i)
                        .ok_or_else(|| missing(format!("{name} has {len} entries, so no [{i}]")))
                }
                (Some(_), _) => Err(missing(format!("{name:?} is not an array"))),
            }
        };
    let (first, index) = path[0];
    let mut current = index_into(
        table
            .get_mut(first)
            .ok_or_else(|| missing(format!("the file has no {first:?} there")))?,
        first,
        index,
    )?;
    for &(name, index) in &path[1..] {
        let Value::Table(t) = current else {
            return Err(missing(format!("{name:?} is inside a value that is not a table")));
        };
        let next = t
            .get_mut(name)
            .ok_or_else(|| missing(format!("the file has no {name:?} there")))?;
        current = index_into(next, name, index)?;
    }
    Ok(current)
}

/// The number at `key` (a TOML float or integer).
pub fn get(table: &Table, key: &str) -> Result<f64, KeyError> {
    let mut copy = table.clone();
    number(slot(&mut copy, key)?, key)
}

fn number(value: &Value, key: &str) -> Result<f64, KeyError> {
    match value {
        Value::Float(v) => Ok(*v),
        Value::Integer(v) => Ok(*v as f64),
        other => Err(KeyError {
            key: key.to_string(),
            reason: format!("it is a {}, not a number", other.type_str()),
        }),
    }
}

/// Sets the number at `key` (which must already hold a number).
pub fn set(table: &mut Table, key: &str, value: f64) -> Result<(), KeyError> {
    let slot = slot(table, key)?;
    number(slot, key)?;
    *slot = Value::Float(value);
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    const FILE: &str = r#"
name = "x"
count = 3
[link2]
bending_rigidity_n_m2 = 890.0
[[arm.joints]]
mass_kg = 1.0
[[arm.joints]]
mass_kg = 2.5
[arm.joints.link]
length_m = 0.6
"#;

    #[test]
    fn reads_and_writes_nested_and_indexed_keys() {
        let mut t: Table = FILE.parse().unwrap();
        assert_eq!(get(&t, "link2.bending_rigidity_n_m2").unwrap(), 890.0);
        assert_eq!(get(&t, "arm.joints[1].mass_kg").unwrap(), 2.5);
        assert_eq!(get(&t, "arm.joints[1].link.length_m").unwrap(), 0.6);
        assert_eq!(get(&t, "count").unwrap(), 3.0);
        set(&mut t, "arm.joints[1].link.length_m", 0.7).unwrap();
        set(&mut t, "count", 4.0).unwrap();
        let back: Table = t.to_string().parse().unwrap();
        assert_eq!(get(&back, "arm.joints[1].link.length_m").unwrap(), 0.7);
        assert_eq!(get(&back, "arm.joints[0].mass_kg").unwrap(), 1.0);
        assert_eq!(get(&back, "count").unwrap(), 4.0);
    }

    #[test]
    fn bad_keys_say_why() {
        let mut t: Table = FILE.parse().unwrap();
        let reason = |k: &str| get(&t, k).unwrap_err().reason;
        assert!(reason("link3.bending_rigidity_n_m2").contains("no \"link3\""));
        assert!(reason("arm.joints[2].mass_kg").contains("2 entries"));
        assert!(reason("arm.joints[x].mass_kg").contains("whole number"));
        assert!(reason("name").contains("string"));
        assert!(reason("link2..x").contains("empty segment"));
        assert!(reason("count.x").contains("not a table"));
        assert!(set(&mut t, "name", 1.0).is_err());
        assert_eq!(get(&t, "name").ok(), None);
    }
}
