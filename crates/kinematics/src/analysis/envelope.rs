//! Envelopes over the motion of a mechanism: the smallest separation of two
//! collision shapes over travel × steer ([`clearance`]), and a spring's
//! velocity ratio over parallel travel ([`velocity_ratio_curve`]).
//!
//! ```
//! use trike_kinematics::analysis::{Rig, envelope, examples};
//! let rig = Rig::new(examples::double_wishbone_corner())?;
//! let vr = envelope::velocity_ratio_curve(&rig, "spring")?;
//! assert_eq!(vr.len(), 13);
//! # Ok::<(), trike_kinematics::analysis::AnalysisError>(())
//! ```

use super::{AnalysisError, Rig, all_travel};
use crate::clearance::{Collider, separation};
use crate::metrics;
use crate::solve::{Driver, Pose, PoseInput, SolverParams, derivative_along, tangent};

/// The smallest separation of two shapes over the envelope.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Clearance {
    /// Smallest separation, m (≤ 0: interference; infinite when no pose
    /// solved).
    pub min_distance: f64,
    /// Steering input of that pose (rad, or m for a rack).
    pub at_steer: f64,
    /// Wheel travel of that pose, m (all wheels together).
    pub at_travel: f64,
    /// Poses solved and examined.
    pub poses: usize,
    /// Whether the steering input is a rack's travel.
    pub rack: bool,
}

/// The smallest separation of `a` and `b` over 21 travels over ± stroke
/// (all wheels together) × 11 steering inputs over ± lock (travel only
/// without steering). Poses that do not solve are skipped; `poses` counts
/// those examined.
///
/// ```
/// use nalgebra::{Point3, Vector3};
/// use trike_kinematics::analysis::{Rig, envelope, examples};
/// use trike_kinematics::clearance::{Collider, ShapeSpec};
/// use trike_kinematics::linkage::BodyId;
/// let rig = Rig::new(examples::double_wishbone_corner())?;
/// let cube = |name: &str, body, x: f64| Collider {
///     name: name.into(),
///     body,
///     shape: ShapeSpec::Box { center: Point3::new(x, 0.0, 0.0), half_extents: [0.01; 3] },
/// };
/// let c = envelope::clearance(&rig, &cube("a", BodyId(0), 0.0), &cube("b", BodyId(0), 0.1))?;
/// assert!((c.min_distance - 0.08).abs() < 1e-9);
/// # Ok::<(), trike_kinematics::analysis::AnalysisError>(())
/// ```
pub fn clearance(rig: &Rig, a: &Collider, b: &Collider) -> Result<Clearance, AnalysisError> {
    let l = &rig.linkage;
    let stroke = rig.stroke();
    let lock = if rig.steers() { rig.lock() } else { 0.0 };
    let travels: Vec<f64> = (0..=20)
        .map(|i| -stroke + stroke * i as f64 / 10.0)
        .collect();
    let steers: Vec<f64> = if lock > 0.0 {
        (0..=10).map(|j| -lock + lock * j as f64 / 5.0).collect()
    } else {
        vec![0.0]
    };
    let mut best = (f64::INFINITY, 0.0, 0.0);
    let mut n = 0;
    for d in &steers {
        let start = ramped(rig, *d);
        let inputs: Vec<PoseInput> = travels
            .iter()
            .map(|t| rig.input(*d, &all_travel(*t)))
            .collect();
        let up: Vec<PoseInput> = inputs[10..].to_vec();
        let down: Vec<PoseInput> = inputs[..=10].iter().rev().cloned().collect();
        for half in [up, down] {
            let res = crate::solve::sweep_from(l, &half, &start, &SolverParams::default(), &|_| {
                "clearance".into()
            });
            for (k, r) in res.into_iter().enumerate() {
                let Ok(sol) = r else { continue };
                let dist =
                    separation(&sol.pose, a, b).map_err(|e| AnalysisError::Other(e.to_string()))?;
                n += 1;
                if dist < best.0 {
                    best = (dist, *d, travel_of(&half[k]));
                }
            }
        }
    }
    Ok(Clearance {
        min_distance: best.0,
        at_steer: best.1,
        at_travel: best.2,
        poses: n,
        rack: rig.rack(),
    })
}

/// The steering ramped from straight ahead to `d` in 8 steps (the design
/// pose when the ramp fails).
fn ramped(rig: &Rig, d: f64) -> Pose {
    let l = &rig.linkage;
    let ramp: Vec<PoseInput> = (1..=8)
        .map(|k| rig.input(d * k as f64 / 8.0, &all_travel(0.0)))
        .collect();
    crate::solve::sweep(l, &ramp, &SolverParams::default(), &|_| "ramp".into())
        .pop()
        .and_then(Result::ok)
        .map_or_else(|| Pose::design(l), |p| p.pose)
}

fn travel_of(inp: &PoseInput) -> f64 {
    inp.drivers
        .iter()
        .find_map(|x| match x {
            Driver::PointHeight { point, z_m, .. } => Some(z_m - point.z),
            _ => None,
        })
        .unwrap_or(0.0)
}

/// Velocity ratio of element `element` (wheel velocity over compression
/// velocity) over parallel travel of every wheel: (travel m, ratio) at 13
/// points over ± stroke, each from the tangent of the solved linkage.
///
/// ```
/// use trike_kinematics::analysis::{Rig, envelope, examples};
/// let rig = Rig::new(examples::double_wishbone_corner())?;
/// let vr = envelope::velocity_ratio_curve(&rig, "spring")?;
/// assert_eq!(vr[6].0, 0.0);
/// assert!(vr.iter().all(|(_, r)| r.is_finite() && *r > 0.0));
/// # Ok::<(), trike_kinematics::analysis::AnalysisError>(())
/// ```
pub fn velocity_ratio_curve(rig: &Rig, element: &str) -> Result<Vec<(f64, f64)>, AnalysisError> {
    let l = &rig.linkage;
    let name = rig.name();
    if l.wheels.is_empty() || !rig.all_wheels_driven() {
        return Err(AnalysisError::Request {
            mechanism: name.to_string(),
            message: "the wheels' travels are not all independent driven coordinates, so parallel travel is not defined".into(),
        });
    }
    let Some([a, b]) = rig.element_markers(element) else {
        return Err(AnalysisError::Other(format!(
            "no element `{element}` in [{name}]"
        )));
    };
    let weights = rig.travel_weights();
    let stroke = rig
        .mechanism
        .stroke_m
        .ok_or_else(|| AnalysisError::Other(format!("[{name}] has no stroke_mm")))?;
    let xs: Vec<f64> = (0..=12)
        .map(|i| -stroke + stroke * i as f64 / 6.0)
        .collect();
    let mut out = vec![(0.0, f64::NAN); xs.len()];
    for half in [(6..xs.len()).collect::<Vec<_>>(), (0..=6).rev().collect()] {
        let inputs: Vec<PoseInput> = half
            .iter()
            .map(|i| rig.input(0.0, &all_travel(xs[*i])))
            .collect();
        let res = crate::solve::sweep(l, &inputs, &SolverParams::default(), &|_| {
            format!("{name} VR sweep")
        });
        for (k, r) in res.into_iter().enumerate() {
            let sol = r?;
            let dq = tangent(l, &inputs[k], &sol.pose, &weights)
                .ok_or_else(|| AnalysisError::Other("singular linkage at a VR pose".into()))?;
            let dl = derivative_along(&sol.pose, &dq, &|q| {
                metrics::point_distance(q, (a.0, &a.1), (b.0, &b.1))
            });
            if dl.abs() < 1e-12 {
                return Err(AnalysisError::Other(format!(
                    "`{element}` does not change length with travel"
                )));
            }
            out[half[k]] = (xs[half[k]], -1.0 / dl);
        }
    }
    Ok(out)
}
