use super::*;
use crate::comparison::{Case, CaseResult, ComparisonPlan};
use crate::experiments::Measures;
use crate::metrics::{DisturbanceMeasures, TrackingMeasures};

const V: fn(f64) -> Measure = Measure::Value;

fn tracking(
    controller: ControllerChoice,
    payload_delta_kg: f64,
    repeat: usize,
    delta_z_mm: f64,
    t_z: Measure,
) -> CaseResult {
    CaseResult {
        case: Case {
            controller,
            payload_delta_kg,
            test: StandardTest::Tracking,
            repeat,
        },
        seed: 1,
        measures: Measures::Tracking(TrackingMeasures {
            steady_state_error_deg: vec![V(0.0); 3],
            max_tracking_error_deg: vec![V(1.0); 3],
            max_deflection_mm: [V(1.0), V(delta_z_mm)],
            settling_time_s: [V(1.0), t_z],
        }),
        log: None,
    }
}

fn disturbance(controller: ControllerChoice, repeat: usize, energy: f64) -> CaseResult {
    CaseResult {
        case: Case {
            controller,
            payload_delta_kg: NOMINAL,
            test: StandardTest::Disturbance,
            repeat,
        },
        seed: 1,
        measures: Measures::Disturbance(DisturbanceMeasures {
            energy_mm2_s: [V(energy); 2],
            settling_time_s: [Measure::NotSettled { observed_s: 10.0 }; 2],
            peak_deflection_mm: [V(1.0); 2],
        }),
        log: None,
    }
}

fn plan(controllers: &[ControllerChoice]) -> ComparisonPlan {
    ComparisonPlan {
        controllers: controllers.to_vec(),
        ..ComparisonPlan::thesis()
    }
}

fn verdict(claims: &[Claim], fragment: &str) -> Verdict {
    claims
        .iter()
        .find(|c| c.statement.contains(fragment))
        .unwrap()
        .verdict
}

/// Verdicts follow the numbers: a GS-LQR that vibrates more horizontally
/// with the payload confirms the thesis, one that vibrates less refutes it;
/// a claim about controllers that did not run cannot be judged.
#[test]
fn verdicts_follow_the_numbers() {
    let comparison = |heavy_z: f64| Comparison {
        plan: plan(&[ControllerChoice::Pd, ControllerChoice::GsLqr]),
        results: vec![
            tracking(ControllerChoice::GsLqr, NOMINAL, 0, 3.0, V(4.0)),
            tracking(ControllerChoice::GsLqr, HEAVY, 0, heavy_z, V(heavy_z + 1.0)),
            disturbance(ControllerChoice::Pd, 0, 100.0),
            disturbance(ControllerChoice::GsLqr, 0, 40.0),
        ],
    };
    let worse = evaluate(&comparison(6.0));
    assert_eq!(verdict(&worse, "deteriorates in the horizontal"), Verdict::Agrees);
    assert_eq!(verdict(&worse, "energy faster than PD"), Verdict::Agrees);
    let better = evaluate(&comparison(2.0));
    assert_eq!(
        verdict(&better, "deteriorates in the horizontal"),
        Verdict::Disagrees
    );
    assert_eq!(
        verdict(&better, "high-gain PD has the best"),
        Verdict::CannotJudge
    );
}

/// A tie, or a difference under the stated tolerance, is not agreement.
#[test]
fn a_tie_or_a_difference_under_the_tolerance_is_inconclusive() {
    for heavy_z in [3.0, 3.0 * (1.0 + 0.9 * RELATIVE_TOLERANCE)] {
        let c = Comparison {
            plan: plan(&[ControllerChoice::GsLqr]),
            results: vec![
                tracking(ControllerChoice::GsLqr, NOMINAL, 0, 3.0, V(4.0)),
                tracking(ControllerChoice::GsLqr, HEAVY, 0, heavy_z, V(6.0)),
            ],
        };
        assert_eq!(
            verdict(&evaluate(&c), "deteriorates in the horizontal"),
            Verdict::Inconclusive,
            "δz {heavy_z}"
        );
    }
}

/// A difference of means larger than the tolerance but inside twice the
/// standard error of the repeats is inconclusive; the same means with a
/// small spread decide the claim.
#[test]
fn a_difference_inside_the_run_to_run_spread_is_inconclusive() {
    let case = |spread: f64| {
        let mut results = Vec::new();
        for (i, d) in [-1.0, 1.0, -1.0, 1.0].iter().enumerate() {
            // Means 40 and 50 of E_y + E_z per run, halves of each.
            results.push(disturbance(ControllerChoice::GsLqr, i, 20.0 + d * spread));
            results.push(disturbance(ControllerChoice::Pd, i, 25.0 - d * spread));
        }
        Comparison {
            plan: plan(&[ControllerChoice::Pd, ControllerChoice::GsLqr]),
            results,
        }
    };
    // Per-run sums: 40 ± 2·spread and 50 ∓ 2·spread; the standard error of
    // the difference is 2·spread·sqrt(4/3)·sqrt(2/4) ≈ 1.63·spread.
    assert_eq!(
        verdict(&evaluate(&case(4.0)), "energy faster than PD"),
        Verdict::Inconclusive
    );
    assert_eq!(
        verdict(&evaluate(&case(0.5)), "energy faster than PD"),
        Verdict::Agrees
    );
}

/// Runs that did not settle are lower bounds: they confirm "the other
/// settles first" and leave "this one settles first" open.
#[test]
fn unsettled_runs_are_lower_bounds_in_the_claims() {
    let c = |heavy_t: Measure| Comparison {
        plan: plan(&[ControllerChoice::GsLqr]),
        results: vec![
            tracking(ControllerChoice::GsLqr, NOMINAL, 0, 3.0, V(1.0)),
            tracking(ControllerChoice::GsLqr, HEAVY, 0, 6.0, heavy_t),
        ],
    };
    let heavy_never = c(Measure::NotSettled { observed_s: 9.0 });
    assert_eq!(
        verdict(&evaluate(&heavy_never), "deteriorates in the horizontal"),
        Verdict::Agrees
    );
    let light_never = Comparison {
        plan: plan(&[ControllerChoice::GsLqr]),
        results: vec![
            tracking(
                ControllerChoice::GsLqr,
                NOMINAL,
                0,
                3.0,
                Measure::NotSettled { observed_s: 9.0 },
            ),
            tracking(ControllerChoice::GsLqr, HEAVY, 0, 6.0, V(9.5)),
        ],
    };
    assert_eq!(
        verdict(&evaluate(&light_never), "deteriorates in the horizontal"),
        Verdict::Inconclusive
    );
    let too_short = c(Measure::TooShort {
        needed_until_s: 1.5,
        record_ends_s: 0.8,
    });
    assert_eq!(
        verdict(&evaluate(&too_short), "deteriorates in the horizontal"),
        Verdict::CannotJudge
    );
}

/// Ranks count how many controllers are decisively better on each measure.
#[test]
fn mean_ranks_count_the_decisively_better_controllers() {
    let c = Comparison {
        plan: plan(&[ControllerChoice::Pd, ControllerChoice::GsLqr]),
        results: vec![
            tracking(ControllerChoice::Pd, NOMINAL, 0, 3.0, V(4.0)),
            tracking(ControllerChoice::GsLqr, NOMINAL, 0, 2.0, V(5.0)),
            disturbance(ControllerChoice::Pd, 0, 100.0),
            disturbance(ControllerChoice::GsLqr, 0, 40.0),
        ],
    };
    // Tracking: equal on 8 measures (both rank 1), GS-LQR better on δz, worse on T_z;
    // disturbance: GS-LQR better on both energies, the unsettled times open (both rank 1).
    let (ranks, counted) = mean_ranks(&c, NOMINAL);
    assert_eq!(counted, 14);
    assert_eq!(ranks[0].0, ControllerChoice::GsLqr);
    approx::assert_abs_diff_eq!(ranks[0].1, 15.0 / 14.0, epsilon = 1e-12);
    approx::assert_abs_diff_eq!(ranks[1].1, 17.0 / 14.0, epsilon = 1e-12);
}
