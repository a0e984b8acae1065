//! Sample robots (library data reused by tests and benches), as specs.

use serde::{Deserialize, Serialize};

use crate::assumed_modes::spec::{
    ArmSpec, Axis, AxisRotation, BodySpec, FlexibleLinkSpec, JointSpec, LinkSpec, RigidLinkSpec, ShapeChoice,
    StructuralDamping,
};

fn joint(name: &str, link: LinkSpec) -> JointSpec {
    JointSpec {
        name: name.to_string(),
        fixed_rotations: Vec::new(),
        motor_inertia_kg_m2: 0.0,
        hub_inertia_kg_m2: 0.0,
        drive_stiffness_n_m_rad: None,
        viscous_damping_n_m_s_rad: 0.0,
        link,
    }
}

fn body(name: &str, link: &str, x_m: f64, mass_kg: f64, inertia_kg_m2: [f64; 3]) -> BodySpec {
    BodySpec {
        name: name.to_string(),
        link: link.to_string(),
        position_along_m: x_m,
        offset_m: [0.0; 3],
        mass_kg,
        inertia_kg_m2: [
            [inertia_kg_m2[0], 0.0, 0.0],
            [0.0, inertia_kg_m2[1], 0.0],
            [0.0, 0.0, inertia_kg_m2[2]],
        ],
    }
}

/// A uniform flexible link with `modes` clamped-free modes per plane.
pub fn uniform_link(
    length_m: f64,
    mass_kg: f64,
    bending_rigidity_n_m2: f64,
    modes: usize,
) -> FlexibleLinkSpec {
    FlexibleLinkSpec {
        length_m,
        root_offset_m: 0.0,
        mass_per_length_kg_m: mass_kg / length_m,
        bending_rigidity_y_n_m2: bending_rigidity_n_m2,
        bending_rigidity_z_n_m2: bending_rigidity_n_m2,
        torsional_rigidity_n_m2: 0.0,
        polar_inertia_per_length_kg_m: 0.0,
        bending_modes_y: modes,
        bending_modes_z: modes,
        shape: ShapeChoice::ClampedFree,
        torsion: false,
        geometric_stiffening: false,
        quadrature_points: None,
    }
}

/// A 1 m flexible link (1 kg/m, EI = 20 N·m² in both planes, GJ = 10 N·m²,
/// two clamped-free modes per plane and torsion) on a hub of 0.5 kg·m² turning
/// about the vertical axis, with a 0.2 kg tip body; gravity sags it along z.
pub fn single_link_on_hub() -> ArmSpec {
    let link = FlexibleLinkSpec {
        torsional_rigidity_n_m2: 10.0,
        polar_inertia_per_length_kg_m: 1e-3,
        torsion: true,
        ..uniform_link(1.0, 1.0, 20.0, 2)
    };
    let mut hub = joint("hub", LinkSpec::Flexible(link));
    hub.hub_inertia_kg_m2 = 0.5;
    ArmSpec {
        gravity_m_s2: 9.81,
        joints: vec![hub],
        bodies: vec![body("tip", "hub", 1.0, 0.2, [1e-4, 5e-5, 5e-5])],
        structural_damping: StructuralDamping::None,
    }
}

/// Two flexible links (0.5 m, 0.25 kg, EI = 10 N·m², two in-plane modes each)
/// on parallel vertical joint axes, an elbow mass of 0.5 kg and a payload of
/// 0.2 kg: planar motion, on which gravity has no effect.
pub fn planar_two_link() -> ArmSpec {
    let link = FlexibleLinkSpec {
        bending_modes_z: 0,
        ..uniform_link(0.5, 0.25, 10.0, 2)
    };
    let mut shoulder = joint("shoulder", LinkSpec::Flexible(link.clone()));
    shoulder.hub_inertia_kg_m2 = 0.1;
    let mut elbow = joint("elbow", LinkSpec::Flexible(link));
    elbow.hub_inertia_kg_m2 = 0.05;
    ArmSpec {
        gravity_m_s2: 9.81,
        joints: vec![shoulder, elbow],
        bodies: vec![
            body("elbow drive", "shoulder", 0.5, 0.5, [0.0; 3]),
            body("payload", "elbow", 0.5, 0.2, [0.0; 3]),
        ],
        structural_damping: StructuralDamping::None,
    }
}

/// One of the two flexible links of [`ThesisLayout`].
#[derive(Debug, Clone, PartialEq)]
pub struct ThesisLink {
    /// Flexible length, m.
    pub length_m: f64,
    /// Rigid offset from the joint axis to the flexible span, m (§4.1).
    pub root_offset_m: f64,
    pub mass_kg: f64,
    pub bending_rigidity_n_m2: f64,
    pub torsional_rigidity_n_m2: f64,
    pub polar_inertia_per_length_kg_m: f64,
}

/// Parameters of the thesis' base-shoulder-elbow arm (Figure 4.1): joint
/// order base, shoulder, elbow; indices [0, 1, 2].
#[derive(Debug, Clone, PartialEq)]
pub struct ThesisLayout {
    pub gravity_m_s2: f64,
    /// Motor-side inertias (eq 4.35), kg·m².
    pub motor_inertias_kg_m2: [f64; 3],
    pub hub_inertias_kg_m2: [f64; 3],
    /// `Some` turns joint flexibility on (eq 4.48), N·m/rad.
    pub drive_stiffnesses_n_m_rad: Option<[f64; 3]>,
    pub viscous_damping_n_m_s_rad: [f64; 3],
    /// Upper arm (link 2) and forearm (link 3).
    pub links: [ThesisLink; 2],
    pub elbow_mass_kg: f64,
    /// Principal inertias of the elbow drive about the forearm frame's axes, kg·m².
    pub elbow_inertia_kg_m2: [f64; 3],
    pub payload_mass_kg: f64,
    pub payload_inertia_kg_m2: [f64; 3],
    pub bending_modes_per_plane: usize,
    pub shape: ShapeChoice,
    pub torsion: bool,
    pub geometric_stiffening: bool,
    pub structural_damping: StructuralDamping,
}

/// The thesis layout as a spec: the base joint rot(z0, θ1) (eq 4.19) with a
/// link of zero length ("the first link has a length of zero", §4.1); the
/// shoulder rot(x, 90°) rot(z, θ2) (eq 4.20) carrying the upper arm; the elbow
/// rot(z_e2, θ3) at the upper arm's deformed tip (eqs 4.21, 4.29) carrying the
/// forearm; the elbow drive at the upper arm's tip and the payload at the
/// forearm's tip (eq 4.36).
pub fn thesis_layout(p: &ThesisLayout) -> ArmSpec {
    let flexible = |l: &ThesisLink| {
        LinkSpec::Flexible(FlexibleLinkSpec {
            torsional_rigidity_n_m2: l.torsional_rigidity_n_m2,
            polar_inertia_per_length_kg_m: l.polar_inertia_per_length_kg_m,
            root_offset_m: l.root_offset_m,
            torsion: p.torsion,
            geometric_stiffening: p.geometric_stiffening,
            shape: p.shape,
            ..uniform_link(
                l.length_m,
                l.mass_kg,
                l.bending_rigidity_n_m2,
                p.bending_modes_per_plane,
            )
        })
    };
    let base_link = LinkSpec::Rigid(RigidLinkSpec {
        length_m: 0.0,
        mass_kg: 0.0,
        centre_of_mass_m: [0.0; 3],
        inertia_kg_m2: [[0.0; 3]; 3],
    });
    let mut joints = vec![
        joint("base", base_link),
        joint("shoulder", flexible(&p.links[0])),
        joint("elbow", flexible(&p.links[1])),
    ];
    joints[1].fixed_rotations.push(AxisRotation {
        axis: Axis::X,
        angle_deg: 90.0,
    });
    for (i, j) in joints.iter_mut().enumerate() {
        j.motor_inertia_kg_m2 = p.motor_inertias_kg_m2[i];
        j.hub_inertia_kg_m2 = p.hub_inertias_kg_m2[i];
        j.drive_stiffness_n_m_rad = p.drive_stiffnesses_n_m_rad.map(|k| k[i]);
        j.viscous_damping_n_m_s_rad = p.viscous_damping_n_m_s_rad[i];
    }
    ArmSpec {
        gravity_m_s2: p.gravity_m_s2,
        joints,
        bodies: vec![
            body(
                "elbow drive",
                "shoulder",
                p.links[0].root_offset_m + p.links[0].length_m,
                p.elbow_mass_kg,
                p.elbow_inertia_kg_m2,
            ),
            body(
                "payload",
                "elbow",
                p.links[1].root_offset_m + p.links[1].length_m,
                p.payload_mass_kg,
                p.payload_inertia_kg_m2,
            ),
        ],
        structural_damping: p.structural_damping.clone(),
    }
}

/// A layout of the thesis' size for tests and benches: Table 3.4's lengths,
/// masses, rigidities, joint inertias (as motor-side inertias) and drive
/// stiffnesses; the link-side hub inertias (0.05 kg·m²), polar and body
/// inertias are rough guesses (tubes of the Table 3.1 diameters, a 0.1 m
/// elbow block, a 0.03 m radius payload), not the thesis' values.
pub fn thesis_sized_layout(bending_modes_per_plane: usize, joint_flexibility: bool) -> ThesisLayout {
    ThesisLayout {
        gravity_m_s2: 9.81,
        motor_inertias_kg_m2: [1.836, 1.638, 1.01],
        hub_inertias_kg_m2: [0.05; 3],
        drive_stiffnesses_n_m_rad: joint_flexibility.then_some([5.82e4, 5.82e4, 2.64e4]),
        viscous_damping_n_m_s_rad: [0.0; 3],
        links: [
            ThesisLink {
                length_m: 0.635,
                root_offset_m: 0.0,
                mass_kg: 0.46,
                bending_rigidity_n_m2: 1108.31,
                torsional_rigidity_n_m2: 874.16,
                polar_inertia_per_length_kg_m: 1.3e-4,
            },
            ThesisLink {
                length_m: 0.635,
                root_offset_m: 0.0,
                mass_kg: 0.27,
                bending_rigidity_n_m2: 202.35,
                torsional_rigidity_n_m2: 159.5,
                polar_inertia_per_length_kg_m: 3.5e-5,
            },
        ],
        elbow_mass_kg: 5.35,
        elbow_inertia_kg_m2: [9e-3, 9e-3, 9e-3],
        payload_mass_kg: 1.54,
        payload_inertia_kg_m2: [7e-4, 7e-4, 7e-4],
        bending_modes_per_plane,
        shape: ShapeChoice::ClampedFree,
        torsion: true,
        geometric_stiffening: false,
        structural_damping: StructuralDamping::None,
    }
}

/// How a joint's Table 3.4 inertia splits between the two sides of its drive
/// spring kt (eq 4.48), which the thesis leaves open.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum JointInertiaSplit {
    /// Eq 4.48 as printed: all of it on the motor (D′θ has I_m set to zero).
    MotorSide,
    /// The rotor of Table A.1 reflected through the 1:100 harmonic drive on
    /// the motor side, the rest (gear output, housing, clamps) on the link side.
    RotorOnMotor,
    /// All of it on the link side; the motor angle keeps the reflected rotor
    /// inertia (counted twice) so that it has one. Only its brakes-locked
    /// modes, which do not see the motor inertia, are meaningful: a bound.
    LinkSide,
}

/// 1 oz·in·s² in kg·m² (ounce-force × inch × s²).
const OZ_IN_S2_KG_M2: f64 = 0.278_013_85 * 0.0254;

/// Rotor inertias of Table A.1 (CMC 3515-C on base and shoulder, 0.0135
/// oz·in·s²; CMC 3505-G on the elbow, 0.0067 oz·in·s², §A.1) times the 1:100
/// reduction squared (§3.4.1): 0.953, 0.953, 0.473 kg·m² on the joint side.
pub fn thesis_reflected_rotor_inertias_kg_m2() -> [f64; 3] {
    [0.0135, 0.0135, 0.0067].map(|j| j * OZ_IN_S2_KG_M2 * 100.0 * 100.0)
}

/// Table 3.4's joint inertias (base, shoulder, elbow), kg·m².
pub const THESIS_JOINT_INERTIAS_KG_M2: [f64; 3] = [1.836, 1.638, 1.01];

/// (motor side, link side) inertia of each joint for a split, kg·m².
pub fn joint_inertia_split(split: JointInertiaSplit) -> [(f64, f64); 3] {
    let rotor = thesis_reflected_rotor_inertias_kg_m2();
    std::array::from_fn(|i| {
        let total = THESIS_JOINT_INERTIAS_KG_M2[i];
        match split {
            JointInertiaSplit::MotorSide => (total, 0.0),
            JointInertiaSplit::RotorOnMotor => (rotor[i], total - rotor[i]),
            JointInertiaSplit::LinkSide => (rotor[i], total),
        }
    })
}

/// Density of steel for the payload cylinder's radius, kg/m³.
const STEEL_DENSITY_KG_M3: f64 = 7850.0;

/// Principal inertias [about the forearm axis, two across] of the payload:
/// Table 3.1's solid steel cylinder, 0.075 m long, 1.5 kg, axis along the
/// forearm, so r = √(1.5/(ρ_steel π 0.075)) = 28.5 mm; with Table 3.4's
/// 1.54 kg: ½ m r² = 6.24e-4 and m (3r² + h²)/12 = 1.03e-3 kg·m².
pub fn thesis_payload_inertia_kg_m2(mass_kg: f64) -> [f64; 3] {
    let h: f64 = 0.075;
    let r2 = 1.5 / (STEEL_DENSITY_KG_M3 * std::f64::consts::PI * h);
    let across = mass_kg * (3.0 * r2 + h * h) / 12.0;
    [0.5 * mass_kg * r2, across, across]
}

/// Principal inertias of the elbow body: its 5.35 kg spread uniformly over a
/// cube of Table 3.1's 0.1 m (the 0.5" Al plates bound that block), m a²/6 =
/// 8.92e-3 kg·m² about every axis, the upper arm's axis included.
pub fn thesis_elbow_inertia_kg_m2(mass_kg: f64) -> [f64; 3] {
    [mass_kg * 0.1 * 0.1 / 6.0; 3]
}

/// The thesis' high-order model (Chapter 4) as a layout, with the payload
/// (1.54 kg) or without it (the "no mass" columns of Tables 5.2-5.5):
/// - geometry of Table 3.4: shoulder-elbow 0.85 m and elbow-tip 0.75 m centre
///   to centre, flexible spans of 0.635 m after massless rigid root offsets of
///   0.215 m and 0.115 m (§4.1), so the elbow mass sits 0.85 m from the
///   shoulder axis and the payload 0.75 m from the elbow axis;
/// - Table 3.4's estimated EI 1108.31 / 202.35 N·m², GJ 874.16 / 159.5 N·m²,
///   link masses 0.46 / 0.27 kg spread over the flexible spans, elbow 5.35 kg
///   (Table 3.4's "elbow", the drive §4.1 models as a rigid mass; its 6.775 kg
///   "elbow joint" adds the attachment plates that clamp the links, whose mass
///   sits along the rigid offsets at the links' roots, not at the link's end),
///   payload 1.54 kg, joint inertias 1.836 / 1.638 / 1.01 kg·m² split by
///   `split`, drive stiffnesses 5.82e4 / 5.82e4 / 2.64e4 N·m/rad (eq 4.48);
/// - one bending mode per plane with the cubic of eq 4.17 (the shape of the
///   thesis' own derivation, Appendix B.1.1: with end masses 6-12 times the
///   link's, the first mode is the static tip-load deflection, which the
///   clamped-free eigenfunction of eq 4.15 is not) and linear torsion (eq 4.18);
/// - rotary inertias the thesis does not give: [`thesis_elbow_inertia_kg_m2`],
///   [`thesis_payload_inertia_kg_m2`], and the links' polar ρJ = μ (r_o² +
///   r_i²)/2 from Table 3.1's pipes (0.75" Sch 40: 26.67 × 2.87 mm; 0.25"
///   Sch 80: 13.72 × 3.02 mm).
///
/// 3 joint angles + 2 × (2 bending + 1 torsion) + 3 motor angles = 12
/// coordinates. No damping (modal analysis); nothing is tuned.
pub fn thesis_high_order_layout(split: JointInertiaSplit, payload: bool) -> ThesisLayout {
    let inertia = joint_inertia_split(split);
    let polar = |mass_kg: f64, outer_mm: f64, wall_mm: f64| {
        let (ro, ri) = (outer_mm / 2000.0, (outer_mm - 2.0 * wall_mm) / 2000.0);
        mass_kg / 0.635 * (ro * ro + ri * ri) / 2.0
    };
    let payload_kg = if payload { 1.54 } else { 0.0 };
    ThesisLayout {
        gravity_m_s2: 9.81,
        motor_inertias_kg_m2: inertia.map(|(m, _)| m),
        hub_inertias_kg_m2: inertia.map(|(_, l)| l),
        drive_stiffnesses_n_m_rad: Some([5.82e4, 5.82e4, 2.64e4]),
        viscous_damping_n_m_s_rad: [0.0; 3],
        links: [
            ThesisLink {
                length_m: 0.635,
                root_offset_m: 0.85 - 0.635,
                mass_kg: 0.46,
                bending_rigidity_n_m2: 1108.31,
                torsional_rigidity_n_m2: 874.16,
                polar_inertia_per_length_kg_m: polar(0.46, 26.67, 2.87),
            },
            ThesisLink {
                length_m: 0.635,
                root_offset_m: 0.75 - 0.635,
                mass_kg: 0.27,
                bending_rigidity_n_m2: 202.35,
                torsional_rigidity_n_m2: 159.5,
                polar_inertia_per_length_kg_m: polar(0.27, 13.72, 3.02),
            },
        ],
        elbow_mass_kg: 5.35,
        elbow_inertia_kg_m2: thesis_elbow_inertia_kg_m2(5.35),
        payload_mass_kg: payload_kg,
        payload_inertia_kg_m2: thesis_payload_inertia_kg_m2(payload_kg),
        bending_modes_per_plane: 1,
        shape: ShapeChoice::Cubic,
        torsion: true,
        geometric_stiffening: false,
        structural_damping: StructuralDamping::None,
    }
}

/// `thesis-high-order` (issue 11): [`thesis_high_order_layout`] with the
/// payload and the rotor on the motor side ([`JointInertiaSplit::RotorOnMotor`]:
/// the harmonic drive's flexspline, the drive spring, sits between the wave
/// generator on the rotor and the output, so only the rotor is before it).
pub fn thesis_high_order() -> ArmSpec {
    thesis_layout(&thesis_high_order_layout(JointInertiaSplit::RotorOnMotor, true))
}
