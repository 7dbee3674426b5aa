//! The Whipple benchmark bicycle (Meijaard, Papadopoulos, Ruina and
//! Schwab 2007, Table 1) built in code, without any vehicle file: its
//! eigenvalues against speed, named modes, and its weave and capsize
//! speeds (published: 4.292 382 536 341 11 and 6.024 262 015 388 37 m/s).
//!
//! `cargo run -p trike-dynamics --example whipple_stability`

// An example prints its results.
#![allow(clippy::print_stdout)]

use nalgebra::{Matrix3, Point3, Unit, Vector3};
use trike_dynamics::analysis::{AnalysisError, StabilityOptions, stability};
use trike_dynamics::model::{BodyMass, InternalCoordinate, Model, ModelSpec, WheelMass};
use trike_kinematics::linkage::{JointKind, JointSpec, LinkageSpec, WheelSpec};

/// Inertia tensor with the benchmark's non-zero entries (ISO axes).
fn tensor(xx: f64, yy: f64, zz: f64, xz: f64) -> Matrix3<f64> {
    Matrix3::new(xx, 0.0, xz, 0.0, yy, 0.0, xz, 0.0, zz)
}

fn wheel(name: &str, body: &str, x: f64, r: f64) -> WheelSpec {
    WheelSpec {
        name: name.into(),
        body: body.into(),
        center: Point3::new(x, 0.0, r),
        spin_axis: Unit::new_normalize(Vector3::y()),
        radius_m: r,
        crown_radius_m: 0.0,
    }
}

/// The benchmark: rear frame with rider, front fork and handlebar, two
/// knife-edge wheels rolling without slip (ISO axes, front contact at the
/// origin, wheelbase 1.02 m, trail 0.08 m, steer axis tilt 18°).
fn benchmark() -> ModelSpec {
    let lower = Point3::new(-0.033_721_893_681_517_2, 0.0, 0.35);
    let upper = Point3::new(-0.244_919_696_232_906_3, 0.0, 1.0);
    ModelSpec {
        linkage: LinkageSpec {
            ground: "body".into(),
            bodies: vec!["fork".into()],
            joints: vec![JointSpec {
                name: "steer".into(),
                kind: JointKind::Revolute,
                bodies: ["body".into(), "fork".into()],
                at: lower,
                axis: Some(Unit::new_normalize(upper - lower)),
                axis2: None,
            }],
            wheels: vec![
                wheel("front", "fork", 0.0, 0.35),
                wheel("rear", "body", -1.02, 0.3),
            ],
            markers: vec![],
        },
        masses: vec![
            BodyMass {
                body: "body".into(),
                mass_kg: 85.0,
                com_m: Point3::new(-0.72, 0.0, 0.9),
                inertia_kgm2: tensor(9.2, 11.0, 2.8, -2.4),
            },
            BodyMass {
                body: "fork".into(),
                mass_kg: 4.0,
                com_m: Point3::new(-0.12, 0.0, 0.7),
                inertia_kgm2: tensor(0.05892, 0.06, 0.00708, 0.00756),
            },
        ],
        wheels: vec![
            WheelMass {
                wheel: "front".into(),
                mass_kg: 3.0,
                axial_inertia_kgm2: 0.28,
                diametral_inertia_kgm2: 0.1405,
            },
            WheelMass {
                wheel: "rear".into(),
                mass_kg: 2.0,
                axial_inertia_kgm2: 0.12,
                diametral_inertia_kgm2: 0.0603,
            },
        ],
        coordinates: vec![InternalCoordinate::JointAngle {
            joint: "steer".into(),
        }],
        gravity_mps2: 9.81,
        forces: vec![],
        tires: vec![],
        joint_stops: vec![],
    }
}

fn main() -> Result<(), AnalysisError> {
    let spec = benchmark();
    let model = Model::new(&spec)?;
    let opts = StabilityOptions {
        speeds_mps: (0..=100).map(|k| 0.1 * k as f64).collect(),
        ..Default::default()
    };
    let s = stability(&model, &spec, &opts)?;
    println!("Whipple benchmark bicycle, q = [{}]", s.coords.join(", "));
    println!("  speed m/s  modes (name: eigenvalue 1/s)");
    for (k, v) in s.speeds.iter().enumerate().step_by(10) {
        let cells: Vec<String> = s.modes[k]
            .iter()
            .zip(&s.mode_names[k])
            .map(|(m, n)| format!("{n}: {:.4} {:+.4}i", m.eigenvalue.re, m.eigenvalue.im))
            .collect();
        println!("  {v:9.1}  {}", cells.join(", "));
    }
    for c in s.labelled_crossings() {
        println!("  {:.9} m/s  {}", c.crossing.speed_mps, c.label);
    }
    let (weave, capsize) = (s.weave_speed(), s.capsize_speed());
    println!("weave speed   {weave:.6?} m/s (Meijaard et al. 2007: 4.292383)");
    println!("capsize speed {capsize:.6?} m/s (Meijaard et al. 2007: 6.024262)");
    Ok(())
}
