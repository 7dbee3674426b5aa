//! Moves of a vehicle file's hardpoints and scalars — the control factors of
//! a design study, and the "moved design" of [`Vehicle::with_moves`].
//!
//! A move edits the file's own numbers (mm, deg, the key's unit) in its TOML
//! table; the edited text is then validated like any file, so a move that
//! breaks a rule is reported as that rule. A mirrored hardpoint is defined
//! once (its left side); moving it moves both sides, mirrored.
//!
//! [`Vehicle::with_moves`]: super::Vehicle::with_moves

use super::ApiError;
use std::path::Path;

/// One edit of a vehicle file.
#[derive(Debug, Clone, PartialEq)]
pub enum Move {
    /// Translate hardpoints (`section.name`) by `mm` along `direction`
    /// (normalised here).
    Translate {
        /// Hardpoints, as `section.name`.
        hardpoints: Vec<String>,
        /// Direction (any length but zero).
        direction: [f64; 3],
        /// Distance, mm.
        mm: f64,
    },
    /// Rotate hardpoints by `deg` about the axis through hardpoint `about`
    /// along `axis` (right-hand rule) — the paper's caster change.
    Rotate {
        /// Hardpoints, as `section.name`.
        hardpoints: Vec<String>,
        /// Axis direction (any length but zero).
        axis: [f64; 3],
        /// A hardpoint on the axis, `section.name`.
        about: String,
        /// Angle, deg.
        deg: f64,
    },
    /// Set the scalar at a key path (`front.stroke_mm`,
    /// `front.springs[0].rate_n_per_mm`), in the key's own unit.
    Value {
        /// Key path.
        key: String,
        /// New value.
        value: f64,
    },
}

impl Move {
    /// A translation of `hardpoints` by `mm` along `direction`.
    pub fn translate(hardpoints: &[&str], direction: [f64; 3], mm: f64) -> Move {
        Move::Translate {
            hardpoints: hardpoints.iter().map(|h| h.to_string()).collect(),
            direction,
            mm,
        }
    }
}

/// The file text with every move applied in order.
pub fn apply_all(source: &str, file: &Path, moves: &[Move]) -> Result<String, ApiError> {
    let err = |message: String| ApiError::Move {
        file: file.to_path_buf(),
        message,
    };
    let mut t: toml::Table = toml::from_str(source).map_err(|e| err(e.to_string()))?;
    for m in moves {
        apply(&mut t, m).map_err(err)?;
    }
    toml::to_string(&t).map_err(|e| err(format!("cannot write the edited vehicle file: {e}")))
}

/// Applies one move to a vehicle file's TOML table.
pub fn apply(t: &mut toml::Table, m: &Move) -> Result<(), String> {
    match m {
        Move::Translate {
            hardpoints,
            direction,
            mm,
        } => {
            let d = unit(*direction, "direction")?;
            for h in hardpoints {
                let p = read_point(t, h)?;
                write_point(t, h, [p[0] + mm * d[0], p[1] + mm * d[1], p[2] + mm * d[2]])?;
            }
            Ok(())
        }
        Move::Rotate {
            hardpoints,
            axis,
            about,
            deg,
        } => {
            let k = unit(*axis, "axis")?;
            let c = read_point(t, about)?;
            let (s, co) = deg.to_radians().sin_cos();
            for h in hardpoints {
                let p = read_point(t, h)?;
                let r = [p[0] - c[0], p[1] - c[1], p[2] - c[2]];
                // Rodrigues: r cosθ + (k × r) sinθ + k (k·r)(1 − cosθ).
                let kxr = [
                    k[1] * r[2] - k[2] * r[1],
                    k[2] * r[0] - k[0] * r[2],
                    k[0] * r[1] - k[1] * r[0],
                ];
                let kr = k[0] * r[0] + k[1] * r[1] + k[2] * r[2];
                let q: Vec<f64> = (0..3)
                    .map(|i| c[i] + r[i] * co + kxr[i] * s + k[i] * kr * (1.0 - co))
                    .collect();
                write_point(t, h, [q[0], q[1], q[2]])?;
            }
            Ok(())
        }
        Move::Value { key, value } => set_key(t, key, *value),
    }
}

/// The `[x, y, z]` of hardpoint `section.name` in a vehicle table (mm).
fn hardpoint_mut<'a>(
    t: &'a mut toml::Table,
    name: &str,
) -> Result<&'a mut toml::value::Array, String> {
    let (sec, hp) = name.split_once('.').ok_or_else(|| {
        format!("hardpoint `{name}`: write it as section.name (e.g. front.tierod_outer)")
    })?;
    let v = t
        .get_mut(sec)
        .and_then(|s| s.get_mut("hardpoints"))
        .and_then(|h| h.get_mut(hp))
        .ok_or_else(|| format!("no hardpoint `{hp}` in [{sec}.hardpoints]"))?;
    let arr = match v {
        toml::Value::Array(a) => a,
        toml::Value::Table(tb) => match tb.get_mut("xyz") {
            Some(toml::Value::Array(a)) => a,
            _ => return Err(format!("hardpoint `{name}` has no `xyz`")),
        },
        _ => {
            return Err(format!(
                "hardpoint `{name}` is neither [x, y, z] nor a table with `xyz`"
            ));
        }
    };
    if arr.len() != 3 {
        return Err(format!(
            "hardpoint `{name}` does not have three coordinates"
        ));
    }
    Ok(arr)
}

fn num(v: &toml::Value) -> Option<f64> {
    match v {
        toml::Value::Float(x) => Some(*x),
        toml::Value::Integer(i) => Some(*i as f64),
        _ => None,
    }
}

fn read_point(t: &mut toml::Table, name: &str) -> Result<[f64; 3], String> {
    let a = hardpoint_mut(t, name)?;
    let mut p = [0.0; 3];
    for (k, x) in a.iter().enumerate() {
        p[k] = num(x)
            .ok_or_else(|| format!("hardpoint `{name}`: coordinate {} is not a number", k + 1))?;
    }
    Ok(p)
}

fn write_point(t: &mut toml::Table, name: &str, p: [f64; 3]) -> Result<(), String> {
    let a = hardpoint_mut(t, name)?;
    for (k, x) in p.iter().enumerate() {
        a[k] = toml::Value::Float(*x);
    }
    Ok(())
}

fn unit(d: [f64; 3], what: &str) -> Result<[f64; 3], String> {
    let n = d.iter().map(|x| x * x).sum::<f64>().sqrt();
    if !(n.is_finite() && n > 0.0) {
        return Err(format!("the move's {what} {d:?} has no direction"));
    }
    Ok([d[0] / n, d[1] / n, d[2] / n])
}

/// Sets the scalar at a key path like `front.springs[0].rate_n_per_mm`.
fn set_key(t: &mut toml::Table, key: &str, v: f64) -> Result<(), String> {
    let parts: Vec<&str> = key.split('.').collect();
    let mut cur: &mut toml::Value = t
        .get_mut(parts[0].split('[').next().unwrap_or_default())
        .ok_or_else(|| format!("key `{key}`: no `{}`", parts[0]))?;
    let index = |seg: &str| -> Result<(String, Option<usize>), String> {
        match seg.split_once('[') {
            Some((n, rest)) => {
                let i = rest
                    .strip_suffix(']')
                    .and_then(|x| x.parse::<usize>().ok())
                    .ok_or_else(|| format!("key `{key}`: bad index in `{seg}`"))?;
                Ok((n.to_string(), Some(i)))
            }
            None => Ok((seg.to_string(), None)),
        }
    };
    let (_, i0) = index(parts[0])?;
    if let Some(i) = i0 {
        cur = cur
            .get_mut(i)
            .ok_or_else(|| format!("key `{key}`: no element {i} of `{}`", parts[0]))?;
    }
    for seg in &parts[1..] {
        let (n, i) = index(seg)?;
        cur = cur
            .get_mut(n.as_str())
            .ok_or_else(|| format!("key `{key}`: no `{n}`"))?;
        if let Some(i) = i {
            cur = cur
                .get_mut(i)
                .ok_or_else(|| format!("key `{key}`: no element {i} of `{n}`"))?;
        }
    }
    match cur {
        toml::Value::Float(_) | toml::Value::Integer(_) => {
            *cur = toml::Value::Float(v);
            Ok(())
        }
        _ => Err(format!("key `{key}` is not a number")),
    }
}
