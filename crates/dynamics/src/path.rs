//! Road paths on the plane `z = 0`: a chain of segments (lines, arcs,
//! clothoids, half-cosine lateral shifts) turned into a dense
//! table of stations, and the projection of a point onto it (the path-frame
//! errors a rider steers by).
//!
//! A path starts at the origin heading along +x (ISO 8855: y left); each
//! segment continues from the end of the one before, tangent to it.
//! Curvature is positive turning left. Arc length `s` runs from 0.
//!
//! ## Invariants
//! * The table's spacing is at most [`TABLE_STEP_M`]; between stations
//!   the path is a cubic Hermite curve ([`Path::at`]), C¹ in position and
//!   heading with continuous curvature, exact in heading on lines, arcs
//!   and clothoids.
//! * [`Path::project`] finds the foot point on that smooth curve (not on
//!   a chord), so the path-frame errors are smooth functions of the
//!   position: an error-controlled integration of a rider steering by
//!   them never meets a corner at a station.
//! * [`Path::mirrored`] is the exact mirror image (y, heading and
//!   curvature negated) of the same table: a left-hand and a right-hand
//!   route differ by nothing else.
//! * Every function is pure; bad segments are typed errors.

use crate::DynamicsError;
use std::f64::consts::PI;

/// Largest spacing of the station table, m.
pub const TABLE_STEP_M: f64 = 0.02;

/// One piece of a path, continuing tangentially from the previous one.
#[derive(Debug, Clone, PartialEq)]
pub enum Segment {
    /// A straight line.
    Line {
        /// Length, m (> 0).
        length_m: f64,
    },
    /// A circular arc.
    Arc {
        /// Arc length, m (> 0).
        length_m: f64,
        /// Radius, m: positive turning left, negative right (|R| > 0).
        radius_m: f64,
    },
    /// A clothoid: curvature linear in arc length.
    Clothoid {
        /// Arc length, m (> 0).
        length_m: f64,
        /// Curvature at its start, 1/m (positive left).
        start_curvature: f64,
        /// Curvature at its end, 1/m.
        end_curvature: f64,
    },
    /// A lateral shift along the current heading: `y = h (1 − cos(π x/ℓ))/2`
    /// for `x ∈ [0, ℓ]` (zero curvature at both ends' headings, a smooth
    /// lane change).
    Shift {
        /// Length along the heading, ℓ, m (> 0).
        length_m: f64,
        /// Lateral offset, h, m (positive left).
        offset_m: f64,
    },
}

/// A point of the path.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PathPoint {
    /// Arc length, m.
    pub s_m: f64,
    /// Position, m.
    pub x_m: f64,
    /// Position, m.
    pub y_m: f64,
    /// Heading of the tangent, rad (from +x, positive left).
    pub heading_rad: f64,
    /// Curvature, 1/m (positive left).
    pub curvature: f64,
}

/// Where a point lies relative to the path.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Projection {
    /// The nearest path point.
    pub point: PathPoint,
    /// Signed lateral distance of the point from the path, m (positive:
    /// to the left of the path).
    pub lateral_m: f64,
}

/// A path as a table of stations.
#[derive(Debug, Clone, PartialEq)]
pub struct Path {
    pts: Vec<PathPoint>,
    /// Curvature at `s = j · TABLE_STEP_M` (for constant-time previews).
    kappa: Vec<f64>,
    /// Heading at `s = j · TABLE_STEP_M`.
    psi: Vec<f64>,
    /// `(cos, sin)` of each station's heading (its unit tangent).
    tan: Vec<(f64, f64)>,
}

fn bad(m: String) -> DynamicsError {
    DynamicsError::InvalidOption(m)
}

fn positive(what: &str, x: f64) -> Result<f64, DynamicsError> {
    if x.is_finite() && x > 0.0 {
        Ok(x)
    } else {
        Err(bad(format!("path: {what} {x} must be positive and finite")))
    }
}

fn finite(what: &str, x: f64) -> Result<f64, DynamicsError> {
    if x.is_finite() {
        Ok(x)
    } else {
        Err(bad(format!("path: {what} {x} must be finite")))
    }
}

/// Longest path accepted, m (bounds the table).
pub const MAX_LENGTH_M: f64 = 20_000.0;

impl Path {
    /// Builds the table of `segments` from the origin heading +x.
    pub fn new(segments: &[Segment]) -> Result<Path, DynamicsError> {
        if segments.is_empty() {
            return Err(bad("path: no segments".into()));
        }
        let mut pts = vec![PathPoint {
            s_m: 0.0,
            x_m: 0.0,
            y_m: 0.0,
            heading_rad: 0.0,
            curvature: 0.0,
        }];
        let mut total = 0.0;
        for (i, seg) in segments.iter().enumerate() {
            let n = i + 1;
            let len = match seg {
                Segment::Line { length_m }
                | Segment::Arc { length_m, .. }
                | Segment::Clothoid { length_m, .. }
                | Segment::Shift { length_m, .. } => {
                    positive(&format!("segment {n} length"), *length_m)?
                }
            };
            total += len;
            if total > MAX_LENGTH_M {
                return Err(bad(format!(
                    "path: longer than {MAX_LENGTH_M} m at segment {n}"
                )));
            }
            let start = *pts.last().ok_or_else(|| bad("path: empty table".into()))?;
            match *seg {
                Segment::Line { length_m } => curve(&mut pts, start, length_m, 0.0, 0.0),
                Segment::Arc { length_m, radius_m } => {
                    let r = finite(&format!("segment {n} radius"), radius_m)?;
                    if r.abs() < 1e-3 {
                        return Err(bad(format!("path: segment {n} radius {r} m is too small")));
                    }
                    curve(&mut pts, start, length_m, 1.0 / r, 1.0 / r)
                }
                Segment::Clothoid {
                    length_m,
                    start_curvature,
                    end_curvature,
                } => {
                    let k0 = finite(&format!("segment {n} start curvature"), start_curvature)?;
                    let k1 = finite(&format!("segment {n} end curvature"), end_curvature)?;
                    if k0.abs().max(k1.abs()) > 1e3 {
                        return Err(bad(format!("path: segment {n} curvature above 1000 1/m")));
                    }
                    curve(&mut pts, start, length_m, k0, k1)
                }
                Segment::Shift { length_m, offset_m } => {
                    let h = finite(&format!("segment {n} offset"), offset_m)?;
                    let w = PI / length_m;
                    let f = |x: f64| {
                        (
                            0.5 * h * (1.0 - (w * x).cos()),
                            0.5 * h * w * (w * x).sin(),
                            0.5 * h * w * w * (w * x).cos(),
                        )
                    };
                    graph(&mut pts, start, length_m, f)
                }
            }
        }
        Ok(Path::from_points(pts))
    }

    fn from_points(pts: Vec<PathPoint>) -> Path {
        let tan = pts
            .iter()
            .map(|q| (q.heading_rad.cos(), q.heading_rad.sin()))
            .collect();
        let mut p = Path {
            pts,
            kappa: Vec::new(),
            psi: Vec::new(),
            tan,
        };
        let n = (p.length_m() / TABLE_STEP_M).ceil() as usize + 1;
        let table: Vec<PathPoint> = (0..=n).map(|j| p.at(j as f64 * TABLE_STEP_M)).collect();
        p.kappa = table.iter().map(|q| q.curvature).collect();
        p.psi = table.iter().map(|q| q.heading_rad).collect();
        p
    }

    /// Total arc length, m.
    pub fn length_m(&self) -> f64 {
        self.pts.last().map_or(0.0, |p| p.s_m)
    }

    /// The stations of the table.
    pub fn points(&self) -> &[PathPoint] {
        &self.pts
    }

    /// The mirror image about the x axis (a right-hand route from a
    /// left-hand one).
    pub fn mirrored(&self) -> Path {
        Path {
            pts: self
                .pts
                .iter()
                .map(|p| PathPoint {
                    y_m: -p.y_m,
                    heading_rad: -p.heading_rad,
                    curvature: -p.curvature,
                    ..*p
                })
                .collect(),
            kappa: self.kappa.iter().map(|k| -k).collect(),
            psi: self.psi.iter().map(|k| -k).collect(),
            tan: self.tan.iter().map(|&(c, s)| (c, -s)).collect(),
        }
    }

    /// Index of the last station at or before `s` (clamped).
    fn index(&self, s: f64) -> usize {
        let n = self.pts.len();
        if n < 2 || s <= 0.0 {
            return 0;
        }
        match self.pts.binary_search_by(|p| p.s_m.total_cmp(&s)) {
            Ok(i) => i.min(n - 2),
            Err(i) => (i.saturating_sub(1)).min(n - 2),
        }
    }

    /// The path point at arc length `s`: cubic Hermite between stations
    /// (position with the stations' unit tangents, heading with their
    /// curvatures as slopes), so position and heading are C¹ in `s` and
    /// the curvature (the heading's derivative) is continuous. A line or a
    /// clothoid (heading at most quadratic in `s`) is reproduced exactly in
    /// heading. Clamped at the start; beyond the end the path continues
    /// straight.
    pub fn at(&self, s: f64) -> PathPoint {
        let n = self.pts.len();
        if n < 2 {
            return self.pts[0];
        }
        let last = self.pts[n - 1];
        if s >= last.s_m {
            let d = s - last.s_m;
            return PathPoint {
                s_m: s,
                x_m: last.x_m + d * last.heading_rad.cos(),
                y_m: last.y_m + d * last.heading_rad.sin(),
                heading_rad: last.heading_rad,
                curvature: 0.0,
            };
        }
        let i = self.index(s);
        let (a, b) = (self.pts[i], self.pts[i + 1]);
        let l = b.s_m - a.s_m;
        let t = ((s - a.s_m) / l).clamp(0.0, 1.0);
        let [h00, h10, h01, h11] = hermite(t);
        let t2 = t * t;
        let (d00, d10, d11) = (6.0 * (t2 - t), 3.0 * t2 - 4.0 * t + 1.0, 3.0 * t2 - 2.0 * t);
        let ((ca, sa), (cb, sb)) = (self.tan[i], self.tan[i + 1]);
        PathPoint {
            s_m: s,
            x_m: h00 * a.x_m + h10 * l * ca + h01 * b.x_m + h11 * l * cb,
            y_m: h00 * a.y_m + h10 * l * sa + h01 * b.y_m + h11 * l * sb,
            heading_rad: h00 * a.heading_rad
                + h10 * l * a.curvature
                + h01 * b.heading_rad
                + h11 * l * b.curvature,
            curvature: (d00 * (a.heading_rad - b.heading_rad)) / l
                + d10 * a.curvature
                + d11 * b.curvature,
        }
    }

    /// Heading at `s` from the uniform tables (cubic Hermite with the
    /// tabled curvatures as slopes; constant beyond the ends).
    fn heading_uniform(&self, s: f64) -> f64 {
        let n = self.psi.len();
        if n == 0 {
            return 0.0;
        }
        if s.is_nan() || s <= 0.0 {
            return self.psi[0];
        }
        let f = s / TABLE_STEP_M;
        let j = f.floor() as usize;
        if j + 1 >= n {
            return self.psi[n - 1];
        }
        let [h00, h10, h01, h11] = hermite(f - j as f64);
        h00 * self.psi[j]
            + h10 * TABLE_STEP_M * self.kappa[j]
            + h01 * self.psi[j + 1]
            + h11 * TABLE_STEP_M * self.kappa[j + 1]
    }

    /// Mean curvature over `[s − ds/2, s + ds/2]`, the heading change over
    /// the interval divided by its length, in constant time: a C¹ function
    /// of `s` even where the curvature has a corner (a clothoid meeting an
    /// arc) or a step (a half-cosine shift meeting a line), so that a
    /// previewing rider's command stays smooth as the preview points pass
    /// them. `ds` below 1 µm: the curvature at `s`.
    pub fn mean_curvature(&self, s: f64, ds: f64) -> f64 {
        if ds.is_nan() || ds <= 1e-6 {
            return self.curvature_at(s);
        }
        (self.heading_uniform(s + 0.5 * ds) - self.heading_uniform(s - 0.5 * ds)) / ds
    }

    /// The mean curvatures ([`Path::mean_curvature`]) of the `n`
    /// contiguous cells centred on `s0 + i · ds`, `i = 0..n`, into `out`
    /// (cleared first): `n + 1` heading lookups, the cells sharing their
    /// boundaries.
    pub fn mean_curvatures(&self, s0: f64, ds: f64, n: usize, out: &mut Vec<f64>) {
        out.clear();
        if ds.is_nan() || ds <= 1e-6 {
            out.extend((0..n).map(|i| self.curvature_at(s0 + ds * i as f64)));
            return;
        }
        let mut prev = self.heading_uniform(s0 - 0.5 * ds);
        for i in 0..n {
            let next = self.heading_uniform(s0 + ds * (i as f64 + 0.5));
            out.push((next - prev) / ds);
            prev = next;
        }
    }

    /// Curvature at `s` (0 beyond the ends), interpolated in constant
    /// time on a uniform table of spacing [`TABLE_STEP_M`].
    pub fn curvature_at(&self, s: f64) -> f64 {
        if s.is_nan() || s < 0.0 || s >= self.length_m() {
            return 0.0;
        }
        let f = s / TABLE_STEP_M;
        let j = f.floor() as usize;
        match (self.kappa.get(j), self.kappa.get(j + 1)) {
            (Some(a), Some(b)) => a + (f - j as f64) * (b - a),
            (Some(a), None) => *a,
            _ => 0.0,
        }
    }

    /// Projects `(x, y)` onto the path, searching the stations within
    /// `window_m` of `s_guess` (a rider's running estimate of its station).
    pub fn project(&self, x: f64, y: f64, s_guess: f64, window_m: f64) -> Projection {
        let n = self.pts.len();
        let lo = self.index(s_guess - window_m);
        let hi = (self.index(s_guess + window_m) + 1).min(n - 1).max(lo + 1);
        // Squared distance to chord `i` and the foot's place on it.
        let chord = |i: usize| -> (f64, usize, f64) {
            let (a, b) = (self.pts[i], self.pts[(i + 1).min(n - 1)]);
            let (dx, dy) = (b.x_m - a.x_m, b.y_m - a.y_m);
            let l2 = dx * dx + dy * dy;
            let t = if l2 > 0.0 {
                (((x - a.x_m) * dx + (y - a.y_m) * dy) / l2).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let (px, py) = (a.x_m + t * dx, a.y_m + t * dy);
            ((x - px).powi(2) + (y - py).powi(2), i, t)
        };
        // The nearest chord: descend from the one at `s_guess` while the
        // distance falls, within the window (the distance along a path
        // that does not fold back within the window has one minimum).
        let start = self.index(s_guess).clamp(lo, hi - 1);
        let mut best = chord(start);
        let mut i = start + 1;
        while i < hi {
            let c = chord(i);
            if c.0 >= best.0 {
                break;
            }
            best = c;
            i += 1;
        }
        if best.1 == start {
            let mut i = start;
            while i > lo {
                i -= 1;
                let c = chord(i);
                if c.0 >= best.0 {
                    break;
                }
                best = c;
            }
        }
        let (_, i, t) = best;
        let mut s = if n < 2 {
            0.0
        } else {
            self.pts[i].s_m + t * (self.pts[i + 1].s_m - self.pts[i].s_m)
        };
        // Beyond the end the path runs on straight.
        let last = self.pts[n - 1];
        if i + 2 >= n && t >= 1.0 {
            let along =
                (x - last.x_m) * last.heading_rad.cos() + (y - last.y_m) * last.heading_rad.sin();
            if along > 0.0 {
                s = last.s_m + along;
            }
        }
        // The chord's foot refined onto the smooth path: Newton on the foot
        // condition `(P − c(s)) · t(s) = 0` (its derivative `−(1 − κ e)`,
        // `e` the lateral distance). The chord's foot is within about
        // `e κ ds / 2` of the root (3e-4 m at e = 0.3 m, κ = 0.1 1/m); two
        // steps leave O(κ³ (e ds)⁴), far below 1e-12 m, so the station and
        // the errors are smooth functions of the point, not of the chord
        // it projects on.
        let mut p = self.at(s);
        if n >= 2 {
            for _ in 0..2 {
                let (c, sn) = (p.heading_rad.cos(), p.heading_rad.sin());
                let (dx, dy) = (x - p.x_m, y - p.y_m);
                let along = dx * c + dy * sn;
                let lateral = -dx * sn + dy * c;
                let denom = (1.0 - p.curvature * lateral).max(0.1);
                s = (s + along / denom).max(0.0);
                p = self.at(s);
            }
        }
        let lateral = -(x - p.x_m) * p.heading_rad.sin() + (y - p.y_m) * p.heading_rad.cos();
        Projection {
            point: p,
            lateral_m: lateral,
        }
    }
}

/// The cubic Hermite basis at `t ∈ [0, 1]`: the weights of the start
/// value, start slope (per unit `t`), end value and end slope.
fn hermite(t: f64) -> [f64; 4] {
    let (t2, t3) = (t * t, t * t * t);
    [
        2.0 * t3 - 3.0 * t2 + 1.0,
        t3 - 2.0 * t2 + t,
        3.0 * t2 - 2.0 * t3,
        t3 - t2,
    ]
}

/// Appends stations of a curve of linear curvature `k0 → k1` over `len`
/// from `start` (heading in closed form, position by Simpson's rule on
/// each sub-step).
fn curve(pts: &mut Vec<PathPoint>, start: PathPoint, len: f64, k0: f64, k1: f64) {
    let n = (len / TABLE_STEP_M).ceil().max(1.0) as usize;
    let h = len / n as f64;
    let dk = (k1 - k0) / len;
    let th = |s: f64| start.heading_rad + k0 * s + 0.5 * dk * s * s;
    let (mut x, mut y) = (start.x_m, start.y_m);
    for j in 1..=n {
        let (sa, sb) = ((j - 1) as f64 * h, j as f64 * h);
        let sm = 0.5 * (sa + sb);
        x += h / 6.0 * (th(sa).cos() + 4.0 * th(sm).cos() + th(sb).cos());
        y += h / 6.0 * (th(sa).sin() + 4.0 * th(sm).sin() + th(sb).sin());
        pts.push(PathPoint {
            s_m: start.s_m + sb,
            x_m: x,
            y_m: y,
            heading_rad: th(sb),
            curvature: k0 + dk * sb,
        });
    }
}

/// Appends stations of the graph `y = f(x)` (`f` returns `y, y', y''`)
/// along the heading of `start` over `len` (arc length by the chords).
fn graph(pts: &mut Vec<PathPoint>, start: PathPoint, len: f64, f: impl Fn(f64) -> (f64, f64, f64)) {
    // The arc is longer than `len`: refine so that chords stay short.
    let (_, d1max, _) = (0..=64)
        .map(|k| f(len * k as f64 / 64.0))
        .fold((0.0, 0.0f64, 0.0), |a, b| (0.0, a.1.max(b.1.abs()), 0.0));
    let stretch = (1.0 + d1max * d1max).sqrt();
    let n = (len * stretch / TABLE_STEP_M).ceil().max(1.0) as usize;
    let (c, sn) = (start.heading_rad.cos(), start.heading_rad.sin());
    let (y0, _, _) = f(0.0);
    let mut prev = (start.x_m, start.y_m);
    let mut s = start.s_m;
    for j in 1..=n {
        let xl = len * j as f64 / n as f64;
        let (yl, d1, d2) = f(xl);
        let yl = yl - y0;
        let (px, py) = (start.x_m + xl * c - yl * sn, start.y_m + xl * sn + yl * c);
        s += ((px - prev.0).powi(2) + (py - prev.1).powi(2)).sqrt();
        prev = (px, py);
        pts.push(PathPoint {
            s_m: s,
            x_m: px,
            y_m: py,
            heading_rad: start.heading_rad + d1.atan(),
            curvature: d2 / (1.0 + d1 * d1).powf(1.5),
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_arc_closes_into_a_circle() {
        let r = 20.0;
        let p = Path::new(&[Segment::Arc {
            length_m: 2.0 * PI * r,
            radius_m: r,
        }])
        .unwrap();
        let end = p.at(p.length_m());
        assert!(end.x_m.abs() < 1e-9 && end.y_m.abs() < 1e-9, "{end:?}");
        assert!((end.heading_rad - 2.0 * PI).abs() < 1e-12);
        // A point 1 m outside the circle at a quarter turn.
        // The smooth path's foot point, not a chord's: exact to the
        // Hermite interpolation of the circle (O(ds⁴/R³)).
        let q = p.project(r + 1.0, r, 0.5 * PI * r, 3.0);
        assert!((q.lateral_m + 1.0).abs() < 1e-9, "{q:?}");
        assert!((q.point.s_m - 0.5 * PI * r).abs() < 1e-9, "{q:?}");
        assert!((q.point.curvature - 1.0 / r).abs() < 1e-12);
    }

    #[test]
    fn a_shift_ends_offset_and_parallel_and_mirrors_exactly() {
        let p = Path::new(&[
            Segment::Line { length_m: 10.0 },
            Segment::Shift {
                length_m: 30.0,
                offset_m: 3.5,
            },
            Segment::Line { length_m: 5.0 },
        ])
        .unwrap();
        let end = p.at(p.length_m());
        assert!((end.y_m - 3.5).abs() < 1e-12 && (end.x_m - 45.0).abs() < 1e-9);
        assert!(end.heading_rad.abs() < 1e-12);
        // Peak curvature of the half cosine: h/2 (π/ℓ)² (at its ends).
        let kmax = p
            .points()
            .iter()
            .map(|q| q.curvature.abs())
            .fold(0.0, f64::max);
        assert!((kmax - 1.75 * (PI / 30.0).powi(2)).abs() < 1e-9, "{kmax}");
        let m = p.mirrored();
        for (a, b) in p.points().iter().zip(m.points()) {
            assert_eq!(a.y_m, -b.y_m);
            assert_eq!(a.curvature, -b.curvature);
        }
        let q = p.project(20.0, 0.0, 20.0, 5.0);
        let r = m.project(20.0, 0.0, 20.0, 5.0);
        assert_eq!(q.lateral_m, -r.lateral_m);
    }

    #[test]
    fn a_clothoid_has_the_closed_form_heading() {
        let p = Path::new(&[Segment::Clothoid {
            length_m: 10.0,
            start_curvature: 0.0,
            end_curvature: 0.1,
        }])
        .unwrap();
        let end = p.at(10.0);
        assert!((end.heading_rad - 0.5).abs() < 1e-12);
        // Fresnel integrals by series: x = ∫ cos(a s²), a = 0.005.
        let a: f64 = 0.005;
        let (mut x, mut y) = (0.0, 0.0);
        let mut term_sign = 1.0;
        let mut fact = 1.0;
        for k in 0..12 {
            let kf = k as f64;
            if k > 0 {
                fact *= 2.0 * kf * (2.0 * kf - 1.0);
            }
            x += term_sign * a.powi(2 * k) * 10f64.powi(4 * k + 1) / (fact * (4.0 * kf + 1.0));
            let fo = fact * (2.0 * kf + 1.0);
            y += term_sign * a.powi(2 * k + 1) * 10f64.powi(4 * k + 3) / (fo * (4.0 * kf + 3.0));
            term_sign = -term_sign;
        }
        assert!(
            (end.x_m - x).abs() < 1e-9 && (end.y_m - y).abs() < 1e-9,
            "{end:?} vs {x} {y}"
        );
    }

    #[test]
    fn between_stations_a_clothoid_keeps_its_closed_form_heading() {
        // Heading 0.005 s², curvature 0.01 s: quadratic and linear in s,
        // which the Hermite interpolation reproduces between stations.
        let p = Path::new(&[Segment::Clothoid {
            length_m: 10.0,
            start_curvature: 0.0,
            end_curvature: 0.1,
        }])
        .unwrap();
        for s in [0.013, 3.3337, 7.90101, 9.999] {
            let q = p.at(s);
            assert!((q.heading_rad - 0.005 * s * s).abs() < 1e-12, "{s}: {q:?}");
            assert!((q.curvature - 0.01 * s).abs() < 1e-12, "{s}: {q:?}");
        }
        // The uniform tables give the same heading: a cell's mean
        // curvature is the curvature at its centre.
        for s in [0.5, 3.3337, 7.90101] {
            assert!((p.mean_curvature(s, 0.3) - 0.01 * s).abs() < 1e-12, "{s}");
        }
    }

    #[test]
    fn the_mean_curvature_across_a_step_is_the_arcs_share() {
        // A line meets an arc of radius 20 m at s = 10 m: the curvature
        // steps from 0 to 0.05 1/m; the mean over [9.75, 10.75] m is
        // 0.75 · 0.05.
        let p = Path::new(&[
            Segment::Line { length_m: 10.0 },
            Segment::Arc {
                length_m: 5.0,
                radius_m: 20.0,
            },
        ])
        .unwrap();
        assert!((p.mean_curvature(10.25, 1.0) - 0.0375).abs() < 1e-12);
        assert!(p.mean_curvature(9.0, 1.0).abs() < 1e-15);
        assert!((p.mean_curvature(12.0, 1.0) - 0.05).abs() < 1e-12);
        // Beyond the end the path runs straight.
        assert!((p.mean_curvature(15.0, 1.0) - 0.025).abs() < 1e-12);
        assert_eq!(p.mean_curvature(30.0, 1.0), 0.0);
        assert_eq!(p.mean_curvature(12.0, 0.0), p.curvature_at(12.0));
        // Contiguous cells, sharing their boundaries, give the same means.
        let mut out = Vec::new();
        p.mean_curvatures(8.3, 0.17, 60, &mut out);
        assert_eq!(out.len(), 60);
        for (i, k) in out.iter().enumerate() {
            let one = p.mean_curvature(8.3 + 0.17 * i as f64, 0.17);
            assert!((k - one).abs() < 1e-12, "{i}: {k} vs {one}");
        }
    }

    #[test]
    fn the_station_and_lateral_error_are_smooth_across_stations() {
        // Points moving in a straight line across a clothoid, 0.3 m to
        // its left: the second differences of the station and of the
        // lateral error are those of smooth functions (O(h²)), with none
        // of the corners a chord polyline puts at every station (the
        // chord foot's station bends by about e·κ·ds/ds ≈ 1e-6 per
        // station here).
        let p = Path::new(&[Segment::Clothoid {
            length_m: 20.0,
            start_curvature: 0.0,
            end_curvature: 0.1,
        }])
        .unwrap();
        let h = 1e-4;
        let at = |u: f64| p.project(u, 0.3 + 0.02 * u, u, 2.0);
        let (mut ws, mut we) = (0.0f64, 0.0f64);
        let mut u = 5.0;
        while u < 5.2 {
            let (a, b, c) = (at(u - h), at(u), at(u + h));
            ws = ws.max((c.point.s_m - 2.0 * b.point.s_m + a.point.s_m).abs());
            we = we.max((c.lateral_m - 2.0 * b.lateral_m + a.lateral_m).abs());
            u += 0.37 * h;
        }
        assert!(ws < 1e-9 && we < 1e-9, "station {ws:e}, lateral {we:e}");
    }

    #[test]
    fn bad_segments_are_errors() {
        assert!(Path::new(&[]).is_err());
        assert!(Path::new(&[Segment::Line { length_m: -1.0 }]).is_err());
        assert!(
            Path::new(&[Segment::Arc {
                length_m: 1.0,
                radius_m: f64::NAN
            }])
            .is_err()
        );
        assert!(Path::new(&[Segment::Line { length_m: 1e9 }]).is_err());
    }
}
