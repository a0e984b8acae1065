//! What the page may ask of a modal test (§5.1 on the simulated arm): the
//! angles it is held at, how it is held and excited, the force's direction,
//! the record's length and the noise seed, each bounded; everything else as `flexarm
//! modal-test`'s defaults. Each refusal names its field.

use crate::refusal::{ApiError, json_body};
use flexarm_model::arm::ArmModel;
use flexarm_model::arm_modal::Hold;
use flexarm_model::joint_limits::JointLimits;
use flexarm_model::station::Station;
use flexarm_study::modal_test::{Analysis, Excitation, ModalTest, tip_stations};
use serde::{Deserialize, Serialize};

/// Longest record (s) a page's modal test simulates: 15 segments (400 s
/// took 4.6 s to simulate in the tests' build on this machine, so 600 s about 7 s).
pub const MAX_DURATION_S: f64 = 600.0;
/// The Welch segment and the hammer's interval between blows (s), as
/// `flexarm modal-test`'s defaults: lines 0.025 Hz apart. A record holds
/// at least one.
pub const SEGMENT_S: f64 = 40.0;
/// The default record (s): three segments (three blows of the hammer, five
/// Hann-windowed averages of the shaker), the fewest in which the hammer
/// finds both modes of each plane of the bent arm (measured: two blows miss
/// the in-plane ones); 1.1-1.5 s to simulate in the tests' build.
pub const DEFAULT_DURATION_S: f64 = 120.0;
/// The shaker's RMS force or the hammer's peak force (N), `flexarm modal-test`'s default.
pub const FORCE_N: f64 = 2.0;
/// The hammer's half-sine pulse (s), `flexarm modal-test`'s default.
pub const PULSE_S: f64 = 0.01;
/// The record's sample rate (Hz) and noise floor below the strongest channel (dB).
pub const SAMPLE_RATE_HZ: f64 = 200.0;
pub const SNR_DB: f64 = 40.0;
/// The band LSCF fits (Hz), its orders, and the consecutive orders a pole
/// must be stable at: `flexarm modal-test`'s defaults.
pub const BAND_HZ: [f64; 2] = [1.0, 30.0];
pub const ORDERS: [usize; 2] = [2, 40];
pub const CONSECUTIVE: usize = 8;
/// The PD hold's gains (V/rad, V·s/rad): the thesis' low gains of Fig 5.1,
/// `flexarm modal-test`'s defaults.
pub const PD_KP_V_PER_RAD: [f64; 3] = [2.6, 4.5, 2.8];
pub const PD_KD_V_S_PER_RAD: [f64; 3] = [2.08, 3.6, 2.24];

/// How the joints are held during the test.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum HoldChoice {
    /// The fail-safe brakes: the thesis' grounded condition (§5.1.1).
    #[default]
    Brakes,
    /// The thesis' low-gain joint PD about the angles (Fig 5.1).
    Pd,
}

/// How the structure is excited.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ExcitationChoice {
    /// A shaker driven by white noise (§5.1.1).
    #[default]
    Random,
    /// Hammer blows, one each segment.
    Hammer,
}

/// The force's direction on the forearm's tip.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum DirectionChoice {
    /// Along the link's y: in the arm's plane (vertical on the thesis arm).
    Y,
    /// Along the link's z: out of the arm's plane (horizontal).
    Z,
    /// Both at 45°: both planes excited.
    #[default]
    Yz,
}

impl DirectionChoice {
    /// [y, z] of the force.
    pub fn vector(self) -> [f64; 2] {
        match self {
            DirectionChoice::Y => [1.0, 0.0],
            DirectionChoice::Z => [0.0, 1.0],
            DirectionChoice::Yz => [1.0, 1.0],
        }
    }
}

/// `POST /api/identify/modal-test`: the modal test of `flexarm modal-test`
/// on the design model, the force at the forearm's tip, an accelerometer
/// pair at each link's tip.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModalTestRequest {
    /// Joint angles θ1, θ2, θ3 (deg, model convention), within the joint
    /// ranges; the straight horizontal arm of Tables 5.2-5.3 by default.
    #[serde(default)]
    pub at_deg: [f64; 3],
    #[serde(default)]
    pub hold: HoldChoice,
    #[serde(default)]
    pub excitation: ExcitationChoice,
    #[serde(default)]
    pub direction: DirectionChoice,
    /// The record's length (s), [`SEGMENT_S`] to [`MAX_DURATION_S`].
    #[serde(default = "default_duration")]
    pub duration_s: f64,
    /// Seed of the shaker's noise and the accelerometers'.
    #[serde(default = "default_seed")]
    pub seed: u64,
}

fn default_duration() -> f64 {
    DEFAULT_DURATION_S
}

fn default_seed() -> u64 {
    1
}

impl Default for ModalTestRequest {
    fn default() -> Self {
        ModalTestRequest {
            at_deg: [0.0; 3],
            hold: HoldChoice::default(),
            excitation: ExcitationChoice::default(),
            direction: DirectionChoice::default(),
            duration_s: DEFAULT_DURATION_S,
            seed: default_seed(),
        }
    }
}

/// A request's test, checked, with its analysis.
#[derive(Debug, Clone)]
pub struct Planned {
    pub test: ModalTest,
    pub analysis: Analysis,
    /// The record's samples (the job's steps).
    pub samples: usize,
}

impl ModalTestRequest {
    /// The request in `body`: a 400 naming the first field that cannot be
    /// read (each is read alone, the others at their defaults), or `body`
    /// when the text is not a JSON object.
    pub(crate) fn parse(body: &[u8]) -> Result<Self, ApiError> {
        let what = "the modal test's description";
        let fields: serde_json::Map<String, serde_json::Value> = json_body(body, "body", what)?;
        for (key, value) in &fields {
            let alone = serde_json::Value::Object([(key.clone(), value.clone())].into_iter().collect());
            serde_json::from_value::<ModalTestRequest>(alone)
                .map_err(|e| ApiError::bad(key, e.to_string()))?;
        }
        serde_json::from_value(serde_json::Value::Object(fields))
            .map_err(|e| ApiError::bad("body", e.to_string()))
    }

    /// The test on `arm` this request asks for, or why not (naming the field).
    pub(crate) fn plan(&self, arm: &dyn ArmModel) -> Result<Planned, ApiError> {
        if self.at_deg.iter().any(|a| !a.is_finite()) {
            return Err(ApiError::bad(
                "at_deg",
                "every angle must be a finite number of degrees",
            ));
        }
        let theta_rad: Vec<f64> = self.at_deg.iter().map(|d| d.to_radians()).collect();
        JointLimits::of(arm)
            .check(&theta_rad)
            .map_err(|outside| ApiError::bad("at_deg", outside.to_string()))?;
        if !(self.duration_s >= SEGMENT_S && self.duration_s <= MAX_DURATION_S) {
            let reason = format!(
                "{} s: it must be at least a segment ({SEGMENT_S} s) and at most {MAX_DURATION_S} s",
                self.duration_s
            );
            return Err(ApiError::bad("duration_s", reason));
        }
        let hold = match self.hold {
            HoldChoice::Brakes => Hold::Locked,
            HoldChoice::Pd => Hold::Pd {
                kp_v_per_rad: PD_KP_V_PER_RAD.to_vec(),
                kd_v_s_per_rad: PD_KD_V_S_PER_RAD.to_vec(),
            },
        };
        let impacts = self.excitation == ExcitationChoice::Hammer;
        let excitation = if impacts {
            Excitation::Hammer {
                peak_force_n: FORCE_N,
                pulse_s: PULSE_S,
                interval_s: SEGMENT_S,
            }
        } else {
            Excitation::Random { rms_force_n: FORCE_N }
        };
        let test = ModalTest {
            theta_rad,
            hold,
            excitation,
            force_at: Station::tip(1),
            force_direction: self.direction.vector(),
            stations: tip_stations(arm),
            duration_s: self.duration_s,
            sample_rate_hz: SAMPLE_RATE_HZ,
            snr_db: Some(SNR_DB),
            seed: self.seed,
        };
        // The library's own checks; the request's bounds leave none to fail
        // but the arm's, named as the library names them.
        let samples = test
            .check(arm)
            .map_err(|e| ApiError::bad("body", e.to_string()))?;
        let analysis = Analysis {
            segment_s: SEGMENT_S,
            impacts,
            band_hz: BAND_HZ,
            orders: ORDERS,
            consecutive: CONSECUTIVE,
        };
        Ok(Planned {
            test,
            analysis,
            samples,
        })
    }
}
