//! Sensitivities of the design geometry to every hardpoint coordinate, by
//! implicit differentiation of the closure equations
//! ([`crate::solve::parameter_sensitivity`]).
//!
//! ```
//! use trike_kinematics::analysis::{Rig, examples, sensitivity};
//! let rig = Rig::new(examples::double_wishbone_corner())?;
//! let s = sensitivity::analyse(&rig)?;
//! // One row per coordinate of every (mirrored pair of) hardpoint(s).
//! assert_eq!(s.rows.len(), 3 * rig.mechanism.hardpoints.points.len());
//! # Ok::<(), trike_kinematics::analysis::AnalysisError>(())
//! ```

use super::{AnalysisError, Mechanism, Rig, Role, marker};
use crate::linkage::{Linkage, LinkageSpec, WheelId};
use crate::metrics::{self, WheelGeometry};
use crate::solve::{Driver, Metric, Pose, PoseInput, derivative_along, tangent};
use nalgebra::{Point3, Unit, Vector3};
use std::collections::BTreeMap;

/// Derivatives of the metrics with respect to each hardpoint coordinate.
#[derive(Debug, Clone, PartialEq)]
pub struct Sensitivity {
    /// Metric names, with their units (`wheel_l.toe_deg`, …).
    pub metrics: Vec<String>,
    /// Metric values at the design position.
    pub values: Vec<f64>,
    /// One row per hardpoint coordinate (`name.x`): d metric / d coordinate,
    /// per m of movement.
    pub rows: Vec<(String, Vec<f64>)>,
}

/// The hardpoint parameters: base names, a mirrored pair (`<b>_l`,
/// `<b>_r`) once, in the order of the mechanism's table.
pub fn parameters(m: &Mechanism) -> Vec<String> {
    let has = |n: &str| m.hardpoints.points.iter().any(|(k, _)| k == n);
    let mut bases: Vec<String> = Vec::new();
    for (name, _) in &m.hardpoints.points {
        let base = match name.strip_suffix("_l").or_else(|| name.strip_suffix("_r")) {
            Some(b) if has(&format!("{b}_l")) && has(&format!("{b}_r")) => b.to_string(),
            _ => name.clone(),
        };
        if !bases.contains(&base) {
            bases.push(base);
        }
    }
    bases
}

/// The linkage spec with hardpoint `base` of each `(base, d)` moved by `d`
/// (m; both sides of a mirrored pair, y mirrored), every joint, axis, wheel
/// centre and marker on a hardpoint following it.
pub fn moved_spec(m: &Mechanism, moves: &[(&str, Vector3<f64>)]) -> LinkageSpec {
    let mut hp: BTreeMap<&str, Point3<f64>> = m
        .hardpoints
        .points
        .iter()
        .map(|(k, p)| (k.as_str(), *p))
        .collect();
    let mut spec = m.linkage.clone();
    if moves.is_empty() {
        return spec;
    }
    for (base, d) in moves {
        let mirrored = [
            (format!("{base}_l"), *d),
            (format!("{base}_r"), Vector3::new(d.x, -d.y, d.z)),
        ];
        let targets = if hp.contains_key(base) {
            vec![(base.to_string(), *d)]
        } else {
            mirrored.to_vec()
        };
        for (name, delta) in &targets {
            if let Some(p) = hp.get_mut(name.as_str()) {
                *p += delta;
            }
        }
    }
    let get = |n: &Option<String>| n.as_deref().and_then(|n| hp.get(n)).copied();
    for (j, (at, to)) in spec.joints.iter_mut().zip(&m.hardpoints.joints) {
        if let Some(p) = get(at) {
            j.at = p;
        }
        if let (Some(q), Some(a)) = (get(to), get(at))
            && (q - a).norm() > 1e-12
        {
            j.axis = Some(Unit::new_normalize(q - a));
        }
    }
    for (w, c) in spec.wheels.iter_mut().zip(&m.hardpoints.wheels) {
        if let Some(p) = get(c) {
            w.center = p;
        }
    }
    for (mk, c) in spec.markers.iter_mut().zip(&m.hardpoints.markers) {
        if let Some(p) = get(c) {
            mk.at = p;
        }
    }
    spec
}

/// The drivers of `roles` for a (perturbed) linkage, at the design values.
fn design_input(l: &Linkage, m: &Mechanism, roles: &[Role]) -> Option<PoseInput> {
    let mut drivers = Vec::new();
    for r in roles {
        drivers.push(match r {
            // The driver follows the joint kind: a rack's travel, a
            // handlebar's angle (an angle driver on a prismatic joint left
            // the rack free: "singular Jacobian", issue 17).
            Role::Steer => Driver::design_of(l, l.joint(&m.steering.as_ref()?.joint)?),
            Role::Travel(w) => {
                let wh = &l.wheels[l.wheel(w)?.0];
                Driver::PointHeight {
                    body: wh.body,
                    point: wh.center,
                    z_m: wh.center.z,
                }
            }
            Role::Hold(j) => Driver::JointAngle {
                joint: l.joint(j)?,
                angle_rad: 0.0,
            },
        });
    }
    Some(PoseInput { drivers })
}

type GeometryFn = fn(&WheelGeometry) -> f64;

type Metrics<'a> = (Vec<String>, Vec<Box<Metric<'a>>>);

/// The first wheel's toe and camber, and with steering its caster, KPI,
/// ground trail and scrub (deg, mm).
fn geometry_metrics<'a>(rig: &Rig, wname: &str, out: &mut Metrics<'a>) {
    let w0 = WheelId(0);
    let table: [(&str, GeometryFn); 6] = [
        ("toe_deg", |g| g.toe_rad * 180.0 / std::f64::consts::PI),
        ("camber_deg", |g| {
            g.camber_rad * 180.0 / std::f64::consts::PI
        }),
        ("caster_deg", |g| {
            g.caster_rad * 180.0 / std::f64::consts::PI
        }),
        ("kpi_deg", |g| g.kpi_rad * 180.0 / std::f64::consts::PI),
        ("ground_trail_mm", |g| g.ground_trail_m * 1e3),
        ("scrub_mm", |g| g.scrub_radius_m * 1e3),
    ];
    for (label, f) in table {
        // Caster, kingpin inclination, trail and scrub are angles and
        // distances of a steering axis: a mechanism that does not steer
        // (a rear swing arm) has none (issue 18).
        if !matches!(label, "toe_deg" | "camber_deg") && !rig.steers() {
            continue;
        }
        out.0.push(format!("{wname}.{label}"));
        out.1
            .push(Box::new(move |l: &Linkage, _: &PoseInput, p: &Pose| {
                f(&metrics::wheel_geometry(l, p, w0))
            }));
    }
}

/// d(first wheel's `f`) along driver `k`, in deg when `deg`.
fn rate_metric<'a>(k: usize, f: fn(&WheelGeometry) -> f64, deg: bool) -> Box<Metric<'a>> {
    Box::new(move |l: &Linkage, inp: &PoseInput, p: &Pose| {
        let mut w = vec![0.0; inp.drivers.len()];
        w[k] = 1.0;
        tangent(l, inp, p, &w).map_or(f64::NAN, |dq| {
            let d = derivative_along(p, &dq, &|q| f(&metrics::wheel_geometry(l, q, WheelId(0))));
            if deg { d.to_degrees() } else { d }
        })
    })
}

/// Steer ratio, camber gain and bump steer of the first wheel, and every
/// spring's velocity ratio.
fn rate_metrics<'a>(rig: &Rig, wname: &str, out: &mut Metrics<'a>) {
    let steer: fn(&WheelGeometry) -> f64 = |g| g.steer_rad;
    let camber: fn(&WheelGeometry) -> f64 = |g| g.camber_rad;
    if let Some(k) = rig.driver_of(&Role::Steer) {
        // Wheel rad per rad of handlebar, or per m of rack travel.
        out.0.push(if rig.rack() {
            format!("{wname}.steer_ratio_rad_per_m")
        } else {
            format!("{wname}.steer_ratio")
        });
        out.1.push(rate_metric(k, steer, false));
    }
    if let Some(k) = rig.driver_of(&Role::Travel(wname.to_string())) {
        out.0.push(format!("{wname}.camber_gain_deg_per_m"));
        out.1.push(rate_metric(k, camber, true));
        out.0.push(format!("{wname}.bump_steer_deg_per_m"));
        out.1.push(rate_metric(k, steer, true));
    }
    for sp in rig.mechanism.elements.iter().filter(|e| e.spring) {
        let (from, to) = (format!("{}.from", sp.name), format!("{}.to", sp.name));
        let tw = rig.travel_weights();
        out.0.push(format!("{}.velocity_ratio", sp.name));
        out.1
            .push(Box::new(move |l: &Linkage, inp: &PoseInput, p: &Pose| {
                let (Some(a), Some(b)) = (marker(l, &from), marker(l, &to)) else {
                    return f64::NAN;
                };
                tangent(l, inp, p, &tw).map_or(f64::NAN, |dq| {
                    -1.0 / derivative_along(p, &dq, &|q| {
                        metrics::point_distance(q, (a.0, &a.1), (b.0, &b.1))
                    })
                })
            }));
    }
}

/// Derivatives of the first wheel's geometry (toe, camber; with steering
/// caster, KPI, trail, scrub), its steer ratio, camber gain and bump steer,
/// and every spring's velocity ratio with respect to each hardpoint
/// coordinate at the design position.
///
/// ```
/// use trike_kinematics::analysis::{Rig, examples, sensitivity};
/// let rig = Rig::new(examples::double_wishbone_corner())?;
/// let s = sensitivity::analyse(&rig)?;
/// assert!(s.metrics.iter().any(|m| m.ends_with("camber_gain_deg_per_m")));
/// # Ok::<(), trike_kinematics::analysis::AnalysisError>(())
/// ```
pub fn analyse(rig: &Rig) -> Result<Sensitivity, AnalysisError> {
    let m = &rig.mechanism;
    let bases = parameters(m);
    let theta = vec![0.0; 3 * bases.len()];
    let build = |t: &[f64]| -> Option<(Linkage, PoseInput)> {
        let moves: Vec<(&str, Vector3<f64>)> = bases
            .iter()
            .enumerate()
            .map(|(i, b)| {
                (
                    b.as_str(),
                    Vector3::new(t[3 * i], t[3 * i + 1], t[3 * i + 2]),
                )
            })
            .filter(|(_, d)| d.norm() > 0.0)
            .collect();
        let l = Linkage::new(&moved_spec(m, &moves)).ok()?;
        let inp = design_input(&l, m, &rig.roles)?;
        Some((l, inp))
    };
    let wname = rig
        .linkage
        .wheels
        .first()
        .map(|w| w.name.clone())
        .unwrap_or_default();
    let mut fns: Metrics<'_> = (Vec::new(), Vec::new());
    geometry_metrics(rig, &wname, &mut fns);
    rate_metrics(rig, &wname, &mut fns);
    let (names, fns) = fns;
    let design = Pose::design(&rig.linkage);
    let (l0, i0) = build(&theta)
        .ok_or_else(|| AnalysisError::Other("cannot build the design linkage".into()))?;
    let values: Vec<f64> = fns.iter().map(|f| f(&l0, &i0, &design)).collect();
    let refs: Vec<&Metric<'_>> = fns.iter().map(|f| f.as_ref()).collect();
    let d = crate::solve::parameter_sensitivity(&build, &theta, &design, &refs, 1e-6).ok_or_else(
        || AnalysisError::Request {
            mechanism: rig.name().to_string(),
            message: "singular Jacobian at the design position".into(),
        },
    )?;
    let mut rows = Vec::new();
    for (i, b) in bases.iter().enumerate() {
        for (c, axis) in ["x", "y", "z"].iter().enumerate() {
            rows.push((
                format!("{b}.{axis}"),
                (0..fns.len()).map(|k| d[(3 * i + c, k)]).collect(),
            ));
        }
    }
    Ok(Sensitivity {
        metrics: names,
        values,
        rows,
    })
}
