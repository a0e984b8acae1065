//! A recorded run replays exactly (issue 14 §2): the same controller on
//! the replay backend writes the recorded volts bit for bit; another
//! controller departs from them; the record is complete and names its end.

mod common;

use common::{rig, scratch, simulated};
use flexarm_control::controllers::{ControllerChoice, Designs};
use flexarm_control::shaping::command::Shaping;
use flexarm_model::robots;
use flexarm_rt::io::Converter;
use flexarm_rt::replay::ReplayHardware;
use flexarm_rt::runtime::{Controllers, Ending};
use flexarm_rt::session::run_recorded;
use flexarm_rt::sim_hardware::SimulatedBoards;
use std::sync::atomic::AtomicBool;

#[test]
fn a_recorded_run_replays_bit_for_bit() {
    let dir = scratch("replay");
    let boards = SimulatedBoards {
        accelerometer_adc: Converter::twelve_bit(5.0 * 9.81),
        dac: Converter::twelve_bit(10.0),
        ..SimulatedBoards::default()
    };
    let mut r = rig(ControllerChoice::GsLqr, boards, None);
    let settings = simulated(1.5);
    let stop = AtomicBool::new(false);
    let mut events = 0;
    let mut frames = 0;
    let live = run_recorded(
        &mut r.hardware,
        &mut r.controllers,
        &r.reference,
        &Shaping::None,
        &settings,
        Default::default(),
        &dir,
        &stop,
        &mut |_| events += 1,
        &mut |_| frames += 1,
    )
    .unwrap()
    .outcome;
    assert_eq!(live.ending, Ending::Finished);
    assert_eq!(frames as u64, live.cycles);
    assert!(events >= 4, "power-on, at home, start, finish: {events}");
    let text = std::fs::read_to_string(dir.join("frames.csv")).unwrap();
    assert!(
        text.lines().last().unwrap().starts_with("# end: 1501 cycles"),
        "{}",
        text.lines().last().unwrap()
    );

    let designs = Designs::new(&robots::thesis());
    for (choice, same) in [(ControllerChoice::GsLqr, true), (ControllerChoice::Lqr, false)] {
        let mut replay = ReplayHardware::open(&dir).unwrap();
        assert!(replay.complete());
        assert_eq!(replay.len() as u64, live.cycles);
        let mut controllers = Controllers {
            main: choice.build(&designs).unwrap(),
            fallback: ControllerChoice::fallback_pd(&designs, 1e-3).unwrap(),
        };
        let again = dir.join(format!("again-{}", choice.key()));
        std::fs::create_dir_all(&again).unwrap();
        let outcome = run_recorded(
            &mut replay,
            &mut controllers,
            &r.reference,
            &Shaping::None,
            &settings,
            Default::default(),
            &again,
            &stop,
            &mut |_| {},
            &mut |_| {},
        )
        .unwrap()
        .outcome;
        assert_eq!(outcome.cycles, live.cycles);
        let (mismatches, first) = replay.mismatches();
        match same {
            true => assert_eq!(mismatches, 0, "first at cycle {first:?}"),
            false => assert!(mismatches > 0 && first.is_some(), "{mismatches}"),
        }
        if same {
            // The replay's own record has the same frames (times, volts, readings).
            let strip = |t: &str| -> Vec<String> {
                t.lines()
                    .filter(|l| !l.starts_with('#'))
                    .map(|l| {
                        let cells: Vec<&str> = l.split(',').collect();
                        [&cells[..8], &cells[10..]].concat().join(",")
                    })
                    .collect()
            };
            let replayed = std::fs::read_to_string(again.join("frames.csv")).unwrap();
            let (a, b) = (strip(&replayed), strip(&text));
            assert_eq!(a.len(), b.len());
            if let Some(k) = (0..a.len()).find(|&k| a[k] != b[k]) {
                panic!("line {k} differs:\n{}\n{}", a[k], b[k]);
            }
        }
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A record cut short (the process killed) still opens: every whole line
/// replays, the half line is left out, and it is marked incomplete.
#[test]
fn a_record_cut_short_replays_up_to_its_last_whole_line() {
    let dir = scratch("cut");
    let mut r = rig(ControllerChoice::Pd, SimulatedBoards::default(), None);
    let stop = AtomicBool::new(false);
    run_recorded(
        &mut r.hardware,
        &mut r.controllers,
        &r.reference,
        &Shaping::None,
        &simulated(0.2),
        Default::default(),
        &dir,
        &stop,
        &mut |_| {},
        &mut |_| {},
    )
    .unwrap();
    let path = dir.join("frames.csv");
    let text = std::fs::read_to_string(&path).unwrap();
    let cut = text.len() * 2 / 3;
    std::fs::write(&path, &text[..cut]).unwrap();
    let whole_lines = text[..cut].matches('\n').count() - 1;
    let replay = ReplayHardware::open(&dir).unwrap();
    assert!(!replay.complete());
    assert_eq!(replay.len(), whole_lines);
    std::fs::remove_dir_all(&dir).unwrap();
}
