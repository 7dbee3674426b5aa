//! The Whipple benchmark bicycle (Meijaard et al. 2007, Table 1) built by
//! hand in ISO axes — the same numbers as
//! `configs/vehicles/benchmark_bicycle.toml` — shared by the integration
//! tests (and by the `whipple_stability` example).
#![allow(dead_code)]

use nalgebra::{Matrix3, Point3, Unit, Vector3};
use trike_dynamics::model::{BodyMass, InternalCoordinate, ModelSpec, WheelMass, WheelTire};
use trike_dynamics::tire::{LinearTire, TireSet};
use trike_kinematics::linkage::{JointKind, JointSpec, LinkageSpec, WheelSpec};

/// Inertia tensor with the benchmark's non-zero entries.
pub fn tensor(xx: f64, yy: f64, zz: f64, xz: f64) -> Matrix3<f64> {
    Matrix3::new(xx, 0.0, xz, 0.0, yy, 0.0, xz, 0.0, zz)
}

/// The benchmark bicycle with rolling contact.
pub fn bicycle() -> ModelSpec {
    let lower = Point3::new(-0.033_721_893_681_517_2, 0.0, 0.35);
    let upper = Point3::new(-0.244_919_696_232_906_3, 0.0, 1.0);
    let y = Unit::new_normalize(Vector3::y());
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
                WheelSpec {
                    name: "front".into(),
                    body: "fork".into(),
                    center: Point3::new(0.0, 0.0, 0.35),
                    spin_axis: y,
                    radius_m: 0.35,
                    crown_radius_m: 0.0,
                },
                WheelSpec {
                    name: "rear".into(),
                    body: "body".into(),
                    center: Point3::new(-1.02, 0.0, 0.3),
                    spin_axis: y,
                    radius_m: 0.3,
                    crown_radius_m: 0.0,
                },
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

/// The benchmark bicycle (Meijaard et al. 2007, ISO axes) on linear tires
/// scaled by `s`: cornering and longitudinal stiffness `s` per unit load,
/// relaxation length 1/s m, radial stiffness 1e4·s N/m, no camber
/// stiffness, no trail, knife edges.
pub fn bicycle_on_tires(s: f64) -> ModelSpec {
    let tire = TireSet::Linear(LinearTire {
        cornering_per_rad: s,
        camber_per_rad: 0.0,
        longitudinal: s,
        trail_m: 0.0,
        relaxation_m: 1.0 / s,
        radial_n_per_m: 1e4 * s,
        radial_damping_n_s_per_m: 2.0 * (1e4 * s * 3.0_f64).sqrt(),
    });
    let mut spec = bicycle();
    spec.tires = ["front", "rear"]
        .iter()
        .map(|w| WheelTire {
            wheel: (*w).into(),
            tire: tire.clone(),
        })
        .collect();
    spec
}
