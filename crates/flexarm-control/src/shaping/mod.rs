//! Input shaping (thesis §12.2.4, "impulse shaping and command filtering"): a
//! reference is convolved with a short train of positive impulses whose
//! vibrations cancel at the arm's modes, so the command excites them less, in
//! front of any controller and with no change to it.
//!
//! # The shapers
//!
//! A shaper is impulses A_i at times t_i (t_1 = 0, A_i > 0, Σ A_i = 1). For a
//! mode of natural frequency ω and damping ratio ζ (ω_d = ω √(1 − ζ²)) its
//! residual vibration (Singer & Seering 1990) is
//!
//! V(ω, ζ) = e^{−ζω t_n} √(C² + S²),  C = Σ A_i e^{ζω t_i} cos ω_d t_i,  S = Σ A_i e^{ζω t_i} sin ω_d t_i,
//!
//! the vibration the shaped command leaves as a fraction of the unshaped command's
//! (the unshaped one delayed to end with the shaper, so damping does not flatter
//! the longer shaper): 1 for a single impulse, 0 where the impulses cancel.
//!
//! - **ZV, ZVD, ZVDD** (N. C. Singer and W. P. Seering, "Preshaping command inputs to
//!   reduce system vibration", ASME J. Dyn. Syst. Meas. Control 112, 1990): V = 0 at the
//!   design frequency and, for ZVD and ZVDD, dV/dω = 0 and d²V/dω² = 0 too, in
//!   closed form with K = exp(−ζπ/√(1 − ζ²)): impulses ∝ the binomial
//!   coefficients times Kⁱ, half a damped period apart ([`closed_form`]).
//! - **EI, two-hump EI, three-hump EI** (W. Singhose, W. Seering and N. Singer,
//!   "Residual vibration reduction using vector diagrams to generate shaped inputs",
//!   ASME J. Mech. Des. 116, 1994; W. Singhose, S. Derezinski and N. Singer,
//!   "Extra-insensitive input shapers for controlling flexible spacecraft",
//!   J. Guid. Control Dyn. 19(2), 1996; W. Singhose, L. Porter, T. Tuttle and N. Singer,
//!   "Vibration reduction using multi-hump input shapers", ASME J. Dyn. Syst. Meas.
//!   Control 119, 1997): V allowed up to a tolerance V_tol (5 %) in humps, for a
//!   much wider band of low vibration; solved exactly for any damping
//!   ([`extra_insensitive`]).
//! - **SI** (specified insensitivity, Singhose, Seering and Singer 1997 in spirit):
//!   V ≤ V_tol over a band [ω_lo, ω_hi] the user names, by a linear programme over
//!   impulses half a damped period apart ([`specified_insensitivity`]).
//! - **Multi-mode shapers** by convolution ([`Shaper::convolve`]): the product's
//!   vibration is the product of the factors' (the identity tested in this module).
//!
//! [`command::ShapedCommand`] applies a shaper, or one per motion segment, to a
//! run's reference, and
//! [`modes`] designs one from the modes flexarm computes for an arm.
//!
//! All frequencies given by a user are natural frequencies in Hz (`frequency_hz`),
//! bounded by [`MIN_FREQUENCY_HZ`] and [`MAX_FREQUENCY_HZ`]; damping ratios lie in
//! [0, [`MAX_DAMPING_RATIO`]]; tolerances in (0, 1). Nothing here panics on a
//! user's number: it is refused with a [`ShaperError`] naming the parameter.

pub mod closed_form;
pub mod command;
pub mod extra_insensitive;
pub mod modes;
pub mod specified_insensitivity;
pub mod tabulated;

use serde::{Deserialize, Serialize};
use std::f64::consts::PI;
use thiserror::Error;

/// The lowest design frequency accepted (Hz): a shaper lasts about one period,
/// so 0.01 Hz already delays a motion by 100 s.
pub const MIN_FREQUENCY_HZ: f64 = 0.01;
/// The highest design frequency accepted (Hz): twice the 5 kHz of the fastest
/// controller here (the PD, §7.2), beyond which a shaper's impulses would fall
/// inside one controller sample.
pub const MAX_FREQUENCY_HZ: f64 = 10_000.0;
/// The highest damping ratio accepted: the shapers need an oscillating mode
/// (ζ < 1); beyond 0.5 the extra-insensitive shapers' humps merge.
pub const MAX_DAMPING_RATIO: f64 = 0.5;
/// The default vibration tolerance of the EI and SI shapers: 5 % (Singhose et al. 1994).
pub const DEFAULT_TOLERANCE: f64 = 0.05;
/// The most impulses a shaper may have (a convolution of many modes multiplies them).
pub const MAX_IMPULSES: usize = 1024;

/// One impulse of a shaper.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Impulse {
    /// Its share of the command (positive; a shaper's sum to 1).
    pub amplitude: f64,
    /// Its delay from the first impulse (s).
    pub time_s: f64,
}

/// An input shaper: impulses in time order, the first at 0, positive amplitudes
/// that sum to 1 (so the shaped command reaches the same end).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Shaper {
    pub impulses: Vec<Impulse>,
}

/// A vibration mode a shaper is designed for.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct VibrationMode {
    /// Natural (undamped) frequency (Hz).
    pub frequency_hz: f64,
    /// Damping ratio ζ (0 ≤ ζ ≤ [`MAX_DAMPING_RATIO`]).
    pub damping_ratio: f64,
}

/// The shapers by name, as the CLI and files spell them ([`ShaperKind::key`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ShaperKind {
    /// Zero vibration: two impulses (Singer & Seering 1990).
    Zv,
    /// Zero vibration and derivative: three impulses.
    Zvd,
    /// Zero vibration, derivative and second derivative: four impulses.
    Zvdd,
    /// Extra-insensitive: three impulses, V ≤ V_tol over about ±20 % (Singhose 1994).
    Ei,
    /// Two-hump extra-insensitive: four impulses (Singhose 1997).
    Ei2,
    /// Three-hump extra-insensitive: five impulses (Singhose 1997).
    Ei3,
    /// Specified insensitivity: V ≤ V_tol over a band of given width.
    Si,
}

impl ShaperKind {
    /// Every shaper, shortest first.
    pub const ALL: [ShaperKind; 7] = [
        ShaperKind::Zv,
        ShaperKind::Zvd,
        ShaperKind::Zvdd,
        ShaperKind::Ei,
        ShaperKind::Ei2,
        ShaperKind::Ei3,
        ShaperKind::Si,
    ];

    /// The shaper whose [`ShaperKind::key`] is `key`.
    pub fn from_key(key: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|k| k.key() == key)
    }

    /// Its name: `zv`, `zvd`, `zvdd`, `ei`, `ei2`, `ei3`, `si`.
    pub fn key(self) -> &'static str {
        match self {
            ShaperKind::Zv => "zv",
            ShaperKind::Zvd => "zvd",
            ShaperKind::Zvdd => "zvdd",
            ShaperKind::Ei => "ei",
            ShaperKind::Ei2 => "ei2",
            ShaperKind::Ei3 => "ei3",
            ShaperKind::Si => "si",
        }
    }
}

/// What the EI and SI shapers need besides the mode.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ShaperOptions {
    /// The vibration allowed (fraction, 0 < V_tol < 1): the EI shapers' hump height
    /// and the SI shaper's bound (default [`DEFAULT_TOLERANCE`]).
    pub tolerance: f64,
    /// The SI shaper's band, as its width over the design frequency, centred on
    /// it (default 0.4: ±20 %, the EI shaper's band at 5 %).
    pub si_width: f64,
}

impl Default for ShaperOptions {
    fn default() -> Self {
        ShaperOptions {
            tolerance: DEFAULT_TOLERANCE,
            si_width: 0.4,
        }
    }
}

/// Why a shaper cannot be made or used.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum ShaperError {
    #[error("{parameter} = {value}: {reason}")]
    BadParameter {
        parameter: &'static str,
        value: f64,
        reason: String,
    },
    #[error(
        "the {shaper} shaper's equations did not converge in {iterations} iterations (residual {residual:.2e}) at damping ratio {damping_ratio:.4}"
    )]
    NotConverged {
        shaper: &'static str,
        damping_ratio: f64,
        iterations: usize,
        residual: f64,
    },
    #[error(
        "the {shaper} shaper has no solution with positive impulses in time order at damping ratio {damping_ratio:.4}"
    )]
    Infeasible {
        shaper: &'static str,
        damping_ratio: f64,
    },
    #[error(
        "no shaper of at most {max_impulses} impulses keeps the vibration below {tolerance} over [{low_hz}, {high_hz}] Hz"
    )]
    BandTooWide {
        low_hz: f64,
        high_hz: f64,
        tolerance: f64,
        max_impulses: usize,
    },
    #[error("the si shaper's linear programme failed: {reason}")]
    LinearProgramme { reason: String },
    #[error("a shaper of {count} impulses: more than the limit of {MAX_IMPULSES}")]
    TooManyImpulses { count: usize },
    #[error(
        "a shaper needs positive amplitudes at finite, increasing times from 0; impulse {index}: {reason}"
    )]
    BadImpulses { index: usize, reason: &'static str },
}

/// `Err` unless `value` is finite and within [lo, hi].
pub(crate) fn check_range(parameter: &'static str, value: f64, lo: f64, hi: f64) -> Result<(), ShaperError> {
    let reason = if !value.is_finite() {
        "must be finite".to_string()
    } else if value < lo || value > hi {
        format!("must lie between {lo} and {hi}")
    } else {
        return Ok(());
    };
    Err(ShaperError::BadParameter {
        parameter,
        value,
        reason,
    })
}

/// `Err` unless 0 < `tolerance` < 1.
pub(crate) fn check_tolerance(tolerance: f64) -> Result<(), ShaperError> {
    if tolerance > 0.0 && tolerance < 1.0 {
        return Ok(());
    }
    Err(ShaperError::BadParameter {
        parameter: "tolerance",
        value: tolerance,
        reason: "must lie strictly between 0 and 1".into(),
    })
}

impl VibrationMode {
    /// `Err` unless the frequency and damping ratio are within the module's bounds.
    pub fn check(&self) -> Result<(), ShaperError> {
        check_range(
            "frequency_hz",
            self.frequency_hz,
            MIN_FREQUENCY_HZ,
            MAX_FREQUENCY_HZ,
        )?;
        check_range("damping_ratio", self.damping_ratio, 0.0, MAX_DAMPING_RATIO)
    }

    /// Natural frequency ω (rad/s).
    pub fn omega_rad_s(&self) -> f64 {
        2.0 * PI * self.frequency_hz
    }

    /// Half a damped period, π/ω_d (s): the spacing of the ZV family's impulses.
    pub fn half_damped_period_s(&self) -> f64 {
        PI / (self.omega_rad_s() * (1.0 - self.damping_ratio * self.damping_ratio).sqrt())
    }
}

/// One impulse's term of the phasor: e^{−ζω(t_n − t)} (cos ω_d t, sin ω_d t) for an
/// impulse of 1 at `time_s` in a shaper ending at `end_s`.
pub(crate) fn phasor_term(time_s: f64, end_s: f64, omega_rad_s: f64, zeta: f64) -> [f64; 2] {
    let decay = (-zeta * omega_rad_s * (end_s - time_s)).exp();
    let (sin, cos) = (omega_rad_s * (1.0 - zeta * zeta).sqrt() * time_s).sin_cos();
    [decay * cos, decay * sin]
}

/// The vibration phasor of `impulses` for a mode (ω, ζ) and its derivative in ω:
/// Z = Σ A_i e^{−ζω(t_n − t_i)} e^{iω_d t_i}, so V = |Z| (the form that cannot
/// overflow however long the shaper), as (Re Z, Im Z, Re dZ/dω, Im dZ/dω).
pub(crate) fn phasor(impulses: &[Impulse], omega_rad_s: f64, zeta: f64) -> [f64; 4] {
    let root = (1.0 - zeta * zeta).sqrt();
    let end_s = impulses.last().map_or(0.0, |i| i.time_s);
    let mut z = [0.0; 4];
    for i in impulses {
        let [cos, sin] = phasor_term(i.time_s, end_s, omega_rad_s, zeta).map(|v| i.amplitude * v);
        // d/dω of e^{−ζω(t_n − t)} e^{iω_d t} = (−ζ(t_n − t) + i√(1−ζ²) t) × itself.
        let (dr, di) = (-zeta * (end_s - i.time_s), root * i.time_s);
        z[0] += cos;
        z[1] += sin;
        z[2] += dr * cos - di * sin;
        z[3] += dr * sin + di * cos;
    }
    z
}

impl Shaper {
    /// The shaper that changes nothing: one impulse of 1 at 0.
    pub fn identity() -> Self {
        Shaper {
            impulses: vec![Impulse {
                amplitude: 1.0,
                time_s: 0.0,
            }],
        }
    }

    /// A shaper of `impulses`, scaled so their amplitudes sum to 1 and shifted so
    /// the first is at 0: `Err` unless there are 1 to [`MAX_IMPULSES`] of them,
    /// with positive finite amplitudes at finite times in increasing order.
    pub fn normalised(mut impulses: Vec<Impulse>) -> Result<Self, ShaperError> {
        if impulses.len() > MAX_IMPULSES {
            return Err(ShaperError::TooManyImpulses {
                count: impulses.len(),
            });
        }
        let Some(first) = impulses.first().copied() else {
            return Err(ShaperError::BadImpulses {
                index: 0,
                reason: "there is none",
            });
        };
        for (index, i) in impulses.iter().enumerate() {
            let reason = if !(i.amplitude > 0.0 && i.amplitude.is_finite()) {
                "the amplitude is not positive and finite"
            } else if !i.time_s.is_finite() {
                "the time is not finite"
            } else if index > 0 && i.time_s <= impulses[index - 1].time_s {
                "the time does not follow the previous impulse's"
            } else {
                continue;
            };
            return Err(ShaperError::BadImpulses { index, reason });
        }
        let total: f64 = impulses.iter().map(|i| i.amplitude).sum();
        for i in &mut impulses {
            i.amplitude /= total;
            i.time_s -= first.time_s;
        }
        Ok(Shaper { impulses })
    }

    /// The shaper of `kind` for `mode`.
    pub fn design(
        kind: ShaperKind,
        mode: &VibrationMode,
        options: &ShaperOptions,
    ) -> Result<Self, ShaperError> {
        mode.check()?;
        match kind {
            ShaperKind::Zv => Ok(closed_form::zv(mode)),
            ShaperKind::Zvd => Ok(closed_form::zvd(mode)),
            ShaperKind::Zvdd => Ok(closed_form::zvdd(mode)),
            ShaperKind::Ei => extra_insensitive::ei(mode, options.tolerance),
            ShaperKind::Ei2 => extra_insensitive::ei2(mode, options.tolerance),
            ShaperKind::Ei3 => extra_insensitive::ei3(mode, options.tolerance),
            ShaperKind::Si => {
                let half = options.si_width / 2.0;
                check_range("si_width", options.si_width, 1e-3, 1.9)?;
                let band_hz = [mode.frequency_hz * (1.0 - half), mode.frequency_hz * (1.0 + half)];
                specified_insensitivity::si(band_hz, mode.damping_ratio, options.tolerance)
            }
        }
    }

    /// The multi-mode shaper of `kind`: one designed for each of `modes`,
    /// convolved (the identity for no mode).
    pub fn design_for_modes(
        kind: ShaperKind,
        modes: &[VibrationMode],
        options: &ShaperOptions,
    ) -> Result<Self, ShaperError> {
        modes.iter().try_fold(Shaper::identity(), |product, mode| {
            product.convolve(&Shaper::design(kind, mode, options)?)
        })
    }

    /// The convolution of two shapers: impulses A_i B_j at t_i + s_j, those at
    /// the same time (within 10⁻¹² of the duration) merged. Its vibration is the
    /// product of the two shapers' at every (ω, ζ): the phasors multiply.
    pub fn convolve(&self, other: &Shaper) -> Result<Self, ShaperError> {
        let count = self.impulses.len() * other.impulses.len();
        if count > MAX_IMPULSES {
            return Err(ShaperError::TooManyImpulses { count });
        }
        let mut all = Vec::with_capacity(count);
        for a in &self.impulses {
            for b in &other.impulses {
                all.push(Impulse {
                    amplitude: a.amplitude * b.amplitude,
                    time_s: a.time_s + b.time_s,
                });
            }
        }
        all.sort_by(|a, b| a.time_s.total_cmp(&b.time_s));
        let same_s = 1e-12 * (self.duration_s() + other.duration_s());
        let mut merged: Vec<Impulse> = Vec::with_capacity(count);
        for i in all {
            match merged.last_mut() {
                Some(last) if i.time_s - last.time_s <= same_s => last.amplitude += i.amplitude,
                _ => merged.push(i),
            }
        }
        Shaper::normalised(merged)
    }

    /// The time from the first impulse to the last (s): the delay the shaper adds.
    pub fn duration_s(&self) -> f64 {
        self.impulses.last().map_or(0.0, |i| i.time_s)
    }

    /// Residual vibration V(ω, ζ) (a fraction; Singer & Seering 1990) of a mode of
    /// natural frequency `omega_rad_s` and damping ratio `zeta`.
    pub fn residual_vibration(&self, omega_rad_s: f64, zeta: f64) -> f64 {
        let z = phasor(&self.impulses, omega_rad_s, zeta);
        z[0].hypot(z[1])
    }

    /// The band of natural frequencies (Hz) around `mode`'s where V ≤ `tolerance`
    /// (with 10⁻¹² for round-off, where a shaper touches it by design): the
    /// contiguous interval containing the design frequency, found by steps of
    /// 0.1 % of it and bisection; `None` where V exceeds the tolerance at the
    /// design frequency itself. Each end is sought up to 4× the design frequency
    /// above and 0 below.
    pub fn insensitive_band_hz(&self, mode: &VibrationMode, tolerance: f64) -> Option<[f64; 2]> {
        let zeta = mode.damping_ratio;
        let within = |hz: f64| self.residual_vibration(2.0 * PI * hz, zeta) <= tolerance + 1e-12;
        let f = mode.frequency_hz;
        if !within(f) {
            return None;
        }
        let step = 1e-3 * f;
        let edge = |direction: f64, limit: usize| {
            let mut inside = f;
            for k in 1..=limit {
                let probe = f + direction * step * k as f64;
                if !within(probe) {
                    let mut outside = probe;
                    for _ in 0..60 {
                        let mid = 0.5 * (inside + outside);
                        if within(mid) { inside = mid } else { outside = mid }
                    }
                    return inside;
                }
                inside = probe;
            }
            inside
        };
        Some([edge(-1.0, 999), edge(1.0, 3000)])
    }
}

#[cfg(test)]
mod tests;
