//! The experiment file: every controller's parameters and the tip sensors'
//! settings, in TOML, each key optional with the thesis' value as default
//! (`flexarm experiment --show` prints them all). Angles in degrees, rates in
//! Hz, everything else SI as the key names say; the schema is documented in
//! `docs/experiment-file.md`. Parsing a text is not I/O: the caller reads the
//! file and passes its name for the errors.

use flexarm_control::compensation::FrictionCompensationParams;
use flexarm_control::controllers::ControllerSettings;
use flexarm_control::inverse_dynamics::InverseDynamicsConfig;
use flexarm_control::lqr::LqrConfig;
use flexarm_control::mrac::MracConfig;
use flexarm_control::observers::phase_compensation::PhaseCompensation;
use flexarm_control::pd::PdConfig;
use flexarm_model::toml_file::{Bound, FileError};
use flexarm_sim::sensors::AccelerometerConfig;
use serde::{Deserialize, Serialize};

/// Resolved settings: what the runs use.
#[derive(Debug, Clone, PartialEq)]
pub struct ExperimentSettings {
    pub controllers: ControllerSettings,
    /// The seed is the comparison's business (one per repeat).
    pub accelerometers: AccelerometerConfig,
}

impl ExperimentSettings {
    pub fn thesis() -> Self {
        ExperimentSettings {
            controllers: ControllerSettings::thesis(),
            accelerometers: AccelerometerConfig::default(),
        }
    }

    /// Parses an experiment file over the thesis' defaults and checks every value.
    pub fn from_toml_str(source_name: &str, text: &str) -> Result<Self, FileError> {
        flexarm_model::bounds::check_settings_file_size(source_name, text)?;
        let file: ExperimentFile = flexarm_model::toml_file::parse(source_name, text)?;
        file.resolve()
            .map_err(|(key, reason)| FileError::at_key(source_name, text, key, reason))
    }

    /// The complete file for these settings (every key present).
    pub fn to_toml_string(&self) -> String {
        toml::to_string(&ExperimentFile::from_settings(self)).expect("an experiment file always serialises")
    }
}

/// The file as written: sections and keys all optional.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct ExperimentFile {
    #[serde(default)]
    accelerometers: AccelerometerSection,
    #[serde(default)]
    friction_compensation: FrictionSection,
    #[serde(default)]
    pd: PdSection,
    #[serde(default)]
    pd_high: PdSection,
    #[serde(default)]
    lqr: LqrSection,
    #[serde(default)]
    gs_lqr: LqrSection,
    #[serde(default)]
    mrac: MracSection,
    #[serde(default)]
    inv_gs: InverseDynamicsSection,
}

/// §8.4: sampling, noise and the band-pass of the tip accelerometers.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct AccelerometerSection {
    sample_rate_hz: Option<f64>,
    noise_std_m_s2: Option<f64>,
    bias_m_s2: Option<[f64; 4]>,
    band_hz: Option<[f64; 2]>,
}

/// Eq 7.7 and Table 7.3, shared by every controller that compensates friction.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct FrictionSection {
    moving_torque_n_m: Option<[f64; 3]>,
    at_rest_torque_n_m: Option<[f64; 3]>,
    dither_torque_n_m: Option<[f64; 3]>,
    dither_frequency_hz: Option<f64>,
    velocity_threshold_rad_s: Option<f64>,
}

/// Eq 7.2 per joint, Table 7.1 / §7.4.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct PdSection {
    sample_rate_hz: Option<f64>,
    proportional_v_per_rad: Option<Vec<f64>>,
    derivative_v_s_per_rad: Option<Vec<f64>>,
    derivative_filter_s: Option<f64>,
    gravity_compensation: Option<bool>,
    friction_compensation: Option<bool>,
}

/// §8.3-8.8; `design_point_deg` only for the fixed-gain LQR.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct LqrSection {
    sample_rate_hz: Option<f64>,
    state_weights: Option<Vec<f64>>,
    input_weights: Option<Vec<f64>>,
    design_point_deg: Option<[f64; 3]>,
    rate_filter_s: Option<f64>,
    deflection_high_pass_hz: Option<f64>,
    gravity_compensation: Option<bool>,
    friction_compensation: Option<bool>,
}

/// §9.3-9.10.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct MracSection {
    sample_rate_hz: Option<f64>,
    design_point_deg: Option<[f64; 3]>,
    state_weights: Option<[f64; 14]>,
    input_weights: Option<[f64; 3]>,
    lyapunov_weights: Option<[f64; 14]>,
    alpha: Option<f64>,
    beta: Option<f64>,
    rate_filter_s: Option<f64>,
    deflection_high_pass_hz: Option<f64>,
    gravity_compensation: Option<bool>,
    friction_compensation: Option<bool>,
}

/// Eqs 10.36, 10.50, 10.51 and 10.52, §10.8-10.11.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct InverseDynamicsSection {
    sample_rate_hz: Option<f64>,
    proportional_per_s2: Option<[f64; 3]>,
    derivative_per_s: Option<[f64; 3]>,
    integral_per_s3: Option<[f64; 3]>,
    sliding_gain_n_m_s_per_rad: Option<[f64; 3]>,
    /// Diagonal of Γ over [I_m1, I_m2, I_m3, m2, m3].
    adaptation_weights: Option<[f64; 5]>,
    adaptation: Option<bool>,
    vibration_regulator: Option<bool>,
    rate_filter_s: Option<f64>,
    deflection_high_pass_hz: Option<f64>,
    friction_compensation: Option<bool>,
}

type Invalid = (String, String);

/// Checks every entry of `values` (key `section.name`) against `bound`.
fn checked<const N: usize>(key: &str, values: [f64; N], bound: Bound) -> Result<[f64; N], Invalid> {
    for v in values {
        bound.check(v).map_err(|reason| (key.to_string(), reason))?;
    }
    Ok(values)
}

/// `Some(value)` overrides `slot` after the check; `None` keeps the default.
/// Arrays have the size the thesis layout gives them; vectors (the per-joint
/// gains) are sized by the robot and checked against it when the controller
/// is built.
fn set<T: AsRef<[f64]>>(slot: &mut T, given: Option<T>, key: &str, bound: Bound) -> Result<(), Invalid> {
    if let Some(v) = given {
        for &x in v.as_ref() {
            bound.check(x).map_err(|reason| (key.to_string(), reason))?;
        }
        *slot = v;
    }
    Ok(())
}

fn set_scalar(slot: &mut f64, given: Option<f64>, key: &str, bound: Bound) -> Result<(), Invalid> {
    if let Some(v) = given {
        *slot = checked(key, [v], bound)?[0];
    }
    Ok(())
}

/// Highest accelerometer sample rate (Hz): a faster sensor is a typing slip
/// whose record would not fit in memory (the runtime itself carries at most
/// `flexarm_rt::runtime::MAX_RAW_SAMPLES` A/D samples a period and refuses
/// a run with more).
pub const MAX_ACCELEROMETER_RATE_HZ: f64 = 1e6;

/// `hz` checked as a rate: finite, in `[low, high]` Hz.
fn checked_rate(key: &str, hz: f64, low: f64, high: f64) -> Result<f64, Invalid> {
    checked(key, [hz], Bound::Positive)?;
    if !(low..=high).contains(&hz) {
        return Err((
            key.to_string(),
            format!(
                "must be in [{low}, {high}] Hz, got {}",
                flexarm_model::toml_file::shown(hz)
            ),
        ));
    }
    Ok(hz)
}

/// A controller's sample rate (Hz) as the period the configs store (s):
/// within the rates the runtime's loop runs at
/// ([`flexarm_rt::runtime::MIN_RATE_HZ`] to [`flexarm_rt::runtime::MAX_RATE_HZ`]).
fn set_rate(period_s: &mut f64, rate_hz: Option<f64>, key: &str) -> Result<(), Invalid> {
    if let Some(hz) = rate_hz {
        let hz = checked_rate(
            key,
            hz,
            flexarm_rt::runtime::MIN_RATE_HZ,
            flexarm_rt::runtime::MAX_RATE_HZ,
        )?;
        *period_s = 1.0 / hz;
    }
    Ok(())
}

fn set_angles(slot: &mut [f64; 3], given_deg: Option<[f64; 3]>, key: &str) -> Result<(), Invalid> {
    if let Some(deg) = given_deg {
        *slot = checked(key, deg, Bound::Finite)?.map(f64::to_radians);
    }
    Ok(())
}

/// `deflection_high_pass_hz`: the high-pass corner the linearised
/// estimator's deflections see (Hz). The accelerometers' own corner (the
/// thesis) is no compensation; a lower one is the phase compensation of
/// [`flexarm_control::observers::phase_compensation`] for the band `band_hz`.
fn set_compensation(
    slot: &mut Option<PhaseCompensation>,
    given_hz: Option<f64>,
    key: &str,
    band_hz: [f64; 2],
) -> Result<(), Invalid> {
    let corner_hz = match given_hz {
        Some(hz) => checked(key, [hz], Bound::Positive)?[0],
        None => slot.map_or(band_hz[0], |c| c.corner_hz),
    };
    if corner_hz > band_hz[0] {
        return Err((
            key.to_string(),
            format!(
                "must not exceed the accelerometers' high-pass corner {} Hz, got {corner_hz}",
                band_hz[0]
            ),
        ));
    }
    *slot = (corner_hz < band_hz[0]).then_some(PhaseCompensation {
        sensor_band_hz: band_hz,
        corner_hz,
    });
    Ok(())
}

/// What `deflection_high_pass_hz` prints for this setting.
fn compensation_corner(slot: &Option<PhaseCompensation>, band_hz: [f64; 2]) -> f64 {
    slot.map_or(band_hz[0], |c| c.corner_hz)
}

fn set_friction(
    slot: &mut Option<FrictionCompensationParams>,
    on: Option<bool>,
    shared: FrictionCompensationParams,
) {
    let on = on.unwrap_or(slot.is_some());
    *slot = on.then_some(shared);
}

impl ExperimentFile {
    fn resolve(self) -> Result<ExperimentSettings, Invalid> {
        let mut s = ExperimentSettings::thesis();
        let a = &mut s.accelerometers;
        let k = "accelerometers";
        if let Some(hz) = self.accelerometers.sample_rate_hz {
            a.sample_rate_hz = checked_rate(
                &format!("{k}.sample_rate_hz"),
                hz,
                f64::MIN_POSITIVE,
                MAX_ACCELEROMETER_RATE_HZ,
            )?;
        }
        set_scalar(
            &mut a.noise_std_m_s2,
            self.accelerometers.noise_std_m_s2,
            &format!("{k}.noise_std_m_s2"),
            Bound::NonNegative,
        )?;
        set(
            &mut a.bias_m_s2,
            self.accelerometers.bias_m_s2,
            &format!("{k}.bias_m_s2"),
            Bound::Finite,
        )?;
        set(
            &mut a.band_hz,
            self.accelerometers.band_hz,
            &format!("{k}.band_hz"),
            Bound::Positive,
        )?;
        if !(a.band_hz[0] < a.band_hz[1] && a.band_hz[1] < 0.5 * a.sample_rate_hz) {
            return Err((
                format!("{k}.band_hz"),
                format!(
                    "the band {:?} Hz must be increasing and below the Nyquist frequency {} Hz",
                    a.band_hz,
                    0.5 * a.sample_rate_hz
                ),
            ));
        }

        let mut friction = FrictionCompensationParams::thesis();
        let f = &self.friction_compensation;
        let k = "friction_compensation";
        set(
            &mut friction.moving_torque_n_m,
            f.moving_torque_n_m,
            &format!("{k}.moving_torque_n_m"),
            Bound::NonNegative,
        )?;
        set(
            &mut friction.at_rest_torque_n_m,
            f.at_rest_torque_n_m,
            &format!("{k}.at_rest_torque_n_m"),
            Bound::NonNegative,
        )?;
        set(
            &mut friction.dither_torque_n_m,
            f.dither_torque_n_m,
            &format!("{k}.dither_torque_n_m"),
            Bound::NonNegative,
        )?;
        set_scalar(
            &mut friction.dither_frequency_hz,
            f.dither_frequency_hz,
            &format!("{k}.dither_frequency_hz"),
            Bound::Positive,
        )?;
        set_scalar(
            &mut friction.velocity_threshold_rad_s,
            f.velocity_threshold_rad_s,
            &format!("{k}.velocity_threshold_rad_s"),
            Bound::NonNegative,
        )?;

        let band = s.accelerometers.band_hz;
        let c = &mut s.controllers;
        self.pd.apply(&mut c.pd, "pd", friction)?;
        self.pd_high.apply(&mut c.pd_high, "pd_high", friction)?;
        if self.gs_lqr.design_point_deg.is_some() {
            return Err((
                "gs_lqr.design_point_deg".into(),
                "a schedule has no single design point (it covers the shoulder × elbow grid)".into(),
            ));
        }
        self.lqr.apply(&mut c.lqr, "lqr", friction, band)?;
        self.gs_lqr.apply(&mut c.gs_lqr, "gs_lqr", friction, band)?;
        self.mrac.apply(&mut c.mrac, "mrac", friction, band)?;
        self.inv_gs.apply(&mut c.inv_gs, "inv_gs", friction, band)?;
        Ok(s)
    }

    fn from_settings(s: &ExperimentSettings) -> Self {
        let a = &s.accelerometers;
        let c = &s.controllers;
        let friction = [&c.pd, &c.pd_high]
            .iter()
            .find_map(|p| p.friction_compensation)
            .unwrap_or_else(FrictionCompensationParams::thesis);
        ExperimentFile {
            accelerometers: AccelerometerSection {
                sample_rate_hz: Some(a.sample_rate_hz),
                noise_std_m_s2: Some(a.noise_std_m_s2),
                bias_m_s2: Some(a.bias_m_s2),
                band_hz: Some(a.band_hz),
            },
            friction_compensation: FrictionSection {
                moving_torque_n_m: Some(friction.moving_torque_n_m),
                at_rest_torque_n_m: Some(friction.at_rest_torque_n_m),
                dither_torque_n_m: Some(friction.dither_torque_n_m),
                dither_frequency_hz: Some(friction.dither_frequency_hz),
                velocity_threshold_rad_s: Some(friction.velocity_threshold_rad_s),
            },
            pd: PdSection::from(&c.pd),
            pd_high: PdSection::from(&c.pd_high),
            lqr: LqrSection::from_config(&c.lqr, true, a.band_hz),
            gs_lqr: LqrSection::from_config(&c.gs_lqr, false, a.band_hz),
            mrac: MracSection::from_config(&c.mrac, a.band_hz),
            inv_gs: InverseDynamicsSection::from_config(&c.inv_gs, a.band_hz),
        }
    }
}

impl PdSection {
    fn apply(self, c: &mut PdConfig, k: &str, friction: FrictionCompensationParams) -> Result<(), Invalid> {
        set_rate(
            &mut c.sample_period_s,
            self.sample_rate_hz,
            &format!("{k}.sample_rate_hz"),
        )?;
        let g = &mut c.gains;
        for (slot, given, name) in [
            (
                &mut g.proportional_v_per_rad,
                self.proportional_v_per_rad,
                "proportional_v_per_rad",
            ),
            (
                &mut g.derivative_v_s_per_rad,
                self.derivative_v_s_per_rad,
                "derivative_v_s_per_rad",
            ),
        ] {
            let key = format!("{k}.{name}");
            if given.as_ref().is_some_and(Vec::is_empty) {
                return Err((key, "needs one gain per joint of the robot, got none".into()));
            }
            set(slot, given, &key, Bound::NonNegative)?;
        }
        set_scalar(
            &mut g.derivative_filter_s,
            self.derivative_filter_s,
            &format!("{k}.derivative_filter_s"),
            Bound::Positive,
        )?;
        c.gravity_compensation = self.gravity_compensation.unwrap_or(c.gravity_compensation);
        set_friction(&mut c.friction_compensation, self.friction_compensation, friction);
        Ok(())
    }
}

impl From<&PdConfig> for PdSection {
    fn from(c: &PdConfig) -> Self {
        PdSection {
            sample_rate_hz: Some(1.0 / c.sample_period_s),
            proportional_v_per_rad: Some(c.gains.proportional_v_per_rad.clone()),
            derivative_v_s_per_rad: Some(c.gains.derivative_v_s_per_rad.clone()),
            derivative_filter_s: Some(c.gains.derivative_filter_s),
            gravity_compensation: Some(c.gravity_compensation),
            friction_compensation: Some(c.friction_compensation.is_some()),
        }
    }
}

impl LqrSection {
    fn apply(
        self,
        c: &mut LqrConfig,
        k: &str,
        friction: FrictionCompensationParams,
        band_hz: [f64; 2],
    ) -> Result<(), Invalid> {
        set_rate(
            &mut c.sample_period_s,
            self.sample_rate_hz,
            &format!("{k}.sample_rate_hz"),
        )?;
        for (slot, given, name, bound) in [
            (
                &mut c.state_weights,
                self.state_weights,
                "state_weights",
                Bound::NonNegative,
            ),
            (
                &mut c.input_weights,
                self.input_weights,
                "input_weights",
                Bound::Positive,
            ),
        ] {
            let key = format!("{k}.{name}");
            if given.as_ref().is_some_and(Vec::is_empty) {
                return Err((
                    key,
                    "needs one weight per state (inputs: per joint), got none".into(),
                ));
            }
            set(slot, given, &key, bound)?;
        }
        set_angles(
            &mut c.design_angles_rad,
            self.design_point_deg,
            &format!("{k}.design_point_deg"),
        )?;
        set_scalar(
            &mut c.estimator.rate_filter_s,
            self.rate_filter_s,
            &format!("{k}.rate_filter_s"),
            Bound::Positive,
        )?;
        set_compensation(
            &mut c.estimator.phase_compensation,
            self.deflection_high_pass_hz,
            &format!("{k}.deflection_high_pass_hz"),
            band_hz,
        )?;
        c.gravity_compensation = self.gravity_compensation.unwrap_or(c.gravity_compensation);
        set_friction(&mut c.friction_compensation, self.friction_compensation, friction);
        Ok(())
    }

    fn from_config(c: &LqrConfig, fixed: bool, band_hz: [f64; 2]) -> Self {
        LqrSection {
            sample_rate_hz: Some(1.0 / c.sample_period_s),
            state_weights: Some(c.state_weights.clone()),
            input_weights: Some(c.input_weights.clone()),
            design_point_deg: fixed.then(|| c.design_angles_rad.map(f64::to_degrees)),
            rate_filter_s: Some(c.estimator.rate_filter_s),
            deflection_high_pass_hz: Some(compensation_corner(&c.estimator.phase_compensation, band_hz)),
            gravity_compensation: Some(c.gravity_compensation),
            friction_compensation: Some(c.friction_compensation.is_some()),
        }
    }
}

impl MracSection {
    fn apply(
        self,
        c: &mut MracConfig,
        k: &str,
        friction: FrictionCompensationParams,
        band_hz: [f64; 2],
    ) -> Result<(), Invalid> {
        set_rate(
            &mut c.sample_period_s,
            self.sample_rate_hz,
            &format!("{k}.sample_rate_hz"),
        )?;
        set_angles(
            &mut c.design_angles_rad,
            self.design_point_deg,
            &format!("{k}.design_point_deg"),
        )?;
        set(
            &mut c.state_weights,
            self.state_weights,
            &format!("{k}.state_weights"),
            Bound::NonNegative,
        )?;
        set(
            &mut c.input_weights,
            self.input_weights,
            &format!("{k}.input_weights"),
            Bound::Positive,
        )?;
        set(
            &mut c.lyapunov_weights,
            self.lyapunov_weights,
            &format!("{k}.lyapunov_weights"),
            Bound::Positive,
        )?;
        set_scalar(
            &mut c.integral_adaptation,
            self.alpha,
            &format!("{k}.alpha"),
            Bound::NonNegative,
        )?;
        set_scalar(
            &mut c.proportional_adaptation,
            self.beta,
            &format!("{k}.beta"),
            Bound::NonNegative,
        )?;
        set_scalar(
            &mut c.estimator.rate_filter_s,
            self.rate_filter_s,
            &format!("{k}.rate_filter_s"),
            Bound::Positive,
        )?;
        set_compensation(
            &mut c.estimator.phase_compensation,
            self.deflection_high_pass_hz,
            &format!("{k}.deflection_high_pass_hz"),
            band_hz,
        )?;
        c.gravity_compensation = self.gravity_compensation.unwrap_or(c.gravity_compensation);
        set_friction(&mut c.friction_compensation, self.friction_compensation, friction);
        Ok(())
    }
}

impl MracSection {
    fn from_config(c: &MracConfig, band_hz: [f64; 2]) -> Self {
        MracSection {
            sample_rate_hz: Some(1.0 / c.sample_period_s),
            design_point_deg: Some(c.design_angles_rad.map(f64::to_degrees)),
            state_weights: Some(c.state_weights),
            input_weights: Some(c.input_weights),
            lyapunov_weights: Some(c.lyapunov_weights),
            alpha: Some(c.integral_adaptation),
            beta: Some(c.proportional_adaptation),
            rate_filter_s: Some(c.estimator.rate_filter_s),
            deflection_high_pass_hz: Some(compensation_corner(&c.estimator.phase_compensation, band_hz)),
            gravity_compensation: Some(c.gravity_compensation),
            friction_compensation: Some(c.friction_compensation.is_some()),
        }
    }
}

impl InverseDynamicsSection {
    fn apply(
        self,
        c: &mut InverseDynamicsConfig,
        k: &str,
        friction: FrictionCompensationParams,
        band_hz: [f64; 2],
    ) -> Result<(), Invalid> {
        set_rate(
            &mut c.sample_period_s,
            self.sample_rate_hz,
            &format!("{k}.sample_rate_hz"),
        )?;
        let o = &mut c.outer_loop;
        set(
            &mut o.proportional_per_s2,
            self.proportional_per_s2,
            &format!("{k}.proportional_per_s2"),
            Bound::NonNegative,
        )?;
        set(
            &mut o.derivative_per_s,
            self.derivative_per_s,
            &format!("{k}.derivative_per_s"),
            Bound::NonNegative,
        )?;
        set(
            &mut o.integral_per_s3,
            self.integral_per_s3,
            &format!("{k}.integral_per_s3"),
            Bound::NonNegative,
        )?;
        set(
            &mut c.sliding_gain_n_m_s_per_rad,
            self.sliding_gain_n_m_s_per_rad,
            &format!("{k}.sliding_gain_n_m_s_per_rad"),
            Bound::Positive,
        )?;
        let mut weights = c.adaptation_weights.unwrap_or([20.0; 5]);
        set(
            &mut weights,
            self.adaptation_weights,
            &format!("{k}.adaptation_weights"),
            Bound::Positive,
        )?;
        let adapt = self.adaptation.unwrap_or(c.adaptation_weights.is_some());
        c.adaptation_weights = adapt.then_some(weights);
        c.vibration_regulator = self.vibration_regulator.unwrap_or(c.vibration_regulator);
        set_scalar(
            &mut c.rate_filter_s,
            self.rate_filter_s,
            &format!("{k}.rate_filter_s"),
            Bound::Positive,
        )?;
        set_compensation(
            &mut c.phase_compensation,
            self.deflection_high_pass_hz,
            &format!("{k}.deflection_high_pass_hz"),
            band_hz,
        )?;
        set_friction(&mut c.friction_compensation, self.friction_compensation, friction);
        Ok(())
    }
}

impl InverseDynamicsSection {
    fn from_config(c: &InverseDynamicsConfig, band_hz: [f64; 2]) -> Self {
        InverseDynamicsSection {
            sample_rate_hz: Some(1.0 / c.sample_period_s),
            proportional_per_s2: Some(c.outer_loop.proportional_per_s2),
            derivative_per_s: Some(c.outer_loop.derivative_per_s),
            integral_per_s3: Some(c.outer_loop.integral_per_s3),
            sliding_gain_n_m_s_per_rad: Some(c.sliding_gain_n_m_s_per_rad),
            adaptation_weights: c.adaptation_weights,
            adaptation: Some(c.adaptation_weights.is_some()),
            vibration_regulator: Some(c.vibration_regulator),
            rate_filter_s: Some(c.rate_filter_s),
            deflection_high_pass_hz: Some(compensation_corner(&c.phase_compensation, band_hz)),
            friction_compensation: Some(c.friction_compensation.is_some()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An empty file is the thesis; the printed defaults read back to the same settings.
    #[test]
    fn defaults_are_the_thesis_and_round_trip() {
        let thesis = ExperimentSettings::thesis();
        assert_eq!(
            ExperimentSettings::from_toml_str("empty.toml", "").unwrap(),
            thesis
        );
        let text = thesis.to_toml_string();
        assert!(text.contains("[inv_gs]") && text.contains("alpha = 1.0"));
        assert_eq!(
            ExperimentSettings::from_toml_str("printed.toml", &text).unwrap(),
            thesis
        );
    }

    /// A key overrides only itself; rates become periods, degrees radians.
    #[test]
    fn keys_override_their_defaults_only() {
        let text = "[mrac]\nalpha = 5.0\nsample_rate_hz = 2000.0\ndesign_point_deg = [0.0, 90.0, 0.0]\n\
                    [pd_high]\nfriction_compensation = false\n";
        let s = ExperimentSettings::from_toml_str("x.toml", text).unwrap();
        let (mrac, thesis) = (&s.controllers.mrac, MracConfig::thesis());
        assert_eq!(mrac.integral_adaptation, 5.0);
        assert_eq!(mrac.sample_period_s, 5e-4);
        approx::assert_abs_diff_eq!(
            mrac.design_angles_rad[1],
            std::f64::consts::FRAC_PI_2,
            epsilon = 1e-15
        );
        assert_eq!(mrac.proportional_adaptation, thesis.proportional_adaptation);
        assert!(s.controllers.pd_high.friction_compensation.is_none());
        assert_eq!(s.controllers.pd_high.gains, PdConfig::thesis_high().gains);
        assert!(s.controllers.pd.friction_compensation.is_some());
    }

    /// `deflection_high_pass_hz` at the sensors' corner is the thesis (no
    /// compensation); below it, the compensation for the file's band; above
    /// it, refused. The printed file reads back to the same settings.
    #[test]
    fn deflection_corner_selects_the_phase_compensation() {
        let thesis = ExperimentSettings::thesis();
        assert!(thesis.to_toml_string().contains("deflection_high_pass_hz = 1.0"));
        let same = "[gs_lqr]\ndeflection_high_pass_hz = 1.0\n";
        assert_eq!(ExperimentSettings::from_toml_str("x.toml", same).unwrap(), thesis);
        let text = "[accelerometers]\nband_hz = [2.0, 30.0]\n[mrac]\ndeflection_high_pass_hz = 0.2\n";
        let s = ExperimentSettings::from_toml_str("x.toml", text).unwrap();
        assert_eq!(
            s.controllers.mrac.estimator.phase_compensation,
            Some(PhaseCompensation {
                sensor_band_hz: [2.0, 30.0],
                corner_hz: 0.2
            })
        );
        assert_eq!(s.controllers.gs_lqr.estimator.phase_compensation, None);
        assert_eq!(s.controllers.inv_gs.phase_compensation, None);
        assert_eq!(
            ExperimentSettings::from_toml_str("printed.toml", &s.to_toml_string()).unwrap(),
            s
        );
        let err = ExperimentSettings::from_toml_str("x.toml", "[inv_gs]\ndeflection_high_pass_hz = 1.5\n")
            .unwrap_err();
        assert_eq!(
            (err.key.as_str(), err.line),
            ("inv_gs.deflection_high_pass_hz", Some(2))
        );
    }

    /// Bad values name the file, the line and the dotted key, and say why.
    #[test]
    fn bad_values_are_located_and_explained() {
        let text = "[gs_lqr]\nsample_rate_hz = 1000.0\ninput_weights = [6.0, 0.0, 1.5]\n";
        let err = ExperimentSettings::from_toml_str("exp.toml", text).unwrap_err();
        assert_eq!((err.key.as_str(), err.line), ("gs_lqr.input_weights", Some(3)));
        assert!(
            err.to_string()
                .starts_with("exp.toml:3: gs_lqr.input_weights: must be positive")
        );

        let err = ExperimentSettings::from_toml_str("exp.toml", "[mrac]\nalpah = 1.0\n").unwrap_err();
        assert_eq!((err.key.as_str(), err.line), ("mrac.alpah", Some(2)));

        let err =
            ExperimentSettings::from_toml_str("exp.toml", "[pd]\nproportional_v_per_rad = []\n").unwrap_err();
        assert_eq!(
            (err.key.as_str(), err.line),
            ("pd.proportional_v_per_rad", Some(2))
        );
        assert!(err.reason.contains("one gain per joint"), "{err}");

        // A rate beyond what the runtime runs (a typing slip: 1e12 Hz would
        // ask for 1e13 cycles of record) is refused at its key.
        for (text, key) in [
            ("[pd]\nsample_rate_hz = 1e12\n", "pd.sample_rate_hz"),
            ("[gs_lqr]\nsample_rate_hz = 0.5\n", "gs_lqr.sample_rate_hz"),
            (
                "[accelerometers]\nsample_rate_hz = 1e9\n",
                "accelerometers.sample_rate_hz",
            ),
        ] {
            let err = ExperimentSettings::from_toml_str("exp.toml", text).unwrap_err();
            assert_eq!((err.key.as_str(), err.line), (key, Some(2)), "{err}");
            assert!(err.reason.contains("must be in ["), "{err}");
        }

        let text = "[accelerometers]\nsample_rate_hz = 60.0\n";
        let err = ExperimentSettings::from_toml_str("exp.toml", text).unwrap_err();
        assert!(err.reason.contains("Nyquist"), "{}", err.reason);

        let err =
            ExperimentSettings::from_toml_str("exp.toml", "[gs_lqr]\ndesign_point_deg = [0.0, 0.0, 0.0]\n")
                .unwrap_err();
        assert_eq!(err.line, Some(2));
    }

    /// Every array of the printed file, one entry longer or shorter, is
    /// refused at its line and dotted key with the expected length (a longer
    /// one used to be cut to the schema's length silently); the PD gains,
    /// one per joint of whatever arm the controller is built on, and the
    /// LQR weights, one per state of it, are checked against it when it is
    /// built, and parse at any length.
    #[test]
    fn every_array_must_have_the_schema_length() {
        let text = ExperimentSettings::thesis().to_toml_string();
        let mut section = String::new();
        let mut arrays = 0;
        for (i, line) in text.lines().enumerate() {
            if let Some(name) = line.strip_prefix('[') {
                section = name.trim_end_matches(']').to_string();
                continue;
            }
            let Some((key, value)) = line.split_once(" = [") else {
                continue;
            };
            arrays += 1;
            let entries: Vec<&str> = value.trim_end_matches(']').split(", ").collect();
            let longer = format!("{key} = [{}, 1.0]", entries.join(", "));
            let shorter = format!("{key} = [{}]", entries[..entries.len() - 1].join(", "));
            let per_joint = key.ends_with("_v_per_rad")
                || key.ends_with("_v_s_per_rad")
                || (matches!(section.as_str(), "lqr" | "gs_lqr") && key.ends_with("_weights"));
            for changed in [longer, shorter] {
                let mut lines: Vec<&str> = text.lines().collect();
                lines[i] = &changed;
                let mutated = lines.join("\n");
                if per_joint {
                    let parsed = ExperimentSettings::from_toml_str("exp.toml", &mutated);
                    assert!(parsed.is_ok(), "{changed}: {parsed:?}");
                    continue;
                }
                let err = ExperimentSettings::from_toml_str("exp.toml", &mutated).unwrap_err();
                assert_eq!(err.key, format!("{section}.{key}"), "{changed}");
                assert_eq!(err.line, Some(i + 1), "{changed}");
                let expected = format!("expected an array of length {}", entries.len());
                assert!(err.reason.ends_with(&expected), "{changed}: {err}");
            }
        }
        assert_eq!(arrays, 23, "the printed file's arrays");
    }

    /// Type errors and duplicates name the dotted key (not the value, not
    /// "(syntax)"), and the message says the key once.
    #[test]
    fn type_errors_and_duplicates_name_the_key_once() {
        let cases = [
            ("[pd]\ngravity_compensation = 1\n", "pd.gravity_compensation", 2),
            (
                "[pd]\nderivative_v_s_per_rad = [1.0, \"a\", 3.0]\n",
                "pd.derivative_v_s_per_rad",
                2,
            ),
            ("mrac.alpha = \"high\"\n", "mrac.alpha", 1),
            (
                "[lqr]\nrate_filter_s = 0.1\nrate_filter_s = 0.2\n",
                "lqr.rate_filter_s",
                3,
            ),
            ("[lqr]\nrate_filter_s = 0.1\n[lqr]\n", "lqr", 3),
            ("[mrac]\nalpah = 1.0\n", "mrac.alpah", 2),
        ];
        for (text, key, line) in cases {
            let err = ExperimentSettings::from_toml_str("exp.toml", text).unwrap_err();
            assert_eq!((err.key.as_str(), err.line), (key, Some(line)), "{text}");
            let last = key.rsplit('.').next().unwrap();
            assert_eq!(err.to_string().matches(last).count(), 1, "{err}");
        }
    }
}
