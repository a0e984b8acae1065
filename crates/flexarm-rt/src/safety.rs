//! The safety chain's state machine (App. C.2) and the limits it enforces.
//!
//! ```text
//! power-off ──power-on──▶ homing ──at home──▶ ready ──start──▶ running ◀──▶ tele-operation
//!                                                               │ finish / stop
//!                                                               ▼
//!            any state ──E-stop or a fault that needs it──▶ e-stopped ──reset──▶ power-off
//!                                                             stopped ──reset──▶ power-off
//! ```
//! In the thesis the operator released the brakes by hand before homing;
//! here homing is a commanded move to the motion's start at a low speed.
//! Outside homing, running and tele-operation the amplifiers are off and
//! the brakes engaged.

use crate::faults::FaultCause;
use serde::{Deserialize, Serialize};

/// Where the arm is in its safety chain.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum SafetyState {
    PowerOff,
    Homing,
    Ready,
    Running,
    Teleoperation,
    /// Stopped normally (the motion finished, or the operator stopped it).
    Stopped,
    /// Stopped by the E-stop or a fault: zero volts, brakes engaged, latched.
    EStopped,
}

impl SafetyState {
    /// Whether the amplifiers may drive the arm (brakes released).
    pub fn drives(self) -> bool {
        matches!(
            self,
            SafetyState::Homing | SafetyState::Running | SafetyState::Teleoperation
        )
    }

    pub fn key(self) -> &'static str {
        match self {
            SafetyState::PowerOff => "power-off",
            SafetyState::Homing => "homing",
            SafetyState::Ready => "ready",
            SafetyState::Running => "running",
            SafetyState::Teleoperation => "teleoperation",
            SafetyState::Stopped => "stopped",
            SafetyState::EStopped => "e-stopped",
        }
    }
}

/// What moves the state machine: the operator's commands and the loop's events.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum SafetyEvent {
    PowerOn,
    AtHome,
    Start,
    Teleoperate,
    Resume,
    Finish,
    Stop,
    EStop,
    Reset,
}

/// An event the current state does not accept.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[error("{event:?} is not accepted in state {}", state.key())]
pub struct RefusedEvent {
    pub state: SafetyState,
    pub event: SafetyEvent,
}

impl SafetyState {
    /// The state after `event`; E-stop is accepted everywhere.
    pub fn after(self, event: SafetyEvent) -> Result<SafetyState, RefusedEvent> {
        use SafetyEvent as E;
        use SafetyState as S;
        Ok(match (self, event) {
            (_, E::EStop) => S::EStopped,
            (S::PowerOff, E::PowerOn) => S::Homing,
            (S::Homing, E::AtHome) => S::Ready,
            (S::Ready, E::Start) => S::Running,
            (S::Running, E::Teleoperate) => S::Teleoperation,
            (S::Teleoperation, E::Resume) => S::Running,
            (S::Running | S::Teleoperation, E::Finish) => S::Stopped,
            (S::Homing | S::Ready | S::Running | S::Teleoperation, E::Stop) => S::Stopped,
            (S::Stopped | S::EStopped, E::Reset) => S::PowerOff,
            (state, event) => return Err(RefusedEvent { state, event }),
        })
    }
}

/// The limits the loop enforces every cycle.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SafetyLimits {
    /// The deceleration the brakes and amplifiers can stop a joint with
    /// (rad/s²): a joint is stopped when θ + θ̇|θ̇|/(2a) would pass its limit.
    pub braking_deceleration_rad_s2: f64,
    /// How far past Table 3.5's limit a joint may get (rad): the thesis'
    /// home is on the shoulder's limit (θ2 = 90°), where the encoder's last
    /// count and the stick-slip must not trip the chain.
    pub overtravel_rad: f64,
    /// The joints' top speed (rad/s). Table 3.5 gives "maximum speed 45"
    /// for every joint with no usable unit; 45 rpm at the joint (4.7 rad/s)
    /// is three times the standard manoeuvre's peak.
    pub max_speed_rad_s: f64,
    /// The most a tip accelerometer may read (m/s², band-passed): Table
    /// 3.5's maximum tip acceleration of the base motion, 11.5 g (the
    /// elbow's is 15 g). At the first mode (about 3.9 Hz held by PD) that is
    /// a vibration of 190 mm, far beyond the links' elastic range: the
    /// tip-deflection limit the accelerometers can enforce.
    pub max_tip_acceleration_m_s2: f64,
}

impl Default for SafetyLimits {
    fn default() -> Self {
        SafetyLimits {
            braking_deceleration_rad_s2: 20.0,
            overtravel_rad: 0.5f64.to_radians(),
            max_speed_rad_s: 45.0 * std::f64::consts::TAU / 60.0,
            max_tip_acceleration_m_s2: 11.5 * 9.80665,
        }
    }
}

impl SafetyLimits {
    /// The first joint outside its limits, given its angle and speed
    /// (rad, rad/s) and its range (rad); `None` when all are inside.
    pub fn check(
        &self,
        angles_rad: &[f64],
        speeds_rad_s: &[f64],
        range_rad: &[(f64, f64)],
    ) -> Option<FaultCause> {
        for (j, ((&angle_rad, &speed_rad_s), &(low, high))) in
            angles_rad.iter().zip(speeds_rad_s).zip(range_rad).enumerate()
        {
            if speed_rad_s.abs() > self.max_speed_rad_s {
                return Some(FaultCause::JointSpeed {
                    joint: j,
                    speed_rad_s,
                });
            }
            let stops_at =
                angle_rad + speed_rad_s * speed_rad_s.abs() / (2.0 * self.braking_deceleration_rad_s2);
            if stops_at < low - self.overtravel_rad || stops_at > high + self.overtravel_rad {
                return Some(FaultCause::JointLimit { joint: j, angle_rad });
            }
        }
        None
    }
}

impl SafetyLimits {
    /// The first accelerometer channel, not among `suspect` (bit c for
    /// channel c: a channel found faulty), reading beyond the tip's limit.
    pub fn check_tip(&self, accelerations_m_s2: &[f64], suspect: u32) -> Option<FaultCause> {
        accelerations_m_s2
            .iter()
            .enumerate()
            .filter(|(c, _)| suspect & (1 << c) == 0)
            .find(|(_, a)| a.abs() > self.max_tip_acceleration_m_s2)
            .map(|(channel, &acceleration_m_s2)| FaultCause::TipAcceleration {
                channel,
                acceleration_m_s2,
            })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use SafetyEvent as E;
    use SafetyState as S;

    /// The chain of App. C.2 in order, tele-operation both ways, and E-stop
    /// from every state; the events a state does not take are refused.
    #[test]
    fn the_state_machine_follows_the_safety_chain() {
        let mut s = S::PowerOff;
        for (event, next) in [
            (E::PowerOn, S::Homing),
            (E::AtHome, S::Ready),
            (E::Start, S::Running),
            (E::Teleoperate, S::Teleoperation),
            (E::Resume, S::Running),
            (E::Finish, S::Stopped),
            (E::Reset, S::PowerOff),
        ] {
            s = s.after(event).unwrap();
            assert_eq!(s, next);
        }
        for state in [
            S::PowerOff,
            S::Homing,
            S::Ready,
            S::Running,
            S::Teleoperation,
            S::Stopped,
            S::EStopped,
        ] {
            assert_eq!(state.after(E::EStop), Ok(S::EStopped));
        }
        assert!(S::PowerOff.after(E::Start).is_err());
        assert!(S::EStopped.after(E::Start).is_err());
        assert!(S::Ready.after(E::Teleoperate).is_err());
        assert!(S::Running.after(E::Reset).is_err());
        assert!(!S::Ready.drives() && S::Homing.drives() && !S::EStopped.drives());
    }

    /// A joint at 10° below its limit moving towards it at 3 rad/s needs
    /// 9/(2·20) = 0.225 rad = 12.9° to stop: stopped now; at 1 rad/s it
    /// needs 1.4° and goes on; on its limit at rest it stays (the home).
    #[test]
    fn a_joint_is_stopped_where_its_brakes_could_not_stop_it_in_time() {
        let limits = SafetyLimits::default();
        let range = [(-90f64.to_radians(), 90f64.to_radians())];
        let at = 80f64.to_radians();
        assert!(matches!(
            limits.check(&[at], &[3.0], &range),
            Some(FaultCause::JointLimit { joint: 0, .. })
        ));
        assert_eq!(limits.check(&[at], &[1.0], &range), None);
        assert_eq!(limits.check(&[at], &[-3.0], &range), None);
        assert_eq!(limits.check(&[range[0].1], &[0.0], &range), None);
        assert!(matches!(
            limits.check(&[0.0], &[5.0], &range),
            Some(FaultCause::JointSpeed { joint: 0, .. })
        ));
        // 11.5 g is 112.8 m/s²: 120 trips, unless the channel is suspect.
        assert_eq!(
            limits.check_tip(&[3.0, -120.0], 0),
            Some(FaultCause::TipAcceleration {
                channel: 1,
                acceleration_m_s2: -120.0
            })
        );
        assert_eq!(limits.check_tip(&[3.0, -120.0], 0b10), None);
        assert_eq!(limits.check_tip(&[112.0], 0), None);
    }
}
