//! The controller's estimate in the frames (issue 15 §3): GS-LQR's
//! estimated coordinates follow the true plant's, PD carries none, the
//! estimate columns of frames.csv are the frames' own numbers, and a
//! record written before them (no estimate columns) still replays.

mod common;

use common::{recorded, rig, scratch, simulated};
use flexarm_control::controllers::ControllerChoice;
use flexarm_model::robots;
use flexarm_rt::hardware::ArmHardware;
use flexarm_rt::replay::ReplayHardware;
use flexarm_rt::runtime::{Frame, MAX_ESTIMATES};
use flexarm_rt::safety::SafetyState;
use flexarm_rt::sim_hardware::SimulatedBoards;

fn correlation(a: &[f64], b: &[f64]) -> f64 {
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    let (ma, mb) = (mean(a), mean(b));
    let (mut ab, mut aa, mut bb) = (0.0, 0.0, 0.0);
    for (x, y) in a.iter().zip(b) {
        ab += (x - ma) * (y - mb);
        aa += (x - ma) * (x - ma);
        bb += (y - mb) * (y - mb);
    }
    ab / (aa * bb).sqrt()
}

/// GS-LQR on the standard manoeuvre (3 s, the manoeuvre ends at 1 s):
/// every running frame carries the 7 coordinates; the estimated joint
/// angles are the encoders' (its estimator takes them as they are) and so
/// within one encoder count of the true ones. From 2 s on (the 1 Hz
/// high-pass, time constant 0.16 s, settled from the quasi-static
/// deflection of the motion) each estimated deflection is within 1 mm of
/// the true one: the static sag the controller adds (3-5 cm, the nominal
/// model's, the plant's own here) is right, and what remains is the
/// vibration estimate's error (measured: at most 0.19, 0.34, 0.23, 0.63 mm
/// for δ2y, δ2z, δ3y, δ3z). The residual vibration is out of the vertical
/// plane (true rms 0.49 mm in δ2z and 0.93 mm in δ3z, against 0.04 and
/// 0.08 mm in δ2y and δ3y, below the estimate's own 0.08-0.10 mm rms
/// error), and there the estimate follows it: correlation above 0.85
/// (measured 0.92; eq 8.15 on band-passed readings leads the first mode by
/// ~21°, which alone caps it at cos 21° = 0.93).
#[test]
fn gs_lqr_frames_carry_an_estimate_that_tracks_the_plant() {
    let r = rig(ControllerChoice::GsLqr, SimulatedBoards::default(), None);
    let mut controllers = r.controllers;
    let mut hardware = common::Watched::new(r.hardware);
    hardware.q_at_read = Some(Vec::with_capacity(4000));
    let (_, frames) = common::run(
        &mut hardware,
        &mut controllers,
        &r.reference,
        &simulated(3.0),
        8192,
    );
    let count = hardware.inner.info().encoder_rad_per_count.clone();
    let running: Vec<&Frame> = frames
        .iter()
        .filter(|f| f.state == SafetyState::Running)
        .collect();
    assert!(running.len() >= 2999, "{}", running.len());
    let mut after: [(Vec<f64>, Vec<f64>); 4] = Default::default();
    for f in &running {
        let q = f.estimated_coordinates();
        assert_eq!(q.len(), 7, "cycle {}", f.cycle);
        let truth = &hardware.q_at_read.as_ref().unwrap()[f.cycle as usize];
        for j in 0..3 {
            assert_eq!(q[j].to_bits(), f.angles_rad[j].to_bits(), "cycle {}", f.cycle);
            assert!(
                (q[j] - truth[j]).abs() <= count[j] * 1.0001,
                "cycle {} joint {j}",
                f.cycle
            );
        }
        if f.time_s >= 2.0 {
            for i in 0..4 {
                let (e, t) = (q[3 + i], truth[3 + i]);
                after[i].0.push(e);
                after[i].1.push(t);
            }
        }
    }
    for (i, (estimated, true_m)) in after.iter().enumerate() {
        let max_m = estimated
            .iter()
            .zip(true_m)
            .fold(0.0f64, |m, (e, t)| m.max((e - t).abs()));
        let r = correlation(estimated, true_m);
        eprintln!("deflection {i}: max error {max_m:.2e} m, correlation {r:.3}");
        assert!(max_m < 1e-3, "deflection {i}: {max_m} m");
        if i % 2 == 1 {
            assert!(r > 0.85, "deflection {i} (z): correlation {r}");
        }
    }
}

/// PD estimates nothing: its frames carry no coordinates, and its record
/// has no estimate columns.
#[test]
fn pd_frames_carry_no_estimate() {
    let mut r = rig(ControllerChoice::Pd, SimulatedBoards::default(), None);
    let (_, frames) = common::run(
        &mut r.hardware,
        &mut r.controllers,
        &r.reference,
        &simulated(0.5),
        4096,
    );
    assert!(frames.len() > 2000);
    assert!(frames.iter().all(|f| f.estimate_count == 0));
    assert_eq!(r.controllers.estimate_columns(), 0);
}

/// frames.csv of a GS-LQR run ends each line with the frame's 7
/// estimates (shortest round-trip decimals: the same bits back); with
/// those columns cut off, as records were written before them (the header
/// of `FramesCsv::new(info, 0)`), the record replays with the same controller
/// writing the recorded volts bit for bit, and a header naming a column
/// that is not an estimate is refused, naming it.
#[test]
fn estimate_columns_are_the_frames_and_old_records_replay() {
    let dir = scratch("estimates");
    let mut r = rig(ControllerChoice::GsLqr, SimulatedBoards::default(), None);
    let mut frames = Vec::new();
    let settings = simulated(1.0);
    recorded(
        &mut r.hardware,
        &mut r.controllers,
        &r.reference,
        &settings,
        &dir,
        &mut |f| frames.push(*f),
    );
    let text = std::fs::read_to_string(dir.join("frames.csv")).unwrap();
    let header = text.lines().next().unwrap();
    let names: Vec<&str> = header.split(',').collect();
    let arm_columns = names.len() - 7;
    let expected: Vec<String> = (0..7).map(|i| format!("estimated_q_{i}")).collect();
    assert_eq!(names[arm_columns..], expected);
    let info = r.hardware.info().clone();
    assert_eq!(
        flexarm_rt::recorder::FramesCsv::new(&info, 0).header().trim_end(),
        names[..arm_columns].join(",")
    );
    let lines: Vec<&str> = text.lines().skip(1).filter(|l| !l.starts_with('#')).collect();
    assert_eq!(lines.len(), frames.len());
    for (line, frame) in lines.iter().zip(&frames) {
        let cells: Vec<&str> = line.split(',').collect();
        // A cycle no controller ran (ready, finished) leaves its cells empty.
        let written: Vec<u64> = cells[arm_columns..]
            .iter()
            .filter(|c| !c.is_empty())
            .map(|c| c.parse::<f64>().unwrap().to_bits())
            .collect();
        let carried: Vec<u64> = frame
            .estimated_coordinates()
            .iter()
            .map(|q| q.to_bits())
            .collect();
        assert_eq!(written, carried, "cycle {}", frame.cycle);
    }

    // The same record without the estimate columns: the old format.
    let old: String = text
        .lines()
        .map(|l| match l.starts_with('#') {
            true => format!("{l}\n"),
            false => format!(
                "{}\n",
                l.split(',').take(arm_columns).collect::<Vec<_>>().join(",")
            ),
        })
        .collect();
    std::fs::write(dir.join("frames.csv"), &old).unwrap();
    let mut replay = ReplayHardware::open(&dir).unwrap();
    assert!(replay.complete());
    assert_eq!(replay.len(), frames.len());
    let designs = flexarm_control::controllers::Designs::new(&robots::thesis());
    let mut controllers = flexarm_rt::runtime::Controllers {
        main: ControllerChoice::GsLqr.build(&designs).unwrap(),
        fallback: ControllerChoice::fallback_pd(&designs, 1e-3).unwrap(),
    };
    let again = dir.join("again");
    std::fs::create_dir_all(&again).unwrap();
    recorded(
        &mut replay,
        &mut controllers,
        &r.reference,
        &settings,
        &again,
        &mut |_| {},
    );
    assert_eq!(replay.mismatches(), (0, None));
    // The replay's own record has the estimates again.
    let replayed = std::fs::read_to_string(again.join("frames.csv")).unwrap();
    assert!(replayed.lines().next().unwrap().ends_with(",estimated_q_6"));

    let bad_header = old.replacen('\n', ",volts_extra\n", 1);
    std::fs::write(dir.join("frames.csv"), bad_header).unwrap();
    let err = ReplayHardware::open(&dir).unwrap_err().to_string();
    assert!(
        err.contains("volts_extra") && err.contains("frames.csv:1"),
        "{err}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Every embedded arm's coordinates fit a frame, so an arm LQR or Kalman
/// observer on any of them has its estimate carried.
#[test]
fn every_embedded_arm_fits_the_frames_estimates() {
    for name in robots::names().chain(robots::flexible_names()) {
        let arm = robots::embedded_arm(name).unwrap().unwrap();
        let n = arm.dims().coordinates;
        assert!(n <= MAX_ESTIMATES, "{name}: {n} coordinates");
    }
}
