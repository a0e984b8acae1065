//! The embedded robots: complete robot files compiled into the library, so the
//! thesis arm works with no file on disk and serves tests, benches and apps.

use crate::model::Model;
use crate::robot::{RobotFileError, RobotSpec};

/// (name, TOML text) of every embedded robot.
const EMBEDDED: [(&str, &str); 2] = [
    ("thesis", include_str!("../robots/thesis.toml")),
    (
        "thesis-estimated",
        include_str!("../robots/thesis-estimated.toml"),
    ),
];

/// Names of the embedded robots; the first is the default.
pub fn names() -> impl Iterator<Item = &'static str> {
    EMBEDDED.iter().map(|(n, _)| *n)
}

/// The TOML text of an embedded robot.
pub fn embedded_text(name: &str) -> Option<&'static str> {
    EMBEDDED.iter().find(|(n, _)| *n == name).map(|(_, t)| *t)
}

/// The parsed spec of an embedded robot.
pub fn embedded_spec(name: &str) -> Option<Result<RobotSpec, RobotFileError>> {
    embedded_text(name).map(|text| RobotSpec::from_toml_str(name, text))
}

/// The thesis arm with the identified parameters of Table 6.1 (the default robot).
pub fn thesis() -> Model {
    build("thesis")
}

/// The thesis arm with the estimated parameters of Table 6.1.
pub fn thesis_estimated() -> Model {
    build("thesis-estimated")
}

fn build(name: &str) -> Model {
    let spec = embedded_spec(name)
        .expect("embedded robot exists")
        .expect("embedded robot file is valid");
    crate::compile(&spec).expect("embedded robot builds")
}

#[cfg(test)]
mod tests {
    #[test]
    fn every_embedded_robot_parses_and_builds() {
        for name in super::names() {
            let spec = super::embedded_spec(name).unwrap().unwrap();
            assert_eq!(spec.name, name);
            crate::compile(&spec).unwrap();
        }
    }
}
