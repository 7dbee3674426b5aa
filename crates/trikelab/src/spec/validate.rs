//! Validation and conversion of [`raw`](super::raw) structs into a
//! [`Vehicle`]: unit conversion (mm → m, deg → rad, N/mm → N/m), mirroring of
//! left-side entities, resolution of every name, range checks and the
//! geometric checks that make a mechanism or body impossible. All problems are
//! collected; none stops the others from being found.

use super::error::{KeyPath, Problem, ProblemKind, key_span_of, line_col, span_of, toml_problem};
use super::raw::*;
use super::*;
use std::collections::{BTreeMap, BTreeSet};
use toml::de::DeTable;

const MM: f64 = 1e-3;
/// Joint centres closer than this are coincident (0.1 mm).
const COINCIDENT_M: f64 = 1e-4;
/// Design-position contact points must lie within this of the road (1 mm).
const ROAD_TOL_M: f64 = 1e-3;

pub(super) fn parse_and_validate(text: &str, path: &Path) -> Result<Vehicle, Vec<Problem>> {
    let (doc, syntax) = DeTable::parse_recoverable(text);
    let doc = doc.get_ref();
    if !syntax.is_empty() {
        let mut out: Vec<Problem> = syntax
            .iter()
            .map(|e| toml_problem(text, doc, e, ProblemKind::Syntax, None))
            .collect();
        out.sort_by_key(|p| p.span.as_ref().map_or(0, |s| s.start));
        return Err(out);
    }
    let raw: RawFile = match toml::from_str(text) {
        Ok(r) => r,
        Err(e) => {
            let msg = e.message().trim().to_string();
            let hint = if msg.starts_with("unknown field") {
                Some(
                    "check the spelling; every key of each table is listed in docs/schema.md"
                        .to_string(),
                )
            } else if msg.starts_with("missing field") {
                Some("this key is required; see docs/schema.md".to_string())
            } else if msg.starts_with("invalid type") {
                Some(
                    "lengths are numbers in mm, angles in deg, masses in kg (see docs/schema.md)"
                        .to_string(),
                )
            } else {
                None
            };
            return Err(vec![toml_problem(text, doc, &e, ProblemKind::Schema, hint)]);
        }
    };
    let mut v = Validator {
        doc,
        text,
        file: path,
        problems: Vec::new(),
    };
    let vehicle = v.vehicle(&raw);
    if v.problems.is_empty() {
        // The mobility rule needs a fully valid vehicle (every name
        // resolved), so it runs last.
        for (sec, raw_sec) in [(&vehicle.front, &raw.front), (&vehicle.rear, &raw.rear)] {
            for m in crate::kin::mobility_check(sec) {
                let path = mobility_path(sec.id.key(), raw_sec, &m.at);
                v.err_hint(
                    ProblemKind::Geometry,
                    path,
                    m.message,
                    "the numeric mobility (rank of the closure Jacobian at the design position) must match the roles: see \"Mobility\" in docs/schema.md",
                );
            }
        }
    }
    if v.problems.is_empty() {
        Ok(vehicle)
    } else {
        let mut p = v.problems;
        p.sort_by_key(|p| p.span.as_ref().map_or(usize::MAX, |s| s.start));
        // A mirrored entry reports the same problem for both sides once.
        p.dedup_by(|a, b| a.path == b.path && a.message == b.message);
        Err(p)
    }
}

/// Largest tilt of a revolute steering axis from vertical, deg.
const MAX_STEER_AXIS_TILT_DEG: f64 = 60.0;

/// The plausibility bound of a file number by its unit, and what such a
/// number is (docs/schema.md, "Plausibility"): beyond it no road vehicle
/// exists and the arithmetic of the analyses overflows.
fn plausible_bound(unit: &str) -> Option<(f64, &'static str)> {
    Some(match unit {
        "mm" => (1e5, "length or coordinate (100 m)"),
        "kg" => (1e4, "mass (10 t)"),
        "kg·m²" => (1e4, "moment of inertia"),
        "N" => (1e7, "force"),
        "N/mm" => (1e6, "stiffness"),
        "N·s/mm" => (1e6, "damping coefficient"),
        "m/s²" => (1e3, "acceleration"),
        "1/rad" | "1" => (1e3, "tire coefficient"),
        "deg" => (3600.0, "angle"),
        "" => (1e3, "ratio"),
        _ => return None,
    })
}

/// The key path of a mobility problem's entity: a mirrored name `x_l` or
/// `x_r` is the raw entry `x`.
fn mobility_path(key: &str, raw: &super::raw::RawSection, at: &crate::kin::MobilityAt) -> KeyPath {
    use crate::kin::MobilityAt;
    let base = KeyPath::root().key(key);
    let same = |raw_name: &str, name: &str| {
        raw_name == name
            || name
                .strip_suffix("_l")
                .or_else(|| name.strip_suffix("_r"))
                .is_some_and(|n| n == raw_name)
    };
    match at {
        MobilityAt::Steering => base.key("steering").key("joint"),
        MobilityAt::Wheel(n) => match raw.wheels.iter().position(|w| same(&w.name, n)) {
            Some(i) => base.key("wheels").index(i),
            None => base,
        },
        MobilityAt::Joint(n) => match raw.joints.iter().position(|j| same(&j.name, n)) {
            Some(i) => base.key("joints").index(i),
            None => base,
        },
        MobilityAt::Link(n) => match raw.links.keys().find(|l| same(l, n)) {
            Some(l) => base.key("links").key(l),
            None => base,
        },
        MobilityAt::Section => base,
    }
}

#[derive(Clone, Copy)]
enum Rule {
    Finite,
    Positive,
    NonNegative,
}

struct Validator<'a, 'i> {
    doc: &'a DeTable<'i>,
    text: &'a str,
    /// The vehicle file (relative references resolve against its
    /// directory).
    file: &'a std::path::Path,
    problems: Vec<Problem>,
}

/// Registry of link names across the vehicle.
struct Links {
    /// Concrete name → (role, section); the body has no role.
    concrete: BTreeMap<String, (Option<LinkRole>, Option<SectionId>)>,
    /// Base names of mirrored links.
    mirrored: BTreeSet<String>,
}

fn mirror_vec(v: [f64; 3], side: Side) -> [f64; 3] {
    match side {
        Side::Right => [v[0], -v[1], v[2]],
        _ => v,
    }
}

fn sides(mirror: bool) -> &'static [Side] {
    if mirror {
        &[Side::Left, Side::Right]
    } else {
        &[Side::Single]
    }
}

impl Validator<'_, '_> {
    fn push(
        &mut self,
        kind: ProblemKind,
        path: KeyPath,
        message: String,
        hint: Option<String>,
        key: bool,
    ) {
        let span = if key {
            key_span_of(self.doc, &path).or_else(|| span_of(self.doc, &path))
        } else {
            span_of(self.doc, &path)
        };
        let (line, col) = span
            .as_ref()
            .map_or((0, 0), |s| line_col(self.text, s.start));
        self.problems.push(Problem {
            kind,
            path,
            message,
            hint,
            span,
            line,
            col,
        });
    }

    fn err(&mut self, kind: ProblemKind, path: KeyPath, message: impl Into<String>) {
        self.push(kind, path, message.into(), None, false);
    }

    /// The joint `name` of a section's `joints` for an entry at `p` of
    /// `what` (`limits`, `bushings`), which apply to revolute and prismatic
    /// joints only; `None` (the problem recorded) for an unknown joint or
    /// another kind.
    fn revolute_or_prismatic<'j>(
        &mut self,
        joints: &'j [Joint],
        name: &str,
        p: &KeyPath,
        what: &str,
    ) -> Option<&'j Joint> {
        let Some(j) = joints.iter().find(|j| j.name == name) else {
            self.err(
                ProblemKind::Reference,
                p.key("joint"),
                format!("unknown joint `{name}`"),
            );
            return None;
        };
        if matches!(j.kind, JointKind::Revolute | JointKind::Prismatic) {
            return Some(j);
        }
        self.err(
            ProblemKind::Value,
            p.key("joint"),
            format!(
                "{what} apply to revolute and prismatic joints; `{}` is {}",
                j.name, j.kind
            ),
        );
        None
    }

    fn err_hint(
        &mut self,
        kind: ProblemKind,
        path: KeyPath,
        message: impl Into<String>,
        hint: impl Into<String>,
    ) {
        self.push(kind, path, message.into(), Some(hint.into()), false);
    }

    fn num(&mut self, path: &KeyPath, x: f64, rule: Rule, unit: &str) -> f64 {
        if !x.is_finite() {
            self.err_hint(
                ProblemKind::Value,
                path.clone(),
                format!("{x} is not a finite number"),
                format!("give a finite value in {unit}"),
            );
            return 0.0;
        }
        if let Some((bound, what)) = plausible_bound(unit)
            && x.abs() > bound
        {
            self.err_hint(
                ProblemKind::Value,
                path.clone(),
                format!("{x:e} {unit} is not a plausible {what}: its magnitude must not exceed {bound:e} {unit}"),
                "see the plausibility rules in docs/schema.md; a number this large is a typo or a unit slip",
            );
            return x;
        }
        match rule {
            Rule::Positive if x <= 0.0 => self.err(
                ProblemKind::Value,
                path.clone(),
                format!("must be positive, got {x} {unit}"),
            ),
            Rule::NonNegative if x < 0.0 => self.err(
                ProblemKind::Value,
                path.clone(),
                format!("must not be negative, got {x} {unit}"),
            ),
            _ => {}
        }
        x
    }

    fn opt(&mut self, path: &KeyPath, x: Option<f64>, rule: Rule, unit: &str) -> Option<f64> {
        x.map(|x| self.num(path, x, rule, unit))
    }

    fn vec3(&mut self, path: &KeyPath, v: [f64; 3], unit: &str) -> [f64; 3] {
        for (i, x) in v.iter().enumerate() {
            self.num(&path.index(i), *x, Rule::Finite, unit);
        }
        v
    }

    fn direction(&mut self, path: &KeyPath, v: [f64; 3], side: Side) -> Option<Unit<Vector3<f64>>> {
        let v = self.vec3(path, v, "(direction)");
        let m = mirror_vec(v, side);
        let vec = Vector3::new(m[0], m[1], m[2]);
        // Scaled by the largest component before normalising, so that a
        // direction such as [1, 0, 1e300] is the z axis rather than a norm
        // that overflows to infinity and a zero "unit" vector (issue 18).
        let scale = vec.amax();
        if !vec.iter().all(|x| x.is_finite()) {
            return None; // reported as non-finite already
        }
        if scale <= 0.0 {
            self.err(ProblemKind::Geometry, path.clone(), "axis has zero length");
            return None;
        }
        let unit = Unit::new_normalize(vec / scale);
        if !unit.iter().all(|x| x.is_finite()) {
            self.err(ProblemKind::Geometry, path.clone(), "axis has no direction");
            return None;
        }
        Some(unit)
    }

    fn vehicle(&mut self, raw: &RawFile) -> Vehicle {
        let root = KeyPath::root();
        if raw.schema != SCHEMA_VERSION {
            self.err_hint(
                ProblemKind::Value,
                root.key("schema"),
                format!("schema version {} is not supported", raw.schema),
                format!("this build reads schema = {SCHEMA_VERSION}"),
            );
        }
        let meta = root.key("vehicle");
        if raw.vehicle.name.trim().is_empty() {
            self.err(
                ProblemKind::Value,
                meta.key("name"),
                "vehicle name is empty",
            );
        }
        let gravity = match raw.vehicle.gravity_mps2 {
            Some(g) => self.num(&meta.key("gravity_mps2"), g, Rule::Positive, "m/s²"),
            None => 9.81,
        };
        let tires = self.tires(&raw.tires);

        // Links of both sections first: parts, joints and wheels refer to them.
        let mut links = Links {
            concrete: BTreeMap::new(),
            mirrored: BTreeSet::new(),
        };
        links.concrete.insert(BODY.to_string(), (None, None));
        let mut section_links = Vec::new();
        for (id, sec) in [(SectionId::Front, &raw.front), (SectionId::Rear, &raw.rear)] {
            section_links.push(self.links(id, sec, &mut links));
        }
        let mut joint_names = BTreeSet::new();
        let mut sections = Vec::new();
        for ((id, sec), sl) in [(SectionId::Front, &raw.front), (SectionId::Rear, &raw.rear)]
            .into_iter()
            .zip(section_links)
        {
            sections.push(self.section(id, sec, sl, &links, &tires, &mut joint_names));
        }
        let rear = sections
            .pop()
            .unwrap_or_else(|| empty_section(SectionId::Rear));
        let front = sections
            .pop()
            .unwrap_or_else(|| empty_section(SectionId::Front));

        let (nf, nr) = (front.wheels.len(), rear.wheels.len());
        let (want_f, want_r, layout_name) = match raw.vehicle.layout {
            Layout::TwoFrontOneRear => (2, 1, "2f1r"),
            Layout::SingleTrack => (1, 1, "1f1r"),
            Layout::Corner => (1, 0, "corner"),
        };
        if nf != want_f || nr != want_r {
            self.err_hint(
                ProblemKind::Value,
                meta.key("layout"),
                format!("layout \"{layout_name}\" needs {want_f} front and {want_r} rear wheel(s); the file has {nf} front and {nr} rear"),
                "a mirrored [[front.wheels]] entry counts as two wheels",
            );
        }
        let parts = self.parts(&raw.parts, &links);
        let clearances = self.clearances(&raw.clearances, &parts);
        Vehicle {
            name: raw.vehicle.name.clone(),
            description: raw.vehicle.description.clone(),
            layout: raw.vehicle.layout,
            gravity_mps2: gravity,
            parts,
            front,
            rear,
            tires,
            clearances,
        }
    }

    fn clearances(&mut self, raw: &[RawClearance], parts: &[Part]) -> Vec<Clearance> {
        let mut out = Vec::new();
        for (i, c) in raw.iter().enumerate() {
            let p = KeyPath::root().key("clearances").index(i);
            let min = self.num(&p.key("min_mm"), c.min_mm, Rule::NonNegative, "mm");
            let mut ok = true;
            for (k, name) in c.parts.iter().enumerate() {
                match parts.iter().find(|x| &x.name == name) {
                    None => {
                        let known: Vec<&str> = parts.iter().map(|x| x.name.as_str()).collect();
                        self.err_hint(
                            ProblemKind::Reference,
                            p.key("parts").index(k),
                            format!("unknown part `{name}`"),
                            format!("parts: {}", known.join(", ")),
                        );
                        ok = false;
                    }
                    Some(x) if x.collision.is_none() => {
                        self.err_hint(
                            ProblemKind::Reference,
                            p.key("parts").index(k),
                            format!("part `{name}` has no collision shape"),
                            "give the part `collision = { kind = \"box\" | \"capsule\" | \"hull\", ... }`",
                        );
                        ok = false;
                    }
                    Some(_) => {}
                }
            }
            if c.parts[0] == c.parts[1] {
                self.err(
                    ProblemKind::Reference,
                    p.key("parts"),
                    "a clearance needs two different parts",
                );
                ok = false;
            }
            if ok {
                out.push(Clearance {
                    parts: c.parts.clone(),
                    min_m: min * MM,
                });
            }
        }
        out
    }

    fn collision(
        &mut self,
        p: &KeyPath,
        c: &RawCollision,
        com: [f64; 3],
        side: Side,
    ) -> Option<Collision> {
        let pt = |v: [f64; 3]| {
            let m = mirror_vec(v, side);
            Point3::new(m[0] * MM, m[1] * MM, m[2] * MM)
        };
        let extra = |this: &mut Self, key: &str, present: bool| {
            if present {
                this.err(
                    ProblemKind::Schema,
                    p.key(key),
                    format!("`{key}` does not apply to this collision kind"),
                );
            }
        };
        match c.kind {
            CollisionKind::Box => {
                extra(self, "from_mm", c.from_mm.is_some());
                extra(self, "to_mm", c.to_mm.is_some());
                extra(self, "radius_mm", c.radius_mm.is_some());
                extra(self, "points_mm", c.points_mm.is_some());
                let Some(sz) = c.size_mm else {
                    self.err(
                        ProblemKind::Schema,
                        p.clone(),
                        "a box needs `size_mm = [lx, ly, lz]`",
                    );
                    return None;
                };
                let mut h = [0.0; 3];
                for k in 0..3 {
                    h[k] = self.num(&p.key("size_mm").index(k), sz[k], Rule::Positive, "mm") * MM
                        / 2.0;
                }
                Some(Collision::Box {
                    center: pt(com),
                    half_extents: h,
                })
            }
            CollisionKind::Capsule => {
                extra(self, "size_mm", c.size_mm.is_some());
                extra(self, "points_mm", c.points_mm.is_some());
                let (Some(a), Some(b), Some(r)) = (c.from_mm, c.to_mm, c.radius_mm) else {
                    self.err(
                        ProblemKind::Schema,
                        p.clone(),
                        "a capsule needs `from_mm`, `to_mm` and `radius_mm`",
                    );
                    return None;
                };
                let a = self.vec3(&p.key("from_mm"), a, "mm");
                let b = self.vec3(&p.key("to_mm"), b, "mm");
                let r = self.num(&p.key("radius_mm"), r, Rule::Positive, "mm");
                Some(Collision::Capsule {
                    a: pt(a),
                    b: pt(b),
                    radius: r * MM,
                })
            }
            CollisionKind::Hull => {
                extra(self, "size_mm", c.size_mm.is_some());
                extra(self, "from_mm", c.from_mm.is_some());
                extra(self, "to_mm", c.to_mm.is_some());
                extra(self, "radius_mm", c.radius_mm.is_some());
                let pts = c.points_mm.clone().unwrap_or_default();
                if pts.len() < 4 {
                    self.err(
                        ProblemKind::Geometry,
                        p.key("points_mm"),
                        format!("a hull needs at least 4 points, got {}", pts.len()),
                    );
                    return None;
                }
                let v: Vec<Point3<f64>> = pts
                    .iter()
                    .enumerate()
                    .map(|(k, q)| pt(self.vec3(&p.key("points_mm").index(k), *q, "mm")))
                    .collect();
                Some(Collision::Hull(v))
            }
        }
    }

    fn tires(&mut self, raw: &BTreeMap<String, RawTire>) -> BTreeMap<String, Tire> {
        let mut out = BTreeMap::new();
        for (name, t) in raw {
            let p = KeyPath::root().key("tires").key(name);
            let cs = self.opt(
                &p.key("cornering_stiffness_per_rad"),
                t.cornering_stiffness_per_rad,
                Rule::Positive,
                "1/rad",
            );
            let cc = self.opt(
                &p.key("camber_stiffness_per_rad"),
                t.camber_stiffness_per_rad,
                Rule::NonNegative,
                "1/rad",
            );
            let rl = self.opt(
                &p.key("relaxation_length_mm"),
                t.relaxation_length_mm,
                Rule::Positive,
                "mm",
            );
            let kr = self.opt(
                &p.key("radial_stiffness_n_per_mm"),
                t.radial_stiffness_n_per_mm,
                Rule::Positive,
                "N/mm",
            );
            if t.model == TireModel::Linear {
                for (k, v) in [
                    ("cornering_stiffness_per_rad", cs),
                    ("camber_stiffness_per_rad", cc),
                ] {
                    if v.is_none() {
                        self.err_hint(
                            ProblemKind::Schema,
                            p.clone(),
                            format!("a linear tire needs `{k}`"),
                            "coefficients are per unit vertical load, 1/rad",
                        );
                    }
                }
            }
            let cr = self.opt(
                &p.key("radial_damping_n_s_per_mm"),
                t.radial_damping_n_s_per_mm,
                Rule::NonNegative,
                "N·s/mm",
            );
            let kl = self.opt(
                &p.key("longitudinal_stiffness"),
                t.longitudinal_stiffness,
                Rule::Positive,
                "1",
            );
            let tp = self.opt(
                &p.key("pneumatic_trail_mm"),
                t.pneumatic_trail_mm,
                Rule::NonNegative,
                "mm",
            );
            let mut parameters = None;
            match (t.model, &t.parameters) {
                (TireModel::MagicFormula, None) => self.err_hint(
                    ProblemKind::Schema,
                    p.clone(),
                    "a magic_formula tire needs `parameters`",
                    "the path of a coefficient file, e.g. \"../tires/evangelou_120_70_zr17.toml\" (relative to this file)",
                ),
                (TireModel::MagicFormula, Some(f)) => {
                    let base = self.file.parent().unwrap_or(std::path::Path::new("."));
                    let full = base.join(f);
                    if full.is_file() {
                        parameters = Some(full);
                    } else {
                        self.err_hint(
                            ProblemKind::Reference,
                            p.key("parameters"),
                            format!("tire coefficient file `{}` not found", full.display()),
                            "paths are relative to the vehicle file; the shipped sets are in configs/tires/",
                        );
                    }
                }
                (_, Some(_)) => self.err_hint(
                    ProblemKind::Schema,
                    p.key("parameters"),
                    "`parameters` belongs to a magic_formula tire",
                    "set `model = \"magic_formula\"` or remove the key",
                ),
                _ => {}
            }
            out.insert(
                name.clone(),
                Tire {
                    model: t.model,
                    cornering_stiffness_per_rad: cs,
                    camber_stiffness_per_rad: cc,
                    relaxation_length_m: rl.map(|x| x * MM),
                    radial_stiffness_n_per_m: kr.map(|x| x * 1e3),
                    radial_damping_n_s_per_m: cr.map(|x| x * 1e3),
                    longitudinal_stiffness: kl,
                    pneumatic_trail_m: tp.map(|x| x * MM),
                    parameters,
                },
            );
        }
        out
    }

    fn links(&mut self, id: SectionId, sec: &RawSection, reg: &mut Links) -> Vec<Link> {
        let base = KeyPath::root().key(id.key()).key("links");
        let mut out = Vec::new();
        for (name, l) in &sec.links {
            let p = base.key(name);
            if name == BODY {
                self.push(
                    ProblemKind::Reference,
                    p.clone(),
                    format!("`{BODY}` is the implicit ground link and cannot be declared"),
                    Some("remove this table; joints refer to the body as \"body\"".into()),
                    true,
                );
                continue;
            }
            if l.mirror {
                reg.mirrored.insert(name.clone());
            }
            for &side in sides(l.mirror) {
                let full = format!("{name}{}", side.suffix());
                if reg.concrete.contains_key(&full) {
                    self.push(
                        ProblemKind::Reference,
                        p.clone(),
                        format!("duplicate link name `{full}`"),
                        Some("link names are unique across [front] and [rear], mirrored ones with their _l/_r suffix".into()),
                        true,
                    );
                    continue;
                }
                reg.concrete.insert(full.clone(), (Some(l.role), Some(id)));
                out.push(Link {
                    name: full,
                    role: l.role,
                    side,
                });
            }
        }
        out
    }

    /// Resolves a link reference made from an entity on `side`.
    fn link_ref(&mut self, path: &KeyPath, name: &str, side: Side, reg: &Links) -> Option<String> {
        if reg.mirrored.contains(name) {
            if side == Side::Single {
                self.err_hint(
                    ProblemKind::Reference,
                    path.clone(),
                    format!("link `{name}` is mirrored: name a side"),
                    format!("write `{name}_l` or `{name}_r`, or set `mirror = true` on this entry"),
                );
                return None;
            }
            return Some(format!("{name}{}", side.suffix()));
        }
        if reg.concrete.contains_key(name) {
            return Some(name.to_string());
        }
        let known: Vec<&str> = reg.concrete.keys().map(String::as_str).collect();
        self.err_hint(
            ProblemKind::Reference,
            path.clone(),
            format!("unknown link `{name}`"),
            format!("known links: {}", known.join(", ")),
        );
        None
    }

    /// Resolves a hardpoint reference made from an entity on `side`.
    fn point_ref(
        &mut self,
        path: &KeyPath,
        name: &str,
        side: Side,
        points: &BTreeMap<String, Point3<f64>>,
        mirrored: &BTreeSet<String>,
        section: SectionId,
    ) -> Option<(String, Point3<f64>)> {
        let full = if mirrored.contains(name) {
            if side == Side::Single {
                self.err_hint(
                    ProblemKind::Reference,
                    path.clone(),
                    format!("hardpoint `{name}` is mirrored: name a side"),
                    format!("write `{name}_l` or `{name}_r`, or set `mirror = true` on this entry"),
                );
                return None;
            }
            format!("{name}{}", side.suffix())
        } else {
            name.to_string()
        };
        match points.get(&full) {
            Some(p) => Some((full, *p)),
            None => {
                self.err_hint(
                    ProblemKind::Reference,
                    path.clone(),
                    format!(
                        "unknown hardpoint `{name}` in [{}.hardpoints]",
                        section.key()
                    ),
                    "hardpoints are referred to by their key in the same section",
                );
                None
            }
        }
    }

    fn section(
        &mut self,
        id: SectionId,
        sec: &RawSection,
        links: Vec<Link>,
        reg: &Links,
        tires: &BTreeMap<String, Tire>,
        joint_names: &mut BTreeSet<String>,
    ) -> Section {
        let base = KeyPath::root().key(id.key());
        // Hardpoints.
        let mut points = BTreeMap::new();
        let mut mirrored = BTreeSet::new();
        for (name, rp) in &sec.hardpoints {
            let p = base.key("hardpoints").key(name);
            let (xyz, mirror) = rp.parts();
            let xyz = self.vec3(&p, xyz, "mm");
            if mirror {
                mirrored.insert(name.clone());
                if xyz[1].is_nan() || xyz[1] <= 0.0 {
                    self.err_hint(
                        ProblemKind::Geometry,
                        p.clone(),
                        format!("mirrored hardpoint has y = {} mm", xyz[1]),
                        "mirrored hardpoints are given on the left side, y > 0 (ISO 8855: y points left)",
                    );
                }
            }
            for &side in sides(mirror) {
                let full = format!("{name}{}", side.suffix());
                let m = mirror_vec(xyz, side);
                if points.contains_key(&full) || (mirror && sec.hardpoints.contains_key(&full)) {
                    self.push(
                        ProblemKind::Reference,
                        p.clone(),
                        format!("duplicate hardpoint `{full}`"),
                        Some("a mirrored hardpoint `x` defines `x_l` and `x_r`".into()),
                        true,
                    );
                    continue;
                }
                points.insert(full, Point3::new(m[0] * MM, m[1] * MM, m[2] * MM));
            }
        }
        let link_names: BTreeSet<String> = links.iter().map(|l| l.name.clone()).collect();

        // Joints.
        let problems_before_joints = self.problems.len();
        let mut joints = Vec::new();
        for (i, j) in sec.joints.iter().enumerate() {
            let p = base.key("joints").index(i);
            let kind = match j.kind {
                RawJointKind::Revolute => JointKind::Revolute,
                RawJointKind::Spherical => JointKind::Spherical,
                RawJointKind::Prismatic => JointKind::Prismatic,
                RawJointKind::Universal => JointKind::Universal,
                RawJointKind::Cylindrical => JointKind::Cylindrical,
            };
            let needs_axis = !matches!(kind, JointKind::Spherical);
            if !needs_axis && (j.axis.is_some() || j.axis_to.is_some() || j.axis2.is_some()) {
                self.err(
                    ProblemKind::Schema,
                    p.clone(),
                    format!("joint `{}`: a spherical joint has no axis", j.name),
                );
            }
            if needs_axis && j.axis.is_some() == j.axis_to.is_some() {
                self.err_hint(
                    ProblemKind::Schema,
                    p.clone(),
                    format!("joint `{}` ({kind}) needs exactly one of `axis` and `axis_to`", j.name),
                    "axis = [x, y, z] gives a direction; axis_to = \"hardpoint\" the direction from `at` to that point",
                );
            }
            if kind == JointKind::Universal && j.axis2.is_none() {
                self.err(
                    ProblemKind::Schema,
                    p.clone(),
                    format!("joint `{}`: a universal joint needs `axis2`", j.name),
                );
            }
            if kind != JointKind::Universal && j.axis2.is_some() {
                self.err(
                    ProblemKind::Schema,
                    p.key("axis2"),
                    format!("joint `{}`: only universal joints take `axis2`", j.name),
                );
            }
            for &side in sides(j.mirror) {
                let name = format!("{}{}", j.name, side.suffix());
                if !joint_names.insert(name.clone()) {
                    self.err(
                        ProblemKind::Reference,
                        p.key("name"),
                        format!("duplicate joint name `{name}`"),
                    );
                }
                let a = self.link_ref(&p.key("links").index(0), &j.links[0], side, reg);
                let b = self.link_ref(&p.key("links").index(1), &j.links[1], side, reg);
                for (k, l) in [&a, &b].into_iter().enumerate() {
                    if let Some(l) = l
                        && l != BODY
                        && !link_names.contains(l)
                    {
                        self.err_hint(
                            ProblemKind::Reference,
                            p.key("links").index(k),
                            format!("link `{l}` belongs to the other section"),
                            "a joint joins the body or links of its own section",
                        );
                    }
                }
                if let (Some(a), Some(b)) = (&a, &b)
                    && a == b
                {
                    self.err(
                        ProblemKind::Geometry,
                        p.key("links"),
                        format!("joint `{name}` joins link `{a}` to itself"),
                    );
                }
                let at = self.point_ref(&p.key("at"), &j.at, side, &points, &mirrored, id);
                let mut axis = None;
                if let Some(ax) = j.axis {
                    axis = self.direction(&p.key("axis"), ax, side);
                }
                let mut axis_to_name = None;
                if let (Some(to), Some((_, at_p))) = (&j.axis_to, &at)
                    && let Some((to_name, to_p)) =
                        self.point_ref(&p.key("axis_to"), to, side, &points, &mirrored, id)
                {
                    axis_to_name = Some(to_name);
                    let d = to_p - at_p;
                    if d.norm() < COINCIDENT_M {
                        self.err(
                            ProblemKind::Geometry,
                            p.key("axis_to"),
                            format!(
                                "joint `{name}`: `axis_to` coincides with `at`, no axis direction"
                            ),
                        );
                    } else {
                        axis = Some(Unit::new_normalize(d));
                    }
                }
                let axis2 = j
                    .axis2
                    .and_then(|a2| self.direction(&p.key("axis2"), a2, side));
                if let (Some(a1), Some(a2)) = (axis, axis2)
                    && a1.cross(&a2).norm() < 1e-6
                {
                    self.err(
                        ProblemKind::Geometry,
                        p.key("axis2"),
                        format!("joint `{name}`: the two axes of a universal joint are parallel"),
                    );
                }
                if let (Some(a), Some(b), Some((at_name, loc))) = (a, b, at) {
                    joints.push(Joint {
                        name,
                        kind,
                        links: [a, b],
                        at: at_name,
                        location_m: loc,
                        axis,
                        axis_to: axis_to_name,
                        axis2,
                        side,
                    });
                }
            }
        }

        // Links must be joined, connected to the body, and not degenerate.
        // Skipped when a joint failed to resolve: its links would look loose.
        let joints_ok = self.problems.len() == problems_before_joints;
        for l in links.iter().filter(|_| joints_ok) {
            let on: Vec<&Joint> = joints
                .iter()
                .filter(|j| j.links.contains(&l.name))
                .collect();
            let lp = base
                .key("links")
                .key(l.name.strip_suffix(l.side.suffix()).unwrap_or(&l.name));
            if on.is_empty() {
                self.push(
                    ProblemKind::Geometry,
                    lp,
                    format!("link `{}` has no joint", l.name),
                    Some("every link is joined to the body or another link".into()),
                    true,
                );
                continue;
            }
            if on.len() >= 2 {
                let spread = on
                    .iter()
                    .flat_map(|a| on.iter().map(move |b| (a.location_m - b.location_m).norm()))
                    .fold(0.0_f64, f64::max);
                if spread < COINCIDENT_M {
                    let names: Vec<&str> = on.iter().map(|j| j.name.as_str()).collect();
                    self.push(
                        ProblemKind::Geometry,
                        lp,
                        format!("link `{}` is degenerate: its joints {} all sit at the same point", l.name, names.join(", ")),
                        Some("move one of the joint hardpoints; a link needs extent between its joints".into()),
                        true,
                    );
                }
            }
        }
        if joints_ok {
            let mut reached: BTreeSet<&str> = BTreeSet::from([BODY]);
            loop {
                let before = reached.len();
                for j in &joints {
                    let [a, b] = [j.links[0].as_str(), j.links[1].as_str()];
                    if reached.contains(a) || reached.contains(b) {
                        reached.insert(a);
                        reached.insert(b);
                    }
                }
                if reached.len() == before {
                    break;
                }
            }
            for l in &links {
                if !reached.contains(l.name.as_str()) {
                    let lp = base
                        .key("links")
                        .key(l.name.strip_suffix(l.side.suffix()).unwrap_or(&l.name));
                    self.push(
                        ProblemKind::Geometry,
                        lp,
                        format!(
                            "link `{}` is not connected to the body through joints",
                            l.name
                        ),
                        None,
                        true,
                    );
                }
            }
        }

        // Springs and dampers.
        let mut springs = Vec::new();
        for (i, s) in sec.springs.iter().enumerate() {
            let p = base.key("springs").index(i);
            let rate = self.opt(
                &p.key("rate_n_per_mm"),
                s.rate_n_per_mm,
                Rule::Positive,
                "N/mm",
            );
            let free = self.opt(
                &p.key("free_length_mm"),
                s.free_length_mm,
                Rule::Positive,
                "mm",
            );
            let pre = self.opt(&p.key("preload_n"), s.preload_n, Rule::NonNegative, "N");
            let vr = self.opt(
                &p.key("velocity_ratio"),
                s.velocity_ratio,
                Rule::Positive,
                "",
            );
            for &side in sides(s.mirror) {
                let ends = self.mounts(&p, &s.from, &s.to, side, reg, &points, &mirrored, id);
                if let Some((from, to)) = ends {
                    springs.push(Spring {
                        name: format!("{}{}", s.name, side.suffix()),
                        from,
                        to,
                        rate_n_per_m: rate.map(|k| k * 1e3),
                        free_length_m: free.map(|x| x * MM),
                        preload_n: pre,
                        velocity_ratio: vr,
                        side,
                    });
                }
            }
        }
        let mut dampers = Vec::new();
        for (i, d) in sec.dampers.iter().enumerate() {
            let p = base.key("dampers").index(i);
            let c = self.opt(
                &p.key("c_n_s_per_mm"),
                d.c_n_s_per_mm,
                Rule::Positive,
                "N·s/mm",
            );
            let z = self.opt(&p.key("damping_ratio"), d.damping_ratio, Rule::Positive, "");
            for &side in sides(d.mirror) {
                if let Some((from, to)) =
                    self.mounts(&p, &d.from, &d.to, side, reg, &points, &mirrored, id)
                {
                    dampers.push(Damper {
                        name: format!("{}{}", d.name, side.suffix()),
                        from,
                        to,
                        c_n_s_per_m: c.map(|c| c * 1e3),
                        damping_ratio: z,
                        side,
                    });
                }
            }
        }

        // Wheels.
        let mut wheels = Vec::new();
        for (i, w) in sec.wheels.iter().enumerate() {
            let p = base.key("wheels").index(i);
            let r = self.num(&p.key("radius_mm"), w.radius_mm, Rule::Positive, "mm");
            let rho = self.num(
                &p.key("crown_radius_mm"),
                w.crown_radius_mm,
                Rule::NonNegative,
                "mm",
            );
            if rho >= r && r > 0.0 {
                self.err(
                    ProblemKind::Geometry,
                    p.key("crown_radius_mm"),
                    format!("crown radius {rho} mm must be smaller than the wheel radius {r} mm"),
                );
            }
            let m = self.num(&p.key("mass_kg"), w.mass_kg, Rule::Positive, "kg");
            let ia = self.num(
                &p.key("inertia_kgm2").key("axial"),
                w.inertia_kgm2.axial,
                Rule::Positive,
                "kg·m²",
            );
            let id_ = self.num(
                &p.key("inertia_kgm2").key("diametral"),
                w.inertia_kgm2.diametral,
                Rule::Positive,
                "kg·m²",
            );
            if ia > 2.0 * id_ * (1.0 + 1e-9) {
                self.err_hint(
                    ProblemKind::Geometry,
                    p.key("inertia_kgm2"),
                    format!("axial inertia {ia} exceeds twice the diametral {id_}: no rigid body has these moments"),
                    "for any axisymmetric body I_axial ≤ 2 I_diametral (triangle inequality)",
                );
            }
            if !tires.contains_key(&w.tire) {
                let known: Vec<&str> = tires.keys().map(String::as_str).collect();
                self.err_hint(
                    ProblemKind::Reference,
                    p.key("tire"),
                    format!("unknown tire `{}`", w.tire),
                    format!("tire sets in [tires]: {}", known.join(", ")),
                );
            }
            for &side in sides(w.mirror) {
                let name = format!("{}{}", w.name, side.suffix());
                let link = self.link_ref(&p.key("link"), &w.link, side, reg);
                let center =
                    self.point_ref(&p.key("center"), &w.center, side, &points, &mirrored, id);
                let axis = self.direction(
                    &p.key("spin_axis"),
                    w.spin_axis.unwrap_or([0.0, 1.0, 0.0]),
                    side,
                );
                if let Some(a) = axis
                    && a.z.abs() > 0.9
                {
                    self.err(
                        ProblemKind::Geometry,
                        p.key("spin_axis"),
                        format!("wheel `{name}`: spin axis is nearly vertical"),
                    );
                }
                if let (Some(link), Some((cname, c)), Some(axis)) = (link, center, axis) {
                    let wheel = Wheel {
                        name: name.clone(),
                        link,
                        center: cname,
                        center_m: c,
                        spin_axis: axis,
                        radius_m: r * MM,
                        crown_radius_m: rho * MM,
                        tire: w.tire.clone(),
                        mass_kg: m,
                        axial_inertia_kgm2: ia,
                        diametral_inertia_kgm2: id_,
                        side,
                    };
                    let cz = wheel.design_contact_m().z;
                    if r > 0.0 && cz.abs() > ROAD_TOL_M {
                        self.err_hint(
                            ProblemKind::Geometry,
                            p.key("center"),
                            format!("wheel `{name}` does not touch the road in the design position: its lowest point is at z = {:.2} mm", cz / MM),
                            "the origin lies on the road plane; wheel centre z must equal the loaded radius",
                        );
                    }
                    wheels.push(wheel);
                }
            }
        }

        let stroke = self
            .opt(&base.key("stroke_mm"), sec.stroke_mm, Rule::Positive, "mm")
            .map(|s| s * MM);
        let steering = sec.steering.as_ref().map(|s| {
            let p = base.key("steering");
            let hw = self.opt(
                &p.key("handlebar_half_width_mm"),
                s.handlebar_half_width_mm,
                Rule::Positive,
                "mm",
            );
            let kind = joints.iter().find(|j| j.name == s.joint).map(|j| j.kind);
            // A handlebar turns about an axis near vertical: beyond
            // MAX_STEER_AXIS_TILT_DEG from vertical the wheels hardly steer
            // and the turning radius is unbounded (issue 18).
            if kind == Some(JointKind::Revolute)
                && let Some(axis) = joints
                    .iter()
                    .find(|j| j.name == s.joint)
                    .and_then(|j| j.axis)
            {
                let tilt = axis.z.abs().clamp(0.0, 1.0).acos().to_degrees();
                if tilt > MAX_STEER_AXIS_TILT_DEG {
                    self.err_hint(
                        ProblemKind::Geometry,
                        p.key("joint"),
                        format!(
                            "steering joint `{}`: its axis is {tilt:.1}° from vertical (at most {MAX_STEER_AXIS_TILT_DEG}°)",
                            s.joint
                        ),
                        "a steering column leans back by its caster (about 15–35°); check the joint's `axis` or `axis_to`",
                    );
                }
            }
            let (mut lock_rad, mut rack) = (0.0, None);
            match kind {
                Some(JointKind::Revolute) => {
                    if s.lock_mm.is_some() {
                        self.err(
                            ProblemKind::Schema,
                            p.key("lock_mm"),
                            format!("steering joint `{}` is revolute: give `lock_deg`", s.joint),
                        );
                    }
                    match s.lock_deg {
                        Some(l) => {
                            let lock = self.num(&p.key("lock_deg"), l, Rule::Positive, "deg");
                            if lock > 90.0 {
                                self.err(
                                    ProblemKind::Value,
                                    p.key("lock_deg"),
                                    format!("lock angle {lock}° exceeds 90°"),
                                );
                            }
                            lock_rad = lock.to_radians();
                        }
                        None => self.err(
                            ProblemKind::Schema,
                            p.clone(),
                            "a revolute steering joint needs `lock_deg`",
                        ),
                    }
                }
                Some(JointKind::Prismatic) => {
                    if s.lock_deg.is_some() {
                        self.err(
                            ProblemKind::Schema,
                            p.key("lock_deg"),
                            format!(
                                "steering joint `{}` is a rack (prismatic): give `lock_mm`",
                                s.joint
                            ),
                        );
                    }
                    match s.lock_mm {
                        Some(l) => {
                            rack = Some(self.num(&p.key("lock_mm"), l, Rule::Positive, "mm") * MM)
                        }
                        None => self.err(
                            ProblemKind::Schema,
                            p.clone(),
                            "a prismatic (rack) steering joint needs `lock_mm`",
                        ),
                    }
                }
                Some(k) => self.err(
                    ProblemKind::Reference,
                    p.key("joint"),
                    format!(
                        "steering joint `{}` is {k}, not revolute or prismatic",
                        s.joint
                    ),
                ),
                None => self.err(
                    ProblemKind::Reference,
                    p.key("joint"),
                    format!("unknown steering joint `{}`", s.joint),
                ),
            }
            Steering {
                joint: s.joint.clone(),
                lock_rad,
                rack_lock_m: rack,
                handlebar_half_width_m: hw.map(|x| x * MM),
            }
        });
        let mut limits = Vec::new();
        for (i, l) in sec.limits.iter().enumerate() {
            let p = base.key("limits").index(i);
            let Some(j) = self.revolute_or_prismatic(&joints, &l.joint, &p, "limits") else {
                continue;
            };
            let (lo, hi, scale, unit) = if j.kind == JointKind::Revolute {
                (l.min_deg, l.max_deg, std::f64::consts::PI / 180.0, "deg")
            } else {
                (l.min_mm, l.max_mm, MM, "mm")
            };
            let wrong = if unit == "deg" {
                l.min_mm.is_some() || l.max_mm.is_some()
            } else {
                l.min_deg.is_some() || l.max_deg.is_some()
            };
            if wrong {
                self.err(
                    ProblemKind::Schema,
                    p.clone(),
                    format!(
                        "joint `{}` is {}: give its limits in {unit}",
                        j.name, j.kind
                    ),
                );
                continue;
            }
            match (lo, hi) {
                (Some(lo), Some(hi)) => {
                    let lo = self.num(&p.key(&format!("min_{unit}")), lo, Rule::Finite, unit);
                    let hi = self.num(&p.key(&format!("max_{unit}")), hi, Rule::Finite, unit);
                    if lo >= hi {
                        self.err(
                            ProblemKind::Value,
                            p.clone(),
                            format!("limit of `{}`: min {lo} ≥ max {hi} {unit}", j.name),
                        );
                    }
                    limits.push(Limit {
                        joint: j.name.clone(),
                        min: lo * scale,
                        max: hi * scale,
                        reason: l.reason.clone(),
                    });
                }
                _ => self.err(
                    ProblemKind::Schema,
                    p.clone(),
                    format!("limit of `{}` needs min_{unit} and max_{unit}", j.name),
                ),
            }
        }
        let mut bushings = Vec::new();
        for (i, b) in sec.bushings.iter().enumerate() {
            let p = base.key("bushings").index(i);
            let Some(j) = self.revolute_or_prismatic(&joints, &b.joint, &p, "bushings") else {
                continue;
            };
            let (rate, damping, scale, names, units) = if j.kind == JointKind::Revolute {
                (
                    b.rate_nm_per_deg,
                    b.damping_nms_per_deg,
                    180.0 / std::f64::consts::PI,
                    ["rate_nm_per_deg", "damping_nms_per_deg"],
                    ["N·m/deg", "N·m·s/deg"],
                )
            } else {
                (
                    b.rate_n_per_mm,
                    b.damping_ns_per_mm,
                    1.0 / MM,
                    ["rate_n_per_mm", "damping_ns_per_mm"],
                    ["N/mm", "N·s/mm"],
                )
            };
            let wrong = if j.kind == JointKind::Revolute {
                b.rate_n_per_mm.is_some() || b.damping_ns_per_mm.is_some()
            } else {
                b.rate_nm_per_deg.is_some() || b.damping_nms_per_deg.is_some()
            };
            if wrong {
                self.err(
                    ProblemKind::Schema,
                    p.clone(),
                    format!(
                        "joint `{}` is {}: give its bushing as {} and {}",
                        j.name, j.kind, names[0], names[1]
                    ),
                );
                continue;
            }
            let rate = rate.map_or(0.0, |x| {
                self.num(&p.key(names[0]), x, Rule::NonNegative, units[0])
            });
            let damping = damping.map_or(0.0, |x| {
                self.num(&p.key(names[1]), x, Rule::NonNegative, units[1])
            });
            if rate == 0.0 && damping == 0.0 {
                self.err(
                    ProblemKind::Value,
                    p.clone(),
                    format!(
                        "bushing on `{}` has neither rate nor damping: give {} or {}",
                        j.name, names[0], names[1]
                    ),
                );
                continue;
            }
            bushings.push(Bushing {
                joint: j.name.clone(),
                rate: rate * scale,
                damping: damping * scale,
                reason: b.reason.clone(),
            });
        }
        Section {
            id,
            hardpoints: points,
            links,
            joints,
            springs,
            dampers,
            wheels,
            stroke_m: stroke,
            steering,
            limits,
            bushings,
        }
    }

    #[allow(clippy::too_many_arguments)]
    fn mounts(
        &mut self,
        p: &KeyPath,
        from: &RawMount,
        to: &RawMount,
        side: Side,
        reg: &Links,
        points: &BTreeMap<String, Point3<f64>>,
        mirrored: &BTreeSet<String>,
        id: SectionId,
    ) -> Option<(Mount, Mount)> {
        let mut ends = Vec::new();
        for (k, m) in [("from", from), ("to", to)] {
            let l = self.link_ref(&p.key(k).key("link"), &m.link, side, reg);
            let pt = self.point_ref(&p.key(k).key("point"), &m.point, side, points, mirrored, id);
            if let (Some(link), Some((point, position_m))) = (l, pt) {
                ends.push(Mount {
                    link,
                    point,
                    position_m,
                });
            }
        }
        let [a, b]: [Mount; 2] = ends.try_into().ok()?;
        if (a.position_m - b.position_m).norm() < 1e-3 {
            self.err(
                ProblemKind::Geometry,
                p.clone(),
                format!(
                    "the two mounts `{}` and `{}` are less than 1 mm apart",
                    a.point, b.point
                ),
            );
            return None;
        }
        if a.link == b.link {
            self.err(
                ProblemKind::Geometry,
                p.clone(),
                format!(
                    "both mounts are on link `{}`: the element could never change length",
                    a.link
                ),
            );
        }
        Some((a, b))
    }

    fn parts(&mut self, raw: &[RawPart], reg: &Links) -> Vec<Part> {
        let mut out = Vec::new();
        let mut names = BTreeSet::new();
        for (i, rp) in raw.iter().enumerate() {
            let p = KeyPath::root().key("parts").index(i);
            let m = self.num(&p.key("mass_kg"), rp.mass_kg, Rule::Positive, "kg");
            let com = self.vec3(&p.key("com_mm"), rp.com_mm, "mm");
            if rp.mirror && (com[1].is_nan() || com[1] <= 0.0) {
                self.err_hint(
                    ProblemKind::Geometry,
                    p.key("com_mm"),
                    format!("mirrored part has y = {} mm", com[1]),
                    "mirrored parts are given on the left side, y > 0",
                );
            }
            let tensor = match (rp.inertia_kgm2, rp.box_mm) {
                (Some(t), None) => {
                    let ip = p.key("inertia_kgm2");
                    for (k, x) in [
                        ("xx", t.xx),
                        ("yy", t.yy),
                        ("zz", t.zz),
                        ("xy", t.xy),
                        ("xz", t.xz),
                        ("yz", t.yz),
                    ] {
                        self.num(&ip.key(k), x, Rule::Finite, "kg·m²");
                    }
                    Matrix3::new(t.xx, t.xy, t.xz, t.xy, t.yy, t.yz, t.xz, t.yz, t.zz)
                }
                (None, Some(b)) => {
                    let bp = p.key("box_mm");
                    let b: Vec<f64> = b
                        .iter()
                        .enumerate()
                        .map(|(k, x)| self.num(&bp.index(k), *x, Rule::Positive, "mm") * MM)
                        .collect();
                    let f = m / 12.0;
                    Matrix3::from_diagonal(&Vector3::new(
                        f * (b[1] * b[1] + b[2] * b[2]),
                        f * (b[0] * b[0] + b[2] * b[2]),
                        f * (b[0] * b[0] + b[1] * b[1]),
                    ))
                }
                _ => {
                    self.err_hint(
                        ProblemKind::Schema,
                        p.clone(),
                        format!(
                            "part `{}` needs exactly one of `inertia_kgm2` and `box_mm`",
                            rp.name
                        ),
                        "box_mm = [lx, ly, lz] computes the inertia of a uniform solid box",
                    );
                    Matrix3::identity()
                }
            };
            let ikey = if rp.inertia_kgm2.is_none() && rp.box_mm.is_some() {
                "box_mm"
            } else {
                "inertia_kgm2"
            };
            // With a bad mass the box inertia is meaningless: that error is enough.
            let mass_ok = m > 0.0;
            if let Some(msg) = inertia_problem(&tensor).filter(|_| mass_ok) {
                self.err_hint(
                    ProblemKind::Geometry,
                    p.key(ikey),
                    format!("part `{}`: {msg}", rp.name),
                    "principal moments must be positive and each at most the sum of the other two",
                );
            }
            let sf = rp
                .sprung_fraction
                .map(|s| self.num(&p.key("sprung_fraction"), s, Rule::NonNegative, ""));
            if let Some(s) = sf
                && s > 1.0
            {
                self.err(
                    ProblemKind::Value,
                    p.key("sprung_fraction"),
                    format!("sprung fraction {s} exceeds 1"),
                );
            }
            let height = self
                .opt(&p.key("height_mm"), rp.height_mm, Rule::Positive, "mm")
                .map(|h| h * MM);
            for &side in sides(rp.mirror) {
                let name = format!("{}{}", rp.name, side.suffix());
                if !names.insert(name.clone()) {
                    self.err(
                        ProblemKind::Reference,
                        p.key("name"),
                        format!("duplicate part name `{name}`"),
                    );
                }
                let Some(link) = self.link_ref(&p.key("link"), &rp.link, side, reg) else {
                    continue;
                };
                let (role, section) = reg.concrete.get(&link).copied().unwrap_or((None, None));
                let c = mirror_vec(com, side);
                let mut t = tensor;
                if side == Side::Right {
                    t[(0, 1)] = -t[(0, 1)];
                    t[(1, 0)] = -t[(1, 0)];
                    t[(1, 2)] = -t[(1, 2)];
                    t[(2, 1)] = -t[(2, 1)];
                }
                let collision = rp
                    .collision
                    .as_ref()
                    .and_then(|c| self.collision(&p.key("collision"), c, com, side));
                out.push(Part {
                    name,
                    kind: rp.kind,
                    link,
                    link_role: role,
                    section,
                    mass_kg: m,
                    com_m: Point3::new(c[0] * MM, c[1] * MM, c[2] * MM),
                    inertia_kgm2: t,
                    sprung_fraction: sf.unwrap_or_else(|| default_sprung_fraction(role)),
                    height_m: height,
                    collision,
                });
            }
        }
        out
    }
}

/// Why an inertia tensor is not that of a rigid body, if it is not.
pub(crate) fn inertia_problem(t: &Matrix3<f64>) -> Option<String> {
    if !t.iter().all(|x| x.is_finite()) {
        return None; // reported as non-finite already
    }
    // Bounded: nalgebra's `symmetric_eigenvalues()` iterates without limit.
    let Some(eig) = t.try_symmetric_eigen(5.0 * f64::EPSILON, 1000) else {
        return Some("inertia tensor: its principal moments cannot be computed".into());
    };
    let eig = eig.eigenvalues;
    let mut l = [eig[0], eig[1], eig[2]];
    l.sort_by(f64::total_cmp);
    let scale = l[2].abs().max(1e-300);
    if l[0] <= 0.0 {
        return Some(format!(
            "inertia tensor is not positive definite (principal moments {:.6}, {:.6}, {:.6} kg·m²)",
            l[0], l[1], l[2]
        ));
    }
    if l[0] + l[1] < l[2] - 1e-9 * scale {
        return Some(format!(
            "principal moments {:.6}, {:.6}, {:.6} kg·m² violate the triangle inequality",
            l[0], l[1], l[2]
        ));
    }
    None
}

fn empty_section(id: SectionId) -> Section {
    Section {
        id,
        hardpoints: BTreeMap::new(),
        links: Vec::new(),
        joints: Vec::new(),
        springs: Vec::new(),
        dampers: Vec::new(),
        wheels: Vec::new(),
        stroke_m: None,
        steering: None,
        limits: Vec::new(),
        bushings: Vec::new(),
    }
}
