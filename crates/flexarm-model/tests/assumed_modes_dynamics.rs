//! Laws the assumed-modes equations of motion must satisfy: the structure of
//! Lagrange's equations, energy conservation, invariance, and exact
//! derivatives against finite differences.

use flexarm_model::assumed_modes::{
    AssumedModesData, AssumedModesModel, Constraint, compile, coriolis_matrix, dynamics_terms, energy,
    forward_dynamics, kinetic_energy, linearize, modal_analysis, point_kinematics, potential_energy,
    single_link_on_hub, static_deflection, thesis_layout, thesis_sized_layout, tip_kinematics,
};
use nalgebra::{DMatrix, DVector};
use num_dual::{Dual64, HyperDual64};
use rand::{Rng, SeedableRng, rngs::StdRng};

/// The thesis-sized arm: 1 mode per plane, torsion, flexible drives (12 coordinates).
fn thesis_12() -> AssumedModesModel {
    compile(&thesis_layout(&thesis_sized_layout(1, true))).unwrap()
}

/// The same with geometric stiffening and two modes per plane (18 coordinates).
fn thesis_stiffened() -> AssumedModesModel {
    let mut layout = thesis_sized_layout(2, true);
    layout.geometric_stiffening = true;
    compile(&thesis_layout(&layout)).unwrap()
}

/// A random state: joint angles within ±1.5 rad, motor angles within 0.01 rad
/// of them, deflections within ±2 cm (torsion ±0.02 rad), rates within ±1.
fn random_state(model: &AssumedModesModel, rng: &mut StdRng) -> (Vec<f64>, Vec<f64>) {
    let n = model.coordinate_count();
    let flexible = model.flexible_coordinates();
    let mut q: Vec<f64> = (0..n)
        .map(|i| {
            if flexible.contains(&i) {
                rng.random_range(-0.02..0.02)
            } else {
                rng.random_range(-1.5..1.5)
            }
        })
        .collect();
    for j in 0..model.joint_count() {
        if let Some(m) = model.motor_coordinate(j) {
            q[m] = q[model.joint_coordinate(j)] + rng.random_range(-0.01..0.01);
        }
    }
    let qd = (0..n).map(|_| rng.random_range(-1.0..1.0)).collect();
    (q, qd)
}

fn mass_matrix(model: &AssumedModesModel, data: &mut AssumedModesData, q: &[f64]) -> DMatrix<f64> {
    dynamics_terms(model, data, q, &vec![0.0; q.len()]).unwrap();
    data.mass_matrix.clone()
}

/// D(q) is symmetric positive definite (a kinetic energy, eqs 4.35, 4.36, 4.37 and 4.38).
#[test]
fn mass_matrix_is_symmetric_positive_definite() {
    for model in [
        thesis_12(),
        compile(&thesis_layout(&thesis_sized_layout(3, false))).unwrap(),
    ] {
        let mut data = AssumedModesData::new(&model);
        let mut rng = StdRng::seed_from_u64(1);
        for _ in 0..200 {
            let (q, _) = random_state(&model, &mut rng);
            let d = mass_matrix(&model, &mut data, &q);
            assert!((&d - d.transpose()).norm() <= 1e-14 * d.norm());
            let eig = d.symmetric_eigenvalues();
            assert!(eig.min() > 0.0, "{eig}");
        }
    }
}

/// Ḋ − 2C is skew-symmetric (the passivity property the adaptive controllers
/// need), with Ḋ by a central difference of D along q̇, and C q̇ equals the
/// velocity product of the equations of motion; with and without geometric
/// stiffening.
#[test]
fn d_dot_minus_two_c_is_skew_symmetric() {
    for model in [thesis_12(), thesis_stiffened()] {
        let mut data = AssumedModesData::new(&model);
        let mut rng = StdRng::seed_from_u64(2);
        let h = 1e-6;
        for _ in 0..50 {
            let (q, qd) = random_state(&model, &mut rng);
            let shifted = |s: f64| q.iter().zip(&qd).map(|(x, v)| x + s * v).collect::<Vec<f64>>();
            let d_dot = (mass_matrix(&model, &mut data, &shifted(h))
                - mass_matrix(&model, &mut data, &shifted(-h)))
                / (2.0 * h);
            let c = coriolis_matrix(&model, &q, &qd).unwrap();
            let n = &d_dot - 2.0 * &c;
            let scale = d_dot.norm().max(1.0);
            assert!(
                (&n + n.transpose()).norm() < 1e-7 * scale,
                "{}",
                (&n + n.transpose()).norm()
            );
            dynamics_terms(&model, &mut data, &q, &qd).unwrap();
            let cq = &c * DVector::from_column_slice(&qd);
            assert!((cq - &data.velocity_product).norm() < 1e-12 * data.velocity_product.norm().max(1.0));
        }
    }
}

/// Without dissipation or input the total energy T + V (eqs 4.38, 4.41) is
/// conserved: RK4 with 25 µs steps for 2 s from a random state drifts by at
/// most 1e-6 of it (the fastest mode, the link-side angles against the
/// bending, stays below 2000 rad/s).
#[test]
fn energy_is_conserved_without_dissipation() {
    let model = thesis_12();
    let mut data = AssumedModesData::new(&model);
    let q0 = vec![0.0; model.coordinate_count()];
    let fastest = modal_analysis(&model, &mut data, &q0, Constraint::Unlocked)
        .unwrap()
        .frequencies_rad_s;
    assert!(fastest.last().unwrap() * 2.5e-5 < 0.05, "{fastest:?}");
    let mut rng = StdRng::seed_from_u64(3);
    let (mut q, mut qd) = random_state(&model, &mut rng);
    let n = q.len();
    let tau = vec![0.0; model.joint_count()];
    let total = |q: &[f64], qd: &[f64]| {
        let (t, v) = energy(&model, q, qd).unwrap();
        t + v
    };
    let start = total(&q, &qd);
    let scale = kinetic_energy(&model, &q, &qd).max(1.0);
    let dt = 2.5e-5;
    let mut accel = |q: &[f64], qd: &[f64]| {
        forward_dynamics(&model, &mut data, q, qd, &tau)
            .unwrap()
            .as_slice()
            .to_vec()
    };
    for _ in 0..80_000 {
        let stage = |q: &[f64], qd: &[f64], dq: &[f64], dv: &[f64], s: f64| {
            let q2: Vec<f64> = (0..n).map(|i| q[i] + s * dq[i]).collect();
            let v2: Vec<f64> = (0..n).map(|i| qd[i] + s * dv[i]).collect();
            (q2, v2)
        };
        let a1 = accel(&q, &qd);
        let (q2, v2) = stage(&q, &qd, &qd, &a1, 0.5 * dt);
        let a2 = accel(&q2, &v2);
        let (q3, v3) = stage(&q, &qd, &v2, &a2, 0.5 * dt);
        let a3 = accel(&q3, &v3);
        let (q4, v4) = stage(&q, &qd, &v3, &a3, dt);
        let a4 = accel(&q4, &v4);
        for i in 0..n {
            q[i] += dt / 6.0 * (qd[i] + 2.0 * v2[i] + 2.0 * v3[i] + v4[i]);
            qd[i] += dt / 6.0 * (a1[i] + 2.0 * a2[i] + 2.0 * a3[i] + a4[i]);
        }
    }
    let drift = (total(&q, &qd) - start).abs() / scale.max(start.abs());
    assert!(drift < 1e-6, "relative drift {drift}");
}

/// §5.1.4: the base axis is vertical, so the base angle changes no natural
/// frequency, locked or unlocked.
#[test]
fn base_angle_changes_no_natural_frequency() {
    let model = thesis_12();
    let mut data = AssumedModesData::new(&model);
    let mut rng = StdRng::seed_from_u64(4);
    for _ in 0..10 {
        let (q, _) = random_state(&model, &mut rng);
        let mut turned = q.clone();
        turned[0] += rng.random_range(-3.0..3.0);
        for constraint in [Constraint::Locked, Constraint::Unlocked] {
            let a = modal_analysis(&model, &mut data, &q, constraint)
                .unwrap()
                .frequencies_rad_s;
            let b = modal_analysis(&model, &mut data, &turned, constraint)
                .unwrap()
                .frequencies_rad_s;
            // ω² to the rounding of the eigenproblem, relative to the largest.
            let largest = a.last().unwrap().powi(2);
            for (x, y) in a.iter().zip(&b) {
                let (x2, y2) = (x * x.abs(), y * y.abs());
                assert!((x2 - y2).abs() < 1e-10 * largest, "{x} vs {y}");
            }
        }
    }
}

/// Lagrange's equations (eqs 4.43 and 4.44) assembled independently from the
/// energies by dual numbers, d/dt ∂T/∂q̇ − ∂T/∂q + ∂V/∂q + C_d q̇ = B τ with
/// d/dt ∂T/∂q̇ = (∂²T/∂q̇²) q̈ + (∂²T/∂q̇∂q) q̇, hold at the q̈ of the forward
/// dynamics (which uses the Kane form and the recursive Jacobians).
#[test]
fn forward_dynamics_satisfy_lagrange_equations_from_the_energies() {
    let model = thesis_12();
    let n = model.coordinate_count();
    let mut data = AssumedModesData::new(&model);
    let mut rng = StdRng::seed_from_u64(5);
    for _ in 0..5 {
        let (q, qd) = random_state(&model, &mut rng);
        let tau: Vec<f64> = (0..model.joint_count())
            .map(|_| rng.random_range(-20.0..20.0))
            .collect();
        let qdd = forward_dynamics(&model, &mut data, &q, &qd, &tau)
            .unwrap()
            .clone();
        let hyper = |x: &[f64], i: usize, di: f64, j: usize, dj: f64| -> Vec<HyperDual64> {
            (0..n)
                .map(|k| {
                    let e1 = if k == i { di } else { 0.0 };
                    let e2 = if k == j { dj } else { 0.0 };
                    HyperDual64::new(x[k], e1, e2, 0.0)
                })
                .collect()
        };
        let mut residual = DVector::zeros(n);
        for i in 0..n {
            let mut row = 0.0;
            for j in 0..n {
                // ∂²T/∂q̇_i∂q̇_j and ∂²T/∂q̇_i∂q_j.
                let qq: Vec<HyperDual64> = q.iter().map(|&x| HyperDual64::from(x)).collect();
                let t = kinetic_energy(&model, &qq, &hyper(&qd, i, 1.0, j, 1.0));
                row += t.eps1eps2 * qdd[j];
                let mixed_q: Vec<HyperDual64> = (0..n)
                    .map(|k| HyperDual64::new(q[k], 0.0, if k == j { 1.0 } else { 0.0 }, 0.0))
                    .collect();
                let mixed_v: Vec<HyperDual64> = (0..n)
                    .map(|k| HyperDual64::new(qd[k], if k == i { 1.0 } else { 0.0 }, 0.0, 0.0))
                    .collect();
                row += kinetic_energy(&model, &mixed_q, &mixed_v).eps1eps2 * qd[j];
            }
            let dq: Vec<Dual64> = (0..n)
                .map(|k| Dual64::new(q[k], if k == i { 1.0 } else { 0.0 }))
                .collect();
            let v: Vec<Dual64> = qd.iter().map(|&x| Dual64::from(x)).collect();
            row -= kinetic_energy(&model, &dq, &v).eps;
            row += potential_energy(&model, &dq).eps;
            residual[i] = row;
        }
        let applied = model.input_matrix() * DVector::from_column_slice(&tau)
            - model.damping_matrix() * DVector::from_column_slice(&qd);
        let error = (&residual - &applied).norm();
        assert!(
            error < 1e-9 * applied.norm().max(residual.norm()).max(1.0),
            "{error}"
        );
    }
}

/// The exact linearisation (Hessian of V by dual numbers) about the static
/// equilibrium agrees with central finite differences of the forward dynamics.
#[test]
fn linearization_matches_finite_differences() {
    let mut layout = thesis_sized_layout(1, true);
    layout.viscous_damping_n_m_s_rad = [2.0, 3.0, 1.0];
    let model = compile(&thesis_layout(&layout)).unwrap();
    let n = model.coordinate_count();
    let mut data = AssumedModesData::new(&model);
    let rest = static_deflection(&model, &[0.3, 0.4, -0.5]).unwrap();
    let lin = linearize(&model, &mut data, &rest).unwrap();
    let tau0 = rest.holding_torque_n_m.clone();
    let zero = vec![0.0; n];
    let at_rest = forward_dynamics(&model, &mut data, &rest.q, &zero, &tau0)
        .unwrap()
        .clone();
    assert!(at_rest.norm() < 1e-6, "not at rest: {at_rest}");
    let h = 1e-6;
    let mut fd = DMatrix::zeros(n, 2 * n + model.joint_count());
    for k in 0..2 * n + model.joint_count() {
        let mut eval = |s: f64| {
            let (mut q, mut qd, mut tau) = (rest.q.clone(), zero.clone(), tau0.clone());
            match k {
                k if k < n => q[k] += s,
                k if k < 2 * n => qd[k - n] += s,
                k => tau[k - 2 * n] += s,
            }
            forward_dynamics(&model, &mut data, &q, &qd, &tau)
                .unwrap()
                .clone()
        };
        let column = (eval(h) - eval(-h)) / (2.0 * h);
        fd.set_column(k, &column);
    }
    let exact_a = lin.a.rows(n, n).into_owned();
    let exact_b = lin.b.rows(n, n).into_owned();
    let fd_a = fd.columns(0, 2 * n).into_owned();
    let fd_b = fd.columns(2 * n, model.joint_count()).into_owned();
    assert!(
        (&exact_a - &fd_a).norm() < 1e-6 * exact_a.norm(),
        "{}",
        (&exact_a - &fd_a).norm() / exact_a.norm()
    );
    assert!((&exact_b - &fd_b).norm() < 1e-6 * exact_b.norm());
}

/// The static sag of a horizontal cantilever under its own weight is
/// μ g L⁴/(8 EI) at the tip (eq 4.1 with f = −μg), reached to 1e-4 with four
/// clamped-free modes; ∂V/∂p = 0 there.
#[test]
fn static_deflection_matches_the_uniform_load_cantilever() {
    let mut spec = single_link_on_hub();
    spec.bodies.clear();
    let flexible = match &mut spec.joints[0].link {
        flexarm_model::assumed_modes::LinkSpec::Flexible(f) => f,
        _ => unreachable!(),
    };
    flexible.bending_modes_z = 4;
    flexible.torsion = false;
    let (mu, length, ei) = (
        flexible.mass_per_length_kg_m,
        flexible.length_m,
        flexible.bending_rigidity_z_n_m2,
    );
    let model = compile(&spec).unwrap();
    let rest = static_deflection(&model, &[0.0]).unwrap();
    let tip = tip_kinematics(&model, &rest.q, &vec![0.0; rest.q.len()], 0).unwrap();
    let expected = -mu * spec.gravity_m_s2 * length.powi(4) / (8.0 * ei);
    assert!(
        (tip.position_m[2] / expected - 1.0).abs() < 1e-4,
        "{} vs {expected}",
        tip.position_m[2]
    );
    assert!((rest.holding_torque_n_m[0]).abs() < 1e-12);
}

/// Point kinematics: the Jacobian is the derivative of the position
/// (central differences), the velocity is J q̇, and J̇ q̇ is the derivative of
/// J q̇ along the motion.
#[test]
fn point_jacobian_and_bias_match_finite_differences() {
    let model = thesis_12();
    let n = model.coordinate_count();
    let mut rng = StdRng::seed_from_u64(6);
    let (q, qd) = random_state(&model, &mut rng);
    let x = 0.4;
    let at = |q: &[f64]| point_kinematics(&model, q, &qd, 2, x, [0.0, 0.01, 0.0]).unwrap();
    let p = at(&q);
    let h = 1e-6;
    for k in 0..n {
        let mut plus = q.clone();
        plus[k] += h;
        let mut minus = q.clone();
        minus[k] -= h;
        for r in 0..3 {
            let fd = (at(&plus).position_m[r] - at(&minus).position_m[r]) / (2.0 * h);
            assert!((fd - p.jacobian[(r, k)]).abs() < 1e-7, "{k} {r}");
        }
    }
    let v = &p.jacobian * DVector::from_column_slice(&qd);
    for r in 0..3 {
        assert!((v[r] - p.velocity_m_s[r]).abs() < 1e-12);
    }
    let along = |s: f64| {
        let q2: Vec<f64> = q.iter().zip(&qd).map(|(a, b)| a + s * b).collect();
        point_kinematics(&model, &q2, &qd, 2, x, [0.0, 0.01, 0.0])
            .unwrap()
            .velocity_m_s
    };
    let (vp, vm) = (along(h), along(-h));
    for r in 0..3 {
        let fd = (vp[r] - vm[r]) / (2.0 * h);
        assert!(
            (fd - p.bias_acceleration_m_s2[r]).abs() < 1e-6,
            "{fd} vs {}",
            p.bias_acceleration_m_s2[r]
        );
    }
}
