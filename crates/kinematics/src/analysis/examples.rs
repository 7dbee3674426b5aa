//! Mechanisms built in code, for examples, doc tests and tests: a
//! double-wishbone corner steered by a rack, and the symmetric axle of two
//! such corners on one rack.

use super::{Axle, Element, Hardpoints, JointLimit, Mechanism, Steering};
use crate::linkage::{JointKind, JointSpec, LinkageSpec, MarkerSpec, WheelSpec};
use nalgebra::{Point3, Unit, Vector3};

/// The hardpoints of the left corner (y > 0), m: name, point.
const LEFT: [(&str, [f64; 3]); 9] = [
    ("lower_inner", [0.0, 0.20, 0.15]),
    ("upper_inner", [0.0, 0.25, 0.42]),
    ("lower_outer", [0.0, 0.58, 0.14]),
    ("upper_outer", [-0.02, 0.55, 0.46]),
    ("tierod_inner", [-0.12, 0.22, 0.30]),
    ("tierod_outer", [-0.12, 0.56, 0.30]),
    ("wheel_center", [0.0, 0.65, 0.30]),
    ("spring_upper", [0.0, 0.30, 0.60]),
    ("spring_lower", [0.0, 0.45, 0.16]),
];

struct Builder {
    spec: LinkageSpec,
    hp: Hardpoints,
}

impl Builder {
    fn point(&self, name: &str) -> Point3<f64> {
        self.hp
            .points
            .iter()
            .find(|(n, _)| n == name)
            .map_or_else(Point3::origin, |(_, p)| *p)
    }

    fn joint(
        &mut self,
        name: &str,
        kind: JointKind,
        bodies: [&str; 2],
        at: &str,
        axis: Option<Vector3<f64>>,
    ) {
        self.spec.joints.push(JointSpec {
            name: name.into(),
            kind,
            bodies: [bodies[0].into(), bodies[1].into()],
            at: self.point(at),
            axis: axis.map(Unit::new_normalize),
            axis2: None,
        });
        self.hp.joints.push((Some(at.into()), None));
    }

    /// One corner on side `s` (`l`: y > 0, `r`: mirrored), its tie rod on
    /// link `rack`.
    fn corner(&mut self, s: &str, rack: &str) {
        let sign = if s == "l" { 1.0 } else { -1.0 };
        for (n, p) in LEFT {
            self.hp
                .points
                .push((format!("{n}_{s}"), Point3::new(p[0], sign * p[1], p[2])));
        }
        let b = |n: &str| format!("{n}_{s}");
        let (lower, upper, upright, tierod) =
            (b("lower_arm"), b("upper_arm"), b("upright"), b("tierod"));
        self.spec.bodies.extend([
            lower.clone(),
            upper.clone(),
            upright.clone(),
            tierod.clone(),
        ]);
        let x = Some(Vector3::x());
        self.joint(
            &b("lower_pivot"),
            JointKind::Revolute,
            ["body", &lower],
            &b("lower_inner"),
            x,
        );
        self.joint(
            &b("upper_pivot"),
            JointKind::Revolute,
            ["body", &upper],
            &b("upper_inner"),
            x,
        );
        self.joint(
            &b("lower_ball"),
            JointKind::Spherical,
            [&lower, &upright],
            &b("lower_outer"),
            None,
        );
        self.joint(
            &b("upper_ball"),
            JointKind::Spherical,
            [&upper, &upright],
            &b("upper_outer"),
            None,
        );
        self.joint(
            &b("tierod_in"),
            JointKind::Spherical,
            [rack, &tierod],
            &b("tierod_inner"),
            None,
        );
        self.joint(
            &b("tierod_out"),
            JointKind::Spherical,
            [&tierod, &upright],
            &b("tierod_outer"),
            None,
        );
        self.spec.wheels.push(WheelSpec {
            name: b("wheel"),
            body: upright,
            center: self.point(&b("wheel_center")),
            spin_axis: Unit::new_normalize(Vector3::y()),
            radius_m: 0.30,
            crown_radius_m: 0.0,
        });
        self.hp.wheels.push(Some(b("wheel_center")));
        self.spring(s, &lower);
    }

    /// Spring `spring_<s>` from the body to the lower arm `lower`.
    fn spring(&mut self, s: &str, lower: &str) {
        let b = |n: &str| format!("{n}_{s}");
        let spring = b("spring");
        for (end, body, at) in [
            ("from", "body".to_string(), b("spring_upper")),
            ("to", lower.to_string(), b("spring_lower")),
        ] {
            self.spec.markers.push(MarkerSpec {
                name: format!("{spring}.{end}"),
                body,
                at: self.point(&at),
            });
            self.hp.markers.push(Some(at));
        }
    }

    fn rack(&mut self) {
        self.hp
            .points
            .push(("rack_center".into(), Point3::new(-0.12, 0.0, 0.30)));
        self.spec.bodies.push("rack".into());
        self.joint(
            "rack_slide",
            JointKind::Prismatic,
            ["body", "rack"],
            "rack_center",
            Some(Vector3::y()),
        );
    }

    fn finish(self, name: &str, springs: Vec<String>) -> Mechanism {
        Mechanism {
            name: name.into(),
            linkage: self.spec,
            axle: Axle::Front,
            steering: Some(Steering {
                joint: "rack_slide".into(),
                lock: 0.03,
            }),
            limits: vec![JointLimit {
                joint: "rack_slide".into(),
                min: -0.025,
                max: 0.025,
            }],
            stroke_m: Some(0.04),
            elements: springs
                .into_iter()
                .map(|name| Element { name, spring: true })
                .collect(),
            hardpoints: self.hp,
        }
    }
}

fn builder() -> Builder {
    Builder {
        spec: LinkageSpec {
            ground: "body".into(),
            ..Default::default()
        },
        hp: Hardpoints::default(),
    }
}

/// A left front double-wishbone corner: lower and upper arms on pivots
/// along x, an upright on two ball joints (caster and kingpin inclination
/// from the upper ball 20 mm behind and 30 mm inboard of the lower one), a
/// tie rod to a rack sliding along y (± 30 mm lock, ± 25 mm limit), a
/// 300 mm wheel and a spring `spring` from the body to the lower arm;
/// stroke ± 40 mm. Two freedoms: rack travel and wheel travel.
///
/// ```
/// use trike_kinematics::analysis::{Rig, Role, examples};
/// let rig = Rig::new(examples::double_wishbone_corner())?;
/// assert_eq!(rig.roles, vec![Role::Steer, Role::Travel("wheel_l".into())]);
/// # Ok::<(), trike_kinematics::analysis::AnalysisError>(())
/// ```
pub fn double_wishbone_corner() -> Mechanism {
    let mut b = builder();
    b.rack();
    b.corner("l", "rack");
    let mut m = b.finish("corner", vec!["spring_l".into()]);
    m.elements[0].name = "spring".into();
    for mk in &mut m.linkage.markers {
        mk.name = mk.name.replace("spring_l", "spring");
    }
    m
}

/// Two mirrored [`double_wishbone_corner`]s (`_l` at y > 0, `_r` mirrored)
/// on one rack: three freedoms (rack, two wheel travels).
///
/// ```
/// use trike_kinematics::analysis::{Rig, examples};
/// let rig = Rig::new(examples::double_wishbone_axle())?;
/// assert_eq!(rig.mobility, 3);
/// # Ok::<(), trike_kinematics::analysis::AnalysisError>(())
/// ```
pub fn double_wishbone_axle() -> Mechanism {
    let mut b = builder();
    b.rack();
    b.corner("l", "rack");
    b.corner("r", "rack");
    b.finish("front", vec!["spring_l".into(), "spring_r".into()])
}
