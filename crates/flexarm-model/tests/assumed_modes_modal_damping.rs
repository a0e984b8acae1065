//! Modal damping of the assumed-modes arm (eq 5.8): the locked modes of the
//! straight arm, read off the complex eigenvalues of the damped locked
//! system (another path than the undamped modes C was built from), have the
//! given ratios and their undamped frequencies; C is symmetric, positive
//! semi-definite and plane-decoupled; the file takes one form and refuses
//! bad ratios naming the key and the line.

use flexarm_model::arm::ArmModel;
use flexarm_model::arm_modal::{Hold, held_modes};
use flexarm_model::assumed_modes::{
    ArmSpec, AssumedModesData, AssumedModesModel, CompileError, Constraint, ModalDampingRatios, ModeKind,
    Plane, StructuralDamping, compile, dynamics_terms, modal_analysis, name_modes, potential_hessian,
    thesis_layout, thesis_sized_layout,
};
use flexarm_model::eigen::complex_eigenvalues;
use flexarm_model::flexible_robot::{
    ActuatorSpec, FlexibleRobotError, FlexibleRobotSpec, ModelKind, compile_flexible,
};
use flexarm_model::robots;
use nalgebra::DMatrix;
use rand::{Rng, SeedableRng};

/// Tables 5.2-5.3 (straight arm, joints locked) and Table 5.2's elbow torsion.
fn thesis_ratios(torsion: Option<f64>) -> ModalDampingRatios {
    ModalDampingRatios {
        in_plane: vec![0.0068, 0.0140],
        out_of_plane: vec![0.0018, 0.0127],
        torsion,
    }
}

fn with_modal(mut arm: ArmSpec, ratios: ModalDampingRatios) -> ArmSpec {
    arm.structural_damping = StructuralDamping::ModalRatios(ratios);
    arm
}

/// The ratio each named locked mode at q = 0 should have: by kind (bending
/// plane or torsion, as `name_modes` names it) and rank in frequency, the
/// last ratio of a list for a mode beyond it, torsion its own or the last
/// out-of-plane one.
fn expected_ratios(model: &AssumedModesModel, ratios: &ModalDampingRatios) -> Vec<(f64, f64)> {
    let mut data = AssumedModesData::new(model);
    let q = vec![0.0; model.coordinate_count()];
    let modes = modal_analysis(model, &mut data, &q, Constraint::Locked).unwrap();
    let (mut y, mut z) = (0, 0);
    let pick = |list: &[f64], rank: &mut usize| {
        let r = list[(*rank).min(list.len() - 1)];
        *rank += 1;
        r
    };
    name_modes(model, &data, &modes)
        .iter()
        .map(|mode| {
            let zeta = match &mode.kind {
                ModeKind::Bending { plane: Plane::Y, .. } => pick(&ratios.in_plane, &mut y),
                ModeKind::Bending { plane: Plane::Z, .. } => pick(&ratios.out_of_plane, &mut z),
                ModeKind::Torsion { .. } => ratios.torsion.unwrap_or(*ratios.out_of_plane.last().unwrap()),
                other => panic!("a locked mode named {other:?}"),
            };
            (mode.frequency_rad_s, zeta)
        })
        .collect()
}

/// (|λ|, −Re λ/|λ|) of the oscillatory eigenvalues of the damped locked
/// system at q = 0, [[0, I], [−M⁻¹H, −M⁻¹C]] over the flexible
/// coordinates, ascending in |λ|.
fn damped_locked_modes(model: &AssumedModesModel) -> Vec<(f64, f64)> {
    let n = model.coordinate_count();
    let q = vec![0.0; n];
    let mut data = AssumedModesData::new(model);
    dynamics_terms(model, &mut data, &q, &q).unwrap();
    let hessian = potential_hessian(model, &q).unwrap();
    let free: Vec<usize> = model.flexible_coordinates().collect();
    let m = free.len();
    let pick = |x: &DMatrix<f64>| DMatrix::from_fn(m, m, |r, c| x[(free[r], free[c])]);
    let lu = pick(&data.mass_matrix).lu();
    let stiffness = lu.solve(&pick(&hessian)).unwrap();
    let damping = lu.solve(&pick(model.damping_matrix())).unwrap();
    let mut a = DMatrix::zeros(2 * m, 2 * m);
    a.view_mut((0, m), (m, m)).fill_with_identity();
    a.view_mut((m, 0), (m, m)).copy_from(&(-stiffness));
    a.view_mut((m, m), (m, m)).copy_from(&(-damping));
    let mut modes: Vec<(f64, f64)> = complex_eigenvalues(&a, "locked")
        .unwrap()
        .into_iter()
        .filter(|l| l.im > 0.0)
        .map(|l| (l.norm(), -l.re / l.norm()))
        .collect();
    modes.sort_by(|x, y| x.0.total_cmp(&y.0));
    modes
}

/// The damped modes have the given ratios to 1e-9 and exactly the undamped
/// frequencies (modal damping moves no |λ|), in ascending order; within a
/// repeated frequency (an in-plane and an out-of-plane mode of the same
/// frequency) the ratios are compared as a set.
fn assert_ratios(damped: &[(f64, f64)], expected: &[(f64, f64)], what: &str) {
    assert_eq!(damped.len(), expected.len(), "{what}: {damped:?}");
    let mut expected = expected.to_vec();
    expected.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut start = 0;
    while start < expected.len() {
        let omega = expected[start].0;
        let end = start
            + expected[start..]
                .iter()
                .take_while(|e| e.0 - omega <= 1e-6 * omega)
                .count();
        let ratios = |modes: &[(f64, f64)]| {
            let mut r: Vec<f64> = modes.iter().map(|m| m.1).collect();
            r.sort_by(f64::total_cmp);
            r
        };
        for (&(w, _), &(omega, _)) in damped[start..end].iter().zip(&expected[start..end]) {
            assert!(
                (w - omega).abs() <= 1e-9 * omega,
                "{what}: {w} against {omega} rad/s"
            );
        }
        for (z, zeta) in ratios(&damped[start..end])
            .into_iter()
            .zip(ratios(&expected[start..end]))
        {
            assert!(
                (z - zeta).abs() <= 1e-9,
                "{what} at {omega} rad/s: ζ {z} against {zeta}"
            );
        }
        start = end;
    }
}

/// The thesis-sized arm with two clamped-free modes per plane and torsion
/// per link, rigid drives and no gravity, so its rest at θ = 0 is q = 0 and
/// the brakes lock exactly the flexible coordinates: through the arm
/// interface (`held_modes`, its own linearisation and eigen-solver).
#[test]
fn the_arm_interface_sees_the_given_ratios_on_the_straight_arm() {
    let mut arm = thesis_layout(&thesis_sized_layout(2, false));
    arm.gravity_m_s2 = 0.0;
    let ratios = thesis_ratios(None);
    let arm = with_modal(arm, ratios.clone());
    let actuator = ActuatorSpec {
        torque_constant_n_m_per_v: 1.0,
        coulomb_friction_n_m: 0.0,
        stiction_n_m: 0.0,
        friction_curve: None,
        voltage_limit_v: 10.0,
        lower_limit_deg: -180.0,
        upper_limit_deg: 180.0,
        encoder_resolution_deg: 0.0,
    };
    let robot = compile_flexible(&FlexibleRobotSpec {
        name: "modal".into(),
        description: String::new(),
        model: ModelKind::AssumedModes,
        arm,
        actuators: vec![actuator; 3],
    })
    .unwrap();
    let expected = expected_ratios(robot.model(), &ratios);
    // 4 in-plane bending, 4 out-of-plane, 2 torsion modes.
    assert_eq!(expected.len(), 10);
    let held: Vec<(f64, f64)> = held_modes(&robot as &dyn ArmModel, &[0.0; 3], &Hold::Locked)
        .unwrap()
        .iter()
        .map(|m| (m.frequency_hz * std::f64::consts::TAU, m.damping_ratio))
        .collect();
    assert_ratios(&held, &expected, "held_modes");
}

/// The thesis high-order arm (gravity, drive springs, one cubic mode per
/// plane and torsion per link), its damped locked system at q = 0 solved
/// directly; with and without a torsion ratio. The embedded arm carries
/// Tables 5.2-5.3's ratios without one.
#[test]
fn the_thesis_arm_locked_at_q0_has_the_measured_ratios() {
    assert_eq!(
        robots_thesis_arm().structural_damping,
        StructuralDamping::ModalRatios(thesis_ratios(None))
    );
    for torsion in [None, Some(0.0014)] {
        let ratios = thesis_ratios(torsion);
        let model = compile(&with_modal(robots_thesis_arm(), ratios.clone())).unwrap();
        let expected = expected_ratios(&model, &ratios);
        assert_eq!(expected.len(), 6);
        assert_ratios(
            &damped_locked_modes(&model),
            &expected,
            &format!("torsion {torsion:?}"),
        );
    }
}

fn robots_thesis_arm() -> ArmSpec {
    robots::embedded_flexible_spec("thesis-high-order").unwrap().arm
}

/// C is exactly symmetric, zero outside the flexible block and between the
/// in-plane (y bending) and out-of-plane (z bending, torsion) coordinates,
/// and dissipates: q̇ᵀ C q̇ ≥ 0 for random rates, for the structural part
/// and for the whole damping matrix (joint viscous damping added).
#[test]
fn modal_damping_is_symmetric_decoupled_and_dissipative() {
    for arm in [robots_thesis_arm(), thesis_layout(&thesis_sized_layout(3, true))] {
        let model = compile(&with_modal(arm, thesis_ratios(Some(0.0014)))).unwrap();
        let c = model.structural_damping_matrix();
        let names = model.coordinate_names();
        let n = names.len();
        let in_plane = |i: usize| names[i].contains("bending_y");
        let flexible = model.flexible_coordinates();
        for i in 0..n {
            for j in 0..n {
                assert_eq!(c[(i, j)], c[(j, i)], "{} {}", names[i], names[j]);
                if !(flexible.contains(&i) && flexible.contains(&j)) || in_plane(i) != in_plane(j) {
                    assert_eq!(c[(i, j)], 0.0, "{} {}", names[i], names[j]);
                }
            }
        }
        assert!(c.iter().any(|&x| x != 0.0));
        let mut rng = rand::rngs::StdRng::seed_from_u64(58);
        for _ in 0..1000 {
            let qd = nalgebra::DVector::from_fn(n, |_, _| rng.random_range(-1.0..1.0));
            for matrix in [c, model.damping_matrix()] {
                let power = qd.dot(&(matrix * &qd));
                assert!(power >= -1e-15 * matrix.norm() * qd.norm_squared(), "{power}");
            }
        }
    }
}

fn thesis_file(damping: &str) -> String {
    let mut spec = robots::embedded_flexible_spec("thesis-high-order").unwrap();
    spec.arm.structural_damping = StructuralDamping::None;
    let text = spec.to_toml_string();
    assert!(text.contains("structural_damping = \"none\""), "{text}");
    text.replace("structural_damping = \"none\"", damping)
}

fn file_error(text: &str) -> flexarm_model::toml_file::FileError {
    match FlexibleRobotSpec::from_toml_str("arm.toml", text) {
        Err(FlexibleRobotError::File(e)) => e,
        other => panic!("{other:?}"),
    }
}

/// The inline form parses, round-trips through `robot --show`'s TOML and
/// gives the compiled model its C; exactly one form is accepted.
#[test]
fn the_file_takes_exactly_one_damping_form() {
    let text = thesis_file(
        "structural_damping = { modal-ratios = { in_plane = [0.0068, 0.014], out_of_plane = [0.0018, 0.0127] } }",
    );
    let spec = FlexibleRobotSpec::from_toml_str("arm.toml", &text).unwrap();
    assert_eq!(
        spec.arm.structural_damping,
        StructuralDamping::ModalRatios(thesis_ratios(None))
    );
    let back = FlexibleRobotSpec::from_toml_str("shown", &spec.to_toml_string()).unwrap();
    assert_eq!(back, spec);
    let robot = compile_flexible(&spec).unwrap();
    assert_eq!(robot.model().structural_damping_s(), 0.0);
    assert!(robot.model().structural_damping_matrix().norm() > 0.0);
    let line = |text: &str| {
        text.lines()
            .position(|l| l.starts_with("structural_damping"))
            .unwrap()
            + 1
    };
    let both = thesis_file(
        "structural_damping = { first-locked-mode-ratio = 0.01, modal-ratios = { in_plane = [0.01], out_of_plane = [0.01] } }",
    );
    let e = file_error(&both);
    assert_eq!(e.line, Some(line(&both)), "{e}");
    assert!(e.key.contains("structural_damping"), "{e}");
}

/// Negative, ≥ 1, non-finite ratios, empty lists, more ratios than the arm
/// has bending modes in the plane (thesis-high-order: one per link and
/// plane, so two), and a torsion ratio for an arm without torsion are
/// refused, naming the key and its line; in code, by a typed error.
#[test]
fn bad_ratios_are_refused_naming_the_key_and_line() {
    let cases = [
        (
            "in_plane = [-0.01, 0.014], out_of_plane = [0.0018]",
            "in_plane[0]",
            "negative",
        ),
        (
            "in_plane = [0.0068], out_of_plane = [0.0018, 1.27]",
            "out_of_plane[1]",
            "below 1",
        ),
        (
            "in_plane = [0.0068], out_of_plane = [0.0018, nan]",
            "out_of_plane[1]",
            "finite",
        ),
        ("in_plane = [], out_of_plane = [0.0018]", "in_plane", "1 to 2"),
        (
            "in_plane = [0.01, 0.01, 0.01], out_of_plane = [0.0018]",
            "in_plane",
            "1 to 2",
        ),
        (
            "in_plane = [0.01], out_of_plane = [0.0018], torsion = -1e-3",
            "torsion",
            "negative",
        ),
    ];
    for (ratios, key, reason) in cases {
        let text = thesis_file(&format!(
            "structural_damping = {{ modal-ratios = {{ {ratios} }} }}"
        ));
        let e = file_error(&text);
        let expected_line = text
            .lines()
            .position(|l| l.starts_with("structural_damping"))
            .unwrap()
            + 1;
        assert_eq!(e.key, format!("arm.structural_damping.modal-ratios.{key}"), "{e}");
        assert_eq!(e.line, Some(expected_line), "{e}");
        assert!(e.reason.contains(reason), "{e}");
    }
    // The table layout of `robot --show` locates the element's own line.
    let mut spec = robots::embedded_flexible_spec("thesis-high-order").unwrap();
    spec.arm.structural_damping = StructuralDamping::ModalRatios(ModalDampingRatios {
        in_plane: vec![0.0068, 0.014],
        out_of_plane: vec![0.0018, 2.0],
        torsion: None,
    });
    let text = spec.to_toml_string();
    let e = file_error(&text);
    let expected_line = text.lines().position(|l| l.starts_with("out_of_plane")).unwrap() + 1;
    assert_eq!(e.line, Some(expected_line), "{e}\n{text}");
    // In code: the compile refuses with the key.
    let mut arm = thesis_layout(&thesis_sized_layout(1, false));
    for link in [1, 2] {
        if let flexarm_model::assumed_modes::LinkSpec::Flexible(f) = &mut arm.joints[link].link {
            f.torsion = false;
        }
    }
    let arm = with_modal(arm, thesis_ratios(Some(0.001)));
    match compile(&arm) {
        Err(CompileError::Damping { key, .. }) => assert_eq!(key, "structural_damping.modal-ratios.torsion"),
        other => panic!("{other:?}"),
    }
}
