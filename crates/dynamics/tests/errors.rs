//! Bad model descriptions give typed errors, never panics.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use nalgebra::{DVector, Matrix3, Point3, Unit, Vector3};
use trike_dynamics::DynamicsError;
use trike_dynamics::model::{BodyMass, InternalCoordinate, Model, ModelSpec, WheelMass};
use trike_kinematics::linkage::{JointKind, JointSpec, LinkageSpec, WheelSpec};

/// A body on one wheel with a fork on a revolute joint (a bicycle's front).
fn spec() -> ModelSpec {
    ModelSpec {
        linkage: LinkageSpec {
            ground: "body".into(),
            bodies: vec!["fork".into()],
            joints: vec![JointSpec {
                name: "steer".into(),
                kind: JointKind::Revolute,
                bodies: ["body".into(), "fork".into()],
                at: Point3::new(0.0, 0.0, 0.4),
                axis: Some(Unit::new_normalize(Vector3::new(-0.3, 0.0, 1.0))),
                axis2: None,
            }],
            wheels: vec![WheelSpec {
                name: "front".into(),
                body: "fork".into(),
                center: Point3::new(0.0, 0.0, 0.3),
                spin_axis: Unit::new_normalize(Vector3::y()),
                radius_m: 0.3,
                crown_radius_m: 0.0,
            }],
            markers: vec![],
        },
        masses: vec![BodyMass {
            body: "body".into(),
            mass_kg: 10.0,
            com_m: Point3::new(-0.5, 0.0, 0.6),
            inertia_kgm2: Matrix3::identity(),
        }],
        wheels: vec![WheelMass {
            wheel: "front".into(),
            mass_kg: 1.0,
            axial_inertia_kgm2: 0.05,
            diametral_inertia_kgm2: 0.025,
        }],
        coordinates: vec![InternalCoordinate::JointAngle {
            joint: "steer".into(),
        }],
        gravity_mps2: 9.81,
        forces: vec![],
        tires: vec![],
        joint_stops: vec![],
    }
}

#[test]
fn a_valid_spec_builds() {
    let m = Model::new(&spec()).unwrap();
    assert_eq!(m.n_coords(), 8);
}

#[test]
fn unknown_names_are_reported() {
    let mut s = spec();
    s.masses[0].body = "frame".into();
    assert_eq!(
        Model::new(&s).unwrap_err(),
        DynamicsError::UnknownBody("frame".into())
    );
    let mut s = spec();
    s.wheels.clear();
    assert_eq!(
        Model::new(&s).unwrap_err(),
        DynamicsError::UnknownWheel("front".into())
    );
    let mut s = spec();
    s.coordinates[0] = InternalCoordinate::JointAngle {
        joint: "nope".into(),
    };
    assert_eq!(
        Model::new(&s).unwrap_err(),
        DynamicsError::UnknownJoint("nope".into())
    );
}

#[test]
fn wrong_coordinates_are_reported() {
    let mut s = spec();
    s.coordinates[0] = InternalCoordinate::JointSlide {
        joint: "steer".into(),
    };
    assert_eq!(
        Model::new(&s).unwrap_err(),
        DynamicsError::BadCoordinate("steer".into())
    );
    let mut s = spec();
    s.coordinates.clear();
    assert!(matches!(
        Model::new(&s).unwrap_err(),
        DynamicsError::CoordinateCount { .. }
    ));
}

#[test]
fn bad_numbers_are_reported() {
    let mut s = spec();
    s.masses[0].mass_kg = -1.0;
    assert!(matches!(
        Model::new(&s).unwrap_err(),
        DynamicsError::Negative { .. }
    ));
    let mut s = spec();
    s.gravity_mps2 = f64::NAN;
    assert!(matches!(
        Model::new(&s).unwrap_err(),
        DynamicsError::NotFinite { .. }
    ));
}

#[test]
fn generalised_mass_is_symmetric_positive_definite_off_design() {
    let m = Model::new(&spec()).unwrap();
    let mut q = DVector::zeros(m.n_coords());
    q[3] = 0.7; // yaw
    q[4] = 0.2; // roll
    q[6] = -0.3; // steer
    let q = m.assemble(&q).unwrap();
    let u = DVector::from_fn(m.n_speeds(), |i, _| 0.3 * i as f64 - 0.4);
    let (mass, _) = m.kane(&q, &u, 1.0).unwrap();
    assert!((&mass - mass.transpose()).amax() < 1e-12 * mass.amax());
    assert!(mass.cholesky().is_some());
}

#[test]
fn states_of_the_wrong_length_are_typed_errors() {
    use trike_dynamics::sim::{Simulation, State, run};
    let m = Model::new(&spec()).unwrap();
    let q = DVector::zeros(m.n_coords());
    let u = DVector::zeros(m.n_speeds());
    let short_q = DVector::zeros(m.n_coords() - 1);
    let long_u = DVector::zeros(m.n_speeds() + 2);
    let is_length = |e: DynamicsError, what: &str| match e {
        DynamicsError::WrongLength { what: w, .. } => assert!(w.contains(what), "{w}"),
        other => panic!("{other}"),
    };
    is_length(m.kane(&short_q, &u, 1.0).unwrap_err(), "coordinates");
    is_length(m.kane(&q, &long_u, 1.0).unwrap_err(), "speeds");
    is_length(m.energy(&q, &long_u).unwrap_err(), "speeds");
    is_length(m.coordinate_rates(&short_q, &u).unwrap_err(), "coordinates");
    is_length(m.assemble(&short_q).unwrap_err(), "coordinates");
    let e = m.forward_speed(&q, &long_u).unwrap_err();
    assert!(e.to_string().contains("entries; the model has"), "{e}");
    assert!(
        run(
            &m,
            &State::new(0.0, q.clone(), long_u),
            &[],
            &Simulation::default()
        )
        .is_err()
    );
}
