//! The thesis' experimental ordering of the controllers (§11.3), stated as
//! checkable claims and evaluated on a simulated comparison, so a report can
//! say where the simulation agrees and where it does not. Nothing here is
//! tuned: a claim that fails is reported as failing.
//!
//! Every comparison is of one quantity over the repeats of two cases. A
//! difference decides a claim only when it exceeds both twice the standard
//! error of the difference of the means (the run-to-run spread) and
//! [`RELATIVE_TOLERANCE`] of the larger mean; otherwise the claim is
//! "inconclusive", as it is when runs that did not settle leave the order
//! open. A claim that needs a controller, a payload or a measure the
//! comparison does not have is "cannot judge".

use crate::comparison::Comparison;
use crate::experiments::StandardTest;
use crate::metrics::{Measure, SETTLE_HOLD_S};
use flexarm_control::controllers::ControllerChoice;
use serde::{Deserialize, Serialize};
use std::borrow::Cow;

/// What the simulation says of a claim.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Verdict {
    Agrees,
    Disagrees,
    /// The differences are inside the spread or the tolerance, or unsettled runs leave them open.
    Inconclusive,
    /// A controller, payload or measure the claim needs is missing (not run, or the runs too short).
    CannotJudge,
}

impl Verdict {
    /// As the console and the report print it.
    pub fn text(self) -> &'static str {
        match self {
            Verdict::Agrees => "agrees",
            Verdict::Disagrees => "DISAGREES",
            Verdict::Inconclusive => "inconclusive",
            Verdict::CannotJudge => "cannot judge",
        }
    }
}

/// One statement of Chapter 11 and what the simulation says of it.
///
/// The thesis' text is borrowed (`Cow::Borrowed`); a claim read back from a
/// summary owns it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Claim {
    /// Where the thesis says it.
    pub source: Cow<'static, str>,
    pub statement: Cow<'static, str>,
    pub verdict: Verdict,
    /// The simulated numbers the verdict rests on.
    pub evidence: String,
}

/// Differences smaller than this fraction of the larger mean do not decide a
/// claim: the model's parameters are estimates (Table 3.4), and a few per cent
/// of a simulated measure says nothing about the order of the real controllers.
pub const RELATIVE_TOLERANCE: f64 = 0.05;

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

/// A quantity of one run: its value, or — for a settling time that had not
/// come — a lower bound on it.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Sample {
    value: f64,
    /// The true value is at least `value`.
    censored: bool,
}

/// A quantity over the repeats of one case; `Err` says why there is none.
type Samples = Result<Vec<Sample>, String>;

/// Σ |measure| over `keys`, per repeat of a case.
fn per_run(
    c: &Comparison,
    who: ControllerChoice,
    payload: f64,
    test: StandardTest,
    keys: &[&str],
) -> Samples {
    if !c.plan.controllers.contains(&who) || !c.plan.payload_deltas_kg.contains(&payload) {
        return Err(format!("{} at Δm = {payload} kg was not run", who.key()));
    }
    let columns: Vec<Vec<Measure>> = keys.iter().map(|k| c.samples(who, payload, test, k)).collect();
    let runs = columns.first().map_or(0, Vec::len);
    if runs == 0 {
        return Err(format!("no {} runs of {}", test_name(test), who.key()));
    }
    (0..runs)
        .map(|i| {
            let mut sample = Sample {
                value: 0.0,
                censored: false,
            };
            for (key, column) in keys.iter().zip(&columns) {
                match column[i] {
                    Measure::Value(v) => sample.value += v.abs(),
                    // It settles after observed − hold, if ever.
                    Measure::NotSettled { observed_s } => {
                        sample.value += (observed_s - SETTLE_HOLD_S).max(0.0);
                        sample.censored = true;
                    }
                    Measure::TooShort { .. } => {
                        return Err(format!("{key} of {} is n/a (the runs are too short)", who.key()));
                    }
                }
            }
            Ok(sample)
        })
        .collect()
}

fn test_name(test: StandardTest) -> &'static str {
    match test {
        StandardTest::Tracking => "tracking",
        StandardTest::Disturbance => "disturbance",
    }
}

/// How two quantities compare over their repeats.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Order {
    Less,
    Greater,
    /// Inside the spread or the tolerance, or left open by unsettled runs.
    Open,
}

fn mean_and_variance_of_mean(s: &[Sample]) -> (f64, f64) {
    let n = s.len() as f64;
    let mean = s.iter().map(|x| x.value).sum::<f64>() / n;
    let var = if s.len() > 1 {
        s.iter().map(|x| (x.value - mean).powi(2)).sum::<f64>() / (n - 1.0)
    } else {
        0.0
    };
    (mean, var / n)
}

/// Whether `a` is decisively smaller or larger than `b`.
fn order(a: &[Sample], b: &[Sample]) -> Order {
    let ((ma, va), (mb, vb)) = (mean_and_variance_of_mean(a), mean_and_variance_of_mean(b));
    let margin = (2.0 * (va + vb).sqrt()).max(RELATIVE_TOLERANCE * ma.abs().max(mb.abs()));
    let censored = |s: &[Sample]| s.iter().any(|x| x.censored);
    if (ma - mb).abs() <= margin {
        Order::Open
    } else if ma < mb {
        // a's lower bounds are below b: a's true values may not be.
        if censored(a) { Order::Open } else { Order::Less }
    } else if censored(b) {
        Order::Open
    } else {
        Order::Greater
    }
}

/// "6.94 ± 0.01 deg" over the repeats, with how many runs had not settled;
/// "– (why)" without a unit when there is no number.
fn describe(s: &Samples, unit: &str) -> String {
    match s {
        Err(why) => format!("– ({why})"),
        Ok(s) => {
            let (mean, var) = mean_and_variance_of_mean(s);
            let n = s.len() as f64;
            let std = (var * n).sqrt();
            let censored = s.iter().filter(|x| x.censored).count();
            let mut text = if s.len() > 1 {
                format!("{mean:.2} ± {std:.2}{unit}")
            } else {
                format!("{mean:.2}{unit}")
            };
            if censored > 0 {
                text = format!("≥ {text} ({censored} of {} not settled)", s.len());
            }
            text
        }
    }
}

/// The verdict on "`a` is smaller than `b`".
fn smaller(a: &Samples, b: &Samples) -> Verdict {
    match (a, b) {
        (Ok(a), Ok(b)) => match order(a, b) {
            Order::Less => Verdict::Agrees,
            Order::Greater => Verdict::Disagrees,
            Order::Open => Verdict::Inconclusive,
        },
        _ => Verdict::CannotJudge,
    }
}

/// All of several verdicts: disagrees if one does, agrees if all do.
fn all(verdicts: &[Verdict]) -> Verdict {
    if verdicts.is_empty() || verdicts.contains(&Verdict::CannotJudge) {
        Verdict::CannotJudge
    } else if verdicts.contains(&Verdict::Disagrees) {
        Verdict::Disagrees
    } else if verdicts.contains(&Verdict::Inconclusive) {
        Verdict::Inconclusive
    } else {
        Verdict::Agrees
    }
}

/// Per repeat, the mean relative change of the vibration measures from the
/// nominal to the heavier payload (repeat i of both payloads has the same
/// noise seed). `Err` with "cannot judge" when a case is missing, with
/// "inconclusive" when unsettled runs make the change unknown.
fn payload_sensitivity(c: &Comparison, who: ControllerChoice) -> Result<Vec<Sample>, (Verdict, String)> {
    let cannot = |why| (Verdict::CannotJudge, why);
    let mut total: Vec<Sample> = Vec::new();
    for &(test, key) in &VIBRATION_MEASURES {
        let a = per_run(c, who, NOMINAL, test, &[key]).map_err(cannot)?;
        let b = per_run(c, who, HEAVY, test, &[key]).map_err(cannot)?;
        if a.iter().chain(&b).any(|s| s.censored) {
            return Err((
                Verdict::Inconclusive,
                format!("{key} of {} did not settle in every run", who.key()),
            ));
        }
        let n = a.len().min(b.len());
        total.resize(
            n,
            Sample {
                value: 0.0,
                censored: false,
            },
        );
        for (i, t) in total.iter_mut().enumerate() {
            let change = (b[i].value - a[i].value).abs() / a[i].value.abs().max(1e-9);
            t.value += 100.0 * change / VIBRATION_MEASURES.len() as f64;
        }
    }
    Ok(total)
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

/// Each controller's rank (1 = best) averaged over the measures of
/// `RANKED_MEASURES` that every controller has at one payload, best first,
/// with the number of measures counted. On each measure a controller's rank
/// is 1 + the number of controllers decisively better than it (see
/// [`RELATIVE_TOLERANCE`]), so controllers within the spread share a rank.
pub fn mean_ranks(c: &Comparison, payload_delta_kg: f64) -> (Vec<(ControllerChoice, f64)>, usize) {
    let who = &c.plan.controllers;
    let mut total = vec![0.0; who.len()];
    let mut counted = 0usize;
    for &(test, key) in &RANKED_MEASURES {
        let samples: Result<Vec<Vec<Sample>>, String> = who
            .iter()
            .map(|&k| per_run(c, k, payload_delta_kg, test, &[key]))
            .collect();
        let Ok(samples) = samples else { continue };
        counted += 1;
        for (i, v) in samples.iter().enumerate() {
            total[i] += 1.0 + samples.iter().filter(|o| order(o, v) == Order::Less).count() as f64;
        }
    }
    let mut ranks: Vec<(ControllerChoice, f64)> = who
        .iter()
        .zip(total)
        .map(|(&k, t)| (k, t / counted.max(1) as f64))
        .collect();
    ranks.sort_by(|a, b| a.1.total_cmp(&b.1));
    (ranks, counted)
}

/// The claims of §11.3.1-11.3.2 on `comparison`.
pub fn evaluate(comparison: &Comparison) -> Vec<Claim> {
    use ControllerChoice::{GsLqr, InvGs, Mrac, Pd, PdHigh};
    use StandardTest::{Disturbance, Tracking};
    let c = comparison;
    let max_errors = ["theta1_max_deg", "theta2_max_deg", "theta3_max_deg"];
    let settling = ["settle_y_s", "settle_z_s"];
    let energy = ["energy_y_mm2", "energy_z_mm2"];
    let mut claims = Vec::new();

    let (hi, lo) = (
        per_run(c, PdHigh, NOMINAL, Tracking, &max_errors),
        per_run(c, Pd, NOMINAL, Tracking, &max_errors),
    );
    claims.push(Claim {
        source: "§11.3.1".into(),
        statement: "The high-gain PD has the best joint tracking of the two PD sets".into(),
        verdict: smaller(&hi, &lo),
        evidence: format!(
            "Σ|θ max| pd-high {} vs pd {}",
            describe(&hi, " deg"),
            describe(&lo, " deg")
        ),
    });
    let (hi, lo) = (
        per_run(c, PdHigh, NOMINAL, Tracking, &settling),
        per_run(c, Pd, NOMINAL, Tracking, &settling),
    );
    claims.push(Claim {
        source: "§11.3.1".into(),
        statement:
            "The low-gain PD has better vibrational performance (shorter settling) than the high-gain PD"
                .into(),
        verdict: smaller(&lo, &hi),
        evidence: format!(
            "T_y + T_z pd {} vs pd-high {}",
            describe(&lo, " s"),
            describe(&hi, " s")
        ),
    });
    let gs = per_run(c, GsLqr, NOMINAL, Tracking, &["settle_y_s"]);
    let others: Vec<(ControllerChoice, Samples)> = c
        .plan
        .controllers
        .iter()
        .filter(|&&o| o != GsLqr)
        .map(|&o| (o, per_run(c, o, NOMINAL, Tracking, &["settle_y_s"])))
        .collect();
    let versus: Vec<Verdict> = others.iter().map(|(_, o)| smaller(&gs, o)).collect();
    claims.push(Claim {
        source: "§11.3.1".into(),
        statement: "GS-LQR damps the vertical vibration best at the nominal payload".into(),
        verdict: if others.is_empty() {
            Verdict::CannotJudge
        } else {
            all(&versus)
        },
        evidence: format!(
            "T_y gs-lqr {}; {}",
            describe(&gs, " s"),
            others
                .iter()
                .map(|(o, v)| format!("{} {}", o.key(), describe(v, " s")))
                .collect::<Vec<_>>()
                .join(", ")
        ),
    });
    let z = |p| per_run(c, GsLqr, p, Tracking, &["delta_z_max_mm"]);
    let tz = |p| per_run(c, GsLqr, p, Tracking, &["settle_z_s"]);
    claims.push(Claim {
        source: "§11.3.1, §11.3.2".into(),
        statement: "GS-LQR deteriorates in the horizontal direction with +0.5 kg".into(),
        verdict: all(&[smaller(&z(NOMINAL), &z(HEAVY)), smaller(&tz(NOMINAL), &tz(HEAVY))]),
        evidence: format!(
            "gs-lqr δz max {} → {}, T_z {} → {}",
            describe(&z(NOMINAL), " mm"),
            describe(&z(HEAVY), " mm"),
            describe(&tz(NOMINAL), " s"),
            describe(&tz(HEAVY), " s")
        ),
    });
    let gs = payload_sensitivity(c, GsLqr);
    let adaptive = [Mrac, InvGs].map(|a| (a, payload_sensitivity(c, a)));
    let missing: Vec<Verdict> = std::iter::once(&gs)
        .chain(adaptive.iter().map(|(_, s)| s))
        .filter_map(|s| s.as_ref().err().map(|e| e.0))
        .collect();
    let as_samples = |s: &Result<Vec<Sample>, (Verdict, String)>| -> Samples { s.clone().map_err(|e| e.1) };
    claims.push(Claim {
        source: "§11.3.1, §11.3.2".into(),
        statement: "MRAC and INV-GS keep their performance with +0.5 kg better than GS-LQR".into(),
        verdict: if missing.contains(&Verdict::CannotJudge) {
            Verdict::CannotJudge
        } else if !missing.is_empty() {
            Verdict::Inconclusive
        } else {
            all(&adaptive
                .each_ref()
                .map(|(_, s)| smaller(&as_samples(s), &as_samples(&gs))))
        },
        evidence: format!(
            "mean relative change of the vibration measures per repeat: gs-lqr {}; {}",
            describe(&as_samples(&gs), " %"),
            adaptive
                .iter()
                .map(|(a, s)| format!("{} {}", a.key(), describe(&as_samples(s), " %")))
                .collect::<Vec<_>>()
                .join(", ")
        ),
    });
    let pd = per_run(c, Pd, NOMINAL, Disturbance, &energy);
    let non_collocated: Vec<(ControllerChoice, Samples)> = c
        .plan
        .controllers
        .iter()
        .filter(|o| o.uses_accelerometers())
        .map(|&o| (o, per_run(c, o, NOMINAL, Disturbance, &energy)))
        .collect();
    let versus: Vec<Verdict> = non_collocated.iter().map(|(_, e)| smaller(e, &pd)).collect();
    claims.push(Claim {
        source: "§11.3.2, Table 11.3".into(),
        statement: "The non-collocated controllers remove the end-point vibration energy faster than PD"
            .into(),
        verdict: all(&versus),
        evidence: format!(
            "E_y + E_z pd {}; {}",
            describe(&pd, " mm²·s"),
            non_collocated
                .iter()
                .map(|(o, e)| format!("{} {}", o.key(), describe(e, " mm²·s")))
                .collect::<Vec<_>>()
                .join(", ")
        ),
    });
    let best_two = |p: f64| -> Verdict {
        let (ranks, counted) = mean_ranks(c, p);
        let present = [Mrac, InvGs].iter().all(|a| c.plan.controllers.contains(a))
            && c.plan.payload_deltas_kg.contains(&p)
            && ranks.len() > 2
            && counted > 0;
        if !present {
            return Verdict::CannotJudge;
        }
        let rank = |adaptive: bool| {
            ranks
                .iter()
                .filter(move |(k, _)| [Mrac, InvGs].contains(k) == adaptive)
                .map(|r| r.1)
        };
        let worst_adaptive = rank(true).fold(f64::NEG_INFINITY, f64::max);
        let best_other = rank(false).fold(f64::INFINITY, f64::min);
        match worst_adaptive.total_cmp(&best_other) {
            std::cmp::Ordering::Less => Verdict::Agrees,
            std::cmp::Ordering::Greater => Verdict::Disagrees,
            std::cmp::Ordering::Equal => Verdict::Inconclusive,
        }
    };
    let ranks_text = |p: f64| {
        let (ranks, counted) = mean_ranks(c, p);
        format!(
            "Δm {p:.1} ({counted} measures): {}",
            ranks
                .iter()
                .map(|(k, r)| format!("{} {r:.2}", k.key()))
                .collect::<Vec<_>>()
                .join(", ")
        )
    };
    claims.push(Claim {
        source: "§11.3.1".into(),
        statement: "MRAC and INV-GS have the best performance overall".into(),
        verdict: all(&[best_two(NOMINAL), best_two(HEAVY)]),
        evidence: format!(
            "mean rank over the measures of Tables 11.2-11.3, ties within the spread shared: {}; {}",
            ranks_text(NOMINAL),
            ranks_text(HEAVY)
        ),
    });
    claims
}

#[cfg(test)]
mod tests;
