//! Vehicle file format v1: load, validate and convert a TOML vehicle file.
//!
//! [`load`] reads a file, parses it into the [`raw`] serde structs (unknown
//! keys rejected), then validates (`validate`) and converts it into a [`Vehicle`] in SI
//! units (m, rad, kg, N, N/m, s) with left-side entities mirrored. Every
//! problem found is reported at once, each with file, line, column and key
//! path ([`SpecError`]). The format is documented key by key in
//! `docs/schema.md`; axes and signs in `docs/conventions.md`.

pub mod error;
pub mod raw;
pub mod synthesis;
mod validate;

pub use error::{KeyPath, Problem, ProblemKind, Seg, SpecError};
pub use raw::{Layout, LinkRole, PartKind, TireModel};

use nalgebra::{Matrix3, Point3, Unit, Vector3};
use std::collections::BTreeMap;
use std::path::Path;
use std::sync::Arc;
use trike_topology::JointKind;

/// The name of the implicit ground link: the vehicle body (frame, rider).
pub const BODY: &str = "body";

/// The format version this build reads.
pub const SCHEMA_VERSION: u32 = 1;

/// Which side a mirrored entity is on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Side {
    /// Not mirrored (centreline or single).
    Single,
    /// Left (y > 0).
    Left,
    /// Right (y < 0), the mirror image of the left.
    Right,
}

impl Side {
    /// Suffix appended to mirrored names.
    pub fn suffix(self) -> &'static str {
        match self {
            Side::Single => "",
            Side::Left => "_l",
            Side::Right => "_r",
        }
    }
}

/// A validated vehicle, SI units.
#[derive(Debug, Clone)]
pub struct Vehicle {
    /// Short identifier.
    pub name: String,
    /// Free text.
    pub description: String,
    /// Wheel layout.
    pub layout: Layout,
    /// Gravity, m/s².
    pub gravity_mps2: f64,
    /// Parts, mirrored ones expanded (left then right).
    pub parts: Vec<Part>,
    /// Front section.
    pub front: Section,
    /// Rear section.
    pub rear: Section,
    /// Tire parameter sets.
    pub tires: BTreeMap<String, Tire>,
    /// Clearance requirements.
    pub clearances: Vec<Clearance>,
}

/// Which section.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum SectionId {
    /// `[front]`.
    Front,
    /// `[rear]`.
    Rear,
}

impl SectionId {
    /// Key of the section in the file.
    pub fn key(self) -> &'static str {
        match self {
            SectionId::Front => "front",
            SectionId::Rear => "rear",
        }
    }
}

/// A suspension section (`[front]` or `[rear]`) as a linkage.
#[derive(Debug, Clone)]
pub struct Section {
    /// Which.
    pub id: SectionId,
    /// Hardpoints by (mirrored) name, m.
    pub hardpoints: BTreeMap<String, Point3<f64>>,
    /// Links of the section (the body is not listed).
    pub links: Vec<Link>,
    /// Joints.
    pub joints: Vec<Joint>,
    /// Springs.
    pub springs: Vec<Spring>,
    /// Dampers.
    pub dampers: Vec<Damper>,
    /// Wheels.
    pub wheels: Vec<Wheel>,
    /// Maximum wheel bump stroke, m.
    pub stroke_m: Option<f64>,
    /// Steering.
    pub steering: Option<Steering>,
    /// Joint motion limits.
    pub limits: Vec<Limit>,
    /// Centring bushings on joints.
    pub bushings: Vec<Bushing>,
}

impl Section {
    /// Link by name.
    pub fn link(&self, name: &str) -> Option<&Link> {
        self.links.iter().find(|l| l.name == name)
    }
    /// Joint by name.
    pub fn joint(&self, name: &str) -> Option<&Joint> {
        self.joints.iter().find(|j| j.name == name)
    }
}

/// A rigid link of a mechanism.
#[derive(Debug, Clone, PartialEq)]
pub struct Link {
    /// Name (with `_l`/`_r` when mirrored).
    pub name: String,
    /// Role.
    pub role: LinkRole,
    /// Side.
    pub side: Side,
}

/// A joint between two links at a hardpoint.
#[derive(Debug, Clone, PartialEq)]
pub struct Joint {
    /// Name (with `_l`/`_r` when mirrored).
    pub name: String,
    /// Kind.
    pub kind: JointKind,
    /// The two links (body = [`BODY`]).
    pub links: [String; 2],
    /// Hardpoint name of the joint centre.
    pub at: String,
    /// Joint centre, m.
    pub location_m: Point3<f64>,
    /// Axis (R, P, C; first axis of U), unit.
    pub axis: Option<Unit<Vector3<f64>>>,
    /// Hardpoint the axis points to, when given by `axis_to`.
    pub axis_to: Option<String>,
    /// Second axis of a universal joint, unit.
    pub axis2: Option<Unit<Vector3<f64>>>,
    /// Side.
    pub side: Side,
}

/// A point on a link.
#[derive(Debug, Clone, PartialEq)]
pub struct Mount {
    /// Link.
    pub link: String,
    /// Hardpoint name.
    pub point: String,
    /// Position, m.
    pub position_m: Point3<f64>,
}

/// A spring between two mounts.
#[derive(Debug, Clone, PartialEq)]
pub struct Spring {
    /// Name.
    pub name: String,
    /// One end.
    pub from: Mount,
    /// Other end.
    pub to: Mount,
    /// Rate, N/m (None: to be sized).
    pub rate_n_per_m: Option<f64>,
    /// Free length, m.
    pub free_length_m: Option<f64>,
    /// Preload, N.
    pub preload_n: Option<f64>,
    /// Design velocity ratio wheel/spring (until kinematics computes it).
    pub velocity_ratio: Option<f64>,
    /// Side.
    pub side: Side,
}

impl Spring {
    /// Mount-to-mount length at the design position, m.
    pub fn design_length_m(&self) -> f64 {
        (self.to.position_m - self.from.position_m).norm()
    }
}

/// A damper between two mounts.
#[derive(Debug, Clone, PartialEq)]
pub struct Damper {
    /// Name.
    pub name: String,
    /// One end.
    pub from: Mount,
    /// Other end.
    pub to: Mount,
    /// Damping coefficient, N·s/m.
    pub c_n_s_per_m: Option<f64>,
    /// Target damping ratio.
    pub damping_ratio: Option<f64>,
    /// Side.
    pub side: Side,
}

/// A wheel spinning on a link.
#[derive(Debug, Clone, PartialEq)]
pub struct Wheel {
    /// Name.
    pub name: String,
    /// Carrier link.
    pub link: String,
    /// Hardpoint name of the centre.
    pub center: String,
    /// Centre, m.
    pub center_m: Point3<f64>,
    /// Spin axis, unit.
    pub spin_axis: Unit<Vector3<f64>>,
    /// Outer radius, m.
    pub radius_m: f64,
    /// Crown radius, m (0 = knife edge).
    pub crown_radius_m: f64,
    /// Tire set name.
    pub tire: String,
    /// Spinning mass, kg.
    pub mass_kg: f64,
    /// Axial moment of inertia, kg·m².
    pub axial_inertia_kgm2: f64,
    /// Diametral moment of inertia, kg·m².
    pub diametral_inertia_kgm2: f64,
    /// Side.
    pub side: Side,
}

impl Wheel {
    /// Lowest point of the tire on a flat road `z = 0` given the wheel pose
    /// in the design position: the centre moved by `r − ρ` down the wheel
    /// plane and by `ρ` straight down (toroidal tire, crown radius ρ).
    pub fn design_contact_m(&self) -> Point3<f64> {
        let a = self.spin_axis.into_inner();
        let down = -Vector3::z();
        let in_plane = down - a * down.dot(&a);
        let n = in_plane.norm();
        // The validator rejects spin axes that are vertical, so n > 0.
        let in_plane = if n > 0.0 { in_plane / n } else { down };
        self.center_m
            + in_plane * (self.radius_m - self.crown_radius_m)
            + down * self.crown_radius_m
    }
}

/// Steering definition.
#[derive(Debug, Clone, PartialEq)]
pub struct Steering {
    /// Joint of the steering input (revolute handlebar or prismatic rack).
    pub joint: String,
    /// Lock angle each way, rad (revolute); 0 for a rack.
    pub lock_rad: f64,
    /// Rack travel each way, m (prismatic steering joint).
    pub rack_lock_m: Option<f64>,
    /// Half grip width, m.
    pub handlebar_half_width_m: Option<f64>,
}

/// Joint motion limit (SI: rad for revolute, m for prismatic).
#[derive(Debug, Clone, PartialEq)]
pub struct Limit {
    /// Joint.
    pub joint: String,
    /// Lower bound.
    pub min: f64,
    /// Upper bound.
    pub max: f64,
    /// Reason.
    pub reason: String,
}

/// A centring spring-damper on a joint, about its design position.
#[derive(Debug, Clone, PartialEq)]
pub struct Bushing {
    /// Joint.
    pub joint: String,
    /// Rate, N·m/rad (N/m for a prismatic joint).
    pub rate: f64,
    /// Damping, N·m·s/rad (N·s/m).
    pub damping: f64,
    /// Reason.
    pub reason: String,
}

/// A part: mass properties fixed to a link.
#[derive(Debug, Clone, PartialEq)]
pub struct Part {
    /// Name (with `_l`/`_r` when mirrored).
    pub name: String,
    /// Kind.
    pub kind: PartKind,
    /// Link.
    pub link: String,
    /// Role of the link (`None` for the body).
    pub link_role: Option<LinkRole>,
    /// Section of the link (`None` for the body).
    pub section: Option<SectionId>,
    /// Mass, kg.
    pub mass_kg: f64,
    /// Centre of mass, m.
    pub com_m: Point3<f64>,
    /// Inertia tensor about the centre of mass, vehicle axes, kg·m².
    pub inertia_kgm2: Matrix3<f64>,
    /// Sprung fraction, resolved (explicit or from the link role).
    pub sprung_fraction: f64,
    /// Stature, m.
    pub height_m: Option<f64>,
    /// Collision shape, design-position coordinates (m).
    pub collision: Option<Collision>,
}

/// A collision shape of a part (SI, design position).
#[derive(Debug, Clone, PartialEq)]
pub enum Collision {
    /// Axis-aligned box centred on the part's centre of mass.
    Box {
        /// Centre.
        center: Point3<f64>,
        /// Half extents.
        half_extents: [f64; 3],
    },
    /// Capsule.
    Capsule {
        /// One end.
        a: Point3<f64>,
        /// Other end.
        b: Point3<f64>,
        /// Radius.
        radius: f64,
    },
    /// Convex hull.
    Hull(Vec<Point3<f64>>),
}

/// A clearance requirement between two parts.
#[derive(Debug, Clone, PartialEq)]
pub struct Clearance {
    /// The parts.
    pub parts: [String; 2],
    /// Required gap, m.
    pub min_m: f64,
}

/// A tire parameter set.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Tire {
    /// Model.
    pub model: TireModel,
    /// Cornering stiffness per unit load, 1/rad.
    pub cornering_stiffness_per_rad: Option<f64>,
    /// Camber stiffness per unit load, 1/rad.
    pub camber_stiffness_per_rad: Option<f64>,
    /// Relaxation length, m.
    pub relaxation_length_m: Option<f64>,
    /// Radial stiffness, N/m.
    pub radial_stiffness_n_per_m: Option<f64>,
    /// Radial damping, N·s/m.
    pub radial_damping_n_s_per_m: Option<f64>,
    /// Longitudinal slip stiffness per unit load (linear).
    pub longitudinal_stiffness: Option<f64>,
    /// Pneumatic trail, m (linear).
    pub pneumatic_trail_m: Option<f64>,
    /// Coefficient file of a `magic_formula` tire (resolved against the
    /// vehicle file's directory).
    pub parameters: Option<std::path::PathBuf>,
}

impl Vehicle {
    /// Both sections, front first.
    pub fn sections(&self) -> [&Section; 2] {
        [&self.front, &self.rear]
    }

    /// All wheels, front first.
    pub fn wheels(&self) -> impl Iterator<Item = (&Section, &Wheel)> {
        self.sections()
            .into_iter()
            .flat_map(|s| s.wheels.iter().map(move |w| (s, w)))
    }

    /// Total mass of parts and wheels, kg.
    pub fn total_mass_kg(&self) -> f64 {
        self.parts.iter().map(|p| p.mass_kg).sum::<f64>()
            + self.wheels().map(|(_, w)| w.mass_kg).sum::<f64>()
    }
}

/// Default sprung fraction of a part fixed to a link of this role: 1 for the
/// body and the steering system carried by it, 0 for wheel carriers, ½ for
/// links between body and wheel (arms, tie rods, shock parts, co-link) — the
/// usual half-mass rule.
pub fn default_sprung_fraction(role: Option<LinkRole>) -> f64 {
    match role {
        None | Some(LinkRole::SteeringHandle) | Some(LinkRole::SteeringLink) => 1.0,
        Some(LinkRole::WheelCarrier) => 0.0,
        Some(_) => 0.5,
    }
}

/// Reads, parses and validates a vehicle file.
pub fn load(path: &Path) -> Result<Vehicle, SpecError> {
    let bytes = std::fs::read(path).map_err(|e| SpecError::io(path, &e))?;
    let text = String::from_utf8(bytes)
        .map_err(|e| SpecError::utf8(path, e.as_bytes(), e.utf8_error()))?;
    parse_str(&text, path)
}

/// Parses and validates vehicle-file text; `path` is used in messages only.
pub fn parse_str(text: &str, path: &Path) -> Result<Vehicle, SpecError> {
    validate::parse_and_validate(text, path).map_err(|problems| SpecError {
        file: path.to_path_buf(),
        source_text: Arc::new(text.to_string()),
        problems,
    })
}
