//! Where the reduced model stops describing the arm: the links' deflections
//! must stay small against their length.
//!
//! The model of Chapter 6 (the assumed-modes beams of Chapter 4 reduced to a
//! tip deflection per plane, eq 6.3) is linear in the deflections: the
//! stiffness is that of a Bernoulli-Euler cantilever, the rotations of the
//! link tips are first order (2R_e2 = I + skew φ2, eq 4.22), and the beams'
//! axial shortening is left out. For a tip-loaded cantilever of length L and
//! tip deflection w the tip slope is 1.5 w/L and the shortening about
//! 0.6 w²/L, so at w/L = 10 % the slope is 0.15 rad, the first-order rotation
//! errs by about φ²/2 ≈ 1 % and the tip's neglected shortening is 0.6 % of L;
//! both grow with the square of w/L. The thesis arm sags by a few percent.
//! Beyond [`VALIDITY_RATIO`] the model's numbers (frequencies, gains,
//! simulated vibration) no longer describe any real arm, however normal they
//! look: flexarm says so.

use crate::sim::RunLog;
use flexarm_model::arm::{ArmModel, SensedLink};
use flexarm_model::dynamics;
use flexarm_model::joint_limits::JOINT_NAMES;
use flexarm_model::model::Model;
use thiserror::Error;

/// Largest link deflection, as a fraction of the link's flexible length,
/// within which the linear-deflection model is taken as valid (module docs).
pub const VALIDITY_RATIO: f64 = 0.10;

/// Points per joint of the shoulder × elbow grid of [`largest_static`]: over
/// the thesis' ranges 5° × 7.5°, with the horizontal links (θ2 = 0, θ2 + θ3 = 0)
/// on the grid; elsewhere a grid point misses the largest sag by under 1 %
/// (it varies as the cosine of the link's angle).
const GRID_POINTS: usize = 25;

/// The largest deflection of one link and where it was found.
#[derive(Debug, Clone, PartialEq)]
pub struct LinkDeflection {
    /// The link's key in its robot file: `link2` (upper arm) or `link3`
    /// (forearm) of a reduced-model file, `arm.joints[i].link` of an
    /// assumed-modes one.
    pub link: String,
    /// The robot-file key(s) of its bending rigidity, for the hint.
    pub rigidity_key: String,
    /// |δ| over both bending planes (m).
    pub deflection_m: f64,
    /// The link's flexible length (m), the beam span δ is measured against.
    pub flexible_length_m: f64,
    /// Where: the joint angles of a static deflection, or the time in a run.
    pub at: String,
}

impl LinkDeflection {
    /// Deflection over flexible length.
    pub fn ratio(&self) -> f64 {
        self.deflection_m / self.flexible_length_m
    }
}

/// A deflection beyond the small-deflection model's validity.
#[derive(Debug, Clone, PartialEq, Error)]
#[error(
    "{what}: {link} deflects {deflection_m:.4} m, {percent:.0} % of its flexible length \
     {flexible_length_m} m ({at}), beyond the small-deflection model's validity of about \
     {limit_percent:.0} % (docs/robot-file.md): the results do not describe a real arm; \
     check {rigidity_key}, the masses and gravity",
    link = .largest.link,
    rigidity_key = .largest.rigidity_key,
    deflection_m = .largest.deflection_m,
    flexible_length_m = .largest.flexible_length_m,
    at = .largest.at,
    percent = 100.0 * .largest.ratio(),
    limit_percent = 100.0 * VALIDITY_RATIO
)]
pub struct BeyondSmallDeflection {
    /// What deflected: the static sag of a robot, or a run.
    pub what: String,
    pub largest: LinkDeflection,
}

/// Largest of `samples` per link, by ratio, from [y, z] per sensed link
/// (the thesis arm: [δ2y, δ2z, δ3y, δ3z]); `links`: each sensed link's keys
/// and flexible length ([`ArmModel::sensed_links`]).
fn largest<D: AsRef<[f64]>, I: Iterator<Item = (D, String)>>(
    links: Vec<SensedLink>,
    samples: I,
) -> Vec<LinkDeflection> {
    let mut best: Vec<LinkDeflection> = links
        .into_iter()
        .map(|l| LinkDeflection {
            link: l.key,
            rigidity_key: l.rigidity_key,
            deflection_m: 0.0,
            flexible_length_m: l.flexible_length_m,
            at: String::new(),
        })
        .collect();
    for (delta, at) in samples {
        let delta = delta.as_ref();
        for (b, yz) in best.iter_mut().zip(delta.chunks_exact(2)) {
            let d = yz[0].hypot(yz[1]);
            // A NaN deflection is the largest of all: it cannot be trusted either.
            if d.is_nan() || d > b.deflection_m {
                b.deflection_m = d;
                b.at.clone_from(&at);
            }
        }
    }
    best
}

fn check(what: &str, largest: Vec<LinkDeflection>) -> Result<(), BeyondSmallDeflection> {
    match largest
        .into_iter()
        .find(|l| l.ratio().is_nan() || l.ratio() > VALIDITY_RATIO)
    {
        Some(largest) => Err(BeyondSmallDeflection {
            what: what.to_string(),
            largest,
        }),
        None => Ok(()),
    }
}

/// The largest static (gravity) deflection of each link over a shoulder ×
/// elbow grid spanning the robot's joint ranges (the base angle changes no
/// deflection, docs/conventions.md §1).
pub fn largest_static(model: &Model) -> Vec<LinkDeflection> {
    let grid = |j: usize| -> Vec<f64> {
        let (lo, hi) = (model.joints[j].lower_limit_rad, model.joints[j].upper_limit_rad);
        (0..GRID_POINTS)
            .map(|i| lo + (hi - lo) * i as f64 / (GRID_POINTS - 1) as f64)
            .collect()
    };
    let (shoulder, elbow) = (grid(1), grid(2));
    let samples = shoulder.iter().flat_map(|&s| {
        elbow.iter().filter_map(move |&e| {
            let delta = dynamics::static_deflection(model, &[0.0, s, e])?;
            let at = format!(
                "at {} {:.1}°, {} {:.1}°",
                JOINT_NAMES[1],
                s.to_degrees(),
                JOINT_NAMES[2],
                e.to_degrees()
            );
            Some((delta, at))
        })
    });
    largest(model.sensed_links(), samples)
}

/// `Err` when a link's static deflection somewhere in the joint ranges is
/// beyond [`VALIDITY_RATIO`] of its flexible length.
pub fn check_static(model: &Model) -> Result<(), BeyondSmallDeflection> {
    check(
        &format!("robot {:?}, static deflection under gravity", model.name),
        largest_static(model),
    )
}

/// `Err` when a link's deflection in the logged run exceeds [`VALIDITY_RATIO`]
/// of its flexible length (`model`: the plant that ran).
pub fn check_run(arm: &dyn ArmModel, log: &RunLog) -> Result<(), BeyondSmallDeflection> {
    let samples = log
        .rows
        .iter()
        .map(|r| (&r.deflections_m, format!("at t = {:.3} s", r.time_s)));
    check(
        &format!("robot {:?}, largest deflection in the run", arm.name()),
        largest(arm.sensed_links(), samples),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use flexarm_model::robot::RobotSpec;
    use flexarm_model::robots;

    /// The thesis arm sags a few centimetres: the forearm's own largest
    /// deflection δ3 is the tip-loaded cantilever's
    /// m3 g L³/(3EI) = 1.9·9.81·0.635³/(3·140) = 11.4 mm (eq 6.23's condensed
    /// stiffness 3EI/L³), to within the second-order effect of the upper arm's
    /// tip rotation φ2 (≈ 0.03 rad, φ²/2 ≈ 5e-4) on the forearm's direction.
    #[test]
    fn thesis_arm_is_well_inside_and_its_forearm_sag_is_the_cantilevers() {
        let model = robots::thesis();
        let [upper, forearm]: [LinkDeflection; 2] = largest_static(&model).try_into().unwrap();
        let expected = 1.9 * 9.81 * 0.635f64.powi(3) / (3.0 * 140.0);
        approx::assert_relative_eq!(forearm.deflection_m, expected, max_relative = 1e-3);
        assert!(forearm.at.contains("elbow"), "{}", forearm.at);
        assert!(upper.ratio() < VALIDITY_RATIO && forearm.ratio() < VALIDITY_RATIO);
        assert!(check_static(&model).is_ok());
    }

    /// A forearm of EI = 0.5 N·m² sags m3 g L³/(3EI) = 3.18 m (to φ2's second
    /// order, as above): refused, naming the link, its length and the key to
    /// look at.
    #[test]
    fn a_limp_forearm_is_beyond_the_model() {
        let text = robots::embedded_text("thesis").unwrap().replacen(
            "bending_rigidity_n_m2 = 140.0",
            "bending_rigidity_n_m2 = 0.5",
            1,
        );
        let model = flexarm_model::compile(&RobotSpec::from_toml_str("limp.toml", &text).unwrap()).unwrap();
        let err = check_static(&model).unwrap_err();
        let expected = 1.9 * 9.81 * 0.635f64.powi(3) / (3.0 * 0.5);
        assert_eq!(err.largest.link, "link3");
        approx::assert_relative_eq!(err.largest.deflection_m, expected, max_relative = 1e-3);
        let text = err.to_string();
        for part in [
            "link3 deflects 3.18",
            "0.635 m",
            "link3.bending_rigidity_n_m2",
            "10 %",
        ] {
            assert!(text.contains(part), "{text:?} lacks {part:?}");
        }
    }
}
