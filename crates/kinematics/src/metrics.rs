//! Wheel, steering and suspension geometry at a solved pose.
//!
//! Conventions (docs/conventions.md; SAE J670 / ISO 8855): x forward, y
//! left, z up; the road is the plane z = 0 of the ground body's frame.
//! Steer δ is positive when the wheel points left; toe-in is positive when
//! the front of the wheel points towards the centreline; camber is positive
//! when the top of the wheel leans outboard; caster is positive when the
//! steering axis top is behind its bottom; kingpin inclination is positive
//! when its top is inboard; ground trail is the along-road distance from the
//! contact point to where the steering axis meets the road, positive ahead;
//! mechanical (normal) trail is ground trail × cos(caster); scrub radius is
//! the lateral road distance from contact point to that intersection,
//! positive inboard; kingpin offset is the same at wheel-centre height.

use crate::linkage::{BodyId, JointKind, Linkage, WheelId};
use crate::solve::Pose;
use nalgebra::{DVector, Point3, Vector2, Vector3};

/// Side of a wheel from its design-position centre: +1 left, −1 right, 0 on
/// the centreline.
pub fn side(l: &Linkage, w: WheelId) -> f64 {
    let y = l.wheels[w.0].center.y;
    if y > 1e-6 {
        1.0
    } else if y < -1e-6 {
        -1.0
    } else {
        0.0
    }
}

/// A steering (kingpin) axis: a point at its lower end and the unit
/// direction pointing up.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SteeringAxis {
    /// Lower point, m.
    pub lower: Point3<f64>,
    /// Upwards unit direction.
    pub up: Vector3<f64>,
}

/// Per-wheel geometry.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WheelGeometry {
    /// Wheel centre, m.
    pub center_m: Point3<f64>,
    /// Contact point (lowest point of the torus), m.
    pub contact_m: Point3<f64>,
    /// Steer angle δ, rad (positive left).
    pub steer_rad: f64,
    /// Toe, rad (toe-in positive).
    pub toe_rad: f64,
    /// Camber, rad (top outboard positive).
    pub camber_rad: f64,
    /// Steering axis, when the carrier has one.
    pub axis: Option<SteeringAxis>,
    /// Caster, rad.
    pub caster_rad: f64,
    /// Kingpin inclination, rad.
    pub kpi_rad: f64,
    /// Ground trail, m.
    pub ground_trail_m: f64,
    /// Mechanical (normal) trail, m.
    pub mechanical_trail_m: f64,
    /// Scrub radius, m.
    pub scrub_radius_m: f64,
    /// Kingpin offset at wheel-centre height, m.
    pub kingpin_offset_m: f64,
    /// Hub trail: the along-road distance from the wheel centre to the
    /// steering axis at wheel-centre height, m, positive when the axis is
    /// ahead of the centre (the ground trail's sign).
    pub hub_trail_m: f64,
}

/// The steering axis of a wheel carrier: the axis of a revolute joint on it,
/// or the line through the two of its spherical joints that is closest to
/// vertical (the upper and lower ball joints, not the tie-rod end).
pub fn steering_axis(l: &Linkage, pose: &Pose, body: BodyId) -> Option<SteeringAxis> {
    let p = pose.body(body);
    let on: Vec<_> = l
        .joints
        .iter()
        .filter(|j| j.bodies.contains(&body))
        .collect();
    if let Some(r) = on.iter().find(|j| j.kind == JointKind::Revolute) {
        let other = if r.bodies[0] == body {
            r.bodies[1]
        } else {
            r.bodies[0]
        };
        let po = pose.body(other);
        let mut up = po.rotation * r.axis;
        if up.z < 0.0 {
            up = -up;
        }
        return Some(SteeringAxis {
            lower: po.point(&r.at),
            up,
        });
    }
    let balls: Vec<Point3<f64>> = on
        .iter()
        .filter(|j| j.kind == JointKind::Spherical)
        .map(|j| p.point(&j.at))
        .collect();
    // Of all pairs of ball joints (upper and lower arm, tie rod...), the
    // steering axis is the pair whose line is closest to vertical.
    let mut best: Option<SteeringAxis> = None;
    for (i, a) in balls.iter().enumerate() {
        for b in balls.iter().skip(i + 1) {
            let (lo, hi) = if a.z <= b.z { (a, b) } else { (b, a) };
            let d = hi - lo;
            if d.norm() < 1e-6 {
                continue;
            }
            let up = d.normalize();
            if best.is_none_or(|s| up.z > s.up.z) {
                best = Some(SteeringAxis { lower: *lo, up });
            }
        }
    }
    best
}

/// Geometry of one wheel at a pose.
pub fn wheel_geometry(l: &Linkage, pose: &Pose, w: WheelId) -> WheelGeometry {
    let wh = &l.wheels[w.0];
    let p = pose.body(wh.body);
    let c = p.point(&wh.center);
    let s = side(l, w);
    let mut a = p.dir(&wh.spin_axis);
    // Spin axis pointing outboard (for a centre wheel: towards +y).
    let out = if s == 0.0 { 1.0 } else { s };
    if a.y * out < 0.0 {
        a = -a;
    }
    let z = Vector3::z();
    let down_in_plane = {
        let d = -z + a * a.z;
        if d.norm() > 1e-12 { d.normalize() } else { -z }
    };
    let contact = c + down_in_plane * (wh.radius_m - wh.crown_radius_m) - z * wh.crown_radius_m;
    // Heading: forward along the wheel plane on the road.
    let fwd = {
        let f = if out > 0.0 { a.cross(&z) } else { z.cross(&a) };
        f.normalize()
    };
    let steer = fwd.y.atan2(fwd.x);
    let toe = if s == 0.0 { 0.0 } else { -steer * s };
    let camber = (-a.z).asin();
    let lateral = z.cross(&fwd); // points left
    let axis = steering_axis(l, pose, wh.body);
    let (mut caster, mut kpi, mut trail, mut scrub, mut offset) = (0.0, 0.0, 0.0, 0.0, 0.0);
    let mut hub_trail = 0.0;
    if let Some(ax) = axis {
        let u = ax.up;
        caster = (-u.x).atan2(u.z);
        let inboard = if s == 0.0 { 0.0 } else { -s };
        kpi = (u.y * inboard).atan2(u.z);
        if u.z.abs() > 1e-9 {
            let at_z = |h: f64| ax.lower + u * ((h - ax.lower.z) / u.z);
            let g = at_z(contact.z);
            trail = (g - contact).dot(&fwd);
            let lat = (g - contact).dot(&lateral);
            scrub = if s == 0.0 { lat } else { -lat * s };
            let h = at_z(c.z);
            let lat_c = (h - c).dot(&lateral);
            offset = if s == 0.0 { lat_c } else { -lat_c * s };
            hub_trail = (h - c).dot(&fwd);
        }
    }
    WheelGeometry {
        center_m: c,
        contact_m: contact,
        steer_rad: steer,
        toe_rad: toe,
        camber_rad: camber,
        axis,
        caster_rad: caster,
        kpi_rad: kpi,
        ground_trail_m: trail,
        mechanical_trail_m: trail * caster.cos(),
        scrub_radius_m: scrub,
        kingpin_offset_m: offset,
        hub_trail_m: hub_trail,
    }
}

/// A wheel on a road plane of unit normal `normal` (pointing up, in the
/// ground body's frame): its contact point — the lowest point of the torus
/// towards that road — and its inclination to the road, rad, top outboard
/// positive (`−asin(a_out · n)`, `a_out` the outboard spin axis). With
/// `normal` = z it is [`wheel_geometry`]'s contact and camber; in a tilt
/// sweep (the road seen from the rolled body) it is the wheel's lean against
/// the road.
pub fn wheel_on_road(
    l: &Linkage,
    pose: &Pose,
    w: WheelId,
    normal: &Vector3<f64>,
) -> (Point3<f64>, f64) {
    let wh = &l.wheels[w.0];
    let p = pose.body(wh.body);
    let c = p.point(&wh.center);
    let n = normal.normalize();
    let mut a = p.dir(&wh.spin_axis);
    let s = side(l, w);
    let out = if s == 0.0 { 1.0 } else { s };
    if a.y * out < 0.0 {
        a = -a;
    }
    let down = {
        let d = -n + a * a.dot(&n);
        if d.norm() > 1e-12 { d.normalize() } else { -n }
    };
    let contact = c + down * (wh.radius_m - wh.crown_radius_m) - n * wh.crown_radius_m;
    (contact, (-a.dot(&n)).asin())
}

/// Ackermann figures for a left–right pair of steered wheels.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ackermann {
    /// Inner wheel steer, rad (magnitude).
    pub inner_rad: f64,
    /// Outer wheel steer, rad (magnitude).
    pub outer_rad: f64,
    /// Ideal outer steer for the inner one: cot δo − cot δi = t / L.
    pub ideal_outer_rad: f64,
    /// Outer minus ideal outer, rad.
    pub error_rad: f64,
    /// Simple Ackermann percentage: 100 (δi − δo) / (δi − δo,ideal).
    pub percent_simple: f64,
    /// Exact Ackermann percentage: 100 (cot δo − cot δi) / (t / L).
    pub percent_exact: f64,
    /// Turn centre (x, y), m: where the outer front wheel's lateral line
    /// (through its contact, square to its heading) meets the rear-axle line
    /// (x of the rear contact). Infinite coordinates when they are parallel.
    pub centre_m: Vector2<f64>,
    /// Turn radius of the outer front contact point about the turn centre, m.
    pub outer_radius_m: f64,
    /// Turn radius of the rear contact (the rear-centre radius), m.
    pub rear_centre_radius_m: f64,
    /// Kerb-to-kerb turning circle: the diameter of the circle swept by the
    /// contact point farthest from the turn centre (the tyre tread centre,
    /// SAE J695's kerb-to-kerb circle), m.
    pub kerb_to_kerb_diameter_m: f64,
}

/// Ackermann geometry and turning radii from two front wheels and the rear
/// contact point (x, y) on the road. `None` when the wheels are straight
/// (|δ| < 1e-9).
pub fn ackermann(
    left: &WheelGeometry,
    right: &WheelGeometry,
    rear_contact: Vector2<f64>,
) -> Option<Ackermann> {
    let rear_contact_x = rear_contact.x;
    let mean = 0.5 * (left.steer_rad + right.steer_rad);
    if mean.abs() < 1e-9 {
        return None;
    }
    // Turning left (mean > 0): left is inner.
    let (inner, outer) = if mean > 0.0 {
        (left, right)
    } else {
        (right, left)
    };
    let (di, dout) = (inner.steer_rad.abs(), outer.steer_rad.abs());
    let mid_x = 0.5 * (left.contact_m.x + right.contact_m.x);
    let wb = mid_x - rear_contact_x;
    let track = (left.contact_m.y - right.contact_m.y).abs();
    let ideal = (1.0 / (1.0 / di.tan() + track / wb)).atan();
    let cot = |x: f64| 1.0 / x.tan();
    // Outer contact path: centre where the outer wheel's lateral line meets x = x_rear.
    let oc = outer.contact_m;
    let lat = Vector2::new(-outer.steer_rad.sin(), outer.steer_rad.cos());
    let (radius, centre) = if lat.x.abs() > 1e-12 {
        let s = (rear_contact_x - oc.x) / lat.x;
        ((lat * s).norm(), Vector2::new(oc.x, oc.y) + lat * s)
    } else {
        (f64::INFINITY, Vector2::new(f64::INFINITY, f64::INFINITY))
    };
    let from_centre = |x: f64, y: f64| {
        if centre.x.is_finite() {
            (Vector2::new(x, y) - centre).norm()
        } else {
            f64::INFINITY
        }
    };
    let rear_radius = from_centre(rear_contact.x, rear_contact.y);
    let kerb = 2.0
        * [
            radius,
            from_centre(inner.contact_m.x, inner.contact_m.y),
            rear_radius,
        ]
        .into_iter()
        .fold(0.0, f64::max);
    Some(Ackermann {
        inner_rad: di,
        outer_rad: dout,
        ideal_outer_rad: ideal,
        error_rad: dout - ideal,
        percent_simple: 100.0 * (di - dout) / (di - ideal),
        percent_exact: 100.0 * (cot(dout) - cot(di)) / (track / wb),
        centre_m: centre,
        outer_radius_m: radius,
        rear_centre_radius_m: rear_radius,
        kerb_to_kerb_diameter_m: kerb,
    })
}

/// A front-view (y–z) point, or a direction when at infinity.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum FrontViewPoint {
    /// A finite point (y, z), m.
    Finite(Vector2<f64>),
    /// Parallel lines: the common direction (unit, y–z).
    AtInfinity(Vector2<f64>),
}

/// Intersection of two front-view lines through (p1, q1) and (p2, q2).
pub fn intersect(
    p1: Vector2<f64>,
    q1: Vector2<f64>,
    p2: Vector2<f64>,
    q2: Vector2<f64>,
) -> FrontViewPoint {
    let d1 = q1 - p1;
    let d2 = q2 - p2;
    let den = d1.x * d2.y - d1.y * d2.x;
    let scale = d1.norm() * d2.norm();
    if den.abs() <= 1e-9 * scale {
        return FrontViewPoint::AtInfinity(if d1.norm() > 0.0 {
            d1.normalize()
        } else {
            Vector2::y()
        });
    }
    let r = p2 - p1;
    let t = (r.x * d2.y - r.y * d2.x) / den;
    FrontViewPoint::Finite(p1 + d1 * t)
}

/// A front-view arm line: two points of it, (y, z). The second is the ball
/// joint's front-view projection moved onto the line (the outer end); the
/// first lies 1 m from it towards the pivot axis (the inner side).
pub type ArmLine = (Vector2<f64>, Vector2<f64>);

fn yz(p: &Point3<f64>) -> Vector2<f64> {
    Vector2::new(p.y, p.z)
}

/// The x of the front-view (transverse) plane of a carrier: its wheel
/// centre's x at the pose, or the mean x of its ball joints when no wheel
/// is mounted on it.
pub fn front_view_plane_x(l: &Linkage, pose: &Pose, carrier: BodyId) -> f64 {
    if let Some(w) = l.wheels.iter().find(|w| w.body == carrier) {
        return pose.body(carrier).point(&w.center).x;
    }
    let xs: Vec<f64> = l
        .joints
        .iter()
        .filter(|j| j.kind == JointKind::Spherical && j.bodies.contains(&carrier))
        .map(|j| pose.body(carrier).point(&j.at).x)
        .collect();
    if xs.is_empty() {
        0.0
    } else {
        xs.iter().sum::<f64>() / xs.len() as f64
    }
}

/// Front-view line of one control arm: the intersection of the arm's plane
/// (its pivot axis, through `pivot` with direction `axis`, and its ball
/// joint `ball`) with the transverse plane `x = plane_x`. It does not depend
/// on where along the axis `pivot` lies. `None` when the arm has no plane
/// (the ball on the axis) or its plane is the transverse plane itself.
pub fn front_view_arm_line(
    pivot: &Point3<f64>,
    axis: &Vector3<f64>,
    ball: &Point3<f64>,
    plane_x: f64,
) -> Option<ArmLine> {
    let arm = ball - pivot;
    let n = axis.cross(&arm);
    let scale = axis.norm() * arm.norm();
    let nyz = Vector2::new(n.y, n.z);
    if scale == 0.0 || nyz.norm().is_nan() || nyz.norm() <= 1e-9 * scale {
        return None;
    }
    // Points (plane_x, y, z) of the arm plane: n_yz · (y, z) = c.
    let c = n.dot(&pivot.coords) - n.x * plane_x;
    let b = yz(ball);
    let outer = b + nyz * ((c - nyz.dot(&b)) / nyz.norm_squared());
    let mut d = Vector2::new(-nyz.y, nyz.x).normalize();
    // Orient the line from the ball towards the pivot axis's side.
    if d.dot(&(yz(pivot) - b)) > 0.0 {
        d = -d;
    }
    Some((outer - d, outer))
}

/// Front-view instant centre of a wheel carrier held by two arms, each arm
/// being a body with a revolute joint to another body and a spherical joint
/// to the carrier: the intersection of the two arm lines
/// ([`front_view_arm_line`]) in the transverse plane through the wheel
/// centre ([`front_view_plane_x`]), i.e. where the line common to the two
/// arm planes pierces that plane. Also returns the two arm lines. `None`
/// when the carrier is not held by two such arms (of more than two, the two
/// pivoted on the ground body are taken).
pub fn carrier_instant_centre(
    l: &Linkage,
    pose: &Pose,
    carrier: BodyId,
) -> Option<(FrontViewPoint, [ArmLine; 2])> {
    let plane_x = front_view_plane_x(l, pose, carrier);
    let [a, b] = carrier_arms(l, pose, carrier)?;
    let la = front_view_arm_line(&a.pivot, &a.axis, &a.ball, plane_x)?;
    let lb = front_view_arm_line(&b.pivot, &b.axis, &b.ball, plane_x)?;
    Some((intersect(la.0, la.1, lb.0, lb.1), [la, lb]))
}

/// One control arm of a wheel carrier, posed: a point of its revolute
/// pivot and the pivot's axis, and its ball joint on the carrier.
#[derive(Debug, Clone, Copy)]
struct Arm {
    pivot: Point3<f64>,
    axis: Vector3<f64>,
    ball: Point3<f64>,
}

/// The two control arms of `carrier`: the links on its spherical joints
/// that turn on a revolute pivot. A tie rod on a revolute joint looks like
/// an arm too, so when there are more than two the arms are the two
/// pivoted on the ground body. `None` unless exactly two remain.
fn carrier_arms(l: &Linkage, pose: &Pose, carrier: BodyId) -> Option<[Arm; 2]> {
    let other = |bodies: [BodyId; 2], b: BodyId| if bodies[0] == b { bodies[1] } else { bodies[0] };
    let mut arms: Vec<(BodyId, Arm)> = l
        .joints
        .iter()
        .filter(|j| j.kind == JointKind::Spherical && j.bodies.contains(&carrier))
        .filter_map(|j| {
            let arm = other(j.bodies, carrier);
            let pivot = l
                .joints
                .iter()
                .find(|r| r.kind == JointKind::Revolute && r.bodies.contains(&arm))?;
            let pb = other(pivot.bodies, arm);
            Some((
                pb,
                Arm {
                    pivot: pose.body(pb).point(&pivot.at),
                    axis: pose.body(pb).dir(&pivot.axis),
                    ball: pose.body(carrier).point(&j.at),
                },
            ))
        })
        .collect();
    if arms.len() > 2 {
        arms.retain(|(pb, _)| pb.0 == 0);
    }
    match arms.as_slice() {
        [(_, a), (_, b)] => Some([*a, *b]),
        _ => None,
    }
}

/// Side-view (x–z) instant centre of a wheel carrier in the longitudinal
/// plane through its wheel centre (`y = y_wheel centre`), as (x, z):
/// for a carrier held by two arms (a revolute pivot each, a ball joint on
/// the carrier) the intersection of the traces of the two arm planes in
/// that plane, the side-view counterpart of [`carrier_instant_centre`]; for
/// a carrier that is itself a swing arm (a revolute joint to the ground body
/// whose axis is closer to y than to x and z) the point where its pivot
/// axis pierces that plane. `None` otherwise (a fork, a strut).
pub fn side_view_instant_centre(
    l: &Linkage,
    pose: &Pose,
    carrier: BodyId,
) -> Option<FrontViewPoint> {
    let wheel = l.wheels.iter().find(|w| w.body == carrier)?;
    let wc = pose.body(carrier).point(&wheel.center);
    let xz = |p: &Point3<f64>| Vector2::new(p.x, p.z);
    // A swing arm pivoted on the body.
    if let Some(r) = l.joints.iter().find(|j| {
        j.kind == JointKind::Revolute
            && j.bodies.contains(&carrier)
            && j.bodies.contains(&BodyId(0))
    }) {
        let u = r.axis;
        if u.y.abs() > 0.5_f64.sqrt() {
            let t = (wc.y - r.at.y) / u.y;
            return Some(FrontViewPoint::Finite(xz(&(r.at + u * t))));
        }
        return None;
    }
    // The arm plane n · X = n · p, traced in y = y_wc: n_x x + n_z z = c.
    let trace = |a: &Arm| {
        let n = a.axis.cross(&(a.ball - a.pivot));
        let nxz = Vector2::new(n.x, n.z);
        if nxz.norm() <= 1e-9 * n.norm() || n.norm() == 0.0 {
            return None;
        }
        let c = n.dot(&a.pivot.coords) - n.y * wc.y;
        let b = xz(&a.ball);
        let q = b + nxz * ((c - nxz.dot(&b)) / nxz.norm_squared());
        Some((q, q + Vector2::new(-nxz.y, nxz.x)))
    };
    let [a, b] = carrier_arms(l, pose, carrier)?;
    let (ta, tb) = (trace(&a)?, trace(&b)?);
    Some(intersect(ta.0, ta.1, tb.0, tb.1))
}

/// How far a tie rod's front-view line is from passing through the
/// carrier's instant centre: the distance (m) for a finite centre, or the
/// angle (rad) between the tie rod and the arms when the centre is at infinity.
pub fn tie_rod_alignment(ic: &FrontViewPoint, inner: Vector2<f64>, outer: Vector2<f64>) -> f64 {
    let d = (outer - inner).normalize();
    match ic {
        FrontViewPoint::Finite(p) => {
            let r = p - inner;
            (r.x * d.y - r.y * d.x).abs()
        }
        FrontViewPoint::AtInfinity(dir) => (d.x * dir.y - d.y * dir.x).abs().asin(),
    }
}

/// Geometric roll centre: the front-view intersection of the lines from
/// each contact point through its carrier's front-view instant centre
/// (Kennedy's theorem on the front-view four-bar road–wheel–body–wheel with
/// the contacts as pins). When both lines are the same line (parallel equal
/// arms: both contact lines run along the road) the centre is taken on that
/// line midway between the contacts.
pub fn roll_centre(
    left_contact: &Point3<f64>,
    left_ic: &FrontViewPoint,
    right_contact: &Point3<f64>,
    right_ic: &FrontViewPoint,
) -> FrontViewPoint {
    let through = |c: &Point3<f64>, ic: &FrontViewPoint| {
        let p = yz(c);
        match ic {
            FrontViewPoint::Finite(q) => (p, *q),
            FrontViewPoint::AtInfinity(d) => (p, p + d),
        }
    };
    let (a, b) = through(left_contact, left_ic);
    let (c, d) = through(right_contact, right_ic);
    match intersect(a, b, c, d) {
        FrontViewPoint::AtInfinity(dir) => {
            let r = c - a;
            if (r.x * dir.y - r.y * dir.x).abs() <= 1e-9 * r.norm().max(1e-3) {
                FrontViewPoint::Finite((a + c) * 0.5)
            } else {
                FrontViewPoint::AtInfinity(dir)
            }
        }
        p => p,
    }
}

/// Velocity of the point `at` (global, at the pose) carried by `body` along
/// the increments `dq` (6 per non-ground body: translation, then rotation).
pub fn point_velocity(
    pose: &Pose,
    dq: &DVector<f64>,
    body: BodyId,
    at: &Point3<f64>,
) -> Vector3<f64> {
    if body.0 == 0 {
        return Vector3::zeros();
    }
    let i = 6 * (body.0 - 1);
    if i + 5 >= dq.len() {
        return Vector3::zeros();
    }
    let dt = Vector3::new(dq[i], dq[i + 1], dq[i + 2]);
    let dth = Vector3::new(dq[i + 3], dq[i + 4], dq[i + 5]);
    dt + dth.cross(&(at.coords - pose.body(body).translation))
}

/// Kinematic roll centre of a two-wheel section: the front-view point
/// (y, z) about which the body (the ground body of the linkage) rolls,
/// relative to the road, for a small roll with both tyre contacts on the
/// road and not sliding sideways, computed from the linkage's velocities.
///
/// `free` holds the tangents of the solution manifold for the drivers that
/// move the wheels relative to the body (one per wheel: their travels, or
/// their distances to a road plane); every other driver (steering, held
/// joints) stays fixed. Seen from the body, the road turns at unit rate
/// about the x-parallel axis through the centre R, so its point at a contact
/// c moves at `(−(c_z − R_z), c_y − R_y)` in (y, z); each contact — taken
/// as a point of its wheel carrier, so a tyre rolling across its crown does
/// not slide — must move the same way for some rates ṫ of the free
/// drivers: four linear equations in (ṫ₁, ṫ₂, R_y, R_z). When the lateral
/// position is undetermined (parallel equal arms: the body may roll about
/// any point of the road line) R_y is taken midway between the contacts.
/// `None` when the body cannot roll with both contacts pinned (centre at
/// infinity: the section's body only translates) or the input is malformed.
///
/// For a planar mechanism (pivot axes parallel to x) this is the geometric
/// [`roll_centre`]; for arms inclined in plan or side view it differs from
/// the front-view construction, which projects a spatial motion.
pub fn kinematic_roll_centre(
    l: &Linkage,
    pose: &Pose,
    wheels: [WheelId; 2],
    free: [&DVector<f64>; 2],
) -> Option<Vector2<f64>> {
    let mut a = nalgebra::Matrix4::<f64>::zeros();
    let mut b = nalgebra::Vector4::<f64>::zeros();
    let mut mid = 0.0;
    for (i, w) in wheels.iter().enumerate() {
        let g = wheel_geometry(l, pose, *w);
        let c = g.contact_m;
        let body = l.wheels.get(w.0)?.body;
        mid += 0.5 * c.y;
        for (k, dq) in free.iter().enumerate() {
            let v = point_velocity(pose, dq, body, &c);
            a[(2 * i, k)] = v.y;
            a[(2 * i + 1, k)] = v.z;
        }
        // y: Σ v_y ṫ − R_z = −c_z ; z: Σ v_z ṫ + R_y = c_y.
        a[(2 * i, 3)] = -1.0;
        b[2 * i] = -c.z;
        a[(2 * i + 1, 2)] = 1.0;
        b[2 * i + 1] = c.y;
    }
    let scale = a.abs().max().max(1.0);
    let svd = a.svd(true, true);
    let smin = svd.singular_values.min();
    if smin > 1e-9 * scale {
        let u = svd.solve(&b, 0.0).ok()?;
        return Some(Vector2::new(u[2], u[3]));
    }
    // R_y undetermined: fix it midway and solve the rest by least squares.
    let mut a3 = nalgebra::Matrix4x3::<f64>::zeros();
    for r in 0..4 {
        a3[(r, 0)] = a[(r, 0)];
        a3[(r, 1)] = a[(r, 1)];
        a3[(r, 2)] = a[(r, 3)];
    }
    let b3 = b - a.column(2) * mid;
    let s3 = a3.svd(true, true);
    if s3.singular_values.min() <= 1e-9 * scale {
        return None;
    }
    let u = s3.solve(&b3, 0.0).ok()?;
    let res = (a3 * u - b3).norm();
    if res > 1e-9 * b.norm().max(1.0) {
        return None;
    }
    Some(Vector2::new(mid, u[2]))
}

/// Both roll centres of a two-wheel section at a solved pose.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RollCentres {
    /// Geometric roll centre ([`roll_centre`] of the carriers' front-view
    /// instant centres); `None` when a carrier has no instant centre.
    pub geometric: Option<FrontViewPoint>,
    /// Kinematic roll centre ([`kinematic_roll_centre`]), (y, z) m.
    pub kinematic: Option<Vector2<f64>>,
}

/// Geometric and kinematic roll centres of the two wheels `wheels` at a pose
/// solved for `inp`, where drivers `free[0]` and `free[1]` are the ones
/// moving the wheels relative to the body (their travels, or their
/// distances to a road plane); the other drivers stay fixed.
///
/// ```
/// use nalgebra::{Point3, Unit, Vector3};
/// use trike_kinematics::linkage::*;
/// use trike_kinematics::metrics::*;
/// use trike_kinematics::solve::*;
/// // Swing axles: each wheel on an arm pivoting about x at the centreline
/// // (y = 0, z = 0.3 m), the wheels at y = ±0.6 m, radius 0.3 m.
/// let side = |s: f64, n: &str| {
///     let arm = format!("arm_{n}");
///     let j = JointSpec {
///         name: format!("pivot_{n}"),
///         kind: JointKind::Revolute,
///         bodies: ["body".into(), arm.clone()],
///         at: Point3::new(0.0, 0.0, 0.3),
///         axis: Some(Unit::new_normalize(Vector3::x())),
///         axis2: None,
///     };
///     let w = WheelSpec {
///         name: format!("wheel_{n}"),
///         body: arm.clone(),
///         center: Point3::new(0.0, 0.6 * s, 0.3),
///         spin_axis: Unit::new_normalize(Vector3::y()),
///         radius_m: 0.3,
///         crown_radius_m: 0.0,
///     };
///     (arm, j, w)
/// };
/// let (al, jl, wl) = side(1.0, "l");
/// let (ar, jr, wr) = side(-1.0, "r");
/// let spec = LinkageSpec {
///     ground: "body".into(),
///     bodies: vec![al, ar],
///     joints: vec![jl, jr],
///     wheels: vec![wl, wr],
///     ..Default::default()
/// };
/// let l = Linkage::new(&spec).unwrap();
/// let height = |w: &Wheel| Driver::PointHeight { body: w.body, point: w.center, z_m: w.center.z };
/// let inp = PoseInput { drivers: vec![height(&l.wheels[0]), height(&l.wheels[1])] };
/// let pose = Pose::design(&l);
/// let rc = roll_centres(&l, &inp, &pose, [WheelId(0), WheelId(1)], [0, 1]);
/// // The body rolls about the pivots: kinematic roll centre at (0, 0.3 m).
/// let k = rc.kinematic.unwrap();
/// assert!(k.x.abs() < 1e-12 && (k.y - 0.3).abs() < 1e-12);
/// ```
pub fn roll_centres(
    l: &Linkage,
    inp: &crate::solve::PoseInput,
    pose: &Pose,
    wheels: [WheelId; 2],
    free: [usize; 2],
) -> RollCentres {
    let ic = |w: WheelId| {
        l.wheels
            .get(w.0)
            .and_then(|wh| carrier_instant_centre(l, pose, wh.body))
            .map(|(ic, _)| ic)
    };
    let geometric = match (ic(wheels[0]), ic(wheels[1])) {
        (Some(a), Some(b)) => {
            let ca = wheel_geometry(l, pose, wheels[0]).contact_m;
            let cb = wheel_geometry(l, pose, wheels[1]).contact_m;
            Some(roll_centre(&ca, &a, &cb, &b))
        }
        _ => None,
    };
    let t0 = crate::solve::pose_sensitivity(l, inp, pose, free[0]);
    let t1 = crate::solve::pose_sensitivity(l, inp, pose, free[1]);
    let kinematic = match (t0, t1) {
        (Some(a), Some(b)) => kinematic_roll_centre(l, pose, wheels, [&a, &b]),
        _ => None,
    };
    RollCentres {
        geometric,
        kinematic,
    }
}

/// `inp` with drivers `free[k]` (which move wheel `wheels[k]` relative to
/// the body, e.g. its travel) replaced by "that wheel on the road rolled by
/// `phi` about x through the origin, seen from the body": normal
/// `(0, sin φ, cos φ)`, offset 0 — the body rolled by φ (left side up for
/// φ > 0) with both wheels on the road.
pub fn road_rolled_input(
    inp: &crate::solve::PoseInput,
    wheels: [WheelId; 2],
    free: [usize; 2],
    phi: f64,
) -> crate::solve::PoseInput {
    let normal = nalgebra::Unit::new_normalize(Vector3::new(0.0, phi.sin(), phi.cos()));
    let mut out = inp.clone();
    for (w, k) in wheels.iter().zip(free) {
        if let Some(d) = out.drivers.get_mut(k) {
            *d = crate::solve::Driver::WheelOnPlane {
                wheel: *w,
                normal,
                offset_m: 0.0,
            };
        }
    }
    out
}

/// Roll steer and roll camber of two wheels: d(steer)/dφ (steer relative to
/// the body) and d(inclination to the road)/dφ ([`wheel_on_road`]) per unit
/// of body roll φ with both wheels on the road ([`road_rolled_input`]), by
/// central differences of poses solved at φ = ± `h` from `pose` (solved for
/// `inp`). `None` when either pose does not solve.
pub fn roll_rates(
    l: &Linkage,
    inp: &crate::solve::PoseInput,
    pose: &Pose,
    wheels: [WheelId; 2],
    free: [usize; 2],
    h: f64,
    params: &crate::solve::SolverParams,
) -> Option<[(f64, f64); 2]> {
    let solve = |phi: f64| {
        crate::solve::solve_pose(
            l,
            &road_rolled_input(inp, wheels, free, phi),
            pose,
            params,
            &format!("roll {:.2}°", phi.to_degrees()),
        )
        .ok()
    };
    let (p, m) = (solve(h)?, solve(-h)?);
    let n = |phi: f64| Vector3::new(0.0, phi.sin(), phi.cos());
    let rate = |w: WheelId| {
        let steer = |q: &Pose| wheel_geometry(l, q, w).steer_rad;
        let rs = (steer(&p.pose) - steer(&m.pose)) / (2.0 * h);
        let rc = (wheel_on_road(l, &p.pose, w, &n(h)).1 - wheel_on_road(l, &m.pose, w, &n(-h)).1)
            / (2.0 * h);
        (rs, rc)
    };
    Some([rate(wheels[0]), rate(wheels[1])])
}

/// Distance between two body points at a pose.
pub fn point_distance(pose: &Pose, a: (BodyId, &Point3<f64>), b: (BodyId, &Point3<f64>)) -> f64 {
    (pose.body(b.0).point(b.1) - pose.body(a.0).point(a.1)).norm()
}
