//! Sweeps of a mechanism over its driven coordinates: wheel travel (all
//! wheels, opposite, single), steering, body tilt with the wheels on the
//! road, and travel × steer grids. Each half runs outwards from the design
//! position with warm starts; a failed pose is recorded and the sweep goes
//! on.
//!
//! ```
//! use trike_kinematics::analysis::{Rig, examples, sweep};
//! let rig = Rig::new(examples::double_wishbone_corner())?;
//! let points = sweep::run(&rig, sweep::Kind::Travel, &sweep::Ranges::default())?;
//! assert_eq!(points.len(), 31);
//! assert!(points.iter().all(|p| matches!(p.outcome, Some(Ok(_)))));
//! # Ok::<(), trike_kinematics::analysis::AnalysisError>(())
//! ```

use super::{AnalysisError, Rig, Role, steer_label};
use crate::linkage::WheelId;
use crate::metrics::{self, Ackermann, WheelGeometry};
use crate::solve::{
    Driver, PoseInput, SolveError, SolvedPose, SolverParams, derivative_along, tangent,
};
use nalgebra::{Point3, Vector2, Vector3};

/// A kind of sweep.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// Every wheel up and down together, ± stroke (31 poses).
    Travel,
    /// First wheel up, second down (two-wheel mechanisms), ± stroke.
    Opposite,
    /// The first wheel alone, ± stroke.
    Single,
    /// Steering from −lock to +lock (41 poses).
    Steer,
    /// Body tilt ± 40° with both wheels on the road (two-wheel mechanisms),
    /// straight ahead or at each handlebar angle of a steer range.
    Tilt,
    /// Travel (61 points over ± stroke) × steer (41 points over ± lock).
    Grid,
}

/// Ranges START:STOP:STEP; None: the defaults of each kind.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Ranges {
    /// Wheel travel, m.
    pub travel_m: Option<[f64; 3]>,
    /// Steering input in the unit of its joint (rad or m).
    pub steer: Option<[f64; 3]>,
    /// Body roll, deg.
    pub roll_deg: Option<[f64; 3]>,
    /// The rear contact (x, y), m: with it a steer sweep of a two-wheel
    /// mechanism gives the Ackermann figures at every pose.
    pub rear_contact: Option<Vector2<f64>>,
}

/// Most poses one sweep may ask for.
pub const MAX_POSES: usize = 200_000;

/// What was measured at a solved pose.
#[derive(Debug, Clone, PartialEq)]
pub struct Figures {
    /// Geometry of each wheel.
    pub wheels: Vec<WheelGeometry>,
    /// Per wheel: the contact on the road (body frame) and the inclination
    /// to it (rad): the rolled road in tilt sweeps, the design road
    /// otherwise.
    pub road: Vec<(Point3<f64>, f64)>,
    /// Lengths of the elements whose markers exist, m.
    pub element_lengths: Vec<f64>,
    /// Velocity ratio of each element along parallel travel (NaN when not
    /// defined: tilt sweeps, wheels not all driven, missing markers).
    pub element_velocity_ratios: Vec<f64>,
    /// Newton iterations.
    pub iterations: usize,
    /// Closure residual.
    pub residual: f64,
    /// Steer sweeps of two wheels with a rear contact: Ackermann figures.
    pub ackermann: Option<Ackermann>,
    /// Steer sweeps: each wheel's contact height above the design road, m.
    pub wheel_lift: Vec<f64>,
    /// Joint limits exceeded, described.
    pub limit_violations: Vec<String>,
}

/// One pose of a sweep.
#[derive(Debug, Clone, PartialEq)]
pub struct Point {
    /// Steering input (rad, or m for a rack).
    pub steer: f64,
    /// Travel of each wheel, m: the input, or in tilt sweeps (both wheels
    /// on the road) the solved travel, NaN only where that pose failed.
    pub travel_m: Vec<f64>,
    /// Body tilt, rad (tilt sweeps).
    pub tilt: Option<f64>,
    /// The figures, or why the pose failed; None when it was not solved.
    pub outcome: Option<Result<Figures, SolveError>>,
    /// Wheels whose travel lies beyond the stroke (tilt sweeps), or, for a
    /// failed pose, why it is taken to lie beyond it.
    pub beyond_stroke: Vec<String>,
}

#[derive(Clone)]
struct Step {
    steer: f64,
    travel: Vec<f64>,
    tilt: Option<f64>,
}

/// Runs a sweep. The rows come back in ascending order of the swept input
/// (grids: travel-major).
///
/// ```
/// use trike_kinematics::analysis::{Rig, examples, sweep};
/// let rig = Rig::new(examples::double_wishbone_corner())?;
/// let r = sweep::Ranges { steer: Some([-0.2, 0.2, 0.1]), ..Default::default() };
/// let points = sweep::run(&rig, sweep::Kind::Steer, &r)?;
/// assert_eq!(points.len(), 5);
/// # Ok::<(), trike_kinematics::analysis::AnalysisError>(())
/// ```
pub fn run(rig: &Rig, kind: Kind, ranges: &Ranges) -> Result<Vec<Point>, AnalysisError> {
    check_counts(rig, ranges)?;
    check_applicable(rig, kind, ranges)?;
    let (steps, grid) = steps(rig, kind, ranges)?;
    let (solved, mid) = solve_all(rig, kind, &steps, grid);
    let mut points: Vec<Point> = steps
        .iter()
        .zip(solved)
        .map(|(stp, res)| point(rig, kind, ranges, stp, res))
        .collect();
    if kind == Kind::Tilt {
        let per = grid.0.1.max(1);
        for block in points.chunks_mut(per) {
            mark_past_stroke(block, mid);
        }
    } else if kind != Kind::Grid && !points.is_empty() {
        mark_past_stroke(&mut points, mid);
    }
    Ok(points)
}

/// A range a sweep of `kind` would not use is an error, not ignored:
/// travel sweeps take `travel_m`, steer sweeps `steer`, tilt sweeps
/// `roll_deg` and `steer` (one tilt sweep per handlebar angle), grids
/// `travel_m` and `steer`.
fn check_applicable(rig: &Rig, kind: Kind, ranges: &Ranges) -> Result<(), AnalysisError> {
    let (travel, steer, roll) = match kind {
        Kind::Travel | Kind::Opposite | Kind::Single => (true, false, false),
        Kind::Steer => (false, true, false),
        Kind::Tilt => (false, true, true),
        Kind::Grid => (true, true, false),
    };
    let unused = [
        (ranges.travel_m.is_some() && !travel, "travel"),
        (ranges.steer.is_some() && !steer, "steer"),
        (ranges.roll_deg.is_some() && !roll, "roll"),
    ];
    if let Some((_, what)) = unused.iter().find(|(bad, _)| *bad) {
        let hint = match (kind, *what) {
            (Kind::Tilt, _) => " (the wheels' travel follows from the road)",
            (Kind::Travel | Kind::Opposite | Kind::Single, "steer") => {
                " (a travel × steer grid is the grid sweep)"
            }
            (Kind::Steer, "travel") => " (a travel × steer grid is the grid sweep)",
            _ => "",
        };
        return Err(request(
            rig,
            format!("a {kind:?} sweep takes no {what} range{hint}"),
        ));
    }
    Ok(())
}

fn request(rig: &Rig, message: String) -> AnalysisError {
    AnalysisError::Request {
        mechanism: rig.name().to_string(),
        message,
    }
}

fn check_counts(rig: &Rig, ranges: &Ranges) -> Result<(), AnalysisError> {
    let count = |r: [f64; 3]| ((r[1] - r[0]) / r[2]).floor() + 1.0;
    for r in [ranges.travel_m, ranges.steer, ranges.roll_deg]
        .into_iter()
        .flatten()
    {
        if count(r) > MAX_POSES as f64 {
            return Err(request(
                rig,
                format!("a sweep range of {} poses; at most {MAX_POSES}", count(r)),
            ));
        }
    }
    Ok(())
}

fn range_values(r: [f64; 3]) -> Vec<f64> {
    let n = ((r[1] - r[0]) / r[2] + 1e-9).floor() as usize;
    (0..=n).map(|i| r[0] + r[2] * i as f64).collect()
}

fn line(n: usize, max: f64) -> Vec<f64> {
    (0..=2 * n)
        .map(|i| max * (i as f64 - n as f64) / n as f64)
        .collect()
}

/// A grid's (travels, steers) and the column nearest straight ahead.
type Grid = ((usize, usize), usize);

/// Rows × columns of steps, row-major, with the shape and the column
/// nearest the design position (each row is solved outwards from it).
fn rows_of_steps(
    rig: &Rig,
    what: &str,
    rows: &[f64],
    cols: &[f64],
    step: impl Fn(f64, f64) -> Step,
) -> Result<(Vec<Step>, Grid), AnalysisError> {
    if rows.len() * cols.len() > MAX_POSES {
        return Err(request(
            rig,
            format!(
                "{what} of {} × {} poses; at most {MAX_POSES}",
                rows.len(),
                cols.len()
            ),
        ));
    }
    let steps = rows
        .iter()
        .flat_map(|&r| cols.iter().map(move |&c| (r, c)))
        .map(|(r, c)| step(r, c))
        .collect();
    Ok((steps, ((rows.len(), cols.len()), nearest_zero(cols))))
}

/// The poses of a sweep, with (grid shape, middle column) for grids.
fn steps(rig: &Rig, kind: Kind, ranges: &Ranges) -> Result<(Vec<Step>, Grid), AnalysisError> {
    let nw = rig.linkage.wheels.len();
    let (stroke, lock) = (rig.stroke(), rig.lock());
    let two = nw == 2 && rig.all_wheels_driven();
    let travels = |n: usize| {
        ranges
            .travel_m
            .map_or_else(|| line(n, stroke), range_values)
    };
    let steers = |n: usize| ranges.steer.map_or_else(|| line(n, lock), range_values);
    let at = |steer: f64, travel: Vec<f64>| Step {
        steer,
        travel,
        tilt: None,
    };
    let steps: Vec<Step> = match kind {
        Kind::Travel => travels(15)
            .into_iter()
            .map(|x| at(0.0, vec![x; nw]))
            .collect(),
        Kind::Opposite if two => travels(15)
            .into_iter()
            .map(|x| at(0.0, vec![x, -x]))
            .collect(),
        Kind::Single => travels(15)
            .into_iter()
            .map(|x| {
                let mut t = vec![0.0; nw];
                if let Some(f) = t.first_mut() {
                    *f = x;
                }
                at(0.0, t)
            })
            .collect(),
        Kind::Steer if lock > 0.0 => steers(20)
            .into_iter()
            .map(|d| at(d, vec![0.0; nw]))
            .collect(),
        Kind::Tilt if two => {
            let rolls: Vec<f64> = ranges.roll_deg.map_or_else(
                || line(20, 40f64.to_radians()),
                |r| range_values(r).into_iter().map(f64::to_radians).collect(),
            );
            // One tilt sweep per handlebar angle (straight ahead unless a
            // steer range is given), handlebar-major.
            let bars = ranges.steer.map_or_else(|| vec![0.0], range_values);
            return rows_of_steps(
                rig,
                "a tilt sweep per handlebar angle",
                &bars,
                &rolls,
                |d, p| Step {
                    steer: d,
                    travel: vec![f64::NAN; nw],
                    tilt: Some(p),
                },
            );
        }
        Kind::Grid if lock > 0.0 => {
            let (ts, ds) = (travels(30), steers(20));
            return rows_of_steps(rig, "a grid", &ts, &ds, |t, d| at(d, vec![t; nw]));
        }
        _ => {
            return Err(request(
                rig,
                format!("a {kind:?} sweep does not apply to this section"),
            ));
        }
    };
    Ok((steps, ((0, 0), 0)))
}

fn step_input(rig: &Rig, s: &Step) -> PoseInput {
    let l = &rig.linkage;
    let mut inp = rig.input(s.steer, &|w| {
        l.wheels
            .iter()
            .position(|n| n.name == w)
            .map_or(0.0, |i| s.travel[i])
    });
    if let Some(phi) = s.tilt {
        // The road as seen from the body, rolled by φ about x through the origin.
        let normal = nalgebra::Unit::new_normalize(Vector3::new(0.0, phi.sin(), phi.cos()));
        for (r, d) in rig.roles.iter().zip(inp.drivers.iter_mut()) {
            if let Role::Travel(w) = r
                && let Some(wid) = l.wheel(w)
            {
                *d = Driver::WheelOnPlane {
                    wheel: wid,
                    normal,
                    offset_m: 0.0,
                };
            }
        }
    }
    inp
}

type Solved = Vec<Option<Result<SolvedPose, SolveError>>>;

/// Solves every step outwards from the design position; returns the
/// results and the index solved first (non-grid sweeps).
fn solve_all(
    rig: &Rig,
    kind: Kind,
    steps: &[Step],
    grid: ((usize, usize), usize),
) -> (Solved, usize) {
    let mut solved: Solved = vec![None; steps.len()];
    let mut order: Vec<Vec<usize>> = Vec::new();
    let mid;
    if kind == Kind::Grid || kind == Kind::Tilt {
        // Rows of steer sweeps (grids) or of tilt sweeps, one per handlebar
        // angle (tilt); each row starts from its column nearest the design
        // position and runs outwards.
        let ((nt, ns), grid_mid) = grid;
        mid = grid_mid;
        for r in 0..nt {
            let base = r * ns;
            order.push((grid_mid..ns).map(|c| base + c).collect());
            order.push((0..=grid_mid).rev().map(|c| base + c).collect());
        }
    } else {
        let swept: Vec<f64> = steps
            .iter()
            .map(|x| match kind {
                Kind::Steer => x.steer,
                _ => x.travel.first().copied().unwrap_or(0.0),
            })
            .collect();
        mid = nearest_zero(&swept);
        order.push((mid..steps.len()).collect());
        order.push((0..=mid).rev().collect());
    }
    let nw = rig.linkage.wheels.len();
    let design_step = Step {
        steer: 0.0,
        travel: vec![if kind == Kind::Tilt { f64::NAN } else { 0.0 }; nw],
        tilt: (kind == Kind::Tilt).then_some(0.0),
    };
    for idx in order {
        for (i, res) in solve_order(rig, steps, &design_step, idx) {
            solved[i] = Some(res);
        }
    }
    (solved, mid)
}

/// One run from the design position (its input first, its result dropped,
/// so that the first requested pose can be reached in subdivided steps when
/// it lies far from the design position) through the steps `idx`.
fn solve_order(
    rig: &Rig,
    steps: &[Step],
    design_step: &Step,
    idx: Vec<usize>,
) -> Vec<(usize, Result<SolvedPose, SolveError>)> {
    let rack = rig.rack();
    let inputs: Vec<PoseInput> = std::iter::once(design_step)
        .chain(idx.iter().map(|i| &steps[*i]))
        .map(|x| step_input(rig, x))
        .collect();
    let res = crate::solve::sweep(&rig.linkage, &inputs, &SolverParams::default(), &|k| {
        let st = if k == 0 {
            design_step
        } else {
            &steps[idx[k - 1]]
        };
        let tilt = st
            .tilt
            .map_or(String::new(), |p| format!(" tilt {:.1}°", p.to_degrees()));
        format!(
            "{} {}{tilt} travel {:?} mm",
            rig.name(),
            steer_label(rack, st.steer, 2),
            st.travel
                .iter()
                .map(|t| (t * 1e4).round() / 10.0)
                .collect::<Vec<_>>()
        )
    });
    idx.into_iter().zip(res.into_iter().skip(1)).collect()
}

fn point(
    rig: &Rig,
    kind: Kind,
    ranges: &Ranges,
    stp: &Step,
    res: Option<Result<SolvedPose, SolveError>>,
) -> Point {
    let mut beyond_stroke = Vec::new();
    let mut travel_m = stp.travel.clone();
    let outcome = res.map(|r| {
        r.map(|sol| {
            if stp.tilt.is_some() {
                // With both wheels on the road the travel is an output.
                travel_m = solved_travel(rig, &sol);
                beyond_stroke = travel_beyond_stroke(rig, &travel_m);
            }
            figures(rig, kind, ranges, stp, &sol)
        })
    });
    Point {
        steer: stp.steer,
        travel_m,
        tilt: stp.tilt,
        outcome,
        beyond_stroke,
    }
}

/// Each wheel's travel at a solved pose: its centre's rise from the
/// design position, m.
fn solved_travel(rig: &Rig, sol: &SolvedPose) -> Vec<f64> {
    rig.linkage
        .wheels
        .iter()
        .map(|w| sol.pose.body(w.body).point(&w.center).z - w.center.z)
        .collect()
}

fn travel_beyond_stroke(rig: &Rig, travel_m: &[f64]) -> Vec<String> {
    let stroke = rig.stroke();
    let mut out = Vec::new();
    for (w, &t) in rig.linkage.wheels.iter().zip(travel_m) {
        if t.abs() > stroke + 1e-12 {
            out.push(format!(
                "{} travel {:+.1} mm beyond the ± {:.1} mm stroke",
                w.name,
                t * 1e3,
                stroke * 1e3
            ));
        }
    }
    out
}

fn figures(rig: &Rig, kind: Kind, ranges: &Ranges, stp: &Step, sol: &SolvedPose) -> Figures {
    let l = &rig.linkage;
    let nw = l.wheels.len();
    let wheels: Vec<WheelGeometry> = (0..nw)
        .map(|i| metrics::wheel_geometry(l, &sol.pose, WheelId(i)))
        .collect();
    let markers: Vec<_> = rig
        .mechanism
        .elements
        .iter()
        .map(|e| rig.element_markers(&e.name))
        .collect();
    let element_lengths = markers
        .iter()
        .flatten()
        .map(|[a, b]| metrics::point_distance(&sol.pose, (a.0, &a.1), (b.0, &b.1)))
        .collect();
    let phi = stp.tilt.unwrap_or(0.0);
    let n = Vector3::new(0.0, phi.sin(), phi.cos());
    let road = (0..nw)
        .map(|i| metrics::wheel_on_road(l, &sol.pose, WheelId(i), &n))
        .collect();
    let inp = step_input(rig, stp);
    let dq = if stp.tilt.is_none() && nw > 0 && rig.all_wheels_driven() {
        tangent(l, &inp, &sol.pose, &rig.travel_weights())
    } else {
        None
    };
    let element_velocity_ratios = markers
        .iter()
        .map(|m| {
            let (Some([a, b]), Some(dq)) = (m, &dq) else {
                return f64::NAN;
            };
            let dl = derivative_along(&sol.pose, dq, &|q| {
                metrics::point_distance(q, (a.0, &a.1), (b.0, &b.1))
            });
            -1.0 / dl
        })
        .collect();
    let (mut wheel_lift, mut ackermann) = (Vec::new(), None);
    if kind == Kind::Steer {
        wheel_lift = wheels.iter().map(|x| x.contact_m.z).collect();
        if let ([a, b], Some(rc)) = (wheels.as_slice(), ranges.rear_contact) {
            let (left, right) = if a.center_m.y > b.center_m.y {
                (a, b)
            } else {
                (b, a)
            };
            ackermann = metrics::ackermann(left, right, rc);
        }
    }
    Figures {
        wheels,
        road,
        element_lengths,
        element_velocity_ratios,
        iterations: sol.iterations,
        residual: sol.max_residual,
        ackermann,
        wheel_lift,
        limit_violations: rig.limit_violations(&sol.pose),
    }
}

/// A failed pose outwards of a solved one already beyond the stroke lies
/// beyond the stroke too: the mechanism is asked for more than it has.
fn mark_past_stroke(points: &mut [Point], mid: usize) {
    let halves: [Vec<usize>; 2] = [(mid..points.len()).collect(), (0..=mid).rev().collect()];
    for half in halves {
        let mut past: Option<String> = None;
        for i in half {
            let p = &mut points[i];
            if matches!(p.outcome, Some(Ok(_))) {
                if past.is_none() && !p.beyond_stroke.is_empty() {
                    past = Some(p.beyond_stroke.join("; "));
                }
            } else if let Some(x) = &past {
                p.beyond_stroke
                    .push(format!("past a pose beyond the stroke ({x})"));
            }
        }
    }
}

/// Index of the value nearest zero (the design position), the first of equals.
fn nearest_zero(v: &[f64]) -> usize {
    let mut best = 0;
    for (i, x) in v.iter().enumerate() {
        if x.abs() < v[best].abs() {
            best = i;
        }
    }
    best
}
