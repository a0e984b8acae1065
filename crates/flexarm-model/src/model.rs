//! The immutable model built from a [`RobotSpec`]: every constant the equations
//! of motion use, derived once. Mutable simulation state lives elsewhere
//! ([`flexarm_sim::plant::PlantState`]), as MuJoCo keeps mjModel apart from mjData.

use crate::dynamics;
use crate::robot::RobotSpec;
use thiserror::Error;

/// A model that cannot be built from an otherwise well-formed spec.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ModelError {
    #[error("payload change {delta_kg} kg leaves a tip mass of {tip_mass_kg} kg; it must stay positive")]
    NonPositiveTipMass { delta_kg: f64, tip_mass_kg: f64 },
    #[error("the joint-locked model has no positive first natural frequency; check masses and stiffnesses")]
    NoLockedMode,
    #[error(transparent)]
    Eigen(#[from] crate::eigen::EigenError),
}

/// Per-joint constants, robot side (Tables 5.6, 5.7, 3.5).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointParams {
    pub inertia_kg_m2: f64,
    pub torque_constant_n_m_per_v: f64,
    pub viscous_damping_n_m_s_per_rad: f64,
    pub coulomb_friction_n_m: f64,
    pub stiction_n_m: f64,
    pub voltage_limit_v: f64,
    pub lower_limit_rad: f64,
    pub upper_limit_rad: f64,
    pub encoder_resolution_rad: f64,
}

/// Constants of the reduced-order equations of motion (Chapter 6).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ModelParams {
    /// Position lengths l2, l3 (m): shoulder→elbow mass, elbow→tip mass.
    pub l2: f64,
    pub l3: f64,
    /// Flexible length of the upper arm (m): the span its deflection δ2 is
    /// measured against (`small_deflection`).
    pub l2_flexible: f64,
    /// Flexible length of the forearm (m), whose tip slope is 3δ3/(2L3).
    pub l3_flexible: f64,
    /// Point masses m2 (elbow) and m3 (tip), kg.
    pub m2: f64,
    pub m3: f64,
    /// Gravity magnitude (m/s²), acting along −z0.
    pub g: f64,
    /// Link 2, eq 6.3 with its flexible length L: 12EI/L³ (N/m).
    pub k2_bending: f64,
    /// 6EI/L² (N), the force-rotation coupling of K_23.
    pub k2_coupling: f64,
    /// 4EI/L (N·m/rad).
    pub k2_rotation: f64,
    /// GJ/L (N·m/rad).
    pub k2_torsion: f64,
    /// Link 3 condensed tip stiffness K31 − K33 K32⁻¹ K33ᵀ = 3EI/L³ (N/m), from eq 6.23.
    pub k3_tip: f64,
    /// κ = l3 · k3_tip (N): elbow moment per unit forearm deflection (eq 6.24).
    pub kappa: f64,
}

/// Immutable model of one robot: geometry, inertia, stiffness, joints, damping.
#[derive(Debug, Clone, PartialEq)]
pub struct Model {
    /// Name of the robot the model was built from.
    pub name: String,
    pub params: ModelParams,
    /// Base, shoulder, elbow.
    pub joints: [JointParams; 3],
    /// γ of eq 4.11 (s): structural damping matrix C_s = γ · K_el(θ3).
    pub structural_damping_s: f64,
    /// Damping ratio that γ was chosen to give the first locked mode.
    pub first_mode_damping_ratio: f64,
}

impl Model {
    /// Builds the model; γ is set so the first joint-locked mode of the straight
    /// horizontal arm has the spec's damping ratio (docs/conventions.md §6).
    pub fn new(spec: &RobotSpec) -> Result<Self, ModelError> {
        let link = |l: &crate::robot::LinkSpec| {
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

    /// The same robot carrying `delta_kg` more at the tip (the plant of the
    /// payload tests of Tables 11.2-11.3); the damping coefficient γ is a
    /// property of the links and is kept.
    pub fn with_payload_delta(&self, delta_kg: f64) -> Result<Self, ModelError> {
        let tip_mass_kg = self.params.m3 + delta_kg;
        if tip_mass_kg <= 0.0 || !tip_mass_kg.is_finite() {
            return Err(ModelError::NonPositiveTipMass {
                delta_kg,
                tip_mass_kg,
            });
        }
        let mut plant = self.clone();
        plant.params.m3 = tip_mass_kg;
        Ok(plant)
    }

    /// Joint torque (N·m) from amplifier voltages, saturated at the limits (eq 4.10).
    pub fn joint_torques(&self, volts: &[f64; 3]) -> [f64; 3] {
        std::array::from_fn(|i| {
            let j = &self.joints[i];
            volts[i].clamp(-j.voltage_limit_v, j.voltage_limit_v) * j.torque_constant_n_m_per_v
        })
    }
}
