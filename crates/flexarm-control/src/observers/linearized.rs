//! The linearised estimator of eqs 8.15, 8.16, 8.17, 8.18 and 8.19: tip deflections straight from
//! the tip accelerometers, joint velocities by filtered differentiation.
//!
//! The deflection rows of the equations of motion (eq 6.25) say that the links
//! bend under the inertial and gravity forces of the masses they carry:
//! K_el(θ3) δ = −Σ m_i J_iδᵀ s_i, with s_i = r̈_i + g·up the specific force at
//! mass i (exact for the lumped model without structural damping). The
//! accelerometers measure s_i along each tip's y and z axes, so
//! δ ≈ W(θ3) a with W = −K_el⁻¹ [m2 J2δᵀ e_y, m2 J2δᵀ e_z, m3 J3δᵀ R23 e_y, m3 J3δᵀ e_z]:
//! the general form of eq 8.15, with the frames taken undeformed and the
//! unmeasured axial component of the forearm's specific force left out (both
//! vanish to first order in δ when the arm is straight, θ3 = 0). Band-passed
//! readings (1-40 Hz) remove the sag, so the result is the vibration, with
//! the band-pass' phase (21° ahead at 3 Hz); [`PhaseCompensation`] optionally
//! lowers the high-pass corner first (module [`super::phase_compensation`]).

use super::phase_compensation::{PhaseCompensation, PhaseCompensator};
use super::{Observer, StateEstimate};
use crate::ThesisMeasurement;
use crate::filters::FilteredDerivative;
use crate::simd::{Lanes, Portable};
use flexarm_model::angle_grid::{AngleGrid, CellLocator};
use flexarm_model::dynamics::{self, Matrix4};
use flexarm_model::kinematics::{self, DOF};
use flexarm_model::model::Model;

/// Settings of the linearised estimator.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinearizedEstimatorConfig {
    /// Sample period of the loop it runs in (s).
    pub sample_period_s: f64,
    /// Time constant of the differentiators giving θ̇ and δ̇ (s).
    pub rate_filter_s: f64,
    /// `None` (the thesis) uses the band-passed readings as they are.
    pub phase_compensation: Option<PhaseCompensation>,
}

impl LinearizedEstimatorConfig {
    /// At the GS-LQR's 1 kHz (Table 11.1), with 5 ms differentiators (32 Hz,
    /// well above the first modes at 2-9 Hz).
    pub fn thesis() -> Self {
        LinearizedEstimatorConfig {
            sample_period_s: 1e-3,
            rate_filter_s: 5e-3,
            phase_compensation: None,
        }
    }
}

/// W(θ) of eq 8.15 in its general form: deflections [δ2y, δ2z, δ3y, δ3z] (m)
/// from the readings [a2y, a2z, a3y, a3z] (m/s²). Only θ3 matters (the
/// deflection Jacobians in the link-2 frame do not depend on θ1, θ2).
pub fn deflection_map(model: &Model, theta3_rad: f64) -> Matrix4 {
    let q = [0.0, 0.0, theta3_rad, 0.0, 0.0, 0.0, 0.0];
    let k = kinematics::evaluate(model, &q, &[0.0; DOF]);
    let (s3, c3) = theta3_rad.sin_cos();
    let (m2, m3) = (model.params.m2, model.params.m3);
    let axes = [
        (m2, &k.elbow, [0.0, 1.0, 0.0]),
        (m2, &k.elbow, [0.0, 0.0, 1.0]),
        (m3, &k.tip, [-s3, c3, 0.0]),
        (m3, &k.tip, [0.0, 0.0, 1.0]),
    ];
    let loads = Matrix4::from_fn(|row, channel| {
        let (mass, point, axis) = axes[channel];
        mass * kinematics::dot(point.jacobian[3 + row], axis)
    });
    let compliance = dynamics::elastic_stiffness(model, theta3_rad)
        .try_inverse()
        .unwrap_or_else(Matrix4::zeros);
    -compliance * loads
}

/// W(θ3) tabulated over the elbow's range, so that the real-time loop
/// interpolates instead of evaluating kinematics and inverting K_el.
#[derive(Debug, Clone, PartialEq)]
pub struct DeflectionMapTable {
    grid: AngleGrid,
    locator: CellLocator,
    cells: Vec<MapCell>,
}

/// One table interval: W at its start and W's change over it, by columns
/// (`[c][i]` = W[(i, c)]), so that W(θ3) a runs four-wide; cache-line
/// aligned, so that no four-wide load straddles two lines.
#[derive(Debug, Clone, Copy, PartialEq)]
#[repr(align(64))]
struct MapCell {
    start: [[f64; 4]; 4],
    change: [[f64; 4]; 4],
}

impl DeflectionMapTable {
    /// Grid step (rad): W varies like sin/cos θ3, so linear interpolation
    /// is accurate to about (step²/8)·|W''| ≈ 3e-6 of W.
    pub const STEP_RAD: f64 = 5e-3;

    /// Covers the elbow's joint limits plus a margin of 0.1 rad.
    pub fn new(model: &Model) -> Self {
        let grid = AngleGrid::elbow_range(model, Self::STEP_RAD);
        let by_columns =
            |w: &Matrix4| -> [[f64; 4]; 4] { std::array::from_fn(|c| std::array::from_fn(|i| w[(i, c)])) };
        let maps: Vec<Matrix4> = (0..grid.points)
            .map(|i| deflection_map(model, grid.angle(i)))
            .collect();
        let cells = maps
            .windows(2)
            .map(|pair| MapCell {
                start: by_columns(&pair[0]),
                change: by_columns(&(pair[1] - pair[0])),
            })
            .collect();
        DeflectionMapTable {
            locator: grid.locator(),
            grid,
            cells,
        }
    }

    /// W(θ3) a (m): the deflections from the readings `a` (m/s²), W linearly
    /// interpolated in θ3 and clamped to the table's ends.
    pub fn deflections(&self, theta3_rad: f64, a: &[f64; 4]) -> [f64; 4] {
        self.deflections_in::<Portable>(theta3_rad, a)
    }

    /// [`DeflectionMapTable::deflections`] in the lanes `V` of the running
    /// variant: W_start a + f (ΔW a), column by column.
    #[inline(always)]
    fn deflections_in<V: Lanes>(&self, theta3_rad: f64, a: &[f64; 4]) -> [f64; 4] {
        let (index, _, f) = self.locator.locate(theta3_rad);
        let cell = &self.cells[index];
        let reading = V::splat(a[0]);
        let mut at_start = V::load(&cell.start[0]).mul(reading);
        let mut change = V::load(&cell.change[0]).mul(reading);
        for c in 1..4 {
            let reading = V::splat(a[c]);
            at_start = at_start.add(V::load(&cell.start[c]).mul(reading));
            change = change.add(V::load(&cell.change[c]).mul(reading));
        }
        at_start.add(change.mul(V::splat(f))).to_array()
    }
}

/// Encoders and tip accelerometers → the 14 states, without a model of the
/// dynamics (eq 8.19): cheap enough for the 500 Hz INV-GS loop.
#[derive(Debug, Clone)]
pub struct LinearizedEstimator {
    maps: DeflectionMapTable,
    /// θ̇ and δ̇ by one bank on [θ1, θ2, θ3, 0, δ2y, δ2z, δ3y, δ3z] (two registers).
    rates: FilteredDerivative<8>,
    compensation: Option<PhaseCompensator>,
}

impl LinearizedEstimator {
    /// `nominal` is the controller's model of the arm.
    pub fn new(config: LinearizedEstimatorConfig, nominal: &Model) -> Self {
        LinearizedEstimator {
            maps: DeflectionMapTable::new(nominal),
            rates: FilteredDerivative::new(config.rate_filter_s, config.sample_period_s),
            compensation: config
                .phase_compensation
                .map(|c| PhaseCompensator::new(c, nominal.params.g, config.sample_period_s)),
        }
    }

    /// The estimate of the arm held at rest at this measurement: the angles
    /// and the vibration the accelerometers show, all rates zero.
    pub fn at_rest(&self, measurement: &ThesisMeasurement) -> StateEstimate {
        StateEstimate {
            joint_angles_rad: measurement.joint_angles_rad,
            vibration_m: self.vibration::<Portable>(measurement),
            ..Default::default()
        }
    }

    /// [`Observer::update`] with its kernels in the lanes `V` of the running
    /// variant (module [`crate::simd`]): the LQR's sample calls it inside its
    /// wide variant, so that the whole sample is compiled with AVX2.
    #[inline(always)]
    pub(crate) fn update_in<V: Lanes>(&mut self, measurement: &ThesisMeasurement) -> StateEstimate {
        let theta = &measurement.joint_angles_rad;
        let vibration = match &mut self.compensation {
            Some(c) => self
                .maps
                .deflections_in::<V>(theta[2], &c.update(theta, &measurement.tip_accelerations_m_s2)),
            None => self.vibration::<V>(measurement),
        };
        let [
            theta1_rate,
            theta2_rate,
            theta3_rate,
            _,
            d2y_rate,
            d2z_rate,
            d3y_rate,
            d3z_rate,
        ] = self.rates.update_in::<V>(&rate_channels(theta, &vibration));
        StateEstimate {
            joint_angles_rad: measurement.joint_angles_rad,
            joint_velocities_rad_s: [theta1_rate, theta2_rate, theta3_rate],
            vibration_m: vibration,
            vibration_rates_m_s: [d2y_rate, d2z_rate, d3y_rate, d3z_rate],
        }
    }

    /// W(θ3) a of the readings as they come (at rest, with the sensors
    /// settled, also what the compensated readings are).
    #[inline(always)]
    fn vibration<V: Lanes>(&self, measurement: &ThesisMeasurement) -> [f64; 4] {
        self.maps.deflections_in::<V>(
            measurement.joint_angles_rad[2],
            &measurement.tip_accelerations_m_s2,
        )
    }
}

impl Observer for LinearizedEstimator {
    fn name(&self) -> &str {
        "linear"
    }

    fn reset(&mut self, measurement: &ThesisMeasurement) {
        let vibration = self.vibration::<Portable>(measurement);
        self.rates
            .reset(&rate_channels(&measurement.joint_angles_rad, &vibration));
        if let Some(c) = &mut self.compensation {
            c.reset(&measurement.joint_angles_rad);
        }
    }

    fn update(&mut self, measurement: &ThesisMeasurement, _applied_volts: &[f64; 3]) -> StateEstimate {
        self.update_in::<Portable>(measurement)
    }
}

/// The differentiator bank's channels: the joint angles (and a zero, so
/// that every lane is defined) then the vibration.
#[inline(always)]
fn rate_channels(theta: &[f64; 3], vibration: &[f64; 4]) -> [f64; 8] {
    let [t1, t2, t3] = *theta;
    let [d2y, d2z, d3y, d3z] = *vibration;
    [t1, t2, t3, 0.0, d2y, d2z, d3y, d3z]
}

#[cfg(test)]
mod tests {
    use super::*;
    use flexarm_model::accelerometers::tip_specific_force;
    use flexarm_model::dynamics::Damping;
    use flexarm_model::robots;

    /// Deflection recovered from exact (unfiltered) specific forces of the
    /// released elastic arm (no gravity, torque or structural damping), at the
    /// given joint angles and a deflection of scale `scale`: the relative error.
    /// Gravity or rigid-body accelerations would add a first-order error
    /// through the tilt of the sensor axes, which the linear map neglects.
    fn recovery_error(theta: [f64; 3], scale: f64) -> f64 {
        let mut model = robots::thesis();
        // Without gravity: under g the sensor axes' tilt (∝ δ) projects g at first order.
        model.params.g = 0.0;
        let delta = [0.8 * scale, -0.5 * scale, 1.0 * scale, 0.6 * scale];
        let q = [
            theta[0], theta[1], theta[2], delta[0], delta[1], delta[2], delta[3],
        ];
        let qd = [0.0; DOF];
        let undamped = Damping {
            viscous: true,
            structural: false,
        };
        let qdd = dynamics::forward_dynamics(&model, &q, &qd, &[0.0; 3], undamped).unwrap();
        let a = tip_specific_force(&model, &q, &qd, &qdd);
        let w = deflection_map(&model, theta[2]);
        let estimate: [f64; 4] = std::array::from_fn(|i| (0..4).map(|c| w[(i, c)] * a[c]).sum());
        let err: f64 = (0..4)
            .map(|i| (estimate[i] - delta[i]).powi(2))
            .sum::<f64>()
            .sqrt();
        err / delta.iter().map(|d| d * d).sum::<f64>().sqrt()
    }

    /// With the forearm in line with the upper arm, the map is the deflection
    /// rows of Lagrange's equations to first order in δ: the relative error
    /// shrinks at least in proportion to the deflection.
    #[test]
    fn straight_arm_recovers_the_deflection_to_first_order() {
        let theta = [0.2, 0.3, 0.0];
        let (coarse, fine) = (recovery_error(theta, 1e-3), recovery_error(theta, 5e-4));
        assert!(coarse < 1e-3, "{coarse}");
        // The remainder is at least second order: halving δ at least halves the relative error.
        assert!(coarse / fine > 1.9, "{coarse} / {fine}");
    }

    /// The table equals the map at its grid points and interpolates it to
    /// the accuracy its step promises in between (each column of W read
    /// off with a unit reading).
    #[test]
    fn table_interpolates_the_map() {
        let model = robots::thesis();
        let table = DeflectionMapTable::new(&model);
        let tabulated = |theta3: f64| {
            Matrix4::from_fn(|i, c| {
                let mut unit = [0.0; 4];
                unit[c] = 1.0;
                table.deflections(theta3, &unit)[i]
            })
        };
        for theta3 in [-1.2, 0.0, 0.7301, 1.5] {
            let exact = deflection_map(&model, theta3);
            let err = (tabulated(theta3) - exact).norm() / exact.norm();
            assert!(err < 1e-5, "θ3 = {theta3}: {err}");
        }
        let on_grid = table.grid.angle(17);
        let err = (tabulated(on_grid) - deflection_map(&model, on_grid)).norm();
        assert!(err <= 1e-12 * deflection_map(&model, on_grid).norm());
        // Beyond the table's ends: its end values.
        let last = table.grid.angle(table.grid.points - 1);
        assert!(
            (tabulated(10.0) - deflection_map(&model, last)).norm()
                <= 1e-12 * deflection_map(&model, last).norm()
        );
    }

    /// With gravity only (arm at rest), the map returns the static sag: the
    /// readings are then exactly g along the tips' axes.
    #[test]
    fn at_rest_the_map_returns_the_static_sag() {
        let model = robots::thesis();
        let theta = [0.0, 0.4, 0.0];
        let sag = dynamics::static_deflection(&model, &theta).unwrap();
        let q = [theta[0], theta[1], theta[2], sag[0], sag[1], sag[2], sag[3]];
        let a = tip_specific_force(&model, &q, &[0.0; DOF], &[0.0; DOF]);
        let w = deflection_map(&model, theta[2]);
        for i in 0..4 {
            let estimate: f64 = (0..4).map(|c| w[(i, c)] * a[c]).sum();
            approx::assert_abs_diff_eq!(estimate, sag[i], epsilon = 0.02 * sag[0].abs().max(sag[2].abs()));
        }
    }
}
