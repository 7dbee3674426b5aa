//! The file format as written: serde structs mirroring the TOML one to one,
//! in file units (mm, deg, kg, N, N/mm, s). Unknown keys are rejected.
//! Nothing here is validated beyond types; see `super::validate`.

use serde::Deserialize;
use std::collections::BTreeMap;

/// A whole vehicle file.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawFile {
    /// Format version; this build reads 1.
    pub schema: u32,
    /// Metadata.
    pub vehicle: RawMeta,
    /// Mass-carrying parts.
    #[serde(default)]
    pub parts: Vec<RawPart>,
    /// Front suspension / steering mechanism.
    pub front: RawSection,
    /// Rear suspension (may be omitted for a corner rig).
    #[serde(default)]
    pub rear: RawSection,
    /// Tire parameter sets by name.
    #[serde(default)]
    pub tires: BTreeMap<String, RawTire>,
    /// Part pairs checked for clearance over the kinematic envelope.
    #[serde(default)]
    pub clearances: Vec<RawClearance>,
}

/// `[vehicle]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawMeta {
    /// Short identifier.
    pub name: String,
    /// Free text.
    #[serde(default)]
    pub description: String,
    /// Wheel layout.
    pub layout: Layout,
    /// Gravity, m/s² (default 9.81).
    pub gravity_mps2: Option<f64>,
}

/// Wheel layout.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, serde::Serialize)]
pub enum Layout {
    /// Two front wheels, one rear wheel.
    #[serde(rename = "2f1r")]
    TwoFrontOneRear,
    /// One front, one rear wheel (bicycle, motorcycle).
    #[serde(rename = "1f1r")]
    SingleTrack,
    /// A single suspension corner on a test rig: one wheel in `[front]`,
    /// no rear section needed.
    #[serde(rename = "corner")]
    Corner,
}

/// A hardpoint: `[x, y, z]` (mm) or `{ xyz = [x, y, z], mirror = true }`.
#[derive(Debug, Clone, Deserialize)]
#[serde(
    untagged,
    expecting = "a hardpoint: [x, y, z] in mm, or { xyz = [x, y, z], mirror = true }"
)]
pub enum RawPoint {
    /// Plain point.
    Plain([f64; 3]),
    /// Point with options.
    Full(RawPointFull),
}

/// Table form of a hardpoint.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawPointFull {
    /// Coordinates, mm.
    pub xyz: [f64; 3],
    /// Left-side point to be mirrored (`name_l`, `name_r`).
    #[serde(default)]
    pub mirror: bool,
}

impl RawPoint {
    /// Coordinates and mirror flag.
    pub fn parts(&self) -> ([f64; 3], bool) {
        match self {
            RawPoint::Plain(p) => (*p, false),
            RawPoint::Full(f) => (f.xyz, f.mirror),
        }
    }
}

/// Role of a link (paper §2.2.2 link types).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Deserialize, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum LinkRole {
    /// Knuckle / upright carrying a wheel (K_W).
    WheelCarrier,
    /// Swing arm or control arm (K_L).
    SwingArm,
    /// Shock-absorber cylinder (K_Y).
    ShockCylinder,
    /// Shock-absorber piston (K_I).
    ShockPiston,
    /// Steering handle / column / fork (K_S).
    SteeringHandle,
    /// Other steering link (drag link, steering bar).
    SteeringLink,
    /// Tie rod (K_S1).
    TieRod,
    /// Co-link shared by the two sides.
    Colink,
    /// Anything else.
    Other,
}

/// `[front.links.NAME]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawLink {
    /// Role.
    pub role: LinkRole,
    /// Left-side link to be mirrored.
    #[serde(default)]
    pub mirror: bool,
    /// Free text.
    #[serde(default)]
    pub description: String,
}

/// Joint kind names.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RawJointKind {
    /// R.
    Revolute,
    /// S.
    Spherical,
    /// P.
    Prismatic,
    /// U.
    Universal,
    /// C.
    Cylindrical,
}

/// `[[front.joints]]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawJoint {
    /// Name, unique in the vehicle.
    pub name: String,
    /// Kind.
    pub kind: RawJointKind,
    /// The two links joined.
    pub links: [String; 2],
    /// Hardpoint at the joint centre.
    pub at: String,
    /// Axis direction (any length).
    pub axis: Option<[f64; 3]>,
    /// Axis given as the direction from `at` to this hardpoint.
    pub axis_to: Option<String>,
    /// Second axis (universal joints).
    pub axis2: Option<[f64; 3]>,
    /// Mirror (one joint per side).
    #[serde(default)]
    pub mirror: bool,
}

/// A mount: a hardpoint on a link.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawMount {
    /// Link the mount is on.
    pub link: String,
    /// Hardpoint.
    pub point: String,
}

/// `[[front.springs]]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawSpring {
    /// Name.
    pub name: String,
    /// One end.
    pub from: RawMount,
    /// Other end.
    pub to: RawMount,
    /// Rate, N/mm; absent: to be sized by `trike springs`.
    pub rate_n_per_mm: Option<f64>,
    /// Free length, mm.
    pub free_length_mm: Option<f64>,
    /// Preload at the design position, N.
    pub preload_n: Option<f64>,
    /// Velocity ratio wheel/spring assumed for sizing until the kinematics
    /// computes it.
    pub velocity_ratio: Option<f64>,
    /// Mirror.
    #[serde(default)]
    pub mirror: bool,
}

/// `[[front.dampers]]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawDamper {
    /// Name.
    pub name: String,
    /// One end.
    pub from: RawMount,
    /// Other end.
    pub to: RawMount,
    /// Linear damping coefficient, N·s/mm.
    pub c_n_s_per_mm: Option<f64>,
    /// Target damping ratio (used when sizing).
    pub damping_ratio: Option<f64>,
    /// Mirror.
    #[serde(default)]
    pub mirror: bool,
}

/// Wheel inertia.
#[derive(Debug, Clone, Copy, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawWheelInertia {
    /// About the spin axis, kg·m².
    pub axial: f64,
    /// About a diameter, kg·m².
    pub diametral: f64,
}

/// `[[front.wheels]]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawWheel {
    /// Name.
    pub name: String,
    /// Link carrying the wheel (it spins relative to it).
    pub link: String,
    /// Hardpoint at the wheel centre.
    pub center: String,
    /// Spin axis (default `[0, 1, 0]`).
    pub spin_axis: Option<[f64; 3]>,
    /// Outer radius, mm.
    pub radius_mm: f64,
    /// Crown (cross-section) radius of the toroidal tire, mm; 0 = knife edge.
    #[serde(default)]
    pub crown_radius_mm: f64,
    /// Tire parameter set (key of `[tires]`).
    pub tire: String,
    /// Mass of the spinning wheel (rim, tire, disc), kg.
    pub mass_kg: f64,
    /// Inertia of the spinning wheel.
    pub inertia_kgm2: RawWheelInertia,
    /// Mirror.
    #[serde(default)]
    pub mirror: bool,
}

/// `[front.steering]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawSteering {
    /// The joint of the steering input: a revolute joint (handlebar angle)
    /// or a prismatic joint (rack travel).
    pub joint: String,
    /// Handlebar lock angle each way, deg (revolute steering joint).
    pub lock_deg: Option<f64>,
    /// Rack travel each way, mm (prismatic steering joint).
    pub lock_mm: Option<f64>,
    /// Half the handlebar grip width, mm (steering torque ↔ grip force).
    pub handlebar_half_width_mm: Option<f64>,
}

/// `[[front.limits]]`: motion limit of a joint.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawLimit {
    /// Joint.
    pub joint: String,
    /// Lower angle, deg (revolute).
    pub min_deg: Option<f64>,
    /// Upper angle, deg (revolute).
    pub max_deg: Option<f64>,
    /// Lower travel, mm (prismatic).
    pub min_mm: Option<f64>,
    /// Upper travel, mm (prismatic).
    pub max_mm: Option<f64>,
    /// Why the limit exists.
    #[serde(default)]
    pub reason: String,
}

/// `[[front.bushings]]`: a centring spring-damper on a joint (a rubber
/// bushing), acting about the design position.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawBushing {
    /// Joint.
    pub joint: String,
    /// Torsional rate, N·m/deg (revolute).
    pub rate_nm_per_deg: Option<f64>,
    /// Torsional damping, N·m·s/deg (revolute).
    pub damping_nms_per_deg: Option<f64>,
    /// Rate, N/mm (prismatic).
    pub rate_n_per_mm: Option<f64>,
    /// Damping, N·s/mm (prismatic).
    pub damping_ns_per_mm: Option<f64>,
    /// Why it is there, where its numbers come from.
    #[serde(default)]
    pub reason: String,
}

/// Section: `[front]` or `[rear]`.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawSection {
    /// Hardpoints, mm.
    #[serde(default)]
    pub hardpoints: BTreeMap<String, RawPoint>,
    /// Links (the body is implicit).
    #[serde(default)]
    pub links: BTreeMap<String, RawLink>,
    /// Joints.
    #[serde(default)]
    pub joints: Vec<RawJoint>,
    /// Springs.
    #[serde(default)]
    pub springs: Vec<RawSpring>,
    /// Dampers.
    #[serde(default)]
    pub dampers: Vec<RawDamper>,
    /// Wheels.
    #[serde(default)]
    pub wheels: Vec<RawWheel>,
    /// Maximum wheel bump stroke from the design position, mm.
    pub stroke_mm: Option<f64>,
    /// Steering (front only).
    pub steering: Option<RawSteering>,
    /// Joint motion limits.
    #[serde(default)]
    pub limits: Vec<RawLimit>,
    /// Centring bushings on joints.
    #[serde(default)]
    pub bushings: Vec<RawBushing>,
}

/// Inertia tensor components about the centre of mass, vehicle axes, kg·m².
#[derive(Debug, Clone, Copy, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawInertia {
    /// I_xx.
    pub xx: f64,
    /// I_yy.
    pub yy: f64,
    /// I_zz.
    pub zz: f64,
    /// I_xy (tensor entry, = −∫xy dm).
    #[serde(default)]
    pub xy: f64,
    /// I_xz (tensor entry).
    #[serde(default)]
    pub xz: f64,
    /// I_yz (tensor entry).
    #[serde(default)]
    pub yz: f64,
}

/// Kind of part.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum PartKind {
    /// A component of the vehicle.
    #[default]
    Component,
    /// The rider (excluded in the rider-less load case).
    Rider,
}

/// `[[parts]]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawPart {
    /// Name.
    pub name: String,
    /// Kind.
    #[serde(default)]
    pub kind: PartKind,
    /// Link the part is fixed to (`body` or a mechanism link).
    pub link: String,
    /// Mass, kg.
    pub mass_kg: f64,
    /// Centre of mass, mm.
    pub com_mm: [f64; 3],
    /// Inertia tensor about the centre of mass.
    pub inertia_kgm2: Option<RawInertia>,
    /// Alternative to `inertia_kgm2`: a uniform solid box of these edge
    /// lengths (mm) along x, y, z.
    pub box_mm: Option<[f64; 3]>,
    /// Fraction carried by the springs (default from the link's role).
    pub sprung_fraction: Option<f64>,
    /// Stature, mm (riders).
    pub height_mm: Option<f64>,
    /// Mirror (a part on each side).
    #[serde(default)]
    pub mirror: bool,
    /// Collision shape for clearance checks.
    pub collision: Option<RawCollision>,
}

/// Kind of collision shape.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CollisionKind {
    /// Box centred on the part's centre of mass, axis-aligned at the design position.
    Box,
    /// Segment swept by a sphere.
    Capsule,
    /// Convex hull of points.
    Hull,
}

/// `collision = { kind = ..., ... }` of a part (design-position coordinates, mm).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawCollision {
    /// Kind.
    pub kind: CollisionKind,
    /// Box edge lengths along x, y, z.
    pub size_mm: Option<[f64; 3]>,
    /// Capsule end.
    pub from_mm: Option<[f64; 3]>,
    /// Capsule end.
    pub to_mm: Option<[f64; 3]>,
    /// Capsule radius.
    pub radius_mm: Option<f64>,
    /// Hull points.
    pub points_mm: Option<Vec<[f64; 3]>>,
}

/// `[[clearances]]`: a pair of parts that must keep apart.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawClearance {
    /// The two parts (names after mirroring, e.g. `upper_arm_l`).
    pub parts: [String; 2],
    /// Required gap, mm (default 0: only interference is an error).
    #[serde(default)]
    pub min_mm: f64,
}

/// Tire model.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum TireModel {
    /// Rolls without slip (nonholonomic contact).
    Ideal,
    /// Linear side-slip and camber force.
    Linear,
    /// Magic Formula motorcycle tire, coefficients from a file.
    MagicFormula,
}

/// `[tires.NAME]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawTire {
    /// Model.
    pub model: TireModel,
    /// Cornering stiffness per unit load, 1/rad (linear).
    pub cornering_stiffness_per_rad: Option<f64>,
    /// Camber stiffness per unit load, 1/rad (linear).
    pub camber_stiffness_per_rad: Option<f64>,
    /// Relaxation length, mm.
    pub relaxation_length_mm: Option<f64>,
    /// Radial stiffness, N/mm.
    pub radial_stiffness_n_per_mm: Option<f64>,
    /// Radial damping, N·s/mm.
    pub radial_damping_n_s_per_mm: Option<f64>,
    /// Longitudinal slip stiffness per unit load (linear).
    pub longitudinal_stiffness: Option<f64>,
    /// Pneumatic trail, mm (linear).
    pub pneumatic_trail_mm: Option<f64>,
    /// Coefficient file of a `magic_formula` tire, relative to the vehicle
    /// file.
    pub parameters: Option<String>,
}
