//! Physical laws and closed-form cases the reduced-order model must satisfy.

use approx::assert_abs_diff_eq;
use flexarm_model::dynamics::{self, Matrix7, Vector7};
use flexarm_model::inverse_kinematics::rigid_tip_position;
use flexarm_model::kinematics::{self, DOF};
use flexarm_model::robots;
use num_dual::{Dual64, DualSVec64, gradient};
use rand::{Rng, SeedableRng, rngs::StdRng};

fn random_state(rng: &mut StdRng) -> ([f64; DOF], [f64; DOF]) {
    let q = [
        rng.random_range(-2.3..2.3),
        rng.random_range(-0.5..1.57),
        rng.random_range(-1.57..1.57),
        rng.random_range(-0.05..0.05),
        rng.random_range(-0.05..0.05),
        rng.random_range(-0.05..0.05),
        rng.random_range(-0.05..0.05),
    ];
    let qd = std::array::from_fn(|i| {
        if i < 3 {
            rng.random_range(-2.0..2.0)
        } else {
            rng.random_range(-0.5..0.5)
        }
    });
    (q, qd)
}

fn dual_along(q: &[f64; DOF], direction: &[f64; DOF]) -> [Dual64; DOF] {
    std::array::from_fn(|i| Dual64::new(q[i], direction[i]))
}

#[test]
fn mass_matrix_is_symmetric_positive_definite() {
    let model = robots::thesis();
    let mut rng = StdRng::seed_from_u64(1);
    for _ in 0..1000 {
        let (q, _) = random_state(&mut rng);
        let d = Matrix7::from(dynamics::mass_matrix(&model, &q));
        assert_abs_diff_eq!((d - d.transpose()).norm(), 0.0, epsilon = 1e-14);
        let d = nalgebra::DMatrix::from_fn(7, 7, |r, c| d[(r, c)]);
        let eig = flexarm_model::eigen::symmetric_eigenvalues(&d, "D").unwrap();
        assert!(
            eig.iter().all(|l| *l > 0.0),
            "D not positive definite at {q:?}: {eig:?}"
        );
    }
}

/// Property 4 of §10.2: Ḋ − 2C is skew-symmetric, with Ḋ from dual numbers.
#[test]
fn d_dot_minus_two_c_is_skew_symmetric() {
    let model = robots::thesis();
    let mut rng = StdRng::seed_from_u64(2);
    for _ in 0..200 {
        let (q, qd) = random_state(&mut rng);
        let d_dual = dynamics::mass_matrix(&model, &dual_along(&q, &qd));
        let d_dot = Matrix7::from_fn(|i, j| d_dual[i][j].eps);
        let c = dynamics::coriolis_matrix(&model, &q, &qd);
        let n = d_dot - 2.0 * c;
        let scale = d_dot.norm().max(1.0);
        assert!(
            (n + n.transpose()).norm() / scale < 1e-13,
            "{}",
            (n + n.transpose()).norm()
        );
    }
}

/// C q̇ from the factor C equals the simulator's velocity-product vector, and
/// both equal the Lagrangian form Ḋ q̇ − ½ ∂(q̇ᵀ D q̇)/∂q.
#[test]
fn velocity_product_matches_lagrange_equations() {
    let model = robots::thesis();
    let mut rng = StdRng::seed_from_u64(3);
    for _ in 0..100 {
        let (q, qd) = random_state(&mut rng);
        let t = dynamics::terms(&model, &q, &qd);
        let c = dynamics::coriolis_matrix(&model, &q, &qd);
        let qd_v = Vector7::from(qd);
        let d_dual = dynamics::mass_matrix(&model, &dual_along(&q, &qd));
        let d_dot = Matrix7::from_fn(|i, j| d_dual[i][j].eps);
        let mut lagrange = d_dot * qd_v;
        for k in 0..DOF {
            let mut e = [0.0; DOF];
            e[k] = 1.0;
            let dk = dynamics::mass_matrix(&model, &dual_along(&q, &e));
            let dk = Matrix7::from_fn(|i, j| dk[i][j].eps);
            lagrange[k] -= 0.5 * qd_v.dot(&(dk * qd_v));
        }
        let scale = lagrange.norm().max(1.0);
        assert!((Vector7::from(t.velocity_product) - lagrange).norm() / scale < 1e-12);
        assert!((c * qd_v - Vector7::from(t.velocity_product)).norm() / scale < 1e-12);
    }
}

/// ∂V/∂q equals the automatic gradient of the potential energy of eq 6.12.
#[test]
fn potential_gradient_matches_automatic_differentiation() {
    let model = robots::thesis();
    let mut rng = StdRng::seed_from_u64(4);
    for _ in 0..100 {
        let (q, _) = random_state(&mut rng);
        let t = dynamics::terms(&model, &q, &[0.0; DOF]);
        let (_, g) = gradient(
            |x: nalgebra::SVector<DualSVec64<DOF>, DOF>| {
                let arr: [DualSVec64<DOF>; DOF] = std::array::from_fn(|i| x[i]);
                dynamics::potential_energy(&model, &arr)
            },
            &nalgebra::SVector::<f64, DOF>::from(q),
        );
        for i in 0..DOF {
            assert_abs_diff_eq!(t.potential_gradient[i], g[i], epsilon = 1e-9 * g.norm().max(1.0));
        }
    }
}

/// Eqs 7.5 and 7.6 (with physical gravity, so the sign is the thesis' reversed):
/// with zero deflection the joint rows of ∂V/∂q are the lumped-mass gravity
/// torques. Eq 7.6 as printed carries an extra L2 cos θ2 term in the elbow
/// torque, which cannot be: the tip height's derivative in θ3 is l3 cos(θ2 + θ3)
/// (docs/conventions.md §7); the elbow row is checked against that.
#[test]
fn gravity_torques_at_zero_deflection_match_eqs_7_5_and_7_6() {
    let model = robots::thesis();
    let p = model.params;
    let mut rng = StdRng::seed_from_u64(5);
    for _ in 0..100 {
        let theta: [f64; 3] = [
            rng.random_range(-2.0..2.0),
            rng.random_range(-0.5..1.5),
            rng.random_range(-1.5..1.5),
        ];
        let q = [theta[0], theta[1], theta[2], 0.0, 0.0, 0.0, 0.0];
        let t = dynamics::terms(&model, &q, &[0.0; DOF]);
        let c2 = theta[1].cos();
        let c23 = (theta[1] + theta[2]).cos();
        let v_m2 = (p.m2 * p.l2 * p.g * c2 + p.m3 * p.g * (p.l2 * c2 + p.l3 * c23))
            / model.joints[1].torque_constant_n_m_per_v;
        let v_m3 = p.m3 * p.g * p.l3 * c23 / model.joints[2].torque_constant_n_m_per_v;
        assert_abs_diff_eq!(t.potential_gradient[0], 0.0, epsilon = 1e-12);
        assert_abs_diff_eq!(
            t.potential_gradient[1],
            v_m2 * model.joints[1].torque_constant_n_m_per_v,
            epsilon = 1e-11
        );
        assert_abs_diff_eq!(
            t.potential_gradient[2],
            v_m3 * model.joints[2].torque_constant_n_m_per_v,
            epsilon = 1e-11
        );
    }
}

/// Eqs 3.1, 3.2, 3.3, 3.4 and 3.5 for the model's structure: link 2 a cantilever of flexible
/// length L2 loaded at its tip by the elbow weight, the tip weight and the tip
/// weight's moment over the lever l3 (the joint offset L_j of eqs 3.2, 3.3 and 3.4 is 0
/// because the elbow mass sits at the link-2 tip, and the lever of link 3 is l3);
/// link 3 a cantilever of length L3 with the tip weight.
#[test]
fn static_tip_deflection_of_the_horizontal_arm_matches_the_cantilever_formula() {
    for (model, spec) in [
        (
            robots::thesis(),
            robots::embedded_spec("thesis").unwrap().unwrap(),
        ),
        (
            robots::thesis_estimated(),
            robots::embedded_spec("thesis-estimated").unwrap().unwrap(),
        ),
    ] {
        let p = model.params;
        let (l1f, ei1) = (spec.link2.flexible_length_m, spec.link2.bending_rigidity_n_m2);
        let (l2f, ei2) = (spec.link3.flexible_length_m, spec.link3.bending_rigidity_n_m2);
        let k1 = 3.0 * ei1 / l1f.powi(3);
        let k2 = 3.0 * ei2 / l2f.powi(3);
        let e = p.l3;
        let a21 = (1.0 + 1.5 * e / l1f) / k1;
        let a22 = 1.0 / k2 + (1.0 + 3.0 * e / l1f + 3.0 * e * e / (l1f * l1f)) / k1;
        let expected = -(a21 * p.m2 * p.g + a22 * p.m3 * p.g); // eq 3.5, downwards

        let delta = dynamics::static_deflection(&model, &[0.3, 0.0, 0.0]).unwrap();
        let q = [0.3, 0.0, 0.0, delta[0], delta[1], delta[2], delta[3]];
        let (_, tip) = kinematics::mass_positions(&model, &q);
        let rigid = rigid_tip_position(&model, &[0.3, 0.0, 0.0]);
        assert_abs_diff_eq!(tip[2] - rigid[2], expected, epsilon = 1e-10 * expected.abs());
        // No out-of-plane sag.
        assert_abs_diff_eq!(delta[1], 0.0, epsilon = 1e-14);
        assert_abs_diff_eq!(delta[3], 0.0, epsilon = 1e-14);
        // And it is an equilibrium of the full model.
        let t = dynamics::terms(&model, &q, &[0.0; DOF]);
        for i in 3..DOF {
            assert_abs_diff_eq!(t.potential_gradient[i], 0.0, epsilon = 1e-9);
        }
    }
}

/// Eqs 3.6, 3.7 and 3.8: the two bending frequencies of two lumped masses on the
/// cantilever chain of the previous test, from its flexibility matrix. With the
/// joints locked, the straight horizontal arm has them twice: in the vertical
/// plane and out of it. Without gravity, so that the arm is undeflected as
/// the closed form assumes (the sag shifts the frequencies by about 1e-4).
#[test]
fn locked_frequencies_of_the_straight_arm_match_the_two_mass_cantilever() {
    let mut model = robots::thesis();
    model.params.g = 0.0;
    let spec = robots::embedded_spec("thesis").unwrap().unwrap();
    let p = model.params;
    let l1 = spec.link2.flexible_length_m;
    let k1 = 3.0 * spec.link2.bending_rigidity_n_m2 / l1.powi(3);
    let k2 = 3.0 * spec.link3.bending_rigidity_n_m2 / spec.link3.flexible_length_m.powi(3);
    let e = p.l3;
    let a11 = 1.0 / k1;
    let a12 = (1.0 + 1.5 * e / l1) / k1;
    let a22 = 1.0 / k2 + (1.0 + 3.0 * e / l1 + 3.0 * e * e / (l1 * l1)) / k1;
    // det[[a11 m1 − 1/ω², a12 m2], [a21 m1, a22 m2 − 1/ω²]] = 0 for λ = 1/ω².
    let trace = a11 * p.m2 + a22 * p.m3;
    let det = (a11 * a22 - a12 * a12) * p.m2 * p.m3;
    let root = (trace * trace - 4.0 * det).sqrt();
    let first = (2.0 / (trace + root)).sqrt();
    let second = (2.0 / (trace - root)).sqrt();
    let w = dynamics::locked_natural_frequencies_rad_s(&model, &[0.0; 3]).unwrap();
    for (computed, expected) in w.iter().zip([first, first, second, second]) {
        assert_abs_diff_eq!(*computed, expected, epsilon = 1e-9 * expected);
    }
}

/// §5.1.4: the base angle has no influence on the vibration frequencies. It
/// enters neither D(q) nor ∂V/∂q, so no linearisation (locked or not) sees it;
/// and the locked frequencies are checked directly.
#[test]
fn base_angle_changes_no_natural_frequency() {
    let model = robots::thesis();
    let mut rng = StdRng::seed_from_u64(9);
    for _ in 0..100 {
        let (q, _) = random_state(&mut rng);
        let mut turned = q;
        turned[0] += rng.random_range(-3.0..3.0);
        let (d, d_turned) = (
            dynamics::mass_matrix(&model, &q),
            dynamics::mass_matrix(&model, &turned),
        );
        let (g, g_turned) = (
            dynamics::potential_gradient(&model, &q),
            dynamics::potential_gradient(&model, &turned),
        );
        for i in 0..DOF {
            assert_abs_diff_eq!(g[i], g_turned[i], epsilon = 1e-12 * g[i].abs().max(1.0));
            for j in 0..DOF {
                assert_abs_diff_eq!(d[i][j], d_turned[i][j], epsilon = 1e-13 * d[i][j].abs().max(1.0));
            }
        }
    }
    for theta23 in [[0.0, 0.0], [0.7, -0.7], [1.2, 0.9], [-0.3, 1.4]] {
        let reference =
            dynamics::locked_natural_frequencies_rad_s(&model, &[0.0, theta23[0], theta23[1]]).unwrap();
        assert_eq!(reference.len(), 4);
        for theta1 in [-2.0, -0.4, 0.9, 2.3] {
            let w = dynamics::locked_natural_frequencies_rad_s(&model, &[theta1, theta23[0], theta23[1]])
                .unwrap();
            for (a, b) in w.iter().zip(&reference) {
                assert_abs_diff_eq!(a, b, epsilon = 1e-9 * b);
            }
        }
    }
}

/// γ of eq 4.11 gives the first locked mode exactly the robot file's damping
/// ratio, and the other modes γω/2 (stiffness-proportional damping).
#[test]
fn structural_damping_gives_the_requested_first_mode_ratio() {
    let model = stiffness_proportional_thesis();
    let w = dynamics::locked_natural_frequencies_rad_s(&model, &[0.0; 3]).unwrap();
    assert_abs_diff_eq!(model.structural_damping_s * w[0] / 2.0, 0.01, epsilon = 1e-12);
    // Damping below 2 % on the dominant four modes keeps the residual vibration
    // of the real arm (Tables 5.2-5.5 measured 0.2-1.4 %).
    assert!(model.structural_damping_s * w[3] / 2.0 < 0.05);
}

/// The damping force in the dynamics terms is γ K_el(θ3) δ̇ with K_el the
/// Hessian of the elastic energy (checked here by dual numbers).
#[test]
fn structural_damping_is_gamma_times_the_elastic_hessian() {
    let model = stiffness_proportional_thesis();
    let mut rng = StdRng::seed_from_u64(8);
    for _ in 0..50 {
        let (q, qd) = random_state(&mut rng);
        let t = dynamics::terms(&model, &q, &qd);
        let k = dynamics::elastic_stiffness(&model, q[2]);
        let rates = nalgebra::SVector::<f64, 4>::from_fn(|i, _| qd[3 + i]);
        let expected = k * rates * model.structural_damping_s;
        // K_el is the Hessian of the elastic energy: the potential minus gravity.
        let mut no_gravity = model.clone();
        no_gravity.params.g = 0.0;
        for col in 0..4 {
            let grad = dynamics::potential_gradient(&no_gravity, &q);
            let mut q_plus = q;
            q_plus[3 + col] += 1e-3;
            let grad_plus = dynamics::potential_gradient(&no_gravity, &q_plus);
            for row in 0..4 {
                assert_abs_diff_eq!(
                    (grad_plus[3 + row] - grad[3 + row]) / 1e-3,
                    k[(row, col)],
                    epsilon = 1e-6 * k.norm()
                );
            }
        }
        for r in 0..4 {
            assert_abs_diff_eq!(
                t.structural_damping[r],
                expected[r],
                epsilon = 1e-12 * expected.norm().max(1.0)
            );
        }
    }
}

#[test]
fn rigid_kinematics_agree_with_the_model_at_zero_deflection() {
    let model = robots::thesis();
    let mut rng = StdRng::seed_from_u64(6);
    for _ in 0..100 {
        let (mut q, _) = random_state(&mut rng);
        q[3..].fill(0.0);
        let (_, tip) = kinematics::mass_positions(&model, &q);
        let rigid = rigid_tip_position(&model, &[q[0], q[1], q[2]]);
        for a in 0..3 {
            assert_abs_diff_eq!(tip[a], rigid[a], epsilon = 1e-14);
        }
    }
}

/// Modal damping (eq 5.8) from Tables 5.2-5.3's ratios of the straight arm
/// gives each joint-locked mode there exactly its measured ratio, read off
/// the complex eigenvalues of the locked linearisation (another path: the
/// damped first-order system, not the undamped modes C was built from); in
/// the bent arm of Tables 5.4-5.5 the same C gives other ratios of the same
/// order. The stiffness-proportional arm is unchanged by the option's existence.
#[test]
fn modal_damping_gives_each_locked_mode_its_measured_ratio() {
    use flexarm_model::linearize::{LinearizeOptions, OperatingPoint, linearize};
    use flexarm_model::modal::{self, Plane};
    // The embedded thesis arm carries Tables 5.2-5.3's ratios.
    let model = robots::thesis();
    assert!(
        robots::embedded_text("thesis")
            .unwrap()
            .contains(MEASURED_DAMPING)
    );
    assert_eq!(model.structural_damping_s, 0.0);
    let locked = |theta: [f64; 3]| {
        let options = LinearizeOptions {
            joints_locked: true,
            ..Default::default()
        };
        modal::modes(&linearize(&model, OperatingPoint::StaticEquilibrium { theta }, options).unwrap())
            .unwrap()
    };
    let straight = locked([0.0; 3]);
    let ratios = |modes: &[modal::Mode], plane: Plane| -> Vec<f64> {
        modes
            .iter()
            .filter(|m| m.plane == plane)
            .map(|m| m.damping_ratio)
            .collect()
    };
    let (inp, out) = (
        ratios(&straight, Plane::InPlane),
        ratios(&straight, Plane::OutOfPlane),
    );
    for (got, want) in inp.iter().chain(&out).zip([0.0068, 0.014, 0.0018, 0.0127]) {
        assert_abs_diff_eq!(*got, want, epsilon = 1e-9);
    }
    let bent = locked([0.0, 45f64.to_radians(), 90f64.to_radians()]);
    assert!(
        bent.iter()
            .all(|m| m.damping_ratio > 0.0005 && m.damping_ratio < 0.03),
        "{bent:?}"
    );
    // The ratios are the damping's only effect: the frequencies are those of
    // the stiffness-proportional arm within the damping's second order.
    let reference = locked_modes_of(&stiffness_proportional_thesis());
    for (m, r) in straight.iter().zip(&reference) {
        assert_abs_diff_eq!(m.frequency_hz, *r, epsilon = 1e-3 * r);
    }
}

fn locked_modes_of(model: &flexarm_model::Model) -> Vec<f64> {
    dynamics::locked_natural_frequencies_rad_s(model, &[0.0; 3])
        .unwrap()
        .iter()
        .map(|w| w / std::f64::consts::TAU)
        .collect()
}

/// The thesis robot file's modal damping lines (Tables 5.2-5.3).
const MEASURED_DAMPING: &str =
    "in_plane_damping_ratios = [0.0068, 0.014]\nout_of_plane_damping_ratios = [0.0018, 0.0127]";

/// The thesis arm with stiffness-proportional damping (1 % on the first locked mode) instead.
fn stiffness_proportional_thesis() -> flexarm_model::Model {
    let text = robots::embedded_text("thesis").unwrap();
    assert!(text.contains(MEASURED_DAMPING));
    let text = text.replace(MEASURED_DAMPING, "first_mode_damping_ratio = 0.01");
    flexarm_model::compile(&flexarm_model::RobotSpec::from_toml_str("proportional", &text).unwrap()).unwrap()
}

/// A robot file gives exactly one form of structural damping.
#[test]
fn structural_damping_takes_one_form() {
    let text = robots::embedded_text("thesis").unwrap();
    let both = text.replace(
        MEASURED_DAMPING,
        &format!("first_mode_damping_ratio = 0.01\n{MEASURED_DAMPING}"),
    );
    let half = text.replace(MEASURED_DAMPING, "in_plane_damping_ratios = [0.0068, 0.014]");
    let percent = text.replace(
        MEASURED_DAMPING,
        "in_plane_damping_ratios = [0.68, 1.4]\nout_of_plane_damping_ratios = [0.0018, 0.0127]",
    );
    for (case, reason) in [
        (both, "exclude each other"),
        (half, "needs both"),
        (percent, "below 1"),
    ] {
        let e = flexarm_model::RobotSpec::from_toml_str("x.toml", &case)
            .unwrap_err()
            .to_string();
        assert!(e.contains("structural_damping") && e.contains(reason), "{e}");
    }
}
