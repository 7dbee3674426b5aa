//! # trike-topology
//!
//! Kinematic chains as graphs — links are vertices, joints are edges — and the
//! structural synthesis of Yan's creative design methodology that the paper
//! (§2.2) applies to the tilting front end:
//! * Grübler–Kutzbach mobility (spatial and planar) and detection of
//!   *passive* degrees of freedom (self-spin of a link held between two
//!   spherical joints, spin of S–P–S and S–C–S dyads) — [`mobility`];
//! * simple graphs with canonical labelling, automorphism groups, link
//!   assortment and McKay's graph6 format — [`graph`];
//! * number synthesis: the atlas of all non-isomorphic (N, J) generalized or
//!   kinematic chains, with or without fractionated chains, and the paper's
//!   Table 1 — [`atlas`];
//! * generalization of a mechanism to its generalized chain —
//!   [`generalize()`] in module [`mod@generalize`];
//! * specialization: required links, adjacency rules, joint kinds and a DoF
//!   target applied to an atlas, modulo automorphisms — [`specialize`].
//!
//! Definitions, algorithms and results: docs/topology.md.
//!
//! ```
//! use trike_topology::{ChainGraph, JointKind};
//! // Spatial four-bar R-S-S-R: one effective DoF plus the coupler's self-spin.
//! let mut g = ChainGraph::new("ground");
//! let crank = g.add_link("crank");
//! let coupler = g.add_link("coupler");
//! let rocker = g.add_link("rocker");
//! let ground = g.ground();
//! g.add_joint("a", ground, crank, JointKind::Revolute).unwrap();
//! g.add_joint("b", crank, coupler, JointKind::Spherical).unwrap();
//! g.add_joint("c", coupler, rocker, JointKind::Spherical).unwrap();
//! g.add_joint("d", rocker, ground, JointKind::Revolute).unwrap();
//! let m = trike_topology::spatial_mobility(&g);
//! assert_eq!((m.grubler, m.passive_count(), m.effective()), (2, 1, 1));
//!
//! // Number synthesis: the 16 one-DoF eight-bar kinematic chains.
//! use trike_topology::atlas::{self, AtlasRequest};
//! let chains = atlas::enumerate(&AtlasRequest::kinematic(8, 10)).unwrap();
//! assert_eq!(chains.len(), 16);
//! let g6 = chains[0].graph.to_graph6();
//! let back = trike_topology::SimpleGraph::from_graph6(&g6).unwrap();
//! assert_eq!(back.canonical_graph(), chains[0].graph);
//! ```
//!
//! ## Not in this crate
//! Geometry (where joints are, axis directions), vehicles, masses, TOML,
//! JSON, SVG and files: the glue crate `trikelab` parses synthesis files and
//! formats atlases. Mobility here is the *generic* count; the numeric rank of
//! a constraint Jacobian at a pose (which sees special geometry such as
//! parallel axes) belongs to `trike-kinematics`. Planarity of chain graphs is
//! tested by [`planar::is_planar`] (optional filter of the atlas).
//!
//! ## Invariants
//! * Link and joint ids are dense indices into the graph's arenas and are never
//!   reused; the ground link always has id 0.
//! * A joint always connects two *different* existing links.
//! * Every function is a pure function of its inputs: no I/O, no global state,
//!   no printing. Results do not depend on the thread count.
//! * An atlas lists each isomorphism class once, as its canonical
//!   representative, in an order fixed by the request alone (not by the
//!   thread count; see [`atlas::enumerate_graphs`]).

use std::fmt;

pub mod atlas;
pub mod generalize;
pub mod graph;
mod kernel;
pub mod mobility;
pub mod planar;
pub mod specialize;

pub use atlas::{AtlasChain, AtlasError, AtlasRequest, ChainClass, Shard};
pub use generalize::{GeneralizeError, GeneralizedChain, generalize};
pub use graph::{Canonical, GraphError, SimpleGraph};
pub use mobility::{Mobility, PassiveDof, PassiveKind, planar_mobility, spatial_mobility};
pub use specialize::{
    Design, DofTarget, Role, Rule, SpecializeError, Synthesis, SynthesisSpec, synthesize,
};

/// Index of a link in a [`ChainGraph`]. The ground link is `LinkId(0)`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct LinkId(pub usize);

/// Index of a joint in a [`ChainGraph`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct JointId(pub usize);

/// Kind of a kinematic pair, with its constraint counts.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum JointKind {
    /// Revolute (R): one rotation.
    Revolute,
    /// Prismatic (P): one translation.
    Prismatic,
    /// Spherical (S): three rotations about a point.
    Spherical,
    /// Cylindrical (C): rotation about and translation along one axis.
    Cylindrical,
    /// Universal (U, Hooke): two rotations about intersecting axes.
    Universal,
}

impl JointKind {
    /// All kinds, in a fixed order.
    pub const ALL: [JointKind; 5] = [
        JointKind::Revolute,
        JointKind::Prismatic,
        JointKind::Spherical,
        JointKind::Cylindrical,
        JointKind::Universal,
    ];

    /// Relative freedoms the pair allows (spatial).
    pub fn freedoms(self) -> u32 {
        6 - self.spatial_constraints()
    }

    /// Constraints the pair imposes in space (C_S of the paper's Eq. 1):
    /// R 5, P 5, S 3, C 4, U 4.
    pub fn spatial_constraints(self) -> u32 {
        match self {
            JointKind::Revolute | JointKind::Prismatic => 5,
            JointKind::Spherical => 3,
            JointKind::Cylindrical | JointKind::Universal => 4,
        }
    }

    /// Constraints the pair imposes in the plane: 2 for the planar lower pairs
    /// (R, P); `None` for pairs that do not exist in planar mechanisms.
    pub fn planar_constraints(self) -> Option<u32> {
        match self {
            JointKind::Revolute | JointKind::Prismatic => Some(2),
            _ => None,
        }
    }

    /// One-letter symbol used in the literature (R, P, S, C, U).
    pub fn symbol(self) -> char {
        match self {
            JointKind::Revolute => 'R',
            JointKind::Prismatic => 'P',
            JointKind::Spherical => 'S',
            JointKind::Cylindrical => 'C',
            JointKind::Universal => 'U',
        }
    }
}

/// A joint-kind name that is not one of R, P, S, C, U.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error(
    "unknown joint type `{0}`: expected R, P, S, C or U (or revolute, prismatic, spherical, cylindrical, universal)"
)]
pub struct UnknownJointKind(pub String);

impl std::str::FromStr for JointKind {
    type Err = UnknownJointKind;

    /// Parses a symbol (`R`) or a name (`revolute`), case-insensitively.
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let t = s.trim().to_ascii_lowercase();
        JointKind::ALL
            .into_iter()
            .find(|k| t == k.symbol().to_ascii_lowercase().to_string() || t == k.to_string())
            .ok_or_else(|| UnknownJointKind(s.to_string()))
    }
}

impl fmt::Display for JointKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let name = match self {
            JointKind::Revolute => "revolute",
            JointKind::Prismatic => "prismatic",
            JointKind::Spherical => "spherical",
            JointKind::Cylindrical => "cylindrical",
            JointKind::Universal => "universal",
        };
        f.write_str(name)
    }
}

/// A link (vertex) of a chain.
#[derive(Debug, Clone, PartialEq)]
pub struct Link {
    /// Name, unique in the graph.
    pub name: String,
}

/// A joint (edge) of a chain.
#[derive(Debug, Clone, PartialEq)]
pub struct Joint {
    /// Name, unique in the graph.
    pub name: String,
    /// The two links it connects (`a != b`).
    pub links: [LinkId; 2],
    /// Kind of pair.
    pub kind: JointKind,
}

/// Errors building or analysing a chain graph.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TopologyError {
    /// A joint connects a link to itself.
    #[error("joint `{joint}` connects link `{link}` to itself")]
    SelfLoop {
        /// Joint name.
        joint: String,
        /// Link name.
        link: String,
    },
    /// A link id does not exist in the graph.
    #[error("joint `{joint}` refers to link id {id}, which does not exist")]
    UnknownLink {
        /// Joint name.
        joint: String,
        /// Offending id.
        id: usize,
    },
    /// Planar mobility was asked of a chain with a non-planar pair.
    #[error("joint `{joint}` is {kind}: a planar chain has only revolute and prismatic pairs")]
    NotPlanar {
        /// Joint name.
        joint: String,
        /// Its kind.
        kind: JointKind,
    },
}

/// A kinematic chain: links as vertices, joints as edges (a multigraph: two
/// links may share several joints). One link is the ground (frame).
#[derive(Debug, Clone, PartialEq)]
pub struct ChainGraph {
    links: Vec<Link>,
    joints: Vec<Joint>,
}

impl ChainGraph {
    /// A graph holding only its ground link.
    pub fn new(ground_name: impl Into<String>) -> Self {
        ChainGraph {
            links: vec![Link {
                name: ground_name.into(),
            }],
            joints: Vec::new(),
        }
    }

    /// The ground link (always `LinkId(0)`).
    pub fn ground(&self) -> LinkId {
        LinkId(0)
    }

    /// Adds a link and returns its id.
    pub fn add_link(&mut self, name: impl Into<String>) -> LinkId {
        self.links.push(Link { name: name.into() });
        LinkId(self.links.len() - 1)
    }

    /// Adds a joint between two different existing links.
    pub fn add_joint(
        &mut self,
        name: impl Into<String>,
        a: LinkId,
        b: LinkId,
        kind: JointKind,
    ) -> Result<JointId, TopologyError> {
        let name = name.into();
        for id in [a, b] {
            if id.0 >= self.links.len() {
                return Err(TopologyError::UnknownLink {
                    joint: name,
                    id: id.0,
                });
            }
        }
        if a == b {
            return Err(TopologyError::SelfLoop {
                joint: name,
                link: self.links[a.0].name.clone(),
            });
        }
        self.joints.push(Joint {
            name,
            links: [a, b],
            kind,
        });
        Ok(JointId(self.joints.len() - 1))
    }

    /// Links, indexed by [`LinkId`].
    pub fn links(&self) -> &[Link] {
        &self.links
    }

    /// Joints, indexed by [`JointId`].
    pub fn joints(&self) -> &[Joint] {
        &self.joints
    }

    /// Link by id.
    pub fn link(&self, id: LinkId) -> &Link {
        &self.links[id.0]
    }

    /// Joint by id.
    pub fn joint(&self, id: JointId) -> &Joint {
        &self.joints[id.0]
    }

    /// Joints incident to a link, in joint order.
    pub fn incident(&self, link: LinkId) -> Vec<JointId> {
        self.joints
            .iter()
            .enumerate()
            .filter(|(_, j)| j.links.contains(&link))
            .map(|(i, _)| JointId(i))
            .collect()
    }

    /// Degree of a link (number of joints on it): 2 binary, 3 ternary, ...
    pub fn degree(&self, link: LinkId) -> usize {
        self.joints
            .iter()
            .filter(|j| j.links.contains(&link))
            .count()
    }

    /// Link assortment: `assortment[d]` is the number of links of degree `d`.
    pub fn assortment(&self) -> Vec<usize> {
        let degrees: Vec<usize> = (0..self.links.len())
            .map(|i| self.degree(LinkId(i)))
            .collect();
        let max = degrees.iter().copied().max().unwrap_or(0);
        let mut out = vec![0; max + 1];
        for d in degrees {
            out[d] += 1;
        }
        out
    }

    /// Count of joints of each kind, in [`JointKind::ALL`] order.
    pub fn joint_counts(&self) -> [usize; 5] {
        let mut out = [0; 5];
        for j in &self.joints {
            let i = JointKind::ALL
                .iter()
                .position(|k| *k == j.kind)
                .unwrap_or_default();
            out[i] += 1;
        }
        out
    }

    /// The joint-type signature in the paper's notation, e.g. `5R1P5S`
    /// (kinds with zero count omitted; order R, P, S, C, U).
    pub fn joint_signature(&self) -> String {
        let counts = self.joint_counts();
        let mut s = String::new();
        for (k, n) in JointKind::ALL.iter().zip(counts) {
            if n > 0 {
                s.push_str(&format!("{n}{}", k.symbol()));
            }
        }
        s
    }

    /// The other end of a joint, seen from `link`.
    pub fn other_end(&self, joint: JointId, link: LinkId) -> LinkId {
        let [a, b] = self.joints[joint.0].links;
        if a == link { b } else { a }
    }

    /// Whether every link is reachable from the ground through joints.
    pub fn is_connected(&self) -> bool {
        let n = self.links.len();
        let mut seen = vec![false; n];
        let mut stack = vec![0usize];
        seen[0] = true;
        while let Some(v) = stack.pop() {
            for j in &self.joints {
                let [a, b] = j.links;
                for (x, y) in [(a.0, b.0), (b.0, a.0)] {
                    if x == v && !seen[y] {
                        seen[y] = true;
                        stack.push(y);
                    }
                }
            }
        }
        seen.iter().all(|s| *s)
    }
}
