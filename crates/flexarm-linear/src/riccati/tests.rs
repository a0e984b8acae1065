//! Tests of the Riccati solvers: closed forms, residuals on flexible-arm-like systems,
//! cross terms and the error cases.

use super::*;
use crate::lyapunov::test_systems::*;
use approx::assert_relative_eq;

fn m(rows: usize, cols: usize, v: &[f64]) -> Mat {
    Mat::from_row_slice(rows, cols, v)
}

fn s(v: f64) -> Mat {
    Mat::from_element(1, 1, v)
}

/// ‖AᵀX + XA − (XB + N)R⁻¹(BᵀX + Nᵀ) + Q‖_F / ‖Q‖_F, evaluated independently.
fn care_rel_residual(a: &Mat, b: &Mat, q: &Mat, r: &Mat, n: Option<&Mat>, x: &Mat) -> f64 {
    let mut xb_n = x * b;
    if let Some(n) = n {
        xb_n += n;
    }
    let res = a.transpose() * x + x * a - &xb_n * r.clone().try_inverse().unwrap() * xb_n.transpose() + q;
    res.norm() / q.norm()
}

/// ‖AᵀXA − X − (AᵀXB + N)(R + BᵀXB)⁻¹(BᵀXA + Nᵀ) + Q‖_F / ‖Q‖_F, evaluated independently.
fn dare_rel_residual(a: &Mat, b: &Mat, q: &Mat, r: &Mat, n: Option<&Mat>, x: &Mat) -> f64 {
    let mut at_xb_n = a.transpose() * x * b;
    if let Some(n) = n {
        at_xb_n += n;
    }
    let s = r + b.transpose() * x * b;
    let res = a.transpose() * x * a - x - &at_xb_n * s.try_inverse().unwrap() * at_xb_n.transpose() + q;
    res.norm() / q.norm()
}

fn care_gain(b: &Mat, r: &Mat, n: Option<&Mat>, x: &Mat) -> Mat {
    let mut bx_nt = b.transpose() * x;
    if let Some(n) = n {
        bx_nt += n.transpose();
    }
    r.clone().try_inverse().unwrap() * bx_nt
}

fn dare_gain(a: &Mat, b: &Mat, r: &Mat, n: Option<&Mat>, x: &Mat) -> Mat {
    let mut bxa_nt = b.transpose() * x * a;
    if let Some(n) = n {
        bxa_nt += n.transpose();
    }
    (r + b.transpose() * x * b).try_inverse().unwrap() * bxa_nt
}

/// Scalar CARE 2ax − (xb + n)²/r + q = 0. With ã = a − bn/r, q̃ = q − n²/r it reads
/// 2ãx − b²x²/r + q̃ = 0, whose stabilising root (ã − b²x/r < 0) is
/// x = (ã r + √(ã² r² + q̃ r b²)) / b².
fn scalar_care_closed_form(a: f64, b: f64, q: f64, r: f64, n: f64) -> f64 {
    let (at, qt) = (a - b * n / r, q - n * n / r);
    (at * r + (at * at * r * r + qt * r * b * b).sqrt()) / (b * b)
}

/// Scalar DARE x = a²x − (axb + n)²/(r + b²x) + q. Reduced (ã, q̃ as for CARE):
/// x = ã² r x / (r + b² x) + q̃, i.e. b²x² + (r − ã²r − q̃b²) x − q̃ r = 0; the
/// stabilising solution is the larger root.
fn scalar_dare_closed_form(a: f64, b: f64, q: f64, r: f64, n: f64) -> f64 {
    let (at, qt) = (a - b * n / r, q - n * n / r);
    let p = r - at * at * r - qt * b * b;
    (-p + (p * p + 4.0 * b * b * qt * r).sqrt()) / (2.0 * b * b)
}

#[test]
fn scalar_care_closed_forms() {
    // a = 1, b = 2, q = 3, r = 1/2: x = (1/2 + √(1/4 + 6)) / 4 = 3/4.
    assert_relative_eq!(
        care(&s(1.0), &s(2.0), &s(3.0), &s(0.5), None).unwrap()[(0, 0)],
        0.75,
        max_relative = 1e-14
    );
    // a = −1, b = q = r = 1: x = √2 − 1.
    let x = care(&s(-1.0), &s(1.0), &s(1.0), &s(1.0), None).unwrap()[(0, 0)];
    assert_relative_eq!(x, 2f64.sqrt() - 1.0, max_relative = 1e-14);
    for (a, b, q, r, n) in [
        (0.3, -1.5, 2.0, 0.7, 0.0),
        (-4.0, 0.1, 10.0, 2.0, 0.0),
        (1.0, 1.0, 2.0, 1.0, 0.5),
    ] {
        let nm = (n != 0.0).then(|| s(n));
        let x = care(&s(a), &s(b), &s(q), &s(r), nm.as_ref()).unwrap()[(0, 0)];
        assert_relative_eq!(x, scalar_care_closed_form(a, b, q, r, n), max_relative = 1e-13);
    }
    // The cross-term case by hand: ã = 1/2, q̃ = 7/4, x = 1/2 + √2.
    let x = care(&s(1.0), &s(1.0), &s(2.0), &s(1.0), Some(&s(0.5))).unwrap()[(0, 0)];
    assert_relative_eq!(x, 0.5 + 2f64.sqrt(), max_relative = 1e-14);
}

#[test]
fn scalar_dare_closed_forms() {
    // a = 2, b = q = r = 1: x² − 4x − 1 = 0, x = 2 + √5.
    let x = dare(&s(2.0), &s(1.0), &s(1.0), &s(1.0), None).unwrap()[(0, 0)];
    assert_relative_eq!(x, 2.0 + 5f64.sqrt(), max_relative = 1e-14);
    for (a, b, q, r, n) in [
        (0.9, 0.5, 2.0, 0.3, 0.0),
        (-1.7, 2.0, 0.1, 5.0, 0.0),
        (1.2, 0.8, 1.0, 0.5, 0.2),
    ] {
        let nm = (n != 0.0).then(|| s(n));
        let x = dare(&s(a), &s(b), &s(q), &s(r), nm.as_ref()).unwrap()[(0, 0)];
        assert_relative_eq!(x, scalar_dare_closed_form(a, b, q, r, n), max_relative = 1e-13);
    }
}

#[test]
fn zero_state_weight_with_unstable_a() {
    // Q = 0: the stabilising solution mirrors the unstable poles.
    // CARE a = b = r = 1: 2x − x² = 0, stabilising root x = 2 (closed loop −1).
    let x = care(&s(1.0), &s(1.0), &s(0.0), &s(1.0), None).unwrap()[(0, 0)];
    assert_relative_eq!(x, 2.0, max_relative = 1e-14);
    // DARE a = 2, b = r = 1: x = 4x/(1 + x), stabilising root x = 3 (closed loop 1/2);
    // SDA stalls at x = 0 here and the Newton–Hewer fallback takes over.
    let x = dare(&s(2.0), &s(1.0), &s(0.0), &s(1.0), None).unwrap()[(0, 0)];
    assert_relative_eq!(x, 3.0, max_relative = 1e-13);
    // A 2-state case, Q = 0: the minimum-energy stabilising feedback leaves the stable
    // mode 0.5 alone and mirrors the unstable 1.5 to 1/1.5.
    let a = Mat::from_diagonal(&nalgebra::DVector::from_vec(vec![1.5, 0.5]));
    let b = m(2, 1, &[1.0, 1.0]);
    let x = dare(&a, &b, &Mat::zeros(2, 2), &s(1.0), None).unwrap();
    let k = dare_gain(&a, &b, &s(1.0), None, &x);
    let mut poles: Vec<f64> = reference_eigenvalues(&(&a - &b * k))
        .iter()
        .map(|l| l.re)
        .collect();
    poles.sort_by(f64::total_cmp);
    assert_relative_eq!(poles[0], 0.5, epsilon = 1e-12);
    assert_relative_eq!(poles[1], 1.0 / 1.5, epsilon = 1e-12);
}

#[test]
fn double_integrator_care() {
    let a = m(2, 2, &[0.0, 1.0, 0.0, 0.0]);
    let b = m(2, 1, &[0.0, 1.0]);
    let x = care(&a, &b, &Mat::identity(2, 2), &s(1.0), None).unwrap();
    let s3 = 3f64.sqrt();
    assert_relative_eq!(x, m(2, 2, &[s3, 1.0, 1.0, s3]), max_relative = 1e-14);
}

/// Independent reference: Kleinman's iteration from K = 0 (A stable), each Lyapunov
/// equation solved by the dense Kronecker system, until the relative change is ≤ 1e-14 or,
/// once below 1e-10, stops decreasing (Newton's rounding floor).
fn care_by_kleinman_kronecker(a: &Mat, b: &Mat, q: &Mat, r: &Mat) -> Mat {
    let n = a.nrows();
    let id = Mat::identity(n, n);
    let r_inv = r.clone().try_inverse().unwrap();
    let mut k = Mat::zeros(b.ncols(), n);
    let mut x = Mat::zeros(n, n);
    let mut previous = f64::INFINITY;
    for _ in 0..100 {
        let act = (a - b * &k).transpose();
        let big = id.kronecker(&act) + act.kronecker(&id);
        let rhs = -(q + k.transpose() * r * &k);
        let v = big
            .lu()
            .solve(&nalgebra::DVector::from_column_slice(rhs.as_slice()))
            .unwrap();
        let next = Mat::from_column_slice(n, n, v.as_slice());
        k = &r_inv * b.transpose() * &next;
        let change = (&next - &x).norm() / next.norm();
        let done = change <= 1e-14 || (change <= 1e-10 && change >= previous);
        previous = change;
        x = next;
        if done {
            return x;
        }
    }
    panic!("Kleinman reference did not converge");
}

#[test]
fn care_matches_kleinman_reference() {
    let (a, b) = flexible_arm(8, 2, 61);
    let q = random_spd(8, 62);
    let r = m(2, 2, &[2.0, 0.5, 0.5, 1.0]);
    let x_ref = care_by_kleinman_kronecker(&a, &b, &q, &r);
    let x = care(&a, &b, &q, &r, None).unwrap();
    assert!(
        (&x - &x_ref).norm() <= 1e-10 * x_ref.norm(),
        "error {:e}",
        (&x - &x_ref).norm() / x_ref.norm()
    );
}

/// Both paths of the CARE refinement: a sign-function solution already within 10·n·ε
/// normwise residual is returned without a Newton–Kleinman step, a less accurate one is
/// refined. The cases cover both (asserted), and either way X matches the independent
/// Kleinman–Kronecker reference to 1e-10 and has a rounding-level residual.
#[test]
fn care_with_and_without_newton_kleinman_matches_kleinman_reference() {
    let cases = [
        // The bench system (benches/solvers.rs): Q = I, R = I.
        (
            flexible_arm(14, 3, 1014),
            Mat::identity(14, 14),
            Mat::identity(3, 3),
        ),
        (
            flexible_arm(8, 2, 61),
            random_spd(8, 62),
            m(2, 2, &[2.0, 0.5, 0.5, 1.0]),
        ),
        (flexible_arm(14, 3, 64), random_spd(14, 65), random_spd(3, 66)),
        (
            flexible_arm_with(4, 1, 69, true),
            Mat::identity(4, 4),
            Mat::identity(1, 1),
        ),
        (
            flexible_arm_with(6, 2, 70, true),
            random_spd(6, 71),
            Mat::identity(2, 2),
        ),
        {
            // Rank-2 state weight, as the fixtures' rank-n/2 Q.
            let c = random(2, 12, 68);
            (flexible_arm(12, 3, 67), c.transpose() * c, Mat::identity(3, 3))
        },
    ];
    let mut skipped = 0;
    let mut refined = 0;
    for ((a, b), q, r) in cases {
        let n = a.nrows();
        let p = Prepared::new(&a, &b, &q, &r, None).unwrap();
        let x_sign = care_sign(&p.a_red, &p.g, &p.q_red).unwrap();
        let (res, scale) = care_residual_reduced(&p, &x_sign);
        eprintln!("n = {n}: sign residual {:e}", res.norm() / scale);
        if res.norm() / scale <= 10.0 * n as f64 * f64::EPSILON {
            skipped += 1;
        } else {
            refined += 1;
        }
        let x_ref = care_by_kleinman_kronecker(&a, &b, &q, &r);
        let x = care(&a, &b, &q, &r, None).unwrap();
        let err = (&x - &x_ref).norm() / x_ref.norm();
        let (res, scale) = care_residual_reduced(&p, &x);
        eprintln!("n = {n}: error {err:e}, residual {:e}", res.norm() / scale);
        assert!(err <= 1e-10, "n = {n}: error {err:e}");
        assert!(res.norm() / scale <= 10.0 * n as f64 * f64::EPSILON, "n = {n}");
    }
    assert!(skipped > 0 && refined > 0, "skipped {skipped}, refined {refined}");
}

#[test]
fn flexible_arm_care_residuals() {
    for (n, seed) in [(14, 71), (28, 72)] {
        let (a, b) = flexible_arm(n, 3, seed);
        let q = Mat::identity(n, n);
        let r = Mat::identity(3, 3);
        let x = care(&a, &b, &q, &r, None).unwrap();
        let rel = care_rel_residual(&a, &b, &q, &r, None, &x);
        eprintln!("care n = {n}: ‖Res‖/‖Q‖ = {rel:e}");
        assert!(rel <= 1e-9, "care n = {n}: {rel:e}");
        assert_eq!(x, x.transpose());
        let k = care_gain(&b, &r, None, &x);
        assert!(max_real_part(&(&a - &b * k)) < 0.0);
    }
}

#[test]
fn flexible_arm_dare_residuals() {
    for (n, seed) in [(14, 81), (28, 82)] {
        let (a, b) = flexible_arm(n, 3, seed);
        let (ad, bd) = zoh(&a, &b, DT);
        let q = Mat::identity(n, n);
        let r = Mat::identity(3, 3);
        let x = dare(&ad, &bd, &q, &r, None).unwrap();
        let rel = dare_rel_residual(&ad, &bd, &q, &r, None, &x);
        eprintln!("dare n = {n}: ‖Res‖/‖Q‖ = {rel:e}");
        assert!(rel <= 1e-9, "dare n = {n}: {rel:e}");
        assert_eq!(x, x.transpose());
        let k = dare_gain(&ad, &bd, &r, None, &x);
        assert!(spectral_radius(&(&ad - &bd * k)) < 1.0);
    }
}

const DT: f64 = 1e-3;

#[test]
fn physical_coordinates_pass_the_normwise_residual_check() {
    for (n, seed) in [(14, 91), (28, 92)] {
        let (a, b) = flexible_arm_with(n, 3, seed, true);
        let q = Mat::identity(n, n);
        let r = Mat::identity(3, 3);
        let x = care(&a, &b, &q, &r, None).unwrap();
        let k = care_gain(&b, &r, None, &x);
        let res = care_rel_residual(&a, &b, &q, &r, None, &x) * q.norm();
        let scale = q.norm() + 2.0 * (a.transpose() * &x).norm() + (&x * &b * &k).norm();
        eprintln!(
            "care physical n = {n}: normwise {:e}, ‖Res‖/‖Q‖ {:e}",
            res / scale,
            res / q.norm()
        );
        assert!(res / scale <= 1e-12);
        assert!(max_real_part(&(&a - &b * k)) < 0.0);

        let (ad, bd) = zoh(&a, &b, DT);
        let x = dare(&ad, &bd, &q, &r, None).unwrap();
        let k = dare_gain(&ad, &bd, &r, None, &x);
        let res = dare_rel_residual(&ad, &bd, &q, &r, None, &x) * q.norm();
        let atxa = ad.transpose() * &x * &ad;
        let scale = q.norm() + x.norm() + atxa.norm() + (ad.transpose() * &x * &bd * &k).norm();
        eprintln!(
            "dare physical n = {n}: normwise {:e}, ‖Res‖/‖Q‖ {:e}",
            res / scale,
            res / q.norm()
        );
        assert!(res / scale <= 1e-12);
        assert!(spectral_radius(&(&ad - &bd * k)) < 1.0);
    }
}

#[test]
fn cross_terms_against_hand_reduction() {
    let (a, b) = flexible_arm(10, 3, 101);
    let q = Mat::identity(10, 10) * 3.0;
    let r = random_spd(3, 102);
    let n = random(10, 3, 103) * 0.5;
    let r_inv = r.clone().try_inverse().unwrap();
    let a_red = &a - &b * &r_inv * n.transpose();
    let q_red = &q - &n * &r_inv * n.transpose();

    let x = care(&a, &b, &q, &r, Some(&n)).unwrap();
    let x_red = care(&a_red, &b, &q_red, &r, None).unwrap();
    assert!((&x - &x_red).norm() <= 1e-10 * x.norm());
    let rel = care_rel_residual(&a, &b, &q, &r, Some(&n), &x);
    eprintln!("care with N: ‖Res‖/‖Q‖ = {rel:e}");
    assert!(rel <= 1e-9);
    assert!(max_real_part(&(&a - &b * care_gain(&b, &r, Some(&n), &x))) < 0.0);

    let (ad, bd) = zoh(&a, &b, 0.005);
    let ad_red = &ad - &bd * &r_inv * n.transpose();
    let x = dare(&ad, &bd, &q, &r, Some(&n)).unwrap();
    let x_red = dare(&ad_red, &bd, &q_red, &r, None).unwrap();
    assert!((&x - &x_red).norm() <= 1e-10 * x.norm());
    let rel = dare_rel_residual(&ad, &bd, &q, &r, Some(&n), &x);
    eprintln!("dare with N: ‖Res‖/‖Q‖ = {rel:e}");
    assert!(rel <= 1e-9);
    assert!(spectral_radius(&(&ad - &bd * dare_gain(&ad, &bd, &r, Some(&n), &x))) < 1.0);
}

#[test]
fn unstabilisable_pairs_are_errors() {
    // Unstable mode λ = 1 with a zero row of B (its input column is zero).
    let a = m(3, 3, &[1.0, 0.0, 0.0, 0.3, -2.0, 1.0, 0.0, -1.0, -0.5]);
    let b = m(3, 1, &[0.0, 1.0, 0.0]);
    let one = s(1.0);
    assert_eq!(
        care(&a, &b, &Mat::identity(3, 3), &one, None),
        Err(LinearError::NotStabilizable)
    );
    // Q blind to the unstable mode: still no stabilising solution.
    let q = Mat::from_diagonal(&nalgebra::DVector::from_vec(vec![0.0, 1.0, 1.0]));
    assert_eq!(care(&a, &b, &q, &one, None), Err(LinearError::NotStabilizable));
    let ad = m(3, 3, &[1.1, 0.0, 0.0, 0.3, 0.5, 0.2, 0.0, -0.2, 0.4]);
    assert_eq!(
        dare(&ad, &b, &Mat::identity(3, 3), &one, None),
        Err(LinearError::NotStabilizable)
    );
    assert_eq!(dare(&ad, &b, &q, &one, None), Err(LinearError::NotStabilizable));
}

/// A 14-state flexible system plus an undamped mode (or a rigid-body integrator) that
/// the inputs cannot reach: the Hamiltonian has eigenvalues on the imaginary axis, the
/// sign iteration cannot converge and must stop at its cap.
#[test]
fn uncontrollable_marginal_modes_terminate_with_an_error() {
    let (a0, b0) = flexible_arm(14, 3, 111);
    for marginal in [m(2, 2, &[0.0, 20.0, -20.0, 0.0]), m(2, 2, &[0.0, 1.0, 0.0, 0.0])] {
        let mut a = Mat::zeros(16, 16);
        a.view_mut((0, 0), (14, 14)).copy_from(&a0);
        a.view_mut((14, 14), (2, 2)).copy_from(&marginal);
        a[(0, 14)] = 0.5; // coupled into the flexible states, but not from the inputs
        let mut b = Mat::zeros(16, 3);
        b.view_mut((0, 0), (14, 3)).copy_from(&b0);
        let q = Mat::identity(16, 16);
        let r = Mat::identity(3, 3);
        let start = std::time::Instant::now();
        assert_eq!(care(&a, &b, &q, &r, None), Err(LinearError::NotStabilizable));
        let (ad, bd) = zoh(&a, &b, DT);
        assert_eq!(dare(&ad, &bd, &q, &r, None), Err(LinearError::NotStabilizable));
        assert!(start.elapsed().as_secs_f64() < 5.0);
    }
}

#[test]
fn unobserved_marginal_mode_has_no_stabilising_solution() {
    // Controllable undamped oscillator that Q does not weight: the optimal control
    // leaves it undamped, so no stabilising solution exists.
    let a = m(2, 2, &[0.0, 1.0, -4.0, 0.0]);
    let b = m(2, 1, &[0.0, 1.0]);
    let q = Mat::zeros(2, 2);
    let err = care(&a, &b, &q, &s(1.0), None).unwrap_err();
    assert!(
        matches!(
            err,
            LinearError::NoConvergence { .. } | LinearError::NoStabilizingSolution { .. }
        ),
        "{err:?}"
    );
    let (ad, bd) = zoh(&a, &b, 0.1);
    let err = dare(&ad, &bd, &q, &s(1.0), None).unwrap_err();
    assert!(
        matches!(
            err,
            LinearError::NoConvergence { .. } | LinearError::NoStabilizingSolution { .. }
        ),
        "{err:?}"
    );
}

#[test]
fn r_must_be_symmetric_positive_definite() {
    let a = -Mat::identity(2, 2);
    let b = Mat::identity(2, 2);
    let q = Mat::identity(2, 2);
    let pd = Err(LinearError::NotPositiveDefinite { what: "R" });
    for r in [
        m(2, 2, &[1.0, 0.0, 0.0, -1.0]),
        m(2, 2, &[1.0, 0.0, 0.0, 0.0]),
        m(2, 2, &[1.0, 0.5, 0.0, 1.0]),
    ] {
        assert_eq!(care(&a, &b, &q, &r, None), pd);
        assert_eq!(dare(&(&a * -0.5), &b, &q, &r, None), pd);
    }
}

#[test]
fn dimension_mismatch_is_rejected() {
    let a = -Mat::identity(3, 3);
    let b = Mat::zeros(3, 2);
    let q = Mat::identity(3, 3);
    let r = Mat::identity(2, 2);
    let bad = |res: Result<Mat, LinearError>| matches!(res, Err(LinearError::DimensionMismatch { .. }));
    for solver in [care, dare] {
        assert!(bad(solver(&Mat::zeros(3, 2), &b, &q, &r, None)));
        assert!(bad(solver(&a, &Mat::zeros(2, 2), &q, &r, None)));
        assert!(bad(solver(&a, &b, &Mat::identity(2, 2), &r, None)));
        assert!(bad(solver(&a, &b, &q, &Mat::identity(3, 3), None)));
        assert!(bad(solver(&a, &b, &q, &r, Some(&Mat::zeros(2, 3)))));
    }
}
