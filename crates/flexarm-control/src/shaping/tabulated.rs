//! A joint reference tabulated once and interpolated, for the shaped
//! command ([`super::command`]): a shaped sample is a sum over the
//! shaper's impulses (each a sample of the reference, through the inverse
//! kinematics of App. C.3 on a Cartesian segment), which a table reduces to
//! one interpolation. The table holds the exact angles, rates and
//! accelerations at its nodes and interpolates between them by quintic
//! Hermite polynomials, which match all three at both nodes of an interval:
//! the reference stays C², a quintic between two nodes (a fifth-order step,
//! eq 7.8, and any sum of shifted ones) is reproduced exactly, and a smooth
//! path's error goes as the spacing's sixth power.

use flexarm_model::trajectory::JointReference;

/// The nodes' spacing along a Cartesian path (s): on the pick-and-place
/// example's lines the interpolation is within [`ACCURACY`] of the inverse
/// kinematics (tested: 7.5e-12 rad, 1.3e-9 rad/s, 4.5e-7 rad/s² at most; the
/// error goes as the spacing's sixth power, and 5 ms gave 1e-13 rad for four
/// times the nodes and the preparation time, issue 13 §4's 1 ms).
pub const NODE_SPACING_S: f64 = 20e-3;

/// What a tabulated Cartesian path must reproduce of the inverse
/// kinematics (rad, rad/s, rad/s²): the angle 1.6e-5 of what the arm can
/// sense (its encoders resolve 3.6e-4°, 6.3e-6 rad, Table 3.5).
pub const ACCURACY: [f64; 3] = [1e-10, 1e-8, 1e-5];

/// Most intervals [`Tabulated::uniform_nodes`] cuts one span into: a
/// longer span gets a wider spacing.
pub const MAX_INTERVALS: usize = 100_000;

/// A joint reference sampled at increasing node times.
#[derive(Debug, Clone, PartialEq)]
pub struct Tabulated {
    joints: usize,
    /// The nodes' times (s), increasing, at least two.
    times_s: Vec<f64>,
    /// Per node: the angles, then the rates, then the accelerations (rad, rad/s, rad/s²).
    nodes: Vec<f64>,
}

impl Tabulated {
    /// The reference `sample` gives, for `joints` joints, sampled exactly at
    /// `times_s` (increasing; at least two).
    pub fn at_nodes(
        joints: usize,
        times_s: Vec<f64>,
        mut sample: impl FnMut(f64, &mut JointReference),
    ) -> Self {
        debug_assert!(times_s.len() >= 2 && times_s.windows(2).all(|w| w[0] < w[1]));
        let mut r = JointReference::at_rest(&vec![0.0; joints]);
        let mut nodes = Vec::with_capacity(times_s.len() * 3 * joints);
        for &t in &times_s {
            sample(t, &mut r);
            nodes.extend(&r.angles_rad);
            nodes.extend(&r.velocities_rad_s);
            nodes.extend(&r.accelerations_rad_s2);
        }
        Tabulated {
            joints,
            times_s,
            nodes,
        }
    }

    /// Node times from `start_s` to `end_s` (> `start_s`) at most
    /// [`NODE_SPACING_S`] apart (wider beyond [`MAX_INTERVALS`]), both ends
    /// included, appended to `times_s`.
    pub fn uniform_nodes(start_s: f64, end_s: f64, times_s: &mut Vec<f64>) {
        let intervals = (((end_s - start_s) / NODE_SPACING_S).ceil() as usize).clamp(1, MAX_INTERVALS);
        let step_s = (end_s - start_s) / intervals as f64;
        times_s.extend((0..intervals).map(|k| start_s + k as f64 * step_s));
        times_s.push(end_s);
    }

    /// The first node's time (s).
    pub fn start_s(&self) -> f64 {
        self.times_s[0]
    }

    /// The last node's time (s).
    pub fn end_s(&self) -> f64 {
        self.times_s[self.times_s.len() - 1]
    }

    /// The reference at `t_s` into `r`, held at the first or last node's
    /// value outside them: O(log n) in the nodes, no allocation.
    pub fn sample_into(&self, t_s: f64, r: &mut JointReference) {
        self.sample_near(t_s, &mut 0, r);
    }

    /// [`Tabulated::sample_into`] starting from the interval `hint` (the
    /// last one used, updated): a run sampling forward in time finds its
    /// interval in one or two comparisons instead of a search.
    pub fn sample_near(&self, t_s: f64, hint: &mut usize, r: &mut JointReference) {
        let n = 3 * self.joints;
        let last = self.times_s.len() - 1;
        let within = |i: usize| i < last && self.times_s[i] <= t_s && t_s < self.times_s[i + 1];
        let i = if within(*hint) {
            *hint
        } else if within(*hint + 1) {
            *hint + 1
        } else {
            self.times_s.partition_point(|&node| node <= t_s).clamp(1, last) - 1
        };
        *hint = i;
        let h = self.times_s[i + 1] - self.times_s[i];
        let u = ((t_s - self.times_s[i]) / h).clamp(0.0, 1.0);
        let (a, b) = (
            &self.nodes[i * n..(i + 1) * n],
            &self.nodes[(i + 1) * n..(i + 2) * n],
        );
        let [p, dp, ddp] = quintic_hermite(u);
        for j in 0..self.joints {
            let j0 = [a[j], h * a[self.joints + j], h * h * a[2 * self.joints + j]];
            let j1 = [b[j], h * b[self.joints + j], h * h * b[2 * self.joints + j]];
            let value = |w: &[f64; 6]| {
                w[0] * j0[0] + w[1] * j0[1] + w[2] * j0[2] + w[3] * j1[2] + w[4] * j1[1] + w[5] * j1[0]
            };
            r.angles_rad[j] = value(&p);
            r.velocities_rad_s[j] = value(&dp) / h;
            r.accelerations_rad_s2[j] = value(&ddp) / (h * h);
        }
    }
}

/// The quintic Hermite basis on [0, 1] and its first two derivatives, in
/// the order p₀, p′₀, p″₀, p″₁, p′₁, p₁ (derivatives in u).
fn quintic_hermite(u: f64) -> [[f64; 6]; 3] {
    let (u2, u3, u4, u5) = (u * u, u * u * u, u * u * u * u, u * u * u * u * u);
    [
        [
            1.0 - 10.0 * u3 + 15.0 * u4 - 6.0 * u5,
            u - 6.0 * u3 + 8.0 * u4 - 3.0 * u5,
            0.5 * (u2 - 3.0 * u3 + 3.0 * u4 - u5),
            0.5 * (u3 - 2.0 * u4 + u5),
            -4.0 * u3 + 7.0 * u4 - 3.0 * u5,
            10.0 * u3 - 15.0 * u4 + 6.0 * u5,
        ],
        [
            -30.0 * u2 + 60.0 * u3 - 30.0 * u4,
            1.0 - 18.0 * u2 + 32.0 * u3 - 15.0 * u4,
            0.5 * (2.0 * u - 9.0 * u2 + 12.0 * u3 - 5.0 * u4),
            0.5 * (3.0 * u2 - 8.0 * u3 + 5.0 * u4),
            -12.0 * u2 + 28.0 * u3 - 15.0 * u4,
            30.0 * u2 - 60.0 * u3 + 30.0 * u4,
        ],
        [
            -60.0 * u + 180.0 * u2 - 120.0 * u3,
            -36.0 * u + 96.0 * u2 - 60.0 * u3,
            0.5 * (2.0 - 18.0 * u + 36.0 * u2 - 20.0 * u3),
            0.5 * (6.0 * u - 24.0 * u2 + 20.0 * u3),
            -24.0 * u + 84.0 * u2 - 60.0 * u3,
            60.0 * u - 180.0 * u2 + 120.0 * u3,
        ],
    ]
}

#[cfg(test)]
mod tests {
    use super::*;
    use flexarm_model::inverse_kinematics::ElbowArm;
    use flexarm_model::motion::MotionPlan;
    use flexarm_model::robots;

    /// The basis reproduces a quintic exactly (p, p′, p″ at both ends fix it).
    #[test]
    fn the_basis_reproduces_a_quintic() {
        let f = |u: f64| {
            [
                2.0 - u + 3.0 * u.powi(3) - 0.5 * u.powi(5),
                -1.0 + 9.0 * u * u - 2.5 * u.powi(4),
                18.0 * u - 10.0 * u.powi(3),
            ]
        };
        let (e0, e1) = (f(0.0), f(1.0));
        let ends = [e0[0], e0[1], e0[2], e1[2], e1[1], e1[0]];
        for k in 0..=10 {
            let u = k as f64 / 10.0;
            let basis = quintic_hermite(u);
            for (d, want) in f(u).iter().enumerate() {
                let got: f64 = basis[d].iter().zip(&ends).map(|(w, e)| w * e).sum();
                assert!(
                    (got - want).abs() < 1e-12,
                    "u = {u}, derivative {d}: {got} against {want}"
                );
            }
        }
    }

    /// Between its nodes the table follows the inverse kinematics' own path
    /// of every Cartesian segment of the pick-and-place example to [`ACCURACY`].
    #[test]
    fn the_table_follows_the_inverse_kinematics_between_its_nodes() {
        let model = robots::thesis();
        let text = include_str!("../../../flexarm-model/motions/pick-and-place.toml");
        let plan =
            MotionPlan::from_toml_str("pick-and-place.toml", text, 3, Some(ElbowArm::of(&model))).unwrap();
        let (mut exact, mut table) = (plan.new_reference(), plan.new_reference());
        for (index, segment) in plan
            .segments()
            .iter()
            .enumerate()
            .filter(|(_, s)| s.path.is_some())
        {
            let mut times_s = Vec::new();
            Tabulated::uniform_nodes(segment.start_s, segment.end_s(), &mut times_s);
            let tabulated = Tabulated::at_nodes(3, times_s, |t, r| plan.sample_segment_into(index, t, r));
            for k in 0..997 {
                let t = segment.start_s + segment.duration_s * (k as f64 + 0.37) / 997.0;
                plan.sample_segment_into(index, t, &mut exact);
                tabulated.sample_into(t, &mut table);
                for j in 0..3 {
                    assert!((exact.angles_rad[j] - table.angles_rad[j]).abs() < ACCURACY[0]);
                    assert!((exact.velocities_rad_s[j] - table.velocities_rad_s[j]).abs() < ACCURACY[1]);
                    assert!(
                        (exact.accelerations_rad_s2[j] - table.accelerations_rad_s2[j]).abs() < ACCURACY[2]
                    );
                }
            }
        }
    }
}
