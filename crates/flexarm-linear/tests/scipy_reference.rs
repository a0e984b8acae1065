//! Agreement with SciPy on seeded flexible-arm-like systems.
//!
//! The fixtures `tests/fixtures/arm14.json` and `arm28.json` are written by
//! `tests/fixtures/make_fixtures.py`, which records the Python, NumPy and SciPy versions and
//! the seed. Per case they hold A, B, Q, R (14 or 28 states, 3 inputs), the 1 ms
//! zero-order hold (Ad, Bd), e^{A·1ms}, and SciPy's `solve_continuous_are`,
//! `solve_discrete_are`, `solve_continuous_lyapunov`, `solve_discrete_lyapunov` and LQR gains,
//! all in flexarm-linear's conventions (lib.rs). `--nocapture` prints every comparison.
//!
//! # What the tolerances rest on
//!
//! Each equation in the fixtures also carries:
//!
//! - `x_ref`: SciPy's X refined until it stops moving, with every residual evaluated in
//!   x87 long double (u' = 2⁻⁶⁴) and the corrections solved in double (Newton for the
//!   Riccati equations). Its fixed point depends on the long-double residual only, not on
//!   the solver used for the corrections or on the starting point (refining our X instead
//!   of SciPy's lands on the same `x_ref` within its uncertainty: checked for every
//!   equation when the fixtures were made);
//! - `ref_uncertainty`: the size of the refinement's corrections once it has converged,
//!   i.e. how far long-double rounding of the residual moves X. Multiplied by u/u' = 2¹¹
//!   it is the double-precision noise floor δ of the equation: the accuracy to which any
//!   method that checks or refines X through its residual in double can pin X down;
//! - `cond`: a first-order normwise relative condition number (Kronecker form of the
//!   linearised equation). On these systems (a dense similarity with cond(T) = 100 and a
//!   mode in position/velocity form make ‖A‖_F 40–1200 times max |λ|) cond · u ranges from
//!   3·10⁻¹⁰ (CARE) to 4·10⁻⁵ (Stein, 28 states): a worst-case bound, two to six orders of
//!   magnitude above the errors either solver actually makes, so it is printed, not used.
//!
//! The checks are then:
//!
//! 1. agreement with SciPy, ‖X − X_scipy‖_F/‖X_scipy‖_F ≤ 1e-8 for every Riccati and
//!    Lyapunov solution and every LQR gain ([`TOL_SCIPY`]). The measured disagreements are
//!    4·10⁻¹³ to 4.8·10⁻⁹; the largest are SciPy's own DARE error (see the DARE test);
//! 2. accuracy against the reference, ‖X − x_ref‖/‖x_ref‖ ≤ 4 δ ([`tol_ref`]): our
//!    Riccati answers are as accurate as a residual in double can make them (measured
//!    0.2–1.0 δ). SciPy's Schur-based CARE can land below δ: on arm14_rigid it is 7 times
//!    closer to the reference than we are (3.8e-11 against our 2.6e-10, δ = 5.7e-10), with
//!    a 75 times larger residual. For the Lyapunov equations δ ≈ 5·10⁻⁹ while both direct
//!    solvers are within 7·10⁻¹¹ of the reference, so there this check is weaker than the
//!    1e-8 agreement with SciPy, which is the binding one;
//! 3. e^{AT} and the ZOH against SciPy and the long-double Taylor reference to
//!    10 · expm_cond · u ([`tol_expm`]).

use flexarm_linear::Mat;
use flexarm_linear::design::{dlqr, lqr};
use flexarm_linear::discretize::{c2d, discrete_cost, expm};
use flexarm_linear::lyapunov::{dlyap, lyap};
use flexarm_linear::riccati::{care, dare};
use serde_json::Value;

const FIXTURES: [(&str, &str); 2] = [
    ("arm14.json", include_str!("fixtures/arm14.json")),
    ("arm28.json", include_str!("fixtures/arm28.json")),
];

/// Unit roundoff of f64, 2⁻⁵³.
const U: f64 = f64::EPSILON / 2.0;

/// Unit roundoff of the x87 long double the references were refined in, 2⁻⁶⁴.
const U_LONG_DOUBLE: f64 = U / 2048.0;

/// Agreement asked of every Riccati/Lyapunov solution and LQR gain with SciPy's.
const TOL_SCIPY: f64 = 1e-8;

fn fixtures() -> Vec<Value> {
    FIXTURES
        .iter()
        .map(|(file, text)| serde_json::from_str(text).unwrap_or_else(|e| panic!("{file}: {e}")))
        .collect()
}

fn cases() -> Vec<Value> {
    fixtures()
        .into_iter()
        .flat_map(|f| f["cases"].as_array().expect("cases").clone())
        .collect()
}

/// A row-major nested list as a matrix.
fn mat(v: &Value) -> Mat {
    let rows: Vec<Vec<f64>> = serde_json::from_value(v.clone()).expect("matrix as nested lists");
    let n = rows.len();
    let m = rows.first().map_or(0, Vec::len);
    assert!(rows.iter().all(|r| r.len() == m), "ragged matrix");
    Mat::from_fn(n, m, |i, j| rows[i][j])
}

fn num(v: &Value) -> f64 {
    v.as_f64().expect("number")
}

fn name(case: &Value) -> &str {
    case["name"].as_str().expect("case name")
}

/// ‖x − reference‖_F / ‖reference‖_F.
fn rel(x: &Mat, reference: &Mat) -> f64 {
    (x - reference).norm() / reference.norm()
}

/// flexarm-linear's normwise CARE residual (riccati.rs module documentation), in f64.
fn care_residual(a: &Mat, b: &Mat, q: &Mat, r: &Mat, n: Option<&Mat>, x: &Mat) -> f64 {
    let mut xb_n = x * b;
    if let Some(n) = n {
        xb_n += n;
    }
    let k = r.clone().cholesky().expect("R SPD").solve(&xb_n.transpose());
    let atx = a.transpose() * x;
    let quad = &xb_n * k;
    let res = &atx + atx.transpose() - &quad + q;
    res.norm() / (q.norm() + 2.0 * atx.norm() + quad.norm())
}

/// flexarm-linear's normwise DARE residual, in f64.
fn dare_residual(a: &Mat, b: &Mat, q: &Mat, r: &Mat, n: Option<&Mat>, x: &Mat) -> f64 {
    let mut at_xb_n = a.transpose() * x * b;
    if let Some(n) = n {
        at_xb_n += n;
    }
    let s = r + b.transpose() * x * b;
    let k = s.cholesky().expect("R + BᵀXB SPD").solve(&at_xb_n.transpose());
    let atxa = a.transpose() * x * a;
    let quad = &at_xb_n * k;
    let res = &atxa - x - &quad + q;
    res.norm() / (q.norm() + x.norm() + atxa.norm() + quad.norm())
}

fn lyap_residual(a: &Mat, q: &Mat, x: &Mat) -> f64 {
    (a * x + x * a.transpose() + q).norm() / (q.norm() + 2.0 * a.norm() * x.norm())
}

fn dlyap_residual(a: &Mat, q: &Mat, x: &Mat) -> f64 {
    (a * x * a.transpose() - x + q).norm() / (q.norm() + (1.0 + a.norm_squared()) * x.norm())
}

/// Collects every comparison of a test and fails at the end with all the violations, so
/// that one run shows the whole picture.
#[derive(Default)]
struct Checks {
    failures: Vec<String>,
}

impl Checks {
    fn at_most(&mut self, what: &str, value: f64, tol: f64) {
        // NaN fails too.
        if value.is_nan() || value > tol {
            self.failures.push(format!("{what}: {value:e} > {tol:e}"));
        }
    }

    fn finish(self) {
        assert!(self.failures.is_empty(), "{}", self.failures.join("\n"));
    }
}

/// The double-precision noise floor δ = (u/u') · ref_uncertainty of an equation (module
/// documentation), and the accuracy asked of us against the reference: 4 δ.
fn tol_ref(rec: &Value) -> f64 {
    4.0 * num(&rec["ref_uncertainty"]) * U / U_LONG_DOUBLE
}

/// Checks our X (and K) of one equation against SciPy's and against the reference, and
/// prints both errors, SciPy's error, the residuals (f64, one formula for all three) and
/// the conditioning.
fn check_solution(
    checks: &mut Checks,
    label: &str,
    rec: &Value,
    x: &Mat,
    k: Option<&Mat>,
    residual: impl Fn(&Mat) -> f64,
) {
    let scipy = mat(&rec["x"]);
    let x_ref = mat(&rec["x_ref"]);
    let (vs_scipy, vs_ref) = (rel(x, &scipy), rel(x, &x_ref));
    let tol = tol_ref(rec);
    eprintln!(
        "{label:20} X ours−scipy {vs_scipy:7.1e} | vs ref: ours {vs_ref:7.1e} scipy {:7.1e} \
         (tol {tol:7.1e}) | residual: ours {:7.1e} scipy {:7.1e} ref {:7.1e} | cond·u {:7.1e}",
        rel(&scipy, &x_ref),
        residual(x),
        residual(&scipy),
        residual(&x_ref),
        num(&rec["cond"]) * U,
    );
    checks.at_most(&format!("{label} X vs SciPy"), vs_scipy, TOL_SCIPY);
    checks.at_most(&format!("{label} X vs reference"), vs_ref, tol);
    if let Some(k) = k {
        let (scipy, k_ref) = (mat(&rec["k"]), mat(&rec["k_ref"]));
        let (vs_scipy, vs_ref) = (rel(k, &scipy), rel(k, &k_ref));
        eprintln!(
            "{label:20} K ours−scipy {vs_scipy:7.1e} | vs ref: ours {vs_ref:7.1e} scipy {:7.1e}",
            rel(&scipy, &k_ref)
        );
        checks.at_most(&format!("{label} K vs SciPy"), vs_scipy, TOL_SCIPY);
        checks.at_most(&format!("{label} K vs reference"), vs_ref, tol);
    }
}

#[test]
fn fixtures_record_versions_and_seed() {
    for f in fixtures() {
        for key in ["python", "numpy", "scipy"] {
            assert!(f["versions"][key].is_string(), "missing {key} version");
        }
        assert!(f["seed"].is_u64());
        for case in f["cases"].as_array().unwrap() {
            let n = case["n"].as_u64().unwrap() as usize;
            let m = case["m"].as_u64().unwrap() as usize;
            assert!(
                [14, 28].contains(&n) && m == 3,
                "{}: {n} states, {m} inputs",
                name(case)
            );
            assert_eq!(mat(&case["a"]).shape(), (n, n));
            assert_eq!(mat(&case["b"]).shape(), (n, m));
            assert!(num(&case["description"]["cond_T"]) <= 100.0 * (1.0 + 1e-9));
        }
    }
}

#[test]
fn care_and_lqr_match_scipy() {
    let mut checks = Checks::default();
    for case in cases().iter().filter(|c| !c["care"].is_null()) {
        let (a, b, q, r) = (mat(&case["a"]), mat(&case["b"]), mat(&case["q"]), mat(&case["r"]));
        let reg = lqr(&a, &b, &q, &r, None).unwrap();
        assert_eq!(care(&a, &b, &q, &r, None).unwrap(), reg.riccati);
        assert!(reg.closed_loop_poles.iter().all(|l| l.re < 0.0));
        check_solution(
            &mut checks,
            &format!("{} care", name(case)),
            &case["care"],
            &reg.riccati,
            Some(&reg.gain),
            |x| care_residual(&a, &b, &q, &r, None, x),
        );
    }
    checks.finish();
}

#[test]
fn dare_and_dlqr_match_scipy() {
    // SciPy's DARE (ordered QZ of the symplectic pencil) is the less accurate of the two
    // solvers on these 1 ms systems, where the pencil's eigenvalues crowd around z = 1:
    // its X is 0.8–5.1·10⁻⁹ off the reference with residuals of 0.5–2.6·10⁻¹¹, where ours is
    // 4·10⁻¹²–3·10⁻¹⁰ off with residuals at the reference's own level. (With the sampled
    // continuous cost of arm14_cross, Qd and Rd of order T, SciPy is accurate: 4·10⁻¹³.)
    // The agreement with SciPy therefore measures SciPy's error, and on arm14_rigid (a
    // double integrator: eigenvalues of Ad exactly at 1) it is 4.8e-9, a margin of only ≈ 2
    // below 1e-8 (δ is 5.7e-10 there and cond·u = 4.7e-6, so SciPy's error is within what
    // its algorithm may make). The reference check is what holds us to the noise floor.
    let mut checks = Checks::default();
    for case in cases().iter().filter(|c| !c["dare"].is_null()) {
        let (a, b, q, r) = (
            mat(&case["ad"]),
            mat(&case["bd"]),
            mat(&case["q"]),
            mat(&case["r"]),
        );
        let reg = dlqr(&a, &b, &q, &r, None).unwrap();
        assert_eq!(dare(&a, &b, &q, &r, None).unwrap(), reg.riccati);
        assert!(reg.closed_loop_poles.iter().all(|l| l.norm() < 1.0));
        check_solution(
            &mut checks,
            &format!("{} dare", name(case)),
            &case["dare"],
            &reg.riccati,
            Some(&reg.gain),
            |x| dare_residual(&a, &b, &q, &r, None, x),
        );
    }
    checks.finish();
}

#[test]
fn cross_terms_match_scipy() {
    let mut checks = Checks::default();
    let cases = cases();
    let with_n: Vec<&Value> = cases.iter().filter(|c| !c["care_n"].is_null()).collect();
    assert!(!with_n.is_empty(), "no cross-term case in the fixtures");
    for case in with_n {
        // CARE with a random N such that [[Q, N], [Nᵀ, R]] ⪰ 0.
        let (a, b) = (mat(&case["a"]), mat(&case["b"]));
        let rec = &case["care_n"];
        let (q, r, n) = (mat(&rec["q"]), mat(&rec["r"]), mat(&rec["n"]));
        let reg = lqr(&a, &b, &q, &r, Some(&n)).unwrap();
        assert_eq!(care(&a, &b, &q, &r, Some(&n)).unwrap(), reg.riccati);
        assert!(reg.closed_loop_poles.iter().all(|l| l.re < 0.0));
        check_solution(
            &mut checks,
            &format!("{} care N", name(case)),
            rec,
            &reg.riccati,
            Some(&reg.gain),
            |x| care_residual(&a, &b, &q, &r, Some(&n), x),
        );

        // The sampled-data LQR: (Qd, Rd, Nd), the exact discrete equivalent of the
        // continuous cost (Q, R), and the DARE with that cross term on (Ad, Bd).
        let (ad, bd) = (mat(&case["ad"]), mat(&case["bd"]));
        let rec = &case["dare_n"];
        let (qd, rd, nd) = (mat(&rec["q"]), mat(&rec["r"]), mat(&rec["n"]));
        let reg = dlqr(&ad, &bd, &qd, &rd, Some(&nd)).unwrap();
        assert_eq!(dare(&ad, &bd, &qd, &rd, Some(&nd)).unwrap(), reg.riccati);
        assert!(reg.closed_loop_poles.iter().all(|l| l.norm() < 1.0));
        check_solution(
            &mut checks,
            &format!("{} dare N", name(case)),
            rec,
            &reg.riccati,
            Some(&reg.gain),
            |x| dare_residual(&ad, &bd, &qd, &rd, Some(&nd), x),
        );
    }
    checks.finish();
}

#[test]
fn lyap_matches_scipy() {
    let mut checks = Checks::default();
    for case in cases().iter().filter(|c| !c["lyap"].is_null()) {
        let a = mat(&case["a"]);
        let rec = &case["lyap"];
        let q = mat(&rec["q"]);
        let x = lyap(&a, &q).unwrap();
        let label = format!("{} lyap", name(case));
        check_solution(&mut checks, &label, rec, &x, None, |x| lyap_residual(&a, &q, x));
    }
    checks.finish();
}

#[test]
fn dlyap_matches_scipy() {
    // SciPy's solve_discrete_lyapunov uses its "bilinear" method at these sizes (a Cayley
    // transform to a continuous Lyapunov equation), ours Barraud's direct Schur method.
    let mut checks = Checks::default();
    for case in cases().iter().filter(|c| !c["dlyap"].is_null()) {
        let a = mat(&case["ad"]);
        let rec = &case["dlyap"];
        let q = mat(&rec["q"]);
        let x = dlyap(&a, &q).unwrap();
        let label = format!("{} dlyap", name(case));
        check_solution(&mut checks, &label, rec, &x, None, |x| dlyap_residual(&a, &q, x));
    }
    checks.finish();
}

/// Tolerance for an exponential: 10 × its relative condition number
/// (`scipy.linalg.expm_cond`, stored in the fixtures) × u, and never below 10⁻¹⁴ (a few
/// ulps of a 28×28 product). Scaling and squaring is forward stable to about cond · u
/// (Higham 2005; Al-Mohy & Higham 2009). arm14_rigid has its 24 Hz mode in
/// position/velocity form: ‖AT‖ = 369 with |λT| ≤ 0.31, expm_cond · u = 2.5e-12, and SciPy
/// itself is 7.8e-13 off the long-double reference there.
fn tol_expm(cond: f64) -> f64 {
    (10.0 * cond * U).max(1e-14)
}

#[test]
fn expm_matches_scipy() {
    let mut checks = Checks::default();
    for case in cases() {
        let e = expm(&(mat(&case["a"]) * num(&case["dt"])));
        let (scipy, e_ref) = (mat(&case["expm_a_dt"]), mat(&case["expm_a_dt_ref"]));
        let (vs_scipy, vs_ref) = (rel(&e, &scipy), rel(&e, &e_ref));
        let cond = num(&case["expm_cond"]);
        let label = format!("{} expm", name(&case));
        eprintln!(
            "{label:20} ours−scipy {vs_scipy:7.1e} | vs ref: ours {vs_ref:7.1e} scipy {:7.1e} | \
             cond·u {:7.1e}",
            rel(&scipy, &e_ref),
            cond * U
        );
        checks.at_most(&format!("{label} vs SciPy"), vs_scipy, tol_expm(cond));
        checks.at_most(&format!("{label} vs reference"), vs_ref, tol_expm(cond));
    }
    checks.finish();
}

#[test]
fn c2d_matches_scipy() {
    let mut checks = Checks::default();
    for case in cases() {
        let (a, b) = (mat(&case["a"]), mat(&case["b"]));
        let (ad, bd) = c2d(&a, &b, num(&case["dt"])).unwrap();
        // exp([[A, B], [0, 0]] T) is conditioned like e^{AT}: the block adds the smooth
        // integral of e^{As} B.
        let tol = tol_expm(num(&case["expm_cond"]));
        for (label, ours, scipy, reference) in [
            ("Ad", &ad, mat(&case["ad"]), mat(&case["ad_ref"])),
            ("Bd", &bd, mat(&case["bd"]), mat(&case["bd_ref"])),
        ] {
            let (vs_scipy, vs_ref) = (rel(ours, &scipy), rel(ours, &reference));
            let label = format!("{} c2d {label}", name(&case));
            eprintln!(
                "{label:20} ours−scipy {vs_scipy:7.1e} | vs ref: ours {vs_ref:7.1e} scipy {:7.1e}",
                rel(&scipy, &reference)
            );
            checks.at_most(&format!("{label} vs SciPy"), vs_scipy, tol);
            checks.at_most(&format!("{label} vs reference"), vs_ref, tol);
        }
    }
    checks.finish();
}

#[test]
fn discrete_cost_matches_scipy() {
    let mut checks = Checks::default();
    for case in cases().iter().filter(|c| !c["dare_n"].is_null()) {
        let (a, b, q, r) = (mat(&case["a"]), mat(&case["b"]), mat(&case["q"]), mat(&case["r"]));
        let rec = &case["dare_n"];
        let cost = discrete_cost(&a, &b, &q, &r, num(&case["dt"])).unwrap();
        // Both are Van Loan's exponential of the same 2(n + m) block matrix; the tolerance
        // is that exponential's conditioning, as for expm.
        let tol = tol_expm(num(&rec["van_loan_expm_cond"]));
        for (label, ours, scipy) in [
            ("Qd", &cost.q, mat(&rec["q"])),
            ("Rd", &cost.r, mat(&rec["r"])),
            ("Nd", &cost.n, mat(&rec["n"])),
        ] {
            let e = rel(ours, &scipy);
            eprintln!(
                "{} discrete_cost {label}: ours−scipy {e:7.1e} (tol {tol:7.1e})",
                name(case)
            );
            checks.at_most(&format!("{} discrete_cost {label}", name(case)), e, tol);
        }
    }
    checks.finish();
}
