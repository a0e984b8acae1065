//! The static sag δ_s(θ2, θ3) (docs/conventions.md §3-4) cheaply enough for a
//! controller's every step. In the link-2 frame the positions depend on θ3
//! and δ only, and gravity enters through up = [sin θ2, cos θ2, 0], so the
//! deflection energy is exactly V = ½δᵀ(H_el + s2 H_x + c2 H_y)δ + (s2 g_x + c2 g_y)ᵀδ
//! with H_el, H_x, H_y, g_x, g_y functions of θ3 alone. Those are tabulated
//! over the elbow's range; a lookup is a blend and a 4 × 4 Cholesky solve,
//! where [`crate::dynamics::static_deflection`] evaluates the potential five times.

use crate::angle_grid::{AngleGrid, CellLocator};
use crate::dynamics::{Matrix4, deflection_quadratic};
use crate::model::Model;
use nalgebra::SVector;

type Vector4 = SVector<f64, 4>;

/// The θ3-dependent parts of the deflection energy at one elbow angle.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Parts {
    h_el: Matrix4,
    h_x: Matrix4,
    h_y: Matrix4,
    g_x: Vector4,
    g_y: Vector4,
}

/// δ_s over (θ2, θ3) from tables in θ3 (linear interpolation).
#[derive(Debug, Clone, PartialEq)]
pub struct StaticSagTable {
    grid: AngleGrid,
    locator: CellLocator,
    parts: Vec<Parts>,
}

impl StaticSagTable {
    /// Grid step in θ3 (rad); the parts vary like sin/cos θ3.
    pub const STEP_RAD: f64 = 5e-3;

    /// Covers the elbow's joint limits plus a margin of 0.1 rad.
    pub fn new(model: &Model) -> Self {
        let grid = AngleGrid::elbow_range(model, Self::STEP_RAD);
        let parts = (0..grid.points)
            .map(|i| {
                let theta3 = grid.angle(i);
                // θ2 = 0, π/2, π put up along y, x, −y of the link-2 frame.
                let at = |theta2: f64| deflection_quadratic(model, &[0.0, theta2, theta3]);
                let (h0, g0) = at(0.0);
                let (h90, g90) = at(std::f64::consts::FRAC_PI_2);
                let (h180, g180) = at(std::f64::consts::PI);
                let (h_el, g_el) = ((h0 + h180) * 0.5, (g0 + g180) * 0.5);
                Parts {
                    h_el,
                    h_x: h90 - h_el,
                    h_y: (h0 - h180) * 0.5,
                    g_x: g90 - g_el,
                    g_y: (g0 - g180) * 0.5,
                }
            })
            .collect();
        StaticSagTable {
            locator: grid.locator(),
            grid,
            parts,
        }
    }

    /// [δ2y, δ2z, δ3y, δ3z] (m) at the joint angles (θ1 plays no part);
    /// `None` if the deflection stiffness is singular there.
    pub fn at(&self, theta: &[f64; 3]) -> Option<[f64; 4]> {
        let (cell, next, f) = self.locator.locate(theta[2]);
        let (a, b) = (&self.parts[cell], &self.parts[next]);
        let (s2, c2) = theta[1].sin_cos();
        let blend = |pa: Matrix4, pb: Matrix4| pa + (pb - pa) * f;
        let blend_v = |va: Vector4, vb: Vector4| va + (vb - va) * f;
        let h = blend(a.h_el, b.h_el) + blend(a.h_x, b.h_x) * s2 + blend(a.h_y, b.h_y) * c2;
        let g = blend_v(a.g_x, b.g_x) * s2 + blend_v(a.g_y, b.g_y) * c2;
        let delta = h.cholesky()?.solve(&(-g));
        Some([delta[0], delta[1], delta[2], delta[3]])
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{dynamics, robots};

    /// The lookup is the direct solve of ∂V/∂δ = 0 to the table's
    /// interpolation accuracy, at grid points to round-off, for any θ2.
    #[test]
    fn lookup_equals_the_direct_static_deflection() {
        let model = robots::thesis();
        let table = StaticSagTable::new(&model);
        let on_grid = table.grid.angle(40);
        for theta in [
            [0.0, 0.0, 0.0],
            [0.4, 0.87, -0.70],
            [-1.0, -0.5, 1.3],
            [2.0, 1.5, 0.123_456],
            [0.0, 0.3, on_grid],
        ] {
            let direct = dynamics::static_deflection(&model, &theta).unwrap();
            let looked_up = table.at(&theta).unwrap();
            let scale = direct.iter().fold(0.0f64, |m, d| m.max(d.abs()));
            let tolerance = if theta[2] == on_grid { 1e-12 } else { 1e-5 };
            for i in 0..4 {
                approx::assert_abs_diff_eq!(looked_up[i], direct[i], epsilon = tolerance * scale);
            }
        }
    }
}
