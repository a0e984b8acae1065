//! Natural frequencies of the assumed-modes arm against closed forms and
//! independently solved frequency equations.

use flexarm_model::assumed_modes::{
    ArmSpec, AssumedModesData, BodySpec, Constraint, FlexibleLinkSpec, JointSpec, LinkSpec, ShapeChoice,
    StructuralDamping, compile, dynamics_terms, modal_analysis, uniform_link,
};
use nalgebra::DMatrix;

const LENGTH_M: f64 = 1.2;
const MU_KG_M: f64 = 2.0;
const EI_N_M2: f64 = 30.0;

/// sqrt(EI / (μ L⁴)), rad/s: eq 4.16 without λ².
fn frequency_unit() -> f64 {
    (EI_N_M2 / (MU_KG_M * LENGTH_M.powi(4))).sqrt()
}

/// One joint carrying a flexible link with bending along y only, no gravity.
fn beam(shape: ShapeChoice, modes: usize) -> FlexibleLinkSpec {
    FlexibleLinkSpec {
        shape,
        bending_modes_z: 0,
        ..uniform_link(LENGTH_M, MU_KG_M * LENGTH_M, EI_N_M2, modes)
    }
}

fn arm(link: FlexibleLinkSpec, hub_inertia_kg_m2: f64, bodies: Vec<BodySpec>) -> ArmSpec {
    ArmSpec {
        gravity_m_s2: 0.0,
        joints: vec![JointSpec {
            name: "hub".into(),
            fixed_rotations: Vec::new(),
            motor_inertia_kg_m2: 0.0,
            hub_inertia_kg_m2,
            drive_stiffness_n_m_rad: None,
            viscous_damping_n_m_s_rad: 0.0,
            link: LinkSpec::Flexible(link),
        }],
        bodies,
        structural_damping: StructuralDamping::None,
    }
}

fn tip_mass(link: &str, x_m: f64, mass_kg: f64) -> BodySpec {
    BodySpec {
        name: "tip".into(),
        link: link.into(),
        position_along_m: x_m,
        offset_m: [0.0; 3],
        mass_kg,
        inertia_kg_m2: [[0.0; 3]; 3],
    }
}

fn frequencies(spec: &ArmSpec, constraint: Constraint) -> Vec<f64> {
    let model = compile(spec).unwrap();
    let mut data = AssumedModesData::new(&model);
    let q = vec![0.0; model.coordinate_count()];
    modal_analysis(&model, &mut data, &q, constraint)
        .unwrap()
        .frequencies_rad_s
}

/// A root of f in [a, b] by bisection (f(a), f(b) of opposite signs).
fn bisect(f: impl Fn(f64) -> f64, mut a: f64, mut b: f64) -> f64 {
    let fa0 = f(a);
    assert!(fa0 * f(b) < 0.0);
    for _ in 0..200 {
        let m = 0.5 * (a + b);
        if f(m) * f(a) <= 0.0 {
            b = m;
        } else {
            a = m;
        }
    }
    0.5 * (a + b)
}

/// Eq 4.16: a clamped-free beam (its joint locked) has ω_i = λ_i² sqrt(EI/(μL⁴))
/// with λ = 1.8751, 4.6941, 7.8548 (the roots of 1 + cos λ cosh λ = 0, to
/// more digits than the thesis quotes). The eigenfunction shapes (eq 4.15)
/// give them to 1e-6; the polynomial (Rayleigh-Ritz) shapes approach the first
/// from above as modes are added; the cubic of eq 4.17 gives sqrt(420/33)
/// = 3.5675 in place of 3.5160.
#[test]
fn clamped_free_frequencies_match_eq_4_16() {
    let lambda = [
        1.875_104_068_711_961,
        4.694_091_132_974_175,
        7.854_757_438_237_613,
    ];
    let w = frequencies(
        &arm(beam(ShapeChoice::ClampedFree, 3), 0.0, vec![]),
        Constraint::Locked,
    );
    for (computed, l) in w.iter().zip(lambda) {
        let expected = l * l * frequency_unit();
        assert!(
            (computed / expected - 1.0).abs() < 1e-6,
            "{computed} vs {expected}"
        );
    }
    let first = lambda[0].powi(2) * frequency_unit();
    let mut previous = f64::INFINITY;
    for modes in 2..=6 {
        let w = frequencies(
            &arm(beam(ShapeChoice::Polynomial, modes), 0.0, vec![]),
            Constraint::Locked,
        )[0];
        assert!(w >= first * (1.0 - 1e-12) && w < previous, "{modes}: {w}");
        previous = w;
    }
    assert!((previous / first - 1.0).abs() < 1e-6, "{previous} vs {first}");
    let cubic = frequencies(&arm(beam(ShapeChoice::Cubic, 1), 0.0, vec![]), Constraint::Locked)[0];
    assert!((cubic / ((420.0f64 / 33.0).sqrt() * frequency_unit()) - 1.0).abs() < 1e-12);
}

/// A cantilever with a tip mass M: 1 + cos λ cosh λ + (M/(μL)) λ (cos λ sinh λ
/// − sin λ cosh λ) = 0, solved here by bisection. The clamped-mass
/// eigenfunction gives the first frequency with one mode; clamped-free shapes
/// converge to it as modes are added.
#[test]
fn cantilever_with_tip_mass_matches_its_frequency_equation() {
    let tip_kg = 0.7 * MU_KG_M * LENGTH_M;
    let ratio = tip_kg / (MU_KG_M * LENGTH_M);
    let equation = |l: f64| 1.0 + l.cos() * l.cosh() + ratio * l * (l.cos() * l.sinh() - l.sin() * l.cosh());
    let expected = bisect(equation, 0.5, 1.875).powi(2) * frequency_unit();
    let with_tip = |shape, modes| arm(beam(shape, modes), 0.0, vec![tip_mass("hub", LENGTH_M, tip_kg)]);
    let exact = frequencies(
        &with_tip(ShapeChoice::ClampedMass { tip_mass_kg: tip_kg }, 1),
        Constraint::Locked,
    )[0];
    assert!((exact / expected - 1.0).abs() < 1e-6, "{exact} vs {expected}");
    let approximate = frequencies(&with_tip(ShapeChoice::ClampedFree, 5), Constraint::Locked)[0];
    assert!(
        (approximate / expected - 1.0).abs() < 1e-4,
        "{approximate} vs {expected}"
    );
}

/// The hub-beam: a beam clamped to a free hub of inertia I_h (no radius).
/// With the absolute deflection Y = xθ + w, Y(0) = 0, Y′(0) = θ, the hub
/// equation I_h θ̈ = EI Y″(0), and a free tip Y″(L) = Y‴(L) = 0, harmonic
/// motion Y = Φ e^{iωt}, β⁴ = μω²/EI, and
/// Φ = a(cosh βx − cos βx) + b sinh βx + c sin βx (so Φ(0) = 0), the hub
/// equation gives a = −½ η λ³ (b + c) with η = I_h/(μL³), λ = βL, and the
/// two tip conditions a(ch + co) + b sh − c si = 0, a(sh − si) + b ch − c co = 0
/// have a solution when sin λ cosh λ − sinh λ cos λ + η λ³ (1 + cos λ cosh λ) = 0
/// (η → ∞: clamped-free, 1 + cos λ cosh λ = 0; η → 0: pinned-free,
/// tan λ = tanh λ). The unlocked model's first non-zero frequency is its root
/// (to 1e-7 with six clamped-free modes).
#[test]
fn hub_beam_unlocked_frequency_matches_the_pinned_hub_equation() {
    for eta in [0.5, 2.0] {
        let hub = eta * MU_KG_M * LENGTH_M.powi(3);
        let equation =
            |l: f64| l.sin() * l.cosh() - l.sinh() * l.cos() + eta * l.powi(3) * (1.0 + l.cos() * l.cosh());
        let expected = bisect(equation, 1.9, 3.93).powi(2) * frequency_unit();
        let w = frequencies(
            &arm(beam(ShapeChoice::ClampedFree, 6), hub, vec![]),
            Constraint::Unlocked,
        );
        assert!(w[0].abs() < 1e-6 * expected, "rigid mode {}", w[0]);
        assert!(
            (w[1] / expected - 1.0).abs() < 1e-7,
            "η {eta}: {} vs {expected}",
            w[1]
        );
    }
}

/// Geometric stiffening (§4.2.2): on a hub spinning at Ω, a cantilever's first
/// out-of-plane bending frequency rises as ω² = ω0² + k_s Ω², with the
/// Southwell coefficient k_s ≈ 1.193 for no hub radius. The linearisation of
/// the flexible rows about steady spin (joint rate Ω held) gives
/// ω² = eig(D_pp⁻¹ ∂(C q̇ + ∂V/∂q)_p/∂p); without stiffening k_s = 0.
#[test]
fn spinning_beam_stiffens_with_the_southwell_coefficient() {
    for (stiffening, expected) in [(true, 1.193), (false, 0.0)] {
        let link = FlexibleLinkSpec {
            bending_modes_y: 0,
            bending_modes_z: 3,
            geometric_stiffening: stiffening,
            ..uniform_link(LENGTH_M, MU_KG_M * LENGTH_M, EI_N_M2, 3)
        };
        let model = compile(&arm(link, 1.0, vec![])).unwrap();
        let mut data = AssumedModesData::new(&model);
        let omega0 = 1.875_104_068_711_961f64.powi(2) * frequency_unit();
        let spin = 0.2 * omega0;
        let flexible: Vec<usize> = model.flexible_coordinates().collect();
        let n = model.coordinate_count();
        let mut qd = vec![0.0; n];
        qd[0] = spin;
        let forces = |data: &mut AssumedModesData, q: &[f64]| {
            dynamics_terms(&model, data, q, &qd).unwrap();
            flexible
                .iter()
                .map(|&i| data.velocity_product[i] + data.potential_gradient[i])
                .collect::<Vec<f64>>()
        };
        let m = flexible.len();
        let h = 1e-6;
        let mut k = DMatrix::zeros(m, m);
        for (c, &j) in flexible.iter().enumerate() {
            let mut q = vec![0.0; n];
            q[j] = h;
            let plus = forces(&mut data, &q);
            q[j] = -h;
            let minus = forces(&mut data, &q);
            for r in 0..m {
                k[(r, c)] = (plus[r] - minus[r]) / (2.0 * h);
            }
        }
        dynamics_terms(&model, &mut data, &vec![0.0; n], &vec![0.0; n]).unwrap();
        let d = DMatrix::from_fn(m, m, |r, c| data.mass_matrix[(flexible[r], flexible[c])]);
        let eig = (d.clone().try_inverse().unwrap() * k).complex_eigenvalues();
        let w2 = eig.iter().map(|e| e.re).fold(f64::INFINITY, f64::min);
        let ks = (w2 - omega0 * omega0) / (spin * spin);
        assert!(
            (ks - expected).abs() < 2e-3,
            "stiffening {stiffening}: k_s = {ks}"
        );
    }
}

/// Eqs 3.6, 3.7 and 3.8: two point masses on a chain of two nearly massless cantilevers
/// (μ a millionth of the masses per metre), joints locked, arm straight: the
/// flexibility matrix a11 = 1/k1, a12 = (1 + 3L2/(2L1))/k1, a22 = 1/k2 +
/// (1 + 3L2/L1 + 3L2²/L1²)/k1 with the tip stiffnesses k = 3EI/L³ gives the
/// two frequencies from det[[a11 m1 − 1/ω², a12 m2], [a21 m1, a22 m2 − 1/ω²]]
/// = 0, once per bending plane. The static deflection of each massless link is
/// a cubic, so the polynomial shapes (x/L)², (x/L)³ represent it exactly.
#[test]
fn massless_links_with_point_masses_match_the_two_mass_cantilever() {
    let (l1, l2, ei1, ei2, m1, m2) = (0.8, 0.6, 40.0, 15.0, 3.0, 1.2);
    let link = |length: f64, ei: f64| {
        LinkSpec::Flexible(FlexibleLinkSpec {
            shape: ShapeChoice::Polynomial,
            ..uniform_link(length, 1e-6 * length, ei, 2)
        })
    };
    let mut spec = arm(beam(ShapeChoice::Polynomial, 2), 0.0, vec![]);
    spec.joints[0].link = link(l1, ei1);
    let mut elbow = spec.joints[0].clone();
    elbow.name = "elbow".into();
    elbow.link = link(l2, ei2);
    spec.joints.push(elbow);
    spec.bodies = vec![tip_mass("hub", l1, m1), tip_mass("elbow", l2, m2)];
    let (k1, k2) = (3.0 * ei1 / l1.powi(3), 3.0 * ei2 / l2.powi(3));
    let a11 = 1.0 / k1;
    let a12 = (1.0 + 1.5 * l2 / l1) / k1;
    let a22 = 1.0 / k2 + (1.0 + 3.0 * l2 / l1 + 3.0 * l2 * l2 / (l1 * l1)) / k1;
    let trace = a11 * m1 + a22 * m2;
    let det = (a11 * a22 - a12 * a12) * m1 * m2;
    let root = (trace * trace - 4.0 * det).sqrt();
    let first = (2.0 / (trace + root)).sqrt();
    let second = (2.0 / (trace - root)).sqrt();
    let w = frequencies(&spec, Constraint::Locked);
    for (computed, expected) in w.iter().zip([first, first, second, second]) {
        assert!(
            (computed / expected - 1.0).abs() < 1e-5,
            "{computed} vs {expected}"
        );
    }
    // One massless cantilever with a tip mass: ω = sqrt(3EI/(L³ M)) with the cubic.
    let single = arm(
        FlexibleLinkSpec {
            shape: ShapeChoice::Cubic,
            bending_modes_z: 0,
            ..uniform_link(l1, 1e-6 * l1, ei1, 1)
        },
        0.0,
        vec![tip_mass("hub", l1, m1)],
    );
    let w = frequencies(&single, Constraint::Locked)[0];
    assert!((w / (k1 / m1).sqrt() - 1.0).abs() < 1e-6, "{w}");
}
