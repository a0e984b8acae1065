//! The tuning of §6.5 on problems with a known answer: a robot whose
//! frequencies are the targets, started from other rigidities.

use flexarm_ident::tune::file::{THESIS_SECTION_6_5, TuneFile};
use flexarm_ident::tune::lm::{LmOptions, Termination};
use flexarm_ident::tune::{model_frequencies, rms_error_percent, tune};
use flexarm_model::arm_modal::Hold;
use flexarm_model::robots;

/// Targets: the frequencies of robot `truth` (ranks 1-2 in both planes at
/// three configurations) as a tuning file fitting `keys` within [lo, hi].
fn file_from_truth(truth: &str, keys: &[(&str, f64, f64)]) -> TuneFile {
    let mut text = String::new();
    for (key, lo, hi) in keys {
        text += &format!("[[parameter]]\nkey = \"{key}\"\nlower = {lo}\nupper = {hi}\n\n");
    }
    let table: toml::Table = robots::embedded_text(truth).unwrap().parse().unwrap();
    for theta in [[0.0, 0.0, 0.0], [0.0, 45.0, 90.0], [10.0, 20.0, -60.0]] {
        for plane in ["in-plane", "out-of-plane"] {
            for rank in [1, 2] {
                let probe = format!(
                    "[[parameter]]\nkey = \"gravity_m_s2\"\nlower = 1\nupper = 20\n[[target]]\nlabel = \"x\"\n\
                     theta_deg = {theta:?}\nplane = \"{plane}\"\nrank = {rank}\nmeasured_hz = 1.0\n"
                );
                let target = &TuneFile::from_toml_str("probe", &probe).unwrap().target;
                let hz = model_frequencies(truth, &table, &Hold::Locked, target).unwrap()[0].model_hz;
                text += &format!(
                    "[[target]]\nlabel = \"{plane} {rank} at {theta:?}\"\ntheta_deg = {theta:?}\n\
                     plane = \"{plane}\"\nrank = {rank}\nmeasured_hz = {hz:e}\n\n"
                );
            }
        }
    }
    TuneFile::from_toml_str("generated", &text).unwrap()
}

/// The thesis arm's identified rigidities (Table 6.1) recovered from its own
/// frequencies, starting from the estimated ones, to 1e-6; the joint
/// inertias, which a locked test cannot see, get resolution 0 and stay put.
#[test]
fn recovers_the_rigidities_that_made_the_frequencies() {
    let keys = [
        ("link2.bending_rigidity_n_m2", 500.0, 2000.0),
        ("link3.bending_rigidity_n_m2", 80.0, 400.0),
        ("link2.torsional_rigidity_n_m2", 400.0, 1800.0),
        ("joints.elbow.inertia_kg_m2", 0.5, 3.0),
    ];
    let file = file_from_truth("thesis", &keys);
    let start = robots::embedded_text("thesis")
        .unwrap()
        .replace("bending_rigidity_n_m2 = 890.0", "bending_rigidity_n_m2 = 1107.0")
        .replace("bending_rigidity_n_m2 = 140.0", "bending_rigidity_n_m2 = 202.2")
        .replace(
            "torsional_rigidity_n_m2 = 721.0",
            "torsional_rigidity_n_m2 = 873.4",
        );
    let tuning = tune("start", &start, &file, LmOptions::default(), &mut |_| {}).unwrap();
    let fitted: Vec<f64> = tuning.parameters.iter().map(|p| p.fitted).collect();
    for (got, truth) in fitted.iter().zip([890.0, 140.0, 721.0, 1.4]) {
        approx::assert_relative_eq!(*got, truth, max_relative = 1e-6);
    }
    let resolution: Vec<f64> = tuning.parameters.iter().map(|p| p.resolution).collect();
    assert!(
        resolution[..3].iter().all(|r| (r - 1.0).abs() < 1e-9),
        "{resolution:?}"
    );
    assert!(resolution[3].abs() < 1e-9, "{resolution:?}");
    assert!(tuning.parameters[3].standard_error_percent.is_none());
    assert!(rms_error_percent(&tuning.targets_fitted) < 1e-5);
    assert_eq!(tuning.determined_combinations, 3);
    assert_ne!(tuning.termination, Termination::EvaluationCap);
}

/// The reduced model has one bending rigidity per link and no torsion of
/// the forearm (eqs 6.23-6.24 eliminate it): GJ of link 3 has resolution 0,
/// and the measured split between the vertical and horizontal modes of the
/// straight arm (2.32 vs 2.59 Hz, Table 6.2) cannot be reached — the two
/// stay equal within 1 %, whatever the nine parameters do.
#[test]
fn the_thesis_tuning_meets_the_limits_of_the_reduced_model() {
    let file = TuneFile::from_toml_str("thesis-6-5", THESIS_SECTION_6_5).unwrap();
    let text = robots::embedded_text("thesis-estimated").unwrap();
    let tuning = tune("thesis-estimated", text, &file, LmOptions::default(), &mut |_| {}).unwrap();
    let by_key = |k: &str| tuning.parameters.iter().find(|p| p.key == k).unwrap();
    assert!(by_key("link3.torsional_rigidity_n_m2").resolution < 1e-9);
    for joint in ["base", "shoulder", "elbow"] {
        let p = by_key(&format!("joints.{joint}.inertia_kg_m2"));
        // Moved by finite-difference noise only.
        assert!(
            p.resolution < 1e-9 && (p.fitted / p.start - 1.0).abs() < 1e-5,
            "{p:?}"
        );
    }
    let f: Vec<f64> = tuning.targets_fitted.iter().map(|m| m.model_hz).collect();
    assert!(
        (f[0] - f[1]).abs() < 0.01 * f[0] && (f[2] - f[3]).abs() < 0.01 * f[2],
        "{f:?}"
    );
    // Were each pair equal, the least relative error would be that of the
    // best common value f = (1/a + 1/b)/(1/a² + 1/b²) of each measured pair;
    // the fit ends at that floor, within what the pairs' residual split (under
    // 1 %) allows (from +46 % and more at the start).
    let floor: f64 = [(2.32, 2.59), (7.0, 7.68)]
        .iter()
        .map(|&(a, b): &(f64, f64)| {
            let f = (1.0 / a + 1.0 / b) / (1.0 / (a * a) + 1.0 / (b * b));
            ((f - a) / a * 100.0).powi(2) + ((f - b) / b * 100.0).powi(2)
        })
        .sum::<f64>()
        / 4.0;
    let rms = rms_error_percent(&tuning.targets_fitted);
    assert!(rms_error_percent(&tuning.targets_start) > 40.0);
    assert!(
        (rms / floor.sqrt() - 1.0).abs() < 0.03,
        "{rms} vs floor {}",
        floor.sqrt()
    );
}
