//! Robot file → reduced model (Chapter 6): the one place where the spec's
//! geometry and rigidities become the constants of eqs 6.3, 6.23 and 6.24, and
//! the structural damping γ of eq 4.11 is chosen from the locked modes. A
//! compiled [`Model`] is immutable; the dynamics are functions of it.

use crate::dynamics;
use crate::model::{JointParams, Model, ModelError, ModelParams};
use crate::robot::{LinkSpec, RobotSpec};

/// Builds the reduced model of a robot file; γ is set so the first joint-locked mode of the straight
/// horizontal arm has the spec's damping ratio (docs/conventions.md §6).
pub fn compile(spec: &RobotSpec) -> Result<Model, ModelError> {
    let link = |l: &LinkSpec| {
        let (ei, len) = (l.bending_rigidity_n_m2, l.flexible_length_m);
        (ei, len, l.torsional_rigidity_n_m2)
    };
    let (ei2, len2, gj2) = link(&spec.link2);
    let (ei3, len3, _) = link(&spec.link3);
    let l3 = spec.link3.position_length_m;
    let k3_tip = 3.0 * ei3 / len3.powi(3);
    let params = ModelParams {
        l2: spec.link2.position_length_m,
        l3,
        l2_flexible: len2,
        l3_flexible: len3,
        m2: spec.masses.elbow_mass_kg,
        m3: spec.masses.tip_mass_kg,
        g: spec.gravity_m_s2,
        k2_bending: 12.0 * ei2 / len2.powi(3),
        k2_coupling: 6.0 * ei2 / len2.powi(2),
        k2_rotation: 4.0 * ei2 / len2,
        k2_torsion: gj2 / len2,
        k3_tip,
        kappa: l3 * k3_tip,
    };
    let joints = spec.joints.as_array().map(|j| JointParams {
        inertia_kg_m2: j.inertia_kg_m2,
        torque_constant_n_m_per_v: j.torque_constant_n_m_per_v,
        viscous_damping_n_m_s_per_rad: j.viscous_damping_n_m_s_per_rad,
        coulomb_friction_n_m: j.coulomb_friction_n_m,
        stiction_n_m: j.stiction_n_m,
        voltage_limit_v: j.voltage_limit_v,
        lower_limit_rad: j.lower_limit_deg.to_radians(),
        upper_limit_rad: j.upper_limit_deg.to_radians(),
        encoder_resolution_rad: j.encoder_resolution_deg.to_radians(),
    });
    let mut model = Model {
        name: spec.name.clone(),
        params,
        joints,
        structural_damping_s: 0.0,
        first_mode_damping_ratio: spec.structural_damping.first_mode_damping_ratio,
    };
    let omega1 = dynamics::locked_natural_frequencies_rad_s(&model, &[0.0; 3])?
        .into_iter()
        .find(|w| *w > 0.0)
        .ok_or(ModelError::NoLockedMode)?;
    // Stiffness-proportional damping gives ζ_i = γ ω_i / 2.
    model.structural_damping_s = 2.0 * model.first_mode_damping_ratio / omega1;
    Ok(model)
}
