//! The synthesis file format (TOML) of `trike synthesize`: parsed into
//! [`trike_topology::specialize::SynthesisSpec`]; every problem names the
//! file, line, column and key. See docs/topology.md.

use crate::spec::SpecError;
use crate::spec::error::{KeyPath, Problem, ProblemKind, line_col, span_of, toml_problem};
use serde::Deserialize;
use std::path::Path;
use std::sync::Arc;
use toml::de::DeTable;
use trike_topology::JointKind;
use trike_topology::atlas::{AtlasRequest, ChainClass};
use trike_topology::specialize::{self, DofTarget, Role, Rule, SpecializeError, SynthesisSpec};

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSynthesis {
    #[serde(default)]
    note: Option<String>,
    atlas: RawAtlas,
    free_joints: Vec<String>,
    dof: RawDof,
    #[serde(rename = "role")]
    roles: Vec<RawRole>,
    #[serde(rename = "rule", default)]
    rules: Vec<RawRule>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawAtlas {
    links: usize,
    joints: usize,
    class: String,
    #[serde(default)]
    fractionated: bool,
    #[serde(default)]
    planar_only: bool,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawDof {
    min: i64,
    #[serde(default)]
    max: Option<i64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawRole {
    name: String,
    class: String,
    min_degree: usize,
    #[serde(default)]
    max_degree: Option<usize>,
    #[serde(default)]
    ground: bool,
    #[serde(default)]
    #[allow(dead_code)]
    note: Option<String>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawRule {
    #[serde(default)]
    adjacent: Option<Vec<String>>,
    #[serde(default)]
    not_adjacent: Option<Vec<String>>,
    #[serde(default)]
    joints_of: Option<String>,
    #[serde(default)]
    to: Option<String>,
    #[serde(default)]
    joint: Option<String>,
    #[serde(default)]
    any: bool,
    #[serde(default)]
    except: Vec<String>,
    #[serde(default)]
    #[allow(dead_code)]
    note: Option<String>,
}

/// Reads and parses a synthesis file.
pub fn load_synthesis(path: &Path) -> Result<SynthesisSpec, SpecError> {
    let text = std::fs::read_to_string(path).map_err(|e| SpecError::io(path, &e))?;
    parse_synthesis(&text, path)
}

/// Parses synthesis-file text (`path` is used in messages only). Checks
/// syntax, keys and types, joint kinds, role references and the library's
/// consistency rules, each problem located by line, column and key.
pub fn parse_synthesis(text: &str, path: &Path) -> Result<SynthesisSpec, SpecError> {
    let fail = |problems: Vec<Problem>| SpecError {
        file: path.to_path_buf(),
        source_text: Arc::new(text.to_string()),
        problems,
    };
    let (doc, syntax) = DeTable::parse_recoverable(text);
    let doc = doc.get_ref();
    if !syntax.is_empty() {
        let problems = syntax
            .iter()
            .map(|e| toml_problem(text, doc, e, ProblemKind::Syntax, None))
            .collect();
        return Err(fail(problems));
    }
    let raw: RawSynthesis = match toml::from_str(text) {
        Ok(r) => r,
        Err(e) => {
            let hint = Some("the keys of a synthesis file are listed in docs/topology.md".into());
            return Err(fail(vec![toml_problem(
                text,
                doc,
                &e,
                ProblemKind::Schema,
                hint,
            )]));
        }
    };
    let _ = &raw.note;
    let problems: std::cell::RefCell<Vec<Problem>> = std::cell::RefCell::new(Vec::new());
    let mut problem = |path: KeyPath, kind: ProblemKind, message: String, hint: Option<&str>| {
        let span = span_of(doc, &path);
        let (line, col) = span.as_ref().map_or((0, 0), |s| line_col(text, s.start));
        let mut p = problems.borrow_mut();
        p.push(Problem {
            kind,
            path,
            message,
            hint: hint.map(str::to_string),
            span,
            line,
            col,
        });
        p.len()
    };
    let root = KeyPath::root();
    let class = match raw.atlas.class.as_str() {
        "kinematic" => ChainClass::Kinematic,
        "generalized" => ChainClass::Generalized,
        other => {
            problem(
                root.key("atlas").key("class"),
                ProblemKind::Value,
                format!("unknown chain class `{other}`"),
                Some("use \"kinematic\" or \"generalized\""),
            );
            ChainClass::Kinematic
        }
    };
    let atlas = AtlasRequest {
        links: raw.atlas.links,
        joints: raw.atlas.joints,
        class,
        fractionated: raw.atlas.fractionated,
        planar_only: raw.atlas.planar_only,
        threads: 1,
        ..AtlasRequest::generalized(raw.atlas.links, raw.atlas.joints)
    };
    let kind = |path: KeyPath, s: &str, problem: &mut ProblemFn<'_>| match s.parse::<JointKind>() {
        Ok(k) => Some(k),
        Err(e) => {
            problem(path, ProblemKind::Value, e.to_string(), None);
            None
        }
    };
    let mut free_joints = Vec::new();
    for (i, s) in raw.free_joints.iter().enumerate() {
        if let Some(k) = kind(root.key("free_joints").index(i), s, &mut problem) {
            free_joints.push(k);
        }
    }
    let roles: Vec<Role> = raw
        .roles
        .iter()
        .map(|r| Role {
            name: r.name.clone(),
            class: r.class.clone(),
            min_degree: r.min_degree,
            max_degree: r.max_degree,
            ground: r.ground,
        })
        .collect();
    let mut rules = Vec::new();
    for (i, r) in raw.rules.iter().enumerate() {
        let at = root.key("rule").index(i);
        let forms = [
            r.adjacent.is_some(),
            r.not_adjacent.is_some(),
            r.joints_of.is_some(),
        ]
        .iter()
        .filter(|x| **x)
        .count();
        if forms != 1 {
            problem(
                at.clone(),
                ProblemKind::Schema,
                format!(
                    "a rule needs exactly one of `adjacent`, `not_adjacent`, `joints_of`; found {forms}"
                ),
                None,
            );
            continue;
        }
        let joint = match &r.joint {
            Some(s) => match kind(at.key("joint"), s, &mut problem) {
                Some(k) => Some(k),
                None => continue,
            },
            None => None,
        };
        if let Some(role) = &r.joints_of {
            let Some(joint) = joint else {
                problem(
                    at.clone(),
                    ProblemKind::Schema,
                    "a `joints_of` rule needs `joint`".into(),
                    None,
                );
                continue;
            };
            rules.push(Rule::JointsOf {
                role: role.clone(),
                joint,
                except: r.except.clone(),
            });
            continue;
        }
        let Some(to) = r.to.clone() else {
            problem(
                at.clone(),
                ProblemKind::Schema,
                "an adjacency rule needs `to`".into(),
                None,
            );
            continue;
        };
        if let Some(list) = &r.adjacent {
            rules.push(Rule::Adjacent {
                roles: list.clone(),
                to,
                joint,
                any: r.any,
            });
        } else if let Some(list) = &r.not_adjacent {
            rules.push(Rule::NotAdjacent {
                roles: list.clone(),
                to,
            });
        }
    }
    let spec = SynthesisSpec {
        atlas,
        roles,
        rules,
        free_joints,
        dof: DofTarget {
            min: raw.dof.min,
            max: raw.dof.max,
        },
    };
    if problems.borrow().is_empty() {
        // The library's own consistency checks, located where possible.
        if let Err(e) = specialize::validate(&spec) {
            let path = match &e {
                SpecializeError::UnknownRole { rule, role } => {
                    role_key(&raw.rules, *rule, role, &root.key("rule").index(*rule))
                }
                SpecializeError::SelfRule { rule, .. } => root.key("rule").index(*rule),
                SpecializeError::Atlas(_) => root.key("atlas"),
                SpecializeError::NoFreeJoints => root.key("free_joints"),
                SpecializeError::DuplicateRole(name)
                | SpecializeError::BadDegree { role: name, .. }
                | SpecializeError::TwoGrounds(_, name) => raw
                    .roles
                    .iter()
                    .position(|r| &r.name == name)
                    .map_or(root.key("role"), |i| root.key("role").index(i)),
                _ => root.key("rule"),
            };
            let path = if let SpecializeError::DuplicateRole(name) = &e {
                raw.roles
                    .iter()
                    .rposition(|r| &r.name == name)
                    .map_or(path, |i| root.key("role").index(i))
            } else {
                path
            };
            problem(path, ProblemKind::Reference, e.to_string(), None);
        }
    }
    let mut problems = problems.into_inner();
    if problems.is_empty() {
        Ok(spec)
    } else {
        problems.sort_by_key(|p| p.span.as_ref().map_or(usize::MAX, |s| s.start));
        Err(fail(problems))
    }
}

/// The key of rule `i` that names `role` (for locating an unknown role).
fn role_key(rules: &[RawRule], i: usize, role: &str, at: &KeyPath) -> KeyPath {
    let Some(r) = rules.get(i) else {
        return at.clone();
    };
    let in_list = |key: &str, list: &Option<Vec<String>>| {
        list.as_ref()
            .and_then(|l| l.iter().position(|x| x == role))
            .map(|k| at.key(key).index(k))
    };
    if r.to.as_deref() == Some(role) {
        return at.key("to");
    }
    if r.joints_of.as_deref() == Some(role) {
        return at.key("joints_of");
    }
    in_list("adjacent", &r.adjacent)
        .or_else(|| in_list("not_adjacent", &r.not_adjacent))
        .or_else(|| in_list("except", &Some(r.except.clone())))
        .unwrap_or_else(|| at.clone())
}

/// Records a problem at a key path; returns the problem count.
type ProblemFn<'a> = dyn FnMut(KeyPath, ProblemKind, String, Option<&str>) -> usize + 'a;
