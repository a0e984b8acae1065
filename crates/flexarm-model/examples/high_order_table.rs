//! Prints the model-versus-measurement table of issue 11 §3: the high-order
//! model's modes at the configurations of Tables 5.2, 5.3, 5.4 and 5.5 beside
//! the measured frequencies and the reduced model's locked modes.
//! `cargo run --release -p flexarm-model --example high_order_table`

use flexarm_model::assumed_modes::{
    Clamp, JointInertiaSplit, ModeKind, NamedMode, Plane, compile, modes_at, thesis_high_order_layout,
    thesis_layout,
};
use flexarm_model::dynamics::locked_natural_frequencies_rad_s;
use flexarm_model::robots;
use std::f64::consts::TAU;

fn name(m: &NamedMode) -> String {
    let link = |l: &str| if l == "shoulder" { "upper arm" } else { "forearm" };
    match &m.kind {
        ModeKind::Bending { link: l, plane } => {
            let p = if *plane == Plane::Y {
                "vertical"
            } else {
                "horizontal"
            };
            format!("bending {p}, {}", link(l))
        }
        ModeKind::Torsion { link: l } => format!("torsion, {}", link(l)),
        ModeKind::Drive { joint } => format!("{joint} drive"),
        ModeKind::Joint { joint } => format!("{joint} joint"),
    }
}

fn modes(split: JointInertiaSplit, payload: bool, theta: &[f64; 3], clamp: Clamp) -> Vec<NamedMode> {
    let model = compile(&thesis_layout(&thesis_high_order_layout(split, payload))).unwrap();
    modes_at(&model, theta, clamp).unwrap()
}

fn reduced(model: &flexarm_model::model::Model, payload: bool, theta: &[f64; 3]) -> String {
    let mut m = model.clone();
    if !payload {
        m.params.m3 -= 1.54;
    }
    let w = locked_natural_frequencies_rad_s(&m, theta).unwrap();
    w.iter()
        .map(|w| format!("{:.2}", w / TAU))
        .collect::<Vec<_>>()
        .join(", ")
}

fn main() {
    let cases = [
        (
            "straight horizontal, θ = (0, 0, 0)",
            [0.0, 0.0, 0.0],
            [
                "H: 2.59 bending, 7.68 bending, 20.12 elbow torsion; V: 2.32, 7.00, 22.05 elbow torsion, 47.51 elbow joint + bending",
                "H: 4.68, 19.45, 20.02 torsion; V: 4.27, 17.24, 22.25 torsion, 61.05 joint",
            ],
        ),
        (
            "bent: shoulder 45°, elbow 90° up, θ = (0, 45°, −90°)",
            [0.0, 45f64.to_radians(), -90f64.to_radians()],
            [
                "H: 3.14, 5.66, 25.06 elbow torsion, 42.83 base joint + bending; V: 2.93, 5.52, 26.74 elbow torsion, 45.06 shoulder joint + bending",
                "H: 4.63, 13.22, 20.02 torsion, 53.03 joint; V: 4.74, 15.89, 20.02 torsion, 63.00 joint",
            ],
        ),
    ];
    let thesis = robots::thesis();
    let estimated = robots::thesis_estimated();
    let splits = [
        JointInertiaSplit::RotorOnMotor,
        JointInertiaSplit::MotorSide,
        JointInertiaSplit::LinkSide,
    ];
    for (title, theta, measured) in &cases {
        for (payload, measured) in [(true, measured[0]), (false, measured[1])] {
            println!(
                "\n### {title}, {}\n",
                if payload { "payload 1.54 kg" } else { "no mass" }
            );
            println!("Measured (Tables 5.2-5.5, Hz): {measured}\n");
            println!(
                "| # | high-order mode, brakes locked (rotor on motor) | Hz | motor-side split | link-side split | joints locked |"
            );
            println!("|---|---|---|---|---|---|");
            let all: Vec<Vec<NamedMode>> = splits
                .iter()
                .map(|s| modes(*s, payload, theta, Clamp::Brakes))
                .collect();
            let locked = modes(JointInertiaSplit::RotorOnMotor, payload, theta, Clamp::Joints);
            for (i, m) in all[0].iter().enumerate() {
                let find = |list: &[NamedMode]| {
                    list.iter()
                        .find(|o| o.kind == m.kind)
                        .map(|o| format!("{:.2}", o.frequency_hz))
                        .unwrap_or_else(|| "—".into())
                };
                println!(
                    "| {} | {} ({:.0} %) | {:.2} | {} | {} | {} |",
                    i + 1,
                    name(m),
                    100.0 * m.share,
                    m.frequency_hz,
                    find(&all[1]),
                    find(&all[2]),
                    find(&locked)
                );
            }
            println!(
                "\nReduced model, joints locked (Hz): thesis {}; thesis-estimated {}",
                reduced(&thesis, payload, theta),
                reduced(&estimated, payload, theta)
            );
        }
    }
}
