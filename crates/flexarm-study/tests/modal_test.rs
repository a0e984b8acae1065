//! The virtual modal test of §5.1 on the simulated arm gives back the
//! plant's own joint-locked modes (`arm_modal::held_modes`, from the arm's
//! linearisation: another path than the time simulation and the FRFs).

use flexarm_ident::modal::mac::{complex_shape, mac};
use flexarm_model::arm::ArmModel;
use flexarm_model::arm_modal::{ArmMode, Hold, held_modes};
use flexarm_model::modal::Plane;
use flexarm_model::robots;
use flexarm_study::modal_test::{
    Analysis, Excitation, FoundMode, ModalTest, ModalTestError, identify_modes, run_modal_test,
};
use std::sync::Arc;

/// The thesis arm with 2 % modal damping on each plane's two modes, which
/// 40 s segments resolve (a half-power band of 5 lines at 3 Hz); the
/// thesis' own 0.18 % would need segments of several minutes.
fn damped_thesis() -> Arc<dyn ArmModel> {
    let text = robots::embedded_text("thesis").unwrap();
    let measured =
        "in_plane_damping_ratios = [0.0068, 0.014]\nout_of_plane_damping_ratios = [0.0018, 0.0127]";
    assert!(text.contains(measured));
    let damped = text.replace(
        measured,
        "in_plane_damping_ratios = [0.02, 0.02]\nout_of_plane_damping_ratios = [0.02, 0.02]",
    );
    robots::arm_from_toml_str("damped", &damped).unwrap()
}

/// H1 FRFs of `segment_s` segments (a hammer's: one blow each), LSCF over
/// 1-30 Hz at orders 2-40, a pole counted when stable at 8 consecutive orders.
fn analysis(segment_s: f64, impacts: bool) -> Analysis {
    Analysis {
        segment_s,
        impacts,
        band_hz: [1.0, 30.0],
        orders: [2, 40],
        consecutive: 8,
    }
}

/// The bent arm of Tables 5.4-5.5 (shoulder 45°, elbow 90°).
fn bent() -> Vec<f64> {
    vec![0.0, 45f64.to_radians(), 90f64.to_radians()]
}

fn shaker_test(direction: [f64; 2]) -> ModalTest {
    ModalTest {
        theta_rad: bent(),
        hold: Hold::Locked,
        excitation: Excitation::Random { rms_force_n: 2.0 },
        force_link: 1,
        force_direction: direction,
        duration_s: 400.0,
        sample_rate_hz: 200.0,
        snr_db: Some(40.0),
        seed: 1,
    }
}

/// What the four tip accelerometers read in a mode: the readings of q̈ = ψ
/// at rest, less those at rest (gravity).
fn sensor_shape(arm: &dyn ArmModel, mode: &ArmMode) -> Vec<f64> {
    let n = arm.dims().coordinates;
    let mut q = vec![0.0; n];
    arm.rest_configuration(&bent(), &mut q);
    let (mut moving, mut still) = (vec![0.0; 4], vec![0.0; 4]);
    arm.tip_specific_force(&q, &vec![0.0; n], &mode.shape, &mut moving);
    arm.tip_specific_force(&q, &vec![0.0; n], &vec![0.0; n], &mut still);
    moving.iter().zip(&still).map(|(a, b)| a - b).collect()
}

/// Runs `test_along(direction)` pushing in the arm's plane (y) and out of
/// it (z), and checks that each finds its plane's locked modes below the
/// band's top (the vertical plane is a plane of symmetry, so each test sees
/// one plane's): frequency within 0.1 %, damping within 3 %, and the
/// accelerometers' shape with a MAC of 0.99 against the plant's.
fn assert_each_plane_found(test_along: impl Fn([f64; 2]) -> ModalTest, analysis: &Analysis) {
    let arm = damped_thesis();
    let truth = held_modes(&*arm, &bent(), &Hold::Locked).unwrap();
    for (direction, plane) in [([1.0, 0.0], Plane::InPlane), ([0.0, 1.0], Plane::OutOfPlane)] {
        let record = run_modal_test(arm.clone(), &test_along(direction), &mut |_| {}).unwrap();
        let found = identify_modes(&record, analysis).unwrap();
        let expected: Vec<&ArmMode> = truth
            .iter()
            .filter(|m| m.plane == plane && m.frequency_hz < analysis.band_hz[1])
            .collect();
        assert_eq!(found.len(), expected.len(), "{plane:?}: {found:?}");
        for (mode, seen) in expected.iter().zip(&found) {
            let FoundMode {
                frequency_hz,
                damping_ratio,
                shape,
            } = seen;
            println!(
                "{plane:?} {:.4} Hz {:.4} → {frequency_hz:.4} Hz {damping_ratio:.4}",
                mode.frequency_hz, mode.damping_ratio
            );
            assert!(
                (frequency_hz / mode.frequency_hz - 1.0).abs() < 1e-3,
                "{mode:?} {seen:?}"
            );
            assert!(
                (damping_ratio / mode.damping_ratio - 1.0).abs() < 0.03,
                "{mode:?} {seen:?}"
            );
            let agreement = mac(shape, &complex_shape(&sensor_shape(&*arm, mode)));
            assert!(agreement >= 0.99, "MAC {agreement}");
        }
    }
}

/// A white-noise shaker at the end point of the braked bent arm (400 s at
/// 200 Hz, 40 dB noise floor) finds each plane's locked modes (measured:
/// 0.003-0.02 % and 0.1-1.9 %).
#[test]
fn a_shaker_test_under_brakes_finds_the_locked_modes() {
    assert_each_plane_found(shaker_test, &analysis(40.0, false));
}

/// Hammer blows at the bent arm's elbow (a 10 ms half-sine of 50 N every
/// 40 s for 400 s): each 40 s segment holds one blow and its response,
/// which has died away (e^−15 for the slowest mode) by the next, so the
/// segments need no window; each plane's locked modes come out as from the
/// shaker (measured: within 0.003 % and 0.7 %).
#[test]
fn hammer_blows_at_the_elbow_find_the_locked_modes() {
    let hammer = |direction| ModalTest {
        excitation: Excitation::Hammer {
            peak_force_n: 50.0,
            pulse_s: 0.01,
            interval_s: 40.0,
        },
        force_link: 0,
        ..shaker_test(direction)
    };
    assert_each_plane_found(hammer, &analysis(40.0, true));
}

/// Fig 5.1: "there is no difference between the FRF with low-gains PD and
/// the brakes locked". The same shaker test with the joints held by the
/// thesis' low PD gains instead of the brakes: the shaker's torques about
/// the joints stay below the friction's breakaway, so the joints stick and
/// the modes found are the locked ones, to the same tolerances. Without
/// friction the gains would hold the arm otherwise: the linear PD-held modes
/// below 30 Hz are 3.29, 4.09, 7.87 and 9.73 Hz against the locked 3.25,
/// 3.25, 5.74 and 6.56 (the free joints' flexible modes lie above the
/// clamped ones, as a pinned beam's do), so the test tells the two apart.
#[test]
fn a_low_gain_pd_hold_gives_the_locked_modes_as_in_fig_5_1() {
    let pd = |direction| ModalTest {
        hold: Hold::Pd {
            kp_v_per_rad: vec![2.6, 4.5, 2.8],
            kd_v_s_per_rad: vec![2.08, 3.6, 2.24],
        },
        ..shaker_test(direction)
    };
    assert_each_plane_found(pd, &analysis(40.0, false));
    // Without friction the same gains would hold the arm otherwise (the
    // linear PD-held modes): the test tells sticking from holding.
    let arm = damped_thesis();
    let below_30 = |hold: &Hold| -> Vec<f64> {
        held_modes(&*arm, &bent(), hold)
            .unwrap()
            .iter()
            .map(|m| m.frequency_hz)
            .filter(|f| *f < 30.0)
            .collect()
    };
    let (locked, held) = (below_30(&Hold::Locked), below_30(&pd([1.0, 0.0]).hold));
    println!("locked {locked:.4?} Hz, PD-held without friction {held:.4?} Hz");
    let moved = locked
        .iter()
        .any(|l| held.iter().all(|h| (h / l - 1.0).abs() > 0.01));
    assert!(moved || held.len() != locked.len(), "{held:?} against {locked:?}");
}

/// Settings a test cannot run with are refused with the key, and a force at
/// a link the arm does not sense with the sensed links' count.
#[test]
fn impossible_tests_are_refused() {
    let arm = damped_thesis();
    let cases = [
        (
            ModalTest {
                sample_rate_hz: 1e9,
                ..shaker_test([1.0, 0.0])
            },
            "sample_rate_hz",
        ),
        (
            ModalTest {
                duration_s: 1e6,
                ..shaker_test([1.0, 0.0])
            },
            "duration_s",
        ),
        (
            ModalTest {
                force_direction: [0.0, 0.0],
                ..shaker_test([1.0, 0.0])
            },
            "force_direction",
        ),
        (
            ModalTest {
                excitation: Excitation::Hammer {
                    peak_force_n: 50.0,
                    pulse_s: 20.0,
                    interval_s: 10.0,
                },
                ..shaker_test([1.0, 0.0])
            },
            "pulse_s",
        ),
    ];
    for (test, key) in cases {
        let err = run_modal_test(arm.clone(), &test, &mut |_| {}).unwrap_err();
        assert!(
            matches!(err, ModalTestError::Setting { key: k, .. } if k == key),
            "{err}"
        );
    }
    let err = run_modal_test(
        arm,
        &ModalTest {
            force_link: 5,
            ..shaker_test([1.0, 0.0])
        },
        &mut |_| {},
    )
    .unwrap_err();
    assert!(err.to_string().contains("2 sensed links"), "{err}");
}
