//! Fuzz-style robustness of the two settings-file loaders: seeded random
//! mutations of the embedded thesis robot and of the printed default
//! experiment file (deleted, duplicated or swapped lines, numbers replaced by
//! extreme or malformed values, arrays lengthened or shortened, the file cut
//! short). For every case: no panic, no hang (a per-case time limit), and when
//! the loader accepts the file, every number that the commands would print
//! from it (dynamics, static deflection, locked and unlocked modes, an LQR design; the
//! controllers' first outputs) is finite, or the call returned an error.
//!
//! Reproducible: case `i` of a file uses the seed `SEED + i`, and a failure
//! names the case, its mutations and the mutated text.

use flexarm_control::Measurement;
use flexarm_control::arm_design;
use flexarm_control::controllers::{ControllerChoice, Designs, cost_probe};
use flexarm_model::dynamics;
use flexarm_model::kinematics::DOF;
use flexarm_model::linearize::{self, LinearizeOptions, OperatingPoint};
use flexarm_model::{Model, RobotSpec, modal, robots};
use flexarm_study::experiment_file::ExperimentSettings;
use rand::{Rng, SeedableRng, rngs::StdRng};
use std::sync::mpsc::{self, RecvTimeoutError};
use std::time::Duration;

const SEED: u64 = 0x1994_0010;
const CASES_PER_FILE: u64 = 300;
/// Far above a case's cost (milliseconds); only a hang reaches it.
const CASE_LIMIT: Duration = Duration::from_secs(20);

/// What replaces a number: extremes, non-finite and malformed values.
const REPLACEMENTS: [&str; 10] = [
    "0", "-1", "1e300", "-1e300", "1e-300", "nan", "inf", "-inf", "\"x\"", "true",
];

/// One random edit of `text`, described for the failure report.
fn mutate(text: &str, rng: &mut StdRng) -> (String, String) {
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    let assignments: Vec<usize> = (0..lines.len()).filter(|&i| lines[i].contains(" = ")).collect();
    let arrays: Vec<usize> = (0..lines.len())
        .filter(|&i| lines[i].contains(" = [") && lines[i].ends_with(']'))
        .collect();
    if assignments.is_empty() {
        return (text.to_string(), "nothing left to mutate".into());
    }
    let pick = |rng: &mut StdRng, from: &[usize]| from[rng.random_range(0..from.len())];
    let what = match rng.random_range(0..7) {
        0 => {
            let i = rng.random_range(0..lines.len());
            format!("delete line {}: {}", i + 1, lines.remove(i))
        }
        1 => {
            let i = rng.random_range(0..lines.len());
            lines.insert(i, lines[i].clone());
            format!("duplicate line {}: {}", i + 1, lines[i])
        }
        2 => {
            let i = pick(rng, &assignments);
            let (key, value) = lines[i].split_once(" = ").unwrap();
            let numbers = number_spans(value);
            if numbers.is_empty() {
                return (lines.join("\n"), format!("line {} has no number", i + 1));
            }
            let (start, end) = numbers[rng.random_range(0..numbers.len())];
            let by = REPLACEMENTS[rng.random_range(0..REPLACEMENTS.len())];
            let changed = format!("{key} = {}{by}{}", &value[..start], &value[end..]);
            let what = format!("line {}: {} -> {changed}", i + 1, lines[i]);
            lines[i] = changed;
            what
        }
        3 if !arrays.is_empty() => {
            let i = pick(rng, &arrays);
            lines[i] = format!("{}, 1.0]", lines[i].trim_end_matches(']'));
            format!("lengthen line {}: {}", i + 1, lines[i])
        }
        4 if !arrays.is_empty() => {
            let i = pick(rng, &arrays);
            let (head, _) = lines[i].rsplit_once(", ").unwrap_or((&lines[i], ""));
            lines[i] = format!("{head}]");
            format!("shorten line {}: {}", i + 1, lines[i])
        }
        5 => {
            let (i, j) = (pick(rng, &assignments), pick(rng, &assignments));
            let (ki, vi) = lines[i]
                .split_once(" = ")
                .map(|(k, v)| (k.to_string(), v.to_string()))
                .unwrap();
            let (kj, vj) = lines[j]
                .split_once(" = ")
                .map(|(k, v)| (k.to_string(), v.to_string()))
                .unwrap();
            lines[i] = format!("{kj} = {vi}");
            lines[j] = format!("{ki} = {vj}");
            format!("swap the keys of lines {} and {}", i + 1, j + 1)
        }
        _ => {
            let joined = lines.join("\n");
            let mut cut = rng.random_range(0..=joined.len());
            while !joined.is_char_boundary(cut) {
                cut -= 1;
            }
            return (joined[..cut].to_string(), format!("truncate at byte {cut}"));
        }
    };
    (lines.join("\n") + "\n", what)
}

/// Byte ranges of the numbers in a value (`1.9`, `-0.03`, `3.6e-4`).
fn number_spans(value: &str) -> Vec<(usize, usize)> {
    let bytes = value.as_bytes();
    let mut spans = Vec::new();
    let mut i = 0;
    while i < bytes.len() {
        let starts = bytes[i].is_ascii_digit()
            || (bytes[i] == b'-' && bytes.get(i + 1).is_some_and(u8::is_ascii_digit));
        if starts && (i == 0 || !bytes[i - 1].is_ascii_alphanumeric()) {
            let start = i;
            i += 1;
            while i < bytes.len()
                && (bytes[i].is_ascii_alphanumeric() || matches!(bytes[i], b'.' | b'-' | b'+'))
            {
                i += 1;
            }
            spans.push((start, i));
        } else {
            i += 1;
        }
    }
    spans
}

/// `Err` naming the first non-finite number among `values`.
fn finite(what: &str, values: impl IntoIterator<Item = f64>) -> Result<(), String> {
    match values.into_iter().find(|v| !v.is_finite()) {
        Some(v) => Err(format!("{what} reported {v} with success")),
        None => Ok(()),
    }
}

/// The numbers `flexarm dynamics`, `modal [--locked]` and `lqr` would print for
/// an accepted robot file (errors are fine, non-finite numbers are not).
fn check_robot(text: &str) -> Result<(), String> {
    let Ok(spec) = RobotSpec::from_toml_str("fuzz.toml", text) else {
        return Ok(());
    };
    let Ok(model) = flexarm_model::compile(&spec) else {
        return Ok(());
    };
    let home = [0.0; DOF];
    let terms = dynamics::terms(&model, &home, &home);
    finite("the mass matrix at home", terms.mass_matrix.into_iter().flatten())?;
    finite("∂V/∂q at home", terms.potential_gradient)?;
    let theta = [0.0, 0.0, std::f64::consts::FRAC_PI_2];
    if let Some(deflection) = dynamics::static_deflection(&model, &theta) {
        finite("the static deflection", deflection)?;
    }
    let locked = LinearizeOptions {
        joints_locked: true,
        ..Default::default()
    };
    for options in [locked, LinearizeOptions::default()] {
        let at = OperatingPoint::StaticEquilibrium { theta };
        if let Ok(lin) = linearize::linearize(&model, at, options) {
            // A non-converging eigenvalue iteration is an error, not a hang.
            for mode in modal::modes(&lin).unwrap_or_default() {
                finite("a mode", [mode.frequency_hz, mode.damping_ratio])?;
                finite("a mode shape", mode.shape_magnitude)?;
            }
        }
    }
    let weights = (arm_design::THESIS_STATE_WEIGHTS, arm_design::THESIS_INPUT_WEIGHTS);
    if let Ok(design) = arm_design::lqr_at(
        &model,
        theta,
        LinearizeOptions::default(),
        &weights.0,
        &weights.1,
        None,
    ) {
        finite("the LQR gain", design.regulator.gain.iter().copied())?;
        finite(
            "the LQR's closed-loop poles",
            design
                .regulator
                .closed_loop_poles
                .iter()
                .flat_map(|p| [p.re, p.im]),
        )?;
    }
    Ok(())
}

/// For an accepted experiment file: `flexarm experiment --file` prints a file
/// that is accepted too, and the controllers that need no
/// gain schedule build (or refuse) and give finite first outputs.
fn check_experiment(text: &str, model: &Model) -> Result<(), String> {
    let Ok(settings) = ExperimentSettings::from_toml_str("fuzz.toml", text) else {
        return Ok(());
    };
    let printed = settings.to_toml_string();
    if let Err(e) = ExperimentSettings::from_toml_str("printed.toml", &printed) {
        return Err(format!("the printed settings are refused: {e}"));
    }
    let designs = Designs::with_settings(model, settings.controllers);
    for choice in [
        ControllerChoice::Pd,
        ControllerChoice::PdHigh,
        ControllerChoice::Lqr,
        ControllerChoice::Mrac,
    ] {
        let Ok(mut controller) = choice.build(&designs) else {
            continue;
        };
        let period = controller.sample_period_s();
        finite(&format!("{} sample period", choice.key()), [period])?;
        let (reference, stream): (_, Vec<Measurement>) = cost_probe(period, 20);
        controller.reset(&stream[0], &reference);
        let mut volts = [0.0; 3];
        for m in &stream {
            controller.update(m, &reference, &mut volts);
            finite(&format!("{} output", choice.key()), volts)?;
        }
    }
    Ok(())
}

/// Runs `check` in a thread: its panic or its not finishing within
/// [`CASE_LIMIT`] is a failure like a non-finite number.
fn run_case(check: impl FnOnce() -> Result<(), String> + Send + 'static) -> Result<(), String> {
    let (send, receive) = mpsc::channel();
    let worker = std::thread::spawn(move || {
        let _ = send.send(check());
    });
    match receive.recv_timeout(CASE_LIMIT) {
        Ok(outcome) => outcome,
        Err(RecvTimeoutError::Timeout) => Err(format!("no result within {CASE_LIMIT:?} (hang)")),
        Err(RecvTimeoutError::Disconnected) => {
            let payload = worker.join().expect_err("the worker ended without a result");
            let message = payload
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| payload.downcast_ref::<String>().cloned())
                .unwrap_or_default();
            Err(format!("panicked: {message}"))
        }
    }
}

/// Mutates `original` `CASES_PER_FILE` times (one or two edits each) and runs
/// `check` on every result; panics listing every failing case.
fn fuzz(
    file: &str,
    original: &str,
    check: impl Fn(String) -> Result<(), String> + Send + Sync + Clone + 'static,
) {
    let mut failures = Vec::new();
    for case in 0..CASES_PER_FILE {
        let seed = SEED + case;
        let mut rng = StdRng::seed_from_u64(seed);
        let (mut text, mut what) = mutate(original, &mut rng);
        if rng.random_bool(0.5) {
            let (again, second) = mutate(&text, &mut rng);
            (text, what) = (again, format!("{what}; then {second}"));
        }
        let check = check.clone();
        let mutated = text.clone();
        if let Err(reason) = run_case(move || check(mutated)) {
            let hang = reason.contains("hang");
            failures.push(format!(
                "{file} case {case} (seed {seed}): {what}\n  {reason}\n--- text ---\n{text}"
            ));
            if hang {
                break; // the hung thread keeps a core busy; stop here.
            }
        }
    }
    assert!(
        failures.is_empty(),
        "{} failing cases:\n{}",
        failures.len(),
        failures.join("\n\n")
    );
}

#[test]
fn mutated_robot_files_are_refused_or_give_finite_numbers() {
    fuzz("thesis.toml", robots::embedded_text("thesis").unwrap(), |text| {
        check_robot(&text)
    });
}

#[test]
fn mutated_experiment_files_are_refused_or_give_finite_numbers() {
    let model = robots::thesis();
    let printed = ExperimentSettings::thesis().to_toml_string();
    fuzz("experiment.toml", &printed, move |text| {
        check_experiment(&text, &model)
    });
}

/// The mutations reach the loaders' every outcome: some cases are accepted,
/// some refused (a fuzz test whose mutants all fail to parse tests nothing).
#[test]
fn mutations_both_pass_and_fail_the_loaders() {
    let robot = robots::embedded_text("thesis").unwrap();
    let (mut accepted, mut refused) = (0, 0);
    for case in 0..CASES_PER_FILE {
        let (text, _) = mutate(robot, &mut StdRng::seed_from_u64(SEED + case));
        match RobotSpec::from_toml_str("fuzz.toml", &text) {
            Ok(_) => accepted += 1,
            Err(_) => refused += 1,
        }
    }
    assert!(
        accepted >= CASES_PER_FILE / 10 && refused >= CASES_PER_FILE / 10,
        "{accepted} accepted, {refused} refused"
    );
}
