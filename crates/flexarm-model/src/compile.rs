//! Robot file → reduced model (Chapter 6): the one place where the spec's
//! geometry and rigidities become the constants of eqs 6.3, 6.23 and 6.24, and
//! the structural damping γ of eq 4.11 is chosen from the locked modes. A
//! compiled [`Model`] is immutable; the dynamics are functions of it.

use crate::dynamics;
use crate::friction::JointFriction;
use crate::modal_damping;
use crate::model::{JointParams, Model, ModelError, ModelParams};
use crate::robot::{DampingLaw, LinkSpec, RobotSpec};
use nalgebra::{DMatrix, Matrix4};

/// Builds the reduced model of a robot file; γ is set so the first joint-locked mode of the straight
/// horizontal arm has the spec's damping ratio (docs/conventions.md §6), or the modal damping
/// matrix of eq 5.8 gives each locked mode of the straight arm its measured ratio.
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
        friction: JointFriction::new(
            j.coulomb_friction_n_m,
            j.stiction_n_m,
            &j.friction_curve.unwrap_or_default(),
        ),
        voltage_limit_v: j.voltage_limit_v,
        lower_limit_rad: j.lower_limit_deg.to_radians(),
        upper_limit_rad: j.upper_limit_deg.to_radians(),
        encoder_resolution_rad: j.encoder_resolution_deg.to_radians(),
    });
    let law = spec
        .structural_damping
        .law()
        .map_err(|(key, reason)| ModelError::Damping { key, reason })?;
    let mut model = Model {
        name: spec.name.clone(),
        params,
        joints,
        structural_damping_s: 0.0,
        first_mode_damping_ratio: 0.0,
        modal_damping_n_s_per_m: None,
    };
    let modes = dynamics::locked_modes(&model, &[0.0; 3])?.ok_or(ModelError::NoLockedMode)?;
    let omega = modes.frequencies_rad_s;
    let omega1 = omega
        .iter()
        .copied()
        .find(|w| *w > 0.0)
        .ok_or(ModelError::NoLockedMode)?;
    match law {
        DampingLaw::StiffnessProportional {
            first_mode_damping_ratio,
        } => {
            // Stiffness-proportional damping gives ζ_i = γ ω_i / 2.
            model.first_mode_damping_ratio = first_mode_damping_ratio;
            model.structural_damping_s = 2.0 * first_mode_damping_ratio / omega1;
        }
        DampingLaw::Modal {
            in_plane,
            out_of_plane,
        } => {
            let (zeta, shapes) = modal_ratios(&modes.shapes, in_plane, out_of_plane);
            let dynamic = |m: &Matrix4<f64>| DMatrix::from_iterator(4, 4, m.iter().copied());
            let c = modal_damping::damping_matrix(&dynamic(&modes.mass), &dynamic(&shapes), &omega, &zeta);
            model.first_mode_damping_ratio = zeta[0];
            model.modal_damping_n_s_per_m = Some(std::array::from_fn(|r| std::array::from_fn(|j| c[(r, j)])));
        }
    }
    Ok(model)
}

/// Each locked mode's measured ratio: its plane from where its shape's energy
/// lies (y rows 0 and 2 against z rows 1 and 3, as `modal::modes` labels
/// them), its rank from the ascending order within the plane. The straight
/// arm's vertical plane is a plane of mirror symmetry, so each mode lies in
/// one plane: the shapes are returned with the other plane's rows set to
/// zero, removing the eigen-solver's round-off there, so that C couples no
/// plane to the other (as M and K do not).
fn modal_ratios(
    shapes: &Matrix4<f64>,
    in_plane: [f64; 2],
    out_of_plane: [f64; 2],
) -> ([f64; 4], Matrix4<f64>) {
    let (mut next_in, mut next_out) = (0, 0);
    let mut planar = *shapes;
    let zeta = std::array::from_fn(|i| {
        let column = shapes.column(i);
        let energy_y = column[0].powi(2) + column[2].powi(2);
        let energy_z = column[1].powi(2) + column[3].powi(2);
        let (ratios, next, other_rows) = if energy_y >= energy_z {
            (&in_plane, &mut next_in, [1, 3])
        } else {
            (&out_of_plane, &mut next_out, [0, 2])
        };
        for r in other_rows {
            planar[(r, i)] = 0.0;
        }
        let z = modal_damping::ratio_by_rank(ratios, *next);
        *next += 1;
        z
    });
    (zeta, planar)
}
