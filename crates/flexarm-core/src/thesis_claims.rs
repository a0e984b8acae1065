//! The thesis' experimental ordering of the controllers (§11.3), stated as
//! checkable claims and evaluated on a simulated comparison, so a report can
//! say where the simulation agrees and where it does not. Nothing here is
//! tuned: a claim that fails is reported as failing.

use crate::comparison::Comparison;
use crate::controllers::ControllerChoice;
use crate::experiments::{DISTURBANCE_TIME_S, Experiment, STANDARD_RISE_TIME_S, StandardTest};
use serde::Serialize;

/// One statement of Chapter 11 and what the simulation says of it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Claim {
    /// Where the thesis says it.
    pub source: &'static str,
    pub statement: &'static str,
    /// `None` when the comparison lacks a controller or payload the claim needs.
    pub holds: Option<bool>,
    /// The simulated numbers the verdict rests on.
    pub evidence: String,
}

const NOMINAL: f64 = 0.0;
const HEAVY: f64 = 0.5;
/// Measures of residual vibration after the manoeuvre (Table 11.2) and of
/// disturbance rejection (Table 11.3) that the payload claims compare.
const VIBRATION_MEASURES: [(StandardTest, &str); 6] = [
    (StandardTest::Tracking, "delta_y_max_mm"),
    (StandardTest::Tracking, "delta_z_max_mm"),
    (StandardTest::Tracking, "settle_y_s"),
    (StandardTest::Tracking, "settle_z_s"),
    (StandardTest::Disturbance, "energy_y_mm2"),
    (StandardTest::Disturbance, "energy_z_mm2"),
];

/// Mean of a measure, a run that never settled counting as the whole window
/// (a lower bound on its settling time).
fn mean(c: &Comparison, who: ControllerChoice, payload: f64, test: StandardTest, key: &str) -> Option<f64> {
    if !c.plan.controllers.contains(&who) || !c.plan.payload_deltas_kg.contains(&payload) {
        return None;
    }
    let mut run = Experiment::new(test, who);
    run.duration_s = c.plan.duration_s;
    let observed_from = match test {
        StandardTest::Tracking => STANDARD_RISE_TIME_S,
        StandardTest::Disturbance => DISTURBANCE_TIME_S,
    };
    let window = run.duration() - observed_from;
    let values: Vec<f64> = c
        .samples(who, payload, test, key)
        .into_iter()
        .map(|v| if v.is_nan() { window } else { v })
        .collect();
    (!values.is_empty()).then(|| values.iter().sum::<f64>() / values.len() as f64)
}

fn sum_of(
    c: &Comparison,
    who: ControllerChoice,
    payload: f64,
    test: StandardTest,
    keys: &[&str],
) -> Option<f64> {
    keys.iter()
        .map(|k| mean(c, who, payload, test, k).map(f64::abs))
        .sum()
}

/// Mean relative change of the vibration measures from the nominal to the heavier payload.
fn payload_sensitivity(c: &Comparison, who: ControllerChoice) -> Option<f64> {
    let changes: Option<Vec<f64>> = VIBRATION_MEASURES
        .iter()
        .map(|&(test, key)| {
            let (a, b) = (mean(c, who, NOMINAL, test, key)?, mean(c, who, HEAVY, test, key)?);
            Some((b - a).abs() / a.abs().max(1e-9))
        })
        .collect();
    changes.map(|v| v.iter().sum::<f64>() / v.len() as f64)
}

/// Every measure of Tables 11.2 and 11.3 that ranks the controllers (smaller
/// magnitude is better; the first peak after the impulse is the disturbance's,
/// not the controller's, and is left out).
const RANKED_MEASURES: [(StandardTest, &str); 14] = [
    (StandardTest::Tracking, "theta1_ss_deg"),
    (StandardTest::Tracking, "theta2_ss_deg"),
    (StandardTest::Tracking, "theta3_ss_deg"),
    (StandardTest::Tracking, "theta1_max_deg"),
    (StandardTest::Tracking, "theta2_max_deg"),
    (StandardTest::Tracking, "theta3_max_deg"),
    (StandardTest::Tracking, "delta_y_max_mm"),
    (StandardTest::Tracking, "delta_z_max_mm"),
    (StandardTest::Tracking, "settle_y_s"),
    (StandardTest::Tracking, "settle_z_s"),
    (StandardTest::Disturbance, "energy_y_mm2"),
    (StandardTest::Disturbance, "energy_z_mm2"),
    (StandardTest::Disturbance, "settle_y_s"),
    (StandardTest::Disturbance, "settle_z_s"),
];

/// Each controller's rank (1 = best) averaged over `RANKED_MEASURES` at one
/// payload, best first; ties share the better rank.
pub fn mean_ranks(c: &Comparison, payload_delta_kg: f64) -> Vec<(ControllerChoice, f64)> {
    let who = &c.plan.controllers;
    let mut total = vec![0.0; who.len()];
    let mut counted = 0usize;
    for &(test, key) in &RANKED_MEASURES {
        let values: Option<Vec<f64>> = who
            .iter()
            .map(|&k| mean(c, k, payload_delta_kg, test, key).map(f64::abs))
            .collect();
        let Some(values) = values else { continue };
        counted += 1;
        for (i, v) in values.iter().enumerate() {
            total[i] += 1.0 + values.iter().filter(|o| *o < v).count() as f64;
        }
    }
    let mut ranks: Vec<(ControllerChoice, f64)> = who
        .iter()
        .zip(total)
        .map(|(&k, t)| (k, t / counted.max(1) as f64))
        .collect();
    ranks.sort_by(|a, b| a.1.total_cmp(&b.1));
    ranks
}

/// The claims of §11.3.1-11.3.2 on `comparison`.
pub fn evaluate(comparison: &Comparison) -> Vec<Claim> {
    use ControllerChoice::{GsLqr, Pd, PdHigh};
    use StandardTest::{Disturbance, Tracking};
    let c = comparison;
    let max_errors = ["theta1_max_deg", "theta2_max_deg", "theta3_max_deg"];
    let settling = ["settle_y_s", "settle_z_s"];
    let energy = ["energy_y_mm2", "energy_z_mm2"];
    let mut claims = Vec::new();

    let (hi, lo) = (
        sum_of(c, PdHigh, NOMINAL, Tracking, &max_errors),
        sum_of(c, Pd, NOMINAL, Tracking, &max_errors),
    );
    claims.push(Claim {
        source: "§11.3.1",
        statement: "The high-gain PD has the best joint tracking of the two PD sets",
        holds: hi.zip(lo).map(|(h, l)| h < l),
        evidence: format!("Σ|θ max| pd-high {} deg vs pd {} deg", fmt(hi), fmt(lo)),
    });
    let (hi, lo) = (
        sum_of(c, PdHigh, NOMINAL, Tracking, &settling),
        sum_of(c, Pd, NOMINAL, Tracking, &settling),
    );
    claims.push(Claim {
        source: "§11.3.1",
        statement: "The low-gain PD has better vibrational performance (shorter settling) than the high-gain PD",
        holds: hi.zip(lo).map(|(h, l)| l < h),
        evidence: format!("T_y + T_z pd {} s vs pd-high {} s", fmt(lo), fmt(hi)),
    });
    let gs = mean(c, GsLqr, NOMINAL, Tracking, "settle_y_s");
    let others: Vec<(ControllerChoice, f64)> = c
        .plan
        .controllers
        .iter()
        .filter(|&&o| o != GsLqr)
        .filter_map(|&o| Some((o, mean(c, o, NOMINAL, Tracking, "settle_y_s")?)))
        .collect();
    claims.push(Claim {
        source: "§11.3.1",
        statement: "GS-LQR damps the vertical vibration best at the nominal payload",
        holds: gs.map(|g| others.iter().all(|(_, o)| g <= *o)),
        evidence: format!(
            "T_y gs-lqr {} s; {}",
            fmt(gs),
            others
                .iter()
                .map(|(o, v)| format!("{} {v:.2} s", o.key()))
                .collect::<Vec<_>>()
                .join(", ")
        ),
    });
    let z = |p| sum_of(c, GsLqr, p, Tracking, &["delta_z_max_mm"]);
    let tz = |p| mean(c, GsLqr, p, Tracking, "settle_z_s");
    claims.push(Claim {
        source: "§11.3.1, §11.3.2",
        statement: "GS-LQR deteriorates in the horizontal direction with +0.5 kg",
        holds: z(NOMINAL)
            .zip(z(HEAVY))
            .zip(tz(NOMINAL).zip(tz(HEAVY)))
            .map(|((z0, z1), (t0, t1))| z1 > z0 && t1 > t0),
        evidence: format!(
            "gs-lqr δz max {} → {} mm, T_z {} → {} s",
            fmt(z(NOMINAL)),
            fmt(z(HEAVY)),
            fmt(tz(NOMINAL)),
            fmt(tz(HEAVY))
        ),
    });
    let adaptive: Vec<ControllerChoice> = ["mrac", "inv-gs"]
        .iter()
        .filter_map(|k| ControllerChoice::from_key(k))
        .collect();
    let gs = payload_sensitivity(c, GsLqr);
    let sens: Vec<(ControllerChoice, Option<f64>)> =
        adaptive.iter().map(|&a| (a, payload_sensitivity(c, a))).collect();
    claims.push(Claim {
        source: "§11.3.1, §11.3.2",
        statement: "MRAC and INV-GS keep their performance with +0.5 kg better than GS-LQR",
        holds: (!sens.is_empty())
            .then_some(())
            .and(gs)
            .and_then(|g| {
                sens.iter()
                    .map(|(_, s)| s.map(|s| s < g))
                    .collect::<Option<Vec<bool>>>()
            })
            .map(|v| v.iter().all(|b| *b)),
        evidence: format!(
            "mean relative change of the vibration measures: gs-lqr {}; {}",
            pct(gs),
            sens.iter()
                .map(|(a, s)| format!("{} {}", a.key(), pct(*s)))
                .collect::<Vec<_>>()
                .join(", ")
        ),
    });
    let pd = sum_of(c, Pd, NOMINAL, Disturbance, &energy);
    let non_collocated: Vec<(ControllerChoice, Option<f64>)> = c
        .plan
        .controllers
        .iter()
        .filter(|o| o.uses_accelerometers())
        .map(|&o| (o, sum_of(c, o, NOMINAL, Disturbance, &energy)))
        .collect();
    claims.push(Claim {
        source: "§11.3.2, Table 11.3",
        statement: "The non-collocated controllers remove the end-point vibration energy faster than PD",
        holds: pd.and_then(|p| {
            (!non_collocated.is_empty()).then(|| non_collocated.iter().all(|(_, e)| e.is_some_and(|e| e < p)))
        }),
        evidence: format!(
            "E_y + E_z pd {} mm²·s; {}",
            fmt(pd),
            non_collocated
                .iter()
                .map(|(o, e)| format!("{} {}", o.key(), fmt(*e)))
                .collect::<Vec<_>>()
                .join(", ")
        ),
    });
    let best_two = |p: f64| -> Option<bool> {
        let ranks = mean_ranks(c, p);
        let adaptive: Vec<ControllerChoice> = ["mrac", "inv-gs"]
            .iter()
            .filter_map(|k| ControllerChoice::from_key(k))
            .collect();
        let present = adaptive.iter().all(|a| c.plan.controllers.contains(a))
            && c.plan.payload_deltas_kg.contains(&p)
            && ranks.len() > 2;
        present.then(|| ranks.iter().take(2).all(|(k, _)| adaptive.contains(k)))
    };
    let describe = |p: f64| {
        mean_ranks(c, p)
            .iter()
            .map(|(k, r)| format!("{} {r:.1}", k.key()))
            .collect::<Vec<_>>()
            .join(", ")
    };
    claims.push(Claim {
        source: "§11.3.1",
        statement: "MRAC and INV-GS have the best performance overall",
        holds: best_two(NOMINAL).zip(best_two(HEAVY)).map(|(a, b)| a && b),
        evidence: format!(
            "mean rank over the 14 measures of Tables 11.2-11.3: Δm 0.0: {}; Δm 0.5: {}",
            describe(NOMINAL),
            describe(HEAVY)
        ),
    });
    claims
}

fn fmt(v: Option<f64>) -> String {
    v.map_or("–".into(), |v| format!("{v:.2}"))
}

fn pct(v: Option<f64>) -> String {
    v.map_or("–".into(), |v| format!("{:.0} %", 100.0 * v))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::comparison::{Case, CaseResult, ComparisonPlan};
    use crate::experiments::Measures;
    use crate::metrics::{DisturbanceMeasures, TrackingMeasures};

    fn tracking(
        controller: ControllerChoice,
        payload_delta_kg: f64,
        delta_z_mm: f64,
        t_z: f64,
    ) -> CaseResult {
        CaseResult {
            case: Case {
                controller,
                payload_delta_kg,
                test: StandardTest::Tracking,
                repeat: 0,
            },
            seed: 1,
            measures: Measures::Tracking(TrackingMeasures {
                steady_state_error_deg: [0.0; 3],
                max_tracking_error_deg: [1.0; 3],
                max_deflection_mm: [1.0, delta_z_mm],
                settling_time_s: [Some(1.0), Some(t_z)],
            }),
            log: None,
        }
    }

    fn disturbance(controller: ControllerChoice, energy: f64) -> CaseResult {
        CaseResult {
            case: Case {
                controller,
                payload_delta_kg: NOMINAL,
                test: StandardTest::Disturbance,
                repeat: 0,
            },
            seed: 1,
            measures: Measures::Disturbance(DisturbanceMeasures {
                energy_mm2_s: [energy; 2],
                settling_time_s: [None; 2],
                peak_deflection_mm: [1.0; 2],
            }),
            log: None,
        }
    }

    fn verdict(claims: &[Claim], fragment: &str) -> Option<bool> {
        claims
            .iter()
            .find(|c| c.statement.contains(fragment))
            .unwrap()
            .holds
    }

    /// Verdicts follow the numbers: a GS-LQR that vibrates more horizontally
    /// with the payload confirms the thesis, one that vibrates less refutes it;
    /// a claim about controllers that did not run has no verdict.
    #[test]
    fn verdicts_follow_the_numbers() {
        let plan = ComparisonPlan {
            controllers: vec![ControllerChoice::Pd, ControllerChoice::GsLqr],
            ..ComparisonPlan::thesis()
        };
        let comparison = |heavy_z: f64| Comparison {
            plan: plan.clone(),
            results: vec![
                tracking(ControllerChoice::GsLqr, NOMINAL, 3.0, 4.0),
                tracking(ControllerChoice::GsLqr, HEAVY, heavy_z, heavy_z + 1.0),
                disturbance(ControllerChoice::Pd, 100.0),
                disturbance(ControllerChoice::GsLqr, 40.0),
            ],
        };
        let worse = evaluate(&comparison(6.0));
        assert_eq!(verdict(&worse, "deteriorates in the horizontal"), Some(true));
        assert_eq!(verdict(&worse, "energy faster than PD"), Some(true));
        let better = evaluate(&comparison(2.0));
        assert_eq!(verdict(&better, "deteriorates in the horizontal"), Some(false));
        assert_eq!(verdict(&better, "high-gain PD has the best"), None);
    }

    /// Ranks count how many controllers beat each one on each measure.
    #[test]
    fn mean_ranks_count_the_better_controllers() {
        let plan = ComparisonPlan {
            controllers: vec![ControllerChoice::Pd, ControllerChoice::GsLqr],
            ..ComparisonPlan::thesis()
        };
        let c = Comparison {
            plan,
            results: vec![
                tracking(ControllerChoice::Pd, NOMINAL, 3.0, 4.0),
                tracking(ControllerChoice::GsLqr, NOMINAL, 2.0, 5.0),
                disturbance(ControllerChoice::Pd, 100.0),
                disturbance(ControllerChoice::GsLqr, 40.0),
            ],
        };
        // Tracking: equal on 8 measures (both rank 1), GS-LQR better on δz, worse on T_z;
        // disturbance: GS-LQR better on both energies, equal on the two (unsettled) times.
        let ranks = mean_ranks(&c, NOMINAL);
        assert_eq!(ranks[0].0, ControllerChoice::GsLqr);
        approx::assert_abs_diff_eq!(ranks[0].1, 15.0 / 14.0, epsilon = 1e-12);
        approx::assert_abs_diff_eq!(ranks[1].1, 17.0 / 14.0, epsilon = 1e-12);
    }
}
