//! Parity with SciPy's `welch`, `csd` and `coherence` on the same signals
//! (tests/fixtures/make_fixtures.py writes SciPy's answers; both sides
//! generate the signals from the same integer generator and recursion, so
//! the signals are equal bit for bit): every density, cross density and
//! coherence agrees to 1e-12 of the array's largest value (the coherence
//! above the 0 Hz line where the segments' means are removed). The worst
//! relative differences are printed (`-- --nocapture`; benches/compare_scipy.py shows them).

use flexarm_ident::frf::{Frf, FrfEstimator};
use flexarm_ident::spectra::{Detrend, WelchSettings, cross_spectra};
use flexarm_ident::window::Window;
use serde::Deserialize;

#[derive(Deserialize)]
struct Fixture {
    scipy: String,
    signals: Signals,
    cases: Vec<Case>,
}

#[derive(Deserialize)]
struct Signals {
    seed: u64,
    samples: usize,
    fs_hz: f64,
    a1: f64,
    a2: f64,
    noise: f64,
}

#[derive(Deserialize)]
struct Case {
    name: String,
    window: String,
    nperseg: usize,
    noverlap: usize,
    detrend: String,
    frequencies_hz: Vec<f64>,
    pxx: Vec<f64>,
    pyy: Vec<f64>,
    pxy_re: Vec<f64>,
    pxy_im: Vec<f64>,
    coherence: Vec<f64>,
}

/// The force and the response of make_fixtures.py (its docstring).
fn signals(s: &Signals) -> (Vec<f64>, Vec<f64>) {
    const A: u64 = 6364136223846793005;
    const C: u64 = 1442695040888963407;
    let mut state = s.seed;
    let mut draw = || {
        state = state.wrapping_mul(A).wrapping_add(C);
        (state >> 11) as f64 / 9007199254740992.0 - 0.5
    };
    let (mut r1, mut r2) = (0.0, 0.0);
    let mut force = Vec::with_capacity(s.samples);
    let mut response = Vec::with_capacity(s.samples);
    for _ in 0..s.samples {
        let f = draw();
        let n = s.noise * draw();
        let r = s.a1 * r1 + s.a2 * r2 + f;
        (r2, r1) = (r1, r);
        force.push(f);
        response.push(r + n);
    }
    (force, response)
}

fn assert_close(what: &str, case: &str, ours: &[f64], scipy: &[f64]) {
    assert_eq!(ours.len(), scipy.len(), "{case}: {what} lengths");
    let scale = scipy.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let worst = ours
        .iter()
        .zip(scipy)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    println!(
        "{case:<28} {what:<12} worst difference / largest value {:.1e}",
        worst / scale
    );
    assert!(
        worst <= 1e-12 * scale,
        "{case}: {what} differs by {worst:e} of {scale:e}"
    );
}

#[test]
fn spectra_and_coherence_match_scipy() {
    let fixture: Fixture = serde_json::from_str(include_str!("fixtures/spectra.json")).unwrap();
    let (force, response) = signals(&fixture.signals);
    assert!(!fixture.scipy.is_empty());
    assert_eq!(fixture.cases.len(), 4);
    for case in &fixture.cases {
        let settings = WelchSettings {
            segment_samples: case.nperseg,
            overlap_samples: case.noverlap,
            window: match case.window.as_str() {
                "hann" => Window::Hann,
                "flattop" => Window::FlatTop,
                "boxcar" => Window::Rectangular,
                other => panic!("window {other}"),
            },
            detrend: if case.detrend == "constant" {
                Detrend::Mean
            } else {
                Detrend::None
            },
        };
        let spectra = cross_spectra(fixture.signals.fs_hz, &force, &[&response], &settings).unwrap();
        let name = &case.name;
        assert_close("frequencies", name, &spectra.frequencies_hz, &case.frequencies_hz);
        assert_close("Pxx", name, &spectra.input, &case.pxx);
        assert_close("Pyy", name, &spectra.outputs[0], &case.pyy);
        // Pxy as its magnitude-scaled parts: re and im side by side.
        let ours: Vec<f64> = spectra.cross[0].iter().flat_map(|c| [c.re, c.im]).collect();
        let scipy: Vec<f64> = case
            .pxy_re
            .iter()
            .zip(&case.pxy_im)
            .flat_map(|(r, i)| [*r, *i])
            .collect();
        assert_close("Pxy", name, &ours, &scipy);
        // With the means removed the 0 Hz line is undefined (NaN); SciPy
        // gives the ratio of its round-off.
        let coherence = Frf::from_spectra(&spectra, 0, FrfEstimator::H1).coherence;
        let first = match settings.detrend {
            Detrend::Mean => {
                assert!(coherence[0].is_nan(), "{name}: 0 Hz coherence {}", coherence[0]);
                1
            }
            Detrend::None => 0,
        };
        assert_close("coherence", name, &coherence[first..], &case.coherence[first..]);
    }
}
