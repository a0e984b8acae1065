//! The thesis' high-order model (Chapter 4; issue 11 §3): rigid root offsets,
//! named modes, joint poles and zeros, and the cross-check with the reduced model.

use flexarm_model::assumed_modes::{
    ArmSpec, BodySpec, Clamp, JointInertiaSplit, JointSpec, LinkSpec, MeasuredAngle, ModeKind, Plane,
    RigidLinkSpec, ShapeChoice, StructuralDamping, compile, joint_inertia_split, modes_at, poles_and_zeros,
    thesis_high_order, thesis_high_order_layout, thesis_layout, thesis_sized_layout, tip_kinematics,
    uniform_link,
};
use flexarm_model::dynamics::locked_natural_frequencies_rad_s;
use flexarm_model::robots;

fn point(link: &str, x_m: f64, mass_kg: f64) -> BodySpec {
    BodySpec {
        name: "mass".into(),
        link: link.into(),
        position_along_m: x_m,
        offset_m: [0.0; 3],
        mass_kg,
        inertia_kg_m2: [[0.0; 3]; 3],
    }
}

/// A hub (inertia I_h, no gravity) carrying a nearly massless cubic cantilever
/// (EI, L, in-plane only) after a rigid offset r, with a tip mass M at r + L.
fn offset_hub_beam(r: f64, hub: f64, ei: f64, l: f64, mass: f64) -> ArmSpec {
    let mut link = uniform_link(l, 1e-6 * l, ei, 1);
    link.bending_modes_z = 0;
    link.shape = ShapeChoice::Cubic;
    link.root_offset_m = r;
    ArmSpec {
        gravity_m_s2: 0.0,
        joints: vec![JointSpec {
            name: "hub".into(),
            fixed_rotations: Vec::new(),
            motor_inertia_kg_m2: 0.0,
            hub_inertia_kg_m2: hub,
            drive_stiffness_n_m_rad: None,
            viscous_damping_n_m_s_rad: 0.0,
            link: LinkSpec::Flexible(link),
        }],
        bodies: vec![point("hub", r + l, mass)],
        structural_damping: StructuralDamping::None,
    }
}

/// A rigid offset r before the flexible span: with the hub locked the tip
/// mass sees the same cantilever, ω² = 3EI/(L³M) whatever r; with the hub
/// free (inertia I_h) the tip mass sits at R = r + L, T = ½ I_h θ̇² +
/// ½ M (R θ̇ + δ̇)², V = ½ (3EI/L³) δ², so ω² = (3EI/L³)(1/M + R²/I_h).
/// The tip is at r + L from the axis.
#[test]
fn a_rigid_root_offset_moves_the_tip_mass_out_and_keeps_the_cantilever() {
    let (hub, ei, l, mass): (f64, f64, f64, f64) = (0.8, 30.0, 0.6, 1.5);
    let k = 3.0 * ei / l.powi(3);
    for r in [0.0, 0.2, 0.5] {
        let model = compile(&offset_hub_beam(r, hub, ei, l, mass)).unwrap();
        let locked = modes_at(&model, &[0.0], Clamp::Joints).unwrap();
        let expected = (k / mass).sqrt();
        assert!(
            (locked[0].frequency_rad_s / expected - 1.0).abs() < 1e-6,
            "r = {r}: {locked:?}"
        );
        let free = modes_at(&model, &[0.0], Clamp::None).unwrap();
        let big_r = r + l;
        let expected = (k * (1.0 / mass + big_r * big_r / hub)).sqrt();
        let w = free.last().unwrap().frequency_rad_s;
        assert!((w / expected - 1.0).abs() < 1e-5, "r = {r}: {w} vs {expected}");
        let n = model.coordinate_count();
        let tip = tip_kinematics(&model, &vec![0.0; n], &vec![0.0; n], 0).unwrap();
        assert!((tip.position_m[0] - big_r).abs() < 1e-12);
    }
}

/// A two-inertia drive (motor I_m, spring k, rigid link I_l, no gravity):
/// θm/τ = (I_l s² + k)/(s² (I_m I_l s² + k (I_m + I_l))), so the poles are
/// 0 and √(k (1/I_m + 1/I_l)), the motor (encoder) angle has the zero
/// √(k/I_l), and the link-side angle θ/τ = k/(…) has no finite zero.
#[test]
fn a_two_inertia_drive_has_the_closed_form_poles_and_zeros() {
    let (im, il, k) = (0.9, 0.6, 5.0e4);
    let spec = ArmSpec {
        gravity_m_s2: 0.0,
        joints: vec![JointSpec {
            name: "drive".into(),
            fixed_rotations: Vec::new(),
            motor_inertia_kg_m2: im,
            hub_inertia_kg_m2: il,
            drive_stiffness_n_m_rad: Some(k),
            viscous_damping_n_m_s_rad: 0.0,
            link: LinkSpec::Rigid(RigidLinkSpec {
                length_m: 0.3,
                mass_kg: 0.0,
                centre_of_mass_m: [0.0; 3],
                inertia_kg_m2: [[0.0; 3]; 3],
            }),
        }],
        bodies: Vec::new(),
        structural_damping: StructuralDamping::None,
    };
    let model = compile(&spec).unwrap();
    let motor = poles_and_zeros(&model, &[0.0], MeasuredAngle::Motor).unwrap();
    let pole = (k * (1.0 / im + 1.0 / il)).sqrt();
    assert_eq!(motor.poles.len(), 2);
    assert!(motor.poles[0].frequency_rad_s.abs() < 1e-6 * pole);
    assert!((motor.poles[1].frequency_rad_s / pole - 1.0).abs() < 1e-12);
    assert_eq!(
        motor.poles[1].kind,
        ModeKind::Drive {
            joint: "drive".into()
        }
    );
    let zeros = &motor.joints[0].zeros;
    assert_eq!(zeros.len(), 1);
    assert!((zeros[0].frequency_rad_s / (k / il).sqrt() - 1.0).abs() < 1e-12);
    let link = poles_and_zeros(&model, &[0.0], MeasuredAngle::LinkSide).unwrap();
    assert!(link.joints[0].zeros.is_empty());
}

/// Chapter 4's coordinates (§4.4.5: 3 joint angles + 6 flexible; eq 4.48 adds
/// 3 motor angles) and Table 3.4's geometry: the elbow body 0.85 m from the
/// shoulder axis, the payload 0.75 m beyond the elbow axis; each split keeps
/// Table 3.4's joint inertia on one side or shared.
#[test]
fn the_high_order_thesis_arm_has_twelve_coordinates_and_table_3_4_geometry() {
    let model = compile(&thesis_high_order()).unwrap();
    assert_eq!(model.coordinate_count(), 12);
    let n = 12;
    let zero = vec![0.0; n];
    let elbow = tip_kinematics(&model, &zero, &zero, 1).unwrap();
    let tip = tip_kinematics(&model, &zero, &zero, 2).unwrap();
    assert!(
        (elbow.position_m[0] - 0.85).abs() < 1e-12,
        "{:?}",
        elbow.position_m
    );
    assert!((tip.position_m[0] - 1.60).abs() < 1e-12, "{:?}", tip.position_m);
    for split in [
        JointInertiaSplit::MotorSide,
        JointInertiaSplit::RotorOnMotor,
        JointInertiaSplit::LinkSide,
    ] {
        for payload in [true, false] {
            compile(&thesis_layout(&thesis_high_order_layout(split, payload))).unwrap();
        }
    }
    let shared = joint_inertia_split(JointInertiaSplit::RotorOnMotor);
    for ((motor, link), total) in shared.iter().zip([1.836, 1.638, 1.01]) {
        assert!((motor + link - total).abs() < 1e-12 && *motor > 0.4 && *link > 0.4);
    }
}

/// The brakes-locked high-order arm (motor angles held) at the straight
/// configuration: the two lowest modes are the first bending pair (vertical
/// y, horizontal z), and a drive mode exists for every joint.
#[test]
fn high_order_modes_are_named_from_their_shapes() {
    let model = compile(&thesis_high_order()).unwrap();
    let modes = modes_at(&model, &[0.0; 3], Clamp::Brakes).unwrap();
    assert_eq!(modes.len(), 9);
    let planes: Vec<_> = modes[..2]
        .iter()
        .map(|m| match &m.kind {
            ModeKind::Bending { plane, .. } => Some(*plane),
            _ => None,
        })
        .collect();
    assert!(
        planes.contains(&Some(Plane::Y)) && planes.contains(&Some(Plane::Z)),
        "{modes:?}"
    );
    for joint in ["base", "shoulder", "elbow"] {
        let kind = ModeKind::Drive { joint: joint.into() };
        assert!(modes.iter().any(|m| m.kind == kind), "{joint}: {modes:?}");
    }
    assert!(modes.iter().all(|m| m.share > 0.3 && m.frequency_hz > 0.5));
    // Unclamped, the three rigid modes are named by kinetic energy; with the
    // shares taken of the full φᵀDφ the shoulder's came out at 126 %.
    let poles = modes_at(&model, &[0.0; 3], Clamp::None).unwrap();
    let rigid = poles
        .iter()
        .filter(|m| matches!(m.kind, ModeKind::Joint { .. }))
        .count();
    assert_eq!(rigid, 3, "{poles:?}");
    assert!(poles.iter().all(|m| (0.0..=1.0).contains(&m.share)), "{poles:?}");
}

/// The assumed-modes arm built like the reduced model (one mode per plane,
/// rigid drives, links of a millionth of the masses, point masses m2, m3 at
/// 0.85 m and 0.75 m from the joint axes after rigid offsets, the reduced
/// model's EI and upper-arm GJ with a negligible polar inertia so that the
/// torsion is condensed as eq 6.24 condenses φ2x) against its locked
/// frequencies (eq 6.25 with the rotations eliminated by eqs 6.23-6.24).
/// Eq 6.23 condenses the forearm exactly (a massless cantilever with a force
/// at its tip, which the cubic is); eq 6.24 lets the upper arm's tip rotation
/// take the forearm's moment, which the cubic (tip slope tied to 3δ/2L)
/// cannot: the cubic arm is stiffer, within 6 % (measured 5.6 %). With the two
/// polynomial shapes (x/L)², (x/L)³ per plane, the exact static shapes of a
/// massless beam under a tip force and moment (eq 6.3's element), what is left
/// is eq 6.24 neglecting the inertia of the condensed rotation: within 0.6 %.
#[test]
fn the_assumed_modes_arm_built_like_the_reduced_model_has_its_locked_frequencies() {
    let reduced = robots::thesis();
    let p = reduced.params;
    let ei = [
        p.k2_rotation * p.l2_flexible / 4.0,
        p.k3_tip * p.l3_flexible.powi(3) / 3.0,
    ];
    let lengths = [(p.l2, p.l2_flexible), (p.l3, p.l3_flexible)];
    for (shape, modes, tolerance) in [(ShapeChoice::Cubic, 1, 0.06), (ShapeChoice::Polynomial, 2, 6e-3)] {
        let mut layout = thesis_sized_layout(modes, false);
        layout.shape = shape;
        layout.elbow_mass_kg = p.m2;
        layout.payload_mass_kg = p.m3;
        layout.elbow_inertia_kg_m2 = [0.0; 3];
        layout.payload_inertia_kg_m2 = [0.0; 3];
        layout.gravity_m_s2 = p.g;
        for (i, link) in layout.links.iter_mut().enumerate() {
            link.length_m = lengths[i].1;
            link.root_offset_m = lengths[i].0 - lengths[i].1;
            link.mass_kg = 1e-6 * p.m3;
            link.bending_rigidity_n_m2 = ei[i];
            link.polar_inertia_per_length_kg_m = 1e-9;
        }
        layout.links[0].torsional_rigidity_n_m2 = p.k2_torsion * p.l2_flexible;
        let model = compile(&thesis_layout(&layout)).unwrap();
        let mut worst: f64 = 0.0;
        for theta in [
            [0.0, 0.0, 0.0],
            [0.3, 0.785, -1.571],
            [0.0, 1.2, 0.6],
            [0.0, -0.4, -0.9],
        ] {
            let expected = locked_natural_frequencies_rad_s(&reduced, &theta).unwrap();
            // The lowest four; the torsion modes, with next to no inertia, are far above.
            let computed = modes_at(&model, &theta, Clamp::Joints).unwrap();
            assert_eq!(computed.len(), 4 * modes + 2);
            assert!(computed[4].frequency_rad_s > 1.5 * expected[3]);
            for (i, (c, e)) in computed.iter().zip(&expected).enumerate() {
                let error = c.frequency_rad_s / e - 1.0;
                worst = worst.max(error.abs());
                assert!(
                    error.abs() < tolerance,
                    "{shape:?} {theta:?} mode {i}: {} vs {e}",
                    c.frequency_rad_s
                );
            }
        }
        println!("{shape:?}: worst relative difference {worst:.2e}");
    }
}
