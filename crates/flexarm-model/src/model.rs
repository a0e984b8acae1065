//! The immutable reduced model (Chapter 6) that [`crate::compile::compile`]
//! builds from a robot file: every constant the equations of motion use,
//! derived once. Mutable simulation state lives elsewhere (the plant's state
//! in flexarm-sim), as MuJoCo keeps mjModel apart from mjData.

use thiserror::Error;

/// A model that cannot be built from an otherwise well-formed spec, or changed as asked.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ModelError {
    #[error("payload change {delta_kg} kg leaves a tip mass of {tip_mass_kg} kg; it must stay positive")]
    NonPositiveTipMass { delta_kg: f64, tip_mass_kg: f64 },
    #[error("the arm has no body named \"payload\" ([[arm.bodies]] name) to carry a payload change")]
    NoPayloadBody,
    #[error("the changed arm does not compile: {0}")]
    Recompile(String),
    #[error("the joint-locked model has no positive first natural frequency; check masses and stiffnesses")]
    NoLockedMode,
    #[error(transparent)]
    Eigen(#[from] crate::eigen::EigenError),
    #[error("{key}: {reason}")]
    Damping { key: String, reason: String },
}

/// Per-joint constants, robot side (Tables 5.6, 5.7, 3.5).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointParams {
    pub inertia_kg_m2: f64,
    pub torque_constant_n_m_per_v: f64,
    pub viscous_damping_n_m_s_per_rad: f64,
    /// Sliding and breakaway friction with its curve (docs/conventions.md §5).
    pub friction: crate::friction::JointFriction,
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
    /// γ of eq 4.11 (s): structural damping matrix C_s = γ · K_el(θ3); 0
    /// with modal damping.
    pub structural_damping_s: f64,
    /// Damping ratio of the first locked mode of the straight arm (that γ
    /// was chosen to give, or the lowest mode's measured one).
    pub first_mode_damping_ratio: f64,
    /// Modal damping (eq 5.8) instead of γ K_el: the constant matrix C over
    /// the deflection rates [δ̇2y, δ̇2z, δ̇3y, δ̇3z] (N·s/m), from the locked
    /// modes of the straight horizontal arm.
    pub modal_damping_n_s_per_m: Option<[[f64; 4]; 4]>,
}

impl Model {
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
