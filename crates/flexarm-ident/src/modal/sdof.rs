//! The single-degree-of-freedom methods of §5.1.2 (Ewins, Modal Testing, the
//! thesis' reference [23]): around one resonance the FRF is taken
//! to be one mode's, the others' contributions nearly constant.
//!
//! Both work on the mobility Y = jω α (an FRF of another [`FrfKind`] is
//! converted), because one viscously damped mode's mobility,
//! Y = A jω / (ω_r² − ω² + 2jζω_rω), has exact properties: |Y| peaks at
//! ω_r; its half-power frequencies satisfy ω_a − ω_b = 2ζω_r; and it traces a
//! circle of diameter A / (2ζω_r) in the complex plane, on which a line at
//! frequency ω sits at the angle θ from the resonance point with
//! tan(θ/2) = (ω_r² − ω²) / (2ζω_rω).
//!
//! - [`peak_amplitude`]: the highest line in the band, refined by a
//!   least-squares parabola through the lines within 10 % of it; the
//!   half-power frequencies where |Y| crosses that peak over √2 (linear
//!   between lines); ζ = (ω_a − ω_b) / (2ω_r).
//! - [`circle_fit`]: a least-squares circle (Kåsa) through the lines of the
//!   resonance (|Y| above half its peak); then ω_r, ζ and the resonance
//!   point's angle θ_r from the lines' angles about the centre,
//!   θ_k = θ_r + 2 atan((ω_r² − ω_k²) / (2ζω_rω_k)), by least squares. That is
//!   Ewins' relation ζ = (ω_a² − ω_b²) / (2ω_r (ω_a tan(θ_a/2) + ω_b tan(θ_b/2)))
//!   (exact on the circle) over every line at once; his ω_r at the
//!   fastest sweep of the angle sits a relative O(ζ²) low and picks noise.
//!
//! Each returns the modal constant A_r (a complex number; real for a real
//! mode), so that near ω_r the receptance is A_r / (ω_r² − ω² + 2jζω_rω).
//! [`circle_fit_detail`] also returns what a plot of the fit shows (Ewins'
//! Nyquist plot, the thesis' Fig 5.7): the band's mobility, the lines fitted,
//! the circle and the points on it at ω_r and at the half-power frequencies.

use super::FrfKind;
use crate::Complex64;
use nalgebra::{Matrix3, Vector3};
use serde::{Deserialize, Serialize};
use std::f64::consts::TAU;
use thiserror::Error;

/// One mode's parameters from one FRF.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SdofEstimate {
    pub frequency_hz: f64,
    pub damping_ratio: f64,
    /// A_r (receptance units × (rad/s)²).
    pub modal_constant: Complex64,
    /// Lines of the FRF the estimate used.
    pub lines: usize,
    /// The fitted circle ([`circle_fit`] only).
    pub circle: Option<Circle>,
}

/// A circle in the complex plane of the mobility.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Circle {
    pub centre_re: f64,
    pub centre_im: f64,
    pub radius: f64,
}

/// A resonance that cannot be analysed in the band given.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum SdofError {
    #[error("the band {from_hz}-{to_hz} Hz holds {lines} defined lines; the method needs {needed}")]
    TooFewLines {
        from_hz: f64,
        to_hz: f64,
        lines: usize,
        needed: usize,
    },
    #[error(
        "the largest response in {from_hz}-{to_hz} Hz is at its edge ({at_hz} Hz): no resonance inside the band"
    )]
    PeakAtEdge { from_hz: f64, to_hz: f64, at_hz: f64 },
    #[error(
        "the response does not fall to half power on both sides of the peak at {peak_hz} Hz within {from_hz}-{to_hz} Hz"
    )]
    NoHalfPower { peak_hz: f64, from_hz: f64, to_hz: f64 },
    #[error(
        "the resonance at {peak_hz} Hz spans {lines} lines above half its peak; the circle fit needs {needed} (a finer resolution)"
    )]
    TooCoarse {
        peak_hz: f64,
        lines: usize,
        needed: usize,
    },
    #[error("the circle through the lines near {peak_hz} Hz is degenerate (collinear points)")]
    DegenerateCircle { peak_hz: f64 },
    #[error("the circle fit's angles near {peak_hz} Hz did not converge in {iterations} steps")]
    NotConverged { peak_hz: f64, iterations: usize },
}

/// Lines the circle fit needs above half the peak.
pub const CIRCLE_FIT_MIN_LINES: usize = 5;

/// Most Gauss-Newton steps of the circle fit's angle fit.
pub const CIRCLE_FIT_ITERATIONS: usize = 50;

/// The least-squares x of Σ (rowᵀ x − y)² over `rows`, three unknowns (the
/// normal equations by nalgebra's SVD); `None` when they are singular to
/// working precision (or not finite).
fn least_squares3(rows: impl IntoIterator<Item = ([f64; 3], f64)>) -> Option<[f64; 3]> {
    let mut normal = Matrix3::zeros();
    let mut rhs = Vector3::zeros();
    for (row, y) in rows {
        let r = Vector3::from(row);
        normal += r * r.transpose();
        rhs += r * y;
    }
    if !normal.iter().chain(rhs.iter()).all(|v| v.is_finite()) {
        return None;
    }
    let svd = normal.svd(true, true);
    let tolerance = 1e-14 * svd.singular_values.max();
    if svd.rank(tolerance) < 3 {
        return None;
    }
    let x = svd.solve(&rhs, tolerance).ok()?;
    Some([x[0], x[1], x[2]])
}

/// The band's defined lines as (ω, Y): the mobility, NaN lines skipped.
fn mobility_in_band(
    frequencies_hz: &[f64],
    values: &[Complex64],
    kind: FrfKind,
    band_hz: [f64; 2],
) -> Vec<(f64, Complex64)> {
    frequencies_hz
        .iter()
        .zip(values)
        .filter(|(f, v)| {
            **f >= band_hz[0] && **f <= band_hz[1] && **f > 0.0 && v.re.is_finite() && v.im.is_finite()
        })
        .map(|(&f, &v)| {
            let omega = TAU * f;
            (
                omega,
                v / kind.from_receptance(omega) * Complex64::new(0.0, omega),
            )
        })
        .collect()
}

/// The index of the largest |Y|, which must not be at either end.
fn peak_index(lines: &[(f64, Complex64)], band_hz: [f64; 2]) -> Result<usize, SdofError> {
    if lines.len() < 3 {
        return Err(SdofError::TooFewLines {
            from_hz: band_hz[0],
            to_hz: band_hz[1],
            lines: lines.len(),
            needed: 3,
        });
    }
    let peak = (0..lines.len())
        .max_by(|&a, &b| lines[a].1.norm().total_cmp(&lines[b].1.norm()))
        .expect("three lines at least");
    if peak == 0 || peak == lines.len() - 1 {
        return Err(SdofError::PeakAtEdge {
            from_hz: band_hz[0],
            to_hz: band_hz[1],
            at_hz: lines[peak].0 / TAU,
        });
    }
    Ok(peak)
}

/// The vertex (x, y) of the least-squares parabola through `points` (three
/// at least), x centred on the middle point for conditioning; the middle
/// point itself if they are not curved downwards.
fn parabola_vertex(points: &[(f64, f64)]) -> (f64, f64) {
    let centre = points[points.len() / 2];
    let rows = points.iter().map(|&(x, y)| {
        let dx = x - centre.0;
        ([dx * dx, dx, 1.0], y)
    });
    match least_squares3(rows) {
        Some([a, b, c]) if a < 0.0 => {
            let dx = -b / (2.0 * a);
            (centre.0 + dx, c - b * b / (4.0 * a))
        }
        _ => centre,
    }
}

/// Peak amplitude with half-power damping (module docs) in `band_hz`.
pub fn peak_amplitude(
    frequencies_hz: &[f64],
    values: &[Complex64],
    kind: FrfKind,
    band_hz: [f64; 2],
) -> Result<SdofEstimate, SdofError> {
    let lines = mobility_in_band(frequencies_hz, values, kind, band_hz);
    let peak = peak_index(&lines, band_hz)?;
    peak_amplitude_of(&lines, peak, band_hz)
}

/// [`peak_amplitude`] on the band's mobility `lines`, `peak` its highest.
fn peak_amplitude_of(
    lines: &[(f64, Complex64)],
    peak: usize,
    band_hz: [f64; 2],
) -> Result<SdofEstimate, SdofError> {
    // The top: the contiguous lines within 10 % of the highest (at least
    // its neighbours), a least-squares parabola through them.
    let top = |k: usize| lines[k].1.norm() >= 0.9 * lines[peak].1.norm();
    let first = (1..=peak)
        .rev()
        .take_while(|&k| top(k))
        .last()
        .unwrap_or(peak)
        .min(peak - 1);
    let last = (peak..lines.len() - 1)
        .take_while(|&k| top(k))
        .last()
        .unwrap_or(peak)
        .max(peak + 1);
    let around: Vec<(f64, f64)> = (first..=last).map(|k| (lines[k].0, lines[k].1.norm())).collect();
    let (omega_r, peak_magnitude) = parabola_vertex(&around);
    let half = peak_magnitude / std::f64::consts::SQRT_2;
    // The crossings of |Y| = half, searched outwards from the peak.
    let crossing = |k: usize, j: usize| -> Option<f64> {
        let (wk, yk) = (lines[k].0, lines[k].1.norm());
        let (wj, yj) = (lines[j].0, lines[j].1.norm());
        (yk >= half && yj < half).then(|| wk + (half - yk) / (yj - yk) * (wj - wk))
    };
    let below = (1..=peak).rev().find_map(|k| crossing(k, k - 1));
    let above = (peak..lines.len() - 1).find_map(|k| crossing(k, k + 1));
    let (Some(omega_b), Some(omega_a)) = (below, above) else {
        return Err(SdofError::NoHalfPower {
            peak_hz: omega_r / TAU,
            from_hz: band_hz[0],
            to_hz: band_hz[1],
        });
    };
    let zeta = (omega_a - omega_b) / (2.0 * omega_r);
    // Y(ω_r) = A / (2ζω_r), with the phase of the peak line.
    let direction = lines[peak].1 / lines[peak].1.norm();
    Ok(SdofEstimate {
        frequency_hz: omega_r / TAU,
        damping_ratio: zeta,
        modal_constant: direction * peak_magnitude * 2.0 * zeta * omega_r,
        lines: lines.len(),
        circle: None,
    })
}

/// The least-squares circle x² + y² + D x + E y + F = 0 through `points`.
fn fit_circle(points: &[Complex64]) -> Option<Circle> {
    let rows = points
        .iter()
        .map(|p| ([p.re, p.im, 1.0], -(p.re * p.re + p.im * p.im)));
    let [dd, ee, ff] = least_squares3(rows)?;
    let (cx, cy) = (-dd / 2.0, -ee / 2.0);
    let radius = (cx * cx + cy * cy - ff).sqrt();
    radius.is_finite().then_some(Circle {
        centre_re: cx,
        centre_im: cy,
        radius,
    })
}

/// The circle fit (module docs) around the resonance in `band_hz`.
pub fn circle_fit(
    frequencies_hz: &[f64],
    values: &[Complex64],
    kind: FrfKind,
    band_hz: [f64; 2],
) -> Result<SdofEstimate, SdofError> {
    circle_fit_detail(frequencies_hz, values, kind, band_hz).map(|d| d.estimate)
}

/// A circle fit with what its plot shows, all in the mobility plane ((m/s)/N).
#[derive(Debug, Clone, PartialEq)]
pub struct CircleFitDetail {
    /// The estimate [`circle_fit`] returns; its `circle` is [`Self::circle`].
    pub estimate: SdofEstimate,
    pub circle: Circle,
    /// The band's defined lines: (frequency in Hz, mobility).
    pub band_lines: Vec<(f64, Complex64)>,
    /// The lines the circle was fitted to (|Y| above half the peak), a
    /// contiguous range of `band_lines`.
    pub fitted: std::ops::Range<usize>,
    /// The point on the circle at ω_r (angle θ_r about the centre), with ω_r in Hz.
    pub natural: (f64, Complex64),
    /// The points on the circle at the half-power frequencies below and
    /// above ω_r, ω_r (√(1 + ζ²) ∓ ζ), where tan(θ/2) = ±1: θ_r ± 90°.
    pub half_power: [(f64, Complex64); 2],
}

/// [`circle_fit`] with its [`CircleFitDetail`].
pub fn circle_fit_detail(
    frequencies_hz: &[f64],
    values: &[Complex64],
    kind: FrfKind,
    band_hz: [f64; 2],
) -> Result<CircleFitDetail, SdofError> {
    let lines = mobility_in_band(frequencies_hz, values, kind, band_hz);
    let peak = peak_index(&lines, band_hz)?;
    let peak_hz = lines[peak].0 / TAU;
    // The resonance's lines: contiguous around the peak, |Y| above half of it.
    let half = lines[peak].1.norm() / 2.0;
    let first = (0..=peak)
        .rev()
        .take_while(|&k| lines[k].1.norm() >= half)
        .last()
        .unwrap_or(peak);
    let last = (peak..lines.len())
        .take_while(|&k| lines[k].1.norm() >= half)
        .last()
        .unwrap_or(peak);
    let resonance = &lines[first..=last];
    if resonance.len() < CIRCLE_FIT_MIN_LINES {
        return Err(SdofError::TooCoarse {
            peak_hz,
            lines: resonance.len(),
            needed: CIRCLE_FIT_MIN_LINES,
        });
    }
    let points: Vec<Complex64> = resonance.iter().map(|(_, y)| *y).collect();
    let circle = fit_circle(&points).ok_or(SdofError::DegenerateCircle { peak_hz })?;
    let centre = Complex64::new(circle.centre_re, circle.centre_im);
    // Angles about the centre, unwrapped along frequency.
    let mut angles: Vec<f64> = Vec::with_capacity(points.len());
    for p in &points {
        let raw = (p - centre).arg();
        let angle = match angles.last() {
            Some(&previous) => {
                previous + (raw - previous + std::f64::consts::PI).rem_euclid(TAU) - std::f64::consts::PI
            }
            None => raw,
        };
        angles.push(angle);
    }
    // θ_k = θ_r + 2 atan((ω_r² − ω_k²) / (2ζω_rω_k)) by Gauss-Newton from
    // the peak-amplitude estimate, in (θ_r, ln ω_r², ln ζ).
    let start = peak_amplitude_of(&lines, peak, band_hz)?;
    let omega0 = TAU * start.frequency_hz;
    let mut p = [
        angles[peak - first],
        (omega0 * omega0).ln(),
        start.damping_ratio.max(1e-6).ln(),
    ];
    let fit = |p: &[f64; 3]| -> (Vec<f64>, Vec<[f64; 3]>) {
        let (ur, zeta) = (p[1].exp(), p[2].exp());
        resonance
            .iter()
            .zip(&angles)
            .map(|((w, _), theta)| {
                let uk = w * w;
                let g = (ur - uk) / (2.0 * zeta * ur.sqrt() * w);
                let slope = 2.0 / (1.0 + g * g);
                let d_ln_ur = slope * (ur + uk) / (4.0 * zeta * w * ur.sqrt());
                (theta - (p[0] + 2.0 * g.atan()), [1.0, d_ln_ur, -slope * g])
            })
            .unzip()
    };
    let mut converged = false;
    for _ in 0..CIRCLE_FIT_ITERATIONS {
        let (residual, jacobian) = fit(&p);
        let Some(step) = least_squares3(jacobian.into_iter().zip(residual)) else {
            break;
        };
        for i in 0..3 {
            p[i] += step[i];
        }
        if step.iter().all(|d| d.abs() < 1e-12) {
            converged = true;
            break;
        }
    }
    let (theta_r, omega_r, zeta) = (p[0], p[1].exp().sqrt(), p[2].exp());
    if !(converged && omega_r.is_finite() && zeta.is_finite() && zeta > 0.0) {
        return Err(SdofError::NotConverged {
            peak_hz,
            iterations: CIRCLE_FIT_ITERATIONS,
        });
    }
    let direction = Complex64::from_polar(1.0, theta_r);
    let on_circle = |angle: f64| centre + Complex64::from_polar(circle.radius, angle);
    let root = (1.0 + zeta * zeta).sqrt();
    let quarter = std::f64::consts::FRAC_PI_2;
    Ok(CircleFitDetail {
        estimate: SdofEstimate {
            frequency_hz: omega_r / TAU,
            damping_ratio: zeta,
            modal_constant: direction * 2.0 * circle.radius * 2.0 * zeta * omega_r,
            lines: resonance.len(),
            circle: Some(circle),
        },
        circle,
        natural: (omega_r / TAU, on_circle(theta_r)),
        half_power: [
            (omega_r * (root - zeta) / TAU, on_circle(theta_r + quarter)),
            (omega_r * (root + zeta) / TAU, on_circle(theta_r - quarter)),
        ],
        fitted: first..last + 1,
        band_lines: lines.iter().map(|&(w, y)| (w / TAU, y)).collect(),
    })
}

/// Which single-degree-of-freedom method.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum SdofMethod {
    PeakAmplitude,
    CircleFit,
}

/// One mode from the FRFs of every station to the same input.
#[derive(Debug, Clone, PartialEq)]
pub struct SdofMode {
    /// From the station where the mode's modal constant is largest, the
    /// others' resonances being smallest beside it there.
    pub frequency_hz: f64,
    pub damping_ratio: f64,
    /// That station.
    pub strongest_station: usize,
    /// The modal constant A_r at each station: φ_ir φ_jr for the input at
    /// station j, so the shape with its signs, up to a scale.
    pub shape: Vec<Complex64>,
}

/// `method` on each station's FRF (`stations[i]` = (frequencies, values))
/// in `band_hz`; `Err` with the first station that fails, numbered.
pub fn mode_from_stations(
    stations: &[(&[f64], &[Complex64])],
    kind: FrfKind,
    band_hz: [f64; 2],
    method: SdofMethod,
) -> Result<SdofMode, (usize, SdofError)> {
    let estimates = stations
        .iter()
        .enumerate()
        .map(|(i, (f, h))| {
            match method {
                SdofMethod::PeakAmplitude => peak_amplitude(f, h, kind, band_hz),
                SdofMethod::CircleFit => circle_fit(f, h, kind, band_hz),
            }
            .map_err(|e| (i, e))
        })
        .collect::<Result<Vec<_>, _>>()?;
    let strongest = (0..estimates.len())
        .max_by(|&a, &b| {
            estimates[a]
                .modal_constant
                .norm()
                .total_cmp(&estimates[b].modal_constant.norm())
        })
        .unwrap_or(0);
    let best = estimates.get(strongest).copied();
    Ok(SdofMode {
        frequency_hz: best.map_or(f64::NAN, |e| e.frequency_hz),
        damping_ratio: best.map_or(f64::NAN, |e| e.damping_ratio),
        strongest_station: strongest,
        shape: estimates.iter().map(|e| e.modal_constant).collect(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::modal::{ModalModel, Mode};

    /// Three well-separated modes (2.6, 7.7 and 20 Hz, ζ = 0.5-2 %, the
    /// thesis arm's range) at two stations, sampled at 0.01 Hz.
    fn model() -> ModalModel {
        ModalModel {
            modes: vec![
                Mode {
                    frequency_hz: 2.6,
                    damping_ratio: 0.018,
                    shape: vec![0.8, 1.2],
                },
                Mode {
                    frequency_hz: 7.7,
                    damping_ratio: 0.0127,
                    shape: vec![0.6, -0.9],
                },
                Mode {
                    frequency_hz: 20.1,
                    damping_ratio: 0.005,
                    shape: vec![0.3, 0.2],
                },
            ],
        }
    }

    fn sampled(model: &ModalModel, kind: FrfKind, output: usize) -> (Vec<f64>, Vec<Complex64>) {
        let f: Vec<f64> = (1..=3000).map(|k| k as f64 * 0.01).collect();
        let h = f.iter().map(|&f| model.frf(output, 0, kind, f)).collect();
        (f, h)
    }

    /// On a single mode both methods recover it, from a mobility and from an
    /// accelerance: the frequency to 1e-5 (the half-power crossings and the
    /// angles are interpolated between lines 0.01 Hz apart), the damping to
    /// 1 %, the modal constant φ_out φ_in to 2 %.
    #[test]
    fn on_one_mode_both_methods_recover_it() {
        let one = ModalModel {
            modes: vec![Mode {
                frequency_hz: 7.7,
                damping_ratio: 0.0127,
                shape: vec![0.6, -0.9],
            }],
        };
        for kind in [FrfKind::Mobility, FrfKind::Accelerance] {
            let (f, h) = sampled(&one, kind, 1);
            for estimate in [
                peak_amplitude(&f, &h, kind, [6.0, 9.5]),
                circle_fit(&f, &h, kind, [6.0, 9.5]),
            ] {
                let e = estimate.unwrap();
                assert!((e.frequency_hz / 7.7 - 1.0).abs() < 1e-5, "{kind:?} {e:?}");
                assert!((e.damping_ratio / 0.0127 - 1.0).abs() < 0.01, "{kind:?} {e:?}");
                let constant = 0.6 * -0.9;
                assert!(
                    (e.modal_constant.re / constant - 1.0).abs() < 0.02,
                    "{kind:?} {e:?}"
                );
                assert!(
                    e.modal_constant.im.abs() < 0.05 * constant.abs(),
                    "{kind:?} {e:?}"
                );
            }
        }
    }

    /// With the other modes near (the thesis' "slight interference"), each
    /// mode of the three-mode model within 0.1 % on frequency and 10 % on
    /// damping by both methods, the circle fit's damping the closer.
    #[test]
    fn with_the_other_modes_near_the_methods_stay_within_their_goals() {
        let model = model();
        let (f, h) = sampled(&model, FrfKind::Accelerance, 1);
        for (mode, band) in model.modes.iter().zip([[1.5, 4.0], [6.0, 10.0], [17.0, 24.0]]) {
            let peak = peak_amplitude(&f, &h, FrfKind::Accelerance, band).unwrap();
            let circle = circle_fit(&f, &h, FrfKind::Accelerance, band).unwrap();
            for e in [peak, circle] {
                assert!(
                    (e.frequency_hz / mode.frequency_hz - 1.0).abs() < 1e-3,
                    "{mode:?} {e:?}"
                );
                assert!(
                    (e.damping_ratio / mode.damping_ratio - 1.0).abs() < 0.1,
                    "{mode:?} {e:?}"
                );
            }
            assert!(
                (circle.damping_ratio / mode.damping_ratio - 1.0).abs()
                    <= (peak.damping_ratio / mode.damping_ratio - 1.0).abs() + 1e-3,
                "{mode:?}: circle {circle:?} peak {peak:?}"
            );
        }
    }

    /// One mode's mobility Y = A jω / (ω_r² − ω² + 2jζω_rω) traces the
    /// circle through 0 of diameter D = A / (2ζω_r), centred at D/2 (A real):
    /// from its receptance (converted) the fitted circle has that centre and
    /// radius to 1e-9 D (the points are exact, the fit a linear least
    /// squares), every fitted line lies on it to 1e-9 D, the natural-frequency
    /// point is D, and the half-power points are D/2 (1 ± j), at
    /// ω_r (√(1 + ζ²) ∓ ζ).
    #[test]
    fn the_circle_of_one_mode_is_its_mobility_circle() {
        let (fr, zeta, constant) = (7.7, 0.0127, 0.6 * 0.9);
        let one = ModalModel {
            modes: vec![Mode {
                frequency_hz: fr,
                damping_ratio: zeta,
                shape: vec![0.6, 0.9],
            }],
        };
        let (f, h) = sampled(&one, FrfKind::Receptance, 1);
        let d = circle_fit_detail(&f, &h, FrfKind::Receptance, [6.0, 9.5]).unwrap();
        let diameter = constant / (2.0 * zeta * TAU * fr);
        let tolerance = 1e-9 * diameter;
        let near = |a: Complex64, b: Complex64| (a - b).norm() < tolerance;
        let centre = Complex64::new(d.circle.centre_re, d.circle.centre_im);
        assert!(near(centre, Complex64::new(diameter / 2.0, 0.0)), "{d:?}");
        assert!((d.circle.radius - diameter / 2.0).abs() < tolerance, "{d:?}");
        assert_eq!(d.estimate.circle, Some(d.circle));
        assert_eq!(d.fitted.len(), d.estimate.lines);
        assert!(d.fitted.len() >= CIRCLE_FIT_MIN_LINES && d.fitted.end <= d.band_lines.len());
        for (_, y) in &d.band_lines[d.fitted.clone()] {
            assert!(((y - centre).norm() - d.circle.radius).abs() < tolerance, "{y}");
        }
        assert!(near(d.natural.1, Complex64::new(diameter, 0.0)), "{d:?}");
        assert!((d.natural.0 / fr - 1.0).abs() < 1e-9, "{d:?}");
        let root = (1.0 + zeta * zeta).sqrt();
        for ((hz, point), sign) in d.half_power.iter().zip([1.0, -1.0]) {
            assert!(near(*point, Complex64::new(1.0, sign) * diameter / 2.0), "{d:?}");
            assert!((hz / (fr * (root - sign * zeta)) - 1.0).abs() < 1e-9, "{d:?}");
        }
    }

    /// A band without a resonance inside, or one the resolution cannot
    /// resolve, is refused with its reason.
    #[test]
    fn a_band_without_a_resonance_is_refused() {
        let model = model();
        let (f, h) = sampled(&model, FrfKind::Mobility, 0);
        assert!(matches!(
            peak_amplitude(&f, &h, FrfKind::Mobility, [3.0, 6.0]),
            Err(SdofError::PeakAtEdge { .. })
        ));
        let coarse_f: Vec<f64> = f.iter().step_by(25).copied().collect();
        let coarse_h: Vec<Complex64> = h.iter().step_by(25).copied().collect();
        assert!(matches!(
            circle_fit(&coarse_f, &coarse_h, FrfKind::Mobility, [17.0, 24.0]),
            Err(SdofError::TooCoarse { .. })
        ));
    }
}
