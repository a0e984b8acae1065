//! Robot specs: TOML round trips, typed errors naming the key, the coordinate
//! layout, quadrature convergence and the structural damping choice.

use flexarm_model::assumed_modes::{
    ArmSpec, AssumedModesData, CompileError, Constraint, DynamicsError, LinkSpec, ShapeChoice, ShapeError,
    StructuralDamping, compile, forward_dynamics, frequency_roots, modal_analysis, planar_two_link,
    single_link_on_hub, thesis_layout, thesis_sized_layout,
};

fn flexible(spec: &mut ArmSpec, joint: usize) -> &mut flexarm_model::assumed_modes::FlexibleLinkSpec {
    match &mut spec.joints[joint].link {
        LinkSpec::Flexible(f) => f,
        LinkSpec::Rigid(_) => panic!("joint {joint} carries a rigid link"),
    }
}

/// Every sample spec survives TOML and back unchanged; an unknown key, also
/// inside a link, is refused.
#[test]
fn specs_round_trip_through_toml_and_refuse_unknown_keys() {
    let mut damped = thesis_layout(&thesis_sized_layout(2, true));
    damped.structural_damping = StructuralDamping::FirstLockedModeRatio(0.01);
    flexible(&mut damped, 2).shape = ShapeChoice::ClampedMass { tip_mass_kg: 1.54 };
    for spec in [single_link_on_hub(), planar_two_link(), damped] {
        let text = toml::to_string(&spec).unwrap();
        let back: ArmSpec = toml::from_str(&text).unwrap();
        assert_eq!(back, spec, "{text}");
        let misspelt = text.replacen("length_m", "lenght_m", 1);
        assert!(toml::from_str::<ArmSpec>(&misspelt).is_err(), "{misspelt}");
        let extra = text.replacen("gravity_m_s2", "colour = 1\ngravity_m_s2", 1);
        assert!(toml::from_str::<ArmSpec>(&extra).is_err());
    }
}

/// q = [joint angles, per link bending y, bending z, torsion, motor angles].
#[test]
fn coordinates_are_named_in_the_documented_order() {
    let model = compile(&thesis_layout(&thesis_sized_layout(1, true))).unwrap();
    let names: Vec<&str> = model.coordinate_names().iter().map(String::as_str).collect();
    assert_eq!(
        names,
        [
            "base.angle_rad",
            "shoulder.angle_rad",
            "elbow.angle_rad",
            "shoulder.link.bending_y1_m",
            "shoulder.link.bending_z1_m",
            "shoulder.link.torsion_rad",
            "elbow.link.bending_y1_m",
            "elbow.link.bending_z1_m",
            "elbow.link.torsion_rad",
            "base.motor_angle_rad",
            "shoulder.motor_angle_rad",
            "elbow.motor_angle_rad",
        ]
    );
    assert_eq!(model.flexible_coordinates(), 3..9);
    assert_eq!(model.motor_coordinate(2), Some(11));
}

/// Bad input gives a typed error that names the key and the reason.
#[test]
fn bad_specs_give_typed_errors_naming_the_key() {
    let mut spec = single_link_on_hub();
    flexible(&mut spec, 0).length_m = 0.0;
    assert_eq!(
        compile(&spec).unwrap_err(),
        CompileError::NotPositive {
            key: "joints[0].link.length_m".into(),
            value: 0.0
        }
    );
    let mut spec = single_link_on_hub();
    let link = flexible(&mut spec, 0);
    link.bending_modes_y = 0;
    link.bending_modes_z = 0;
    assert!(matches!(compile(&spec), Err(CompileError::NoModes { key }) if key == "joints[0].link"));
    let mut spec = single_link_on_hub();
    flexible(&mut spec, 0).shape = ShapeChoice::Cubic;
    assert!(matches!(
        compile(&spec),
        Err(CompileError::TooManyModes { requested: 2, .. })
    ));
    // A typo of 100 000 modes stalled the compile; it is refused at once.
    let mut spec = single_link_on_hub();
    flexible(&mut spec, 0).bending_modes_z = 100_000;
    assert!(matches!(
        compile(&spec),
        Err(CompileError::TooManyModes { key, max: 16, requested: 100_000, .. })
            if key == "joints[0].link.bending_modes_z"
    ));
    let mut spec = single_link_on_hub();
    spec.bodies[0].link = "wrist".into();
    assert!(matches!(compile(&spec), Err(CompileError::UnknownLink { name, .. }) if name == "wrist"));
    let mut spec = single_link_on_hub();
    spec.bodies[0].position_along_m = 1.5;
    assert!(matches!(compile(&spec), Err(CompileError::OutsideLink { .. })));
    let mut spec = single_link_on_hub();
    spec.bodies[0].inertia_kg_m2[1][1] = -1.0;
    assert!(matches!(compile(&spec), Err(CompileError::Negative { .. })));
    // Torsion of the forearm with a point payload and no polar inertia: nothing resists its acceleration.
    let mut layout = thesis_sized_layout(1, false);
    layout.payload_inertia_kg_m2 = [0.0; 3];
    layout.links[1].polar_inertia_per_length_kg_m = 0.0;
    assert_eq!(
        compile(&thesis_layout(&layout)).unwrap_err(),
        CompileError::SingularMassMatrix {
            coordinate: "elbow.link.torsion_rad".into()
        }
    );
    assert!(matches!(
        frequency_roots(2, f64::NAN),
        Err(ShapeError::RootNotFound { index: 1, .. })
    ));
    let model = compile(&single_link_on_hub()).unwrap();
    let mut data = AssumedModesData::new(&model);
    let n = model.coordinate_count();
    assert_eq!(
        forward_dynamics(&model, &mut data, &vec![0.0; n], &vec![0.0; n - 1], &[0.0]).unwrap_err(),
        DynamicsError::WrongLength {
            what: "q̇",
            expected: n,
            got: n - 1
        }
    );
}

/// The modal integrals by Gauss-Legendre quadrature have converged at the
/// default number of points: 40 points change no natural frequency by more
/// than 1e-8 (relative; 1e-9 with one mode per plane), with and without
/// geometric stiffening.
#[test]
fn default_quadrature_has_converged() {
    for (modes, stiffening) in [(1, false), (4, false), (3, true)] {
        let mut layout = thesis_sized_layout(modes, true);
        layout.geometric_stiffening = stiffening;
        let spec = thesis_layout(&layout);
        let mut fine = spec.clone();
        for joint in [1, 2] {
            flexible(&mut fine, joint).quadrature_points = Some(40);
        }
        let q: Vec<f64> = {
            let model = compile(&spec).unwrap();
            (0..model.coordinate_count()).map(|i| 0.05 * i as f64).collect()
        };
        for constraint in [Constraint::Locked, Constraint::Unlocked] {
            let w = |spec: &ArmSpec| {
                let model = compile(spec).unwrap();
                let mut data = AssumedModesData::new(&model);
                modal_analysis(&model, &mut data, &q, constraint)
                    .unwrap()
                    .frequencies_rad_s
            };
            let (coarse, reference) = (w(&spec), w(&fine));
            let tolerance = if modes == 1 { 1e-9 } else { 1e-8 };
            for (a, b) in coarse.iter().zip(&reference).filter(|(_, b)| b.abs() > 1.0) {
                assert!((a / b - 1.0).abs() < tolerance, "{modes} modes: {a} vs {b}");
            }
        }
    }
}

/// C = γ K (eq 4.11) with γ = 2ζ/ω1 gives the first locked mode the damping
/// ratio ζ, and mode i the ratio γ ω_i / 2 (stiffness-proportional damping;
/// without gravity, whose geometric stiffness C does not follow).
#[test]
fn structural_damping_gives_the_first_locked_mode_its_ratio() {
    let mut spec = thesis_layout(&thesis_sized_layout(2, false));
    spec.gravity_m_s2 = 0.0;
    spec.structural_damping = StructuralDamping::FirstLockedModeRatio(0.02);
    let model = compile(&spec).unwrap();
    let mut data = AssumedModesData::new(&model);
    let modes = modal_analysis(
        &model,
        &mut data,
        &vec![0.0; model.coordinate_count()],
        Constraint::Locked,
    )
    .unwrap();
    assert!(
        (modes.damping_ratios[0] - 0.02).abs() < 1e-12,
        "{}",
        modes.damping_ratios[0]
    );
    let gamma = model.structural_damping_s();
    for (w, zeta) in modes.frequencies_rad_s.iter().zip(&modes.damping_ratios) {
        assert!(
            (zeta - gamma * w / 2.0).abs() < 1e-9 * zeta.max(1e-3),
            "{w}: {zeta}"
        );
    }
}
