//! Non-collocated control damps what collocated PD cannot (Chapter 8, §11.3.2):
//! with the tip accelerometers and the linearised estimator in the loop, the
//! LQR controllers take the vibration energy out of the end point faster than
//! the PD of Table 7.1 after the same impulse.

use flexarm_core::controllers::{ControllerChoice, Designs};
use flexarm_core::experiments::{self, Experiment, Measures, StandardTest};
use flexarm_core::robots;

fn energies(designs: &Designs, controller: ControllerChoice) -> [f64; 2] {
    let mut e = Experiment::new(StandardTest::Disturbance, controller);
    e.duration_s = Some(4.5);
    let result = experiments::run_with(designs, &e, &mut |_| {}).unwrap();
    match result.measures {
        Measures::Disturbance(m) => m.energy_mm2_s,
        Measures::Tracking(_) => unreachable!("a disturbance test"),
    }
}

#[test]
fn lqr_and_gs_lqr_remove_more_vibration_energy_than_pd() {
    let designs = Designs::new(&robots::thesis());
    let pd = energies(&designs, ControllerChoice::Pd);
    for controller in [ControllerChoice::Lqr, ControllerChoice::GsLqr] {
        let lqr = energies(&designs, controller);
        for axis in 0..2 {
            assert!(
                lqr[axis] < 0.6 * pd[axis],
                "{controller:?} axis {axis}: {} vs PD {}",
                lqr[axis],
                pd[axis]
            );
        }
    }
}
