//! Linear stability of upright straight running over a list of speeds:
//! eigenvalues, named modes (unique names per speed), the wobble, the
//! weave and capsize speeds (crossings of the imaginary axis by band, with
//! notes when the range holds none), and the roll-per-steering-torque
//! frequency response of the paper's Eq. 8 with its lag.
//!
//! With rolling contact the model is linearised once in the benchmark form
//! of Meijaard et al. (2007) ([`BenchmarkForm`]); on tires a first-order
//! state space is built about the static equilibrium at every speed
//! ([`crate::linear::state_space`]).

use super::AnalysisError;
use super::names::{coordinate_name, rate_name, unique_names};
use crate::DynamicsError;
use crate::linear::{
    BenchmarkForm, Crossing, Mode, ModeKind, WOBBLE_MIN_HZ, benchmark_form, crossings_below,
    crossings_of, load_vector, state_space,
};
use crate::model::{Coord, Load, Model, ModelSpec};
use nalgebra::{Complex, DVector};

/// What [`stability`] computes.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct StabilityOptions {
    /// Speeds, m/s, in increasing order.
    pub speeds_mps: Vec<f64>,
    /// Lower end of the crossing scan, m/s (default: the first speed); the
    /// scan runs to the last speed in `speeds_mps.len() − 1` equal
    /// intervals, each sign change refined by bisection to 1e-6 m/s.
    pub scan_start_mps: Option<f64>,
    /// Frequencies of the roll-per-steering-torque response, Hz (none:
    /// no response).
    pub frf_hz: Option<Vec<f64>>,
}

/// How the model was linearised.
#[derive(Debug, Clone, PartialEq)]
pub enum Linearisation {
    /// Rolling contact: the benchmark form at the design position.
    Benchmark(Box<BenchmarkForm>),
    /// Tires: a state space about the static equilibrium at each speed.
    OnTires {
        /// How far the body sits down on its tires at the equilibrium, m.
        sink_m: f64,
    },
}

/// The roll-per-steering-torque response `φ/τ` (rad/(N·m)).
#[derive(Debug, Clone, PartialEq)]
pub struct FrequencyResponse {
    /// Frequencies, Hz.
    pub frequencies_hz: Vec<f64>,
    /// Per speed, the response at each frequency.
    pub response: Vec<Vec<Complex<f64>>>,
}

/// A crossing with what it means.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LabelledCrossing {
    /// The crossing.
    pub crossing: Crossing,
    /// What it is ([`crossing_label`]).
    pub label: &'static str,
}

/// The wobble at one speed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WobblePoint {
    /// Speed, m/s.
    pub speed_mps: f64,
    /// Damped frequency, Hz.
    pub frequency_hz: f64,
    /// Damping ratio.
    pub damping_ratio: f64,
}

/// Eigenvalues against speed and the stability crossings.
#[derive(Debug, Clone, PartialEq)]
pub struct Stability {
    /// Names of the coordinates (rolling contact) or rates (tires) that
    /// name the modes.
    pub coords: Vec<String>,
    /// The speeds, m/s.
    pub speeds: Vec<f64>,
    /// Per speed, the eigenvalues sorted by real part, then imaginary part.
    pub eigenvalues: Vec<Vec<Complex<f64>>>,
    /// Per speed, the modes (complex pairs once, `Im λ > 0`).
    pub modes: Vec<Vec<Mode>>,
    /// Per speed, the modes' names, unique at that speed.
    pub mode_names: Vec<Vec<String>>,
    /// Crossings of every class of modes.
    pub crossings: Vec<Crossing>,
    /// Crossings of the weave band (oscillations below
    /// [`WOBBLE_MIN_HZ`]): the weave speed comes from these, never from a
    /// wheel-spin or co-link mode.
    pub weave_crossings: Vec<Crossing>,
    /// How the model was linearised.
    pub linearisation: Linearisation,
    /// The frequency response, when asked for.
    pub frf: Option<FrequencyResponse>,
    /// The steering joint (the input of the response).
    pub steer_joint: String,
}

/// Linear stability of `model` (built from `spec`) over a list of speeds.
///
/// ```no_run
/// # fn demo(model: &trike_dynamics::model::Model, spec: &trike_dynamics::model::ModelSpec)
/// # -> Result<(), trike_dynamics::analysis::AnalysisError> {
/// use trike_dynamics::analysis::{StabilityOptions, stability};
/// let opts = StabilityOptions {
///     speeds_mps: (0..=100).map(|k| 0.1 * k as f64).collect(),
///     ..Default::default()
/// };
/// let s = stability(model, spec, &opts)?;
/// println!("weave {:?} m/s, capsize {:?} m/s", s.weave_speed(), s.capsize_speed());
/// # Ok(()) }
/// ```
///
/// # Errors
/// No static equilibrium on the tires, a linearisation or eigenvalue solve
/// that fails, or no roll coordinate for the frequency response.
pub fn stability(
    model: &Model,
    spec: &ModelSpec,
    opts: &StabilityOptions,
) -> Result<Stability, AnalysisError> {
    let mut s = if model.has_tires() {
        on_tires(model, spec, opts)?
    } else {
        rolling(model, spec, opts)?
    };
    s.mode_names = s.modes.iter().map(|ms| mode_names(&s.coords, ms)).collect();
    Ok(s)
}

/// The lower end, upper end and number of intervals of the crossing scan,
/// `None` for fewer than two speeds.
fn scan(opts: &StabilityOptions) -> Option<(f64, f64, usize)> {
    let v = &opts.speeds_mps;
    (v.len() > 1).then(|| {
        (
            opts.scan_start_mps.unwrap_or(v[0]),
            v[v.len() - 1],
            v.len() - 1,
        )
    })
}

/// A mode's name: its kind, or the coordinate that dominates it.
fn mode_name(coords: &[String], m: &Mode) -> String {
    match m.kind {
        ModeKind::Coordinate(k) => format!("{} mode", coords.get(k).map_or("?", String::as_str)),
        k => k.name(),
    }
}

/// The names of the modes at one speed, made unique ([`unique_names`]).
pub fn mode_names(coords: &[String], ms: &[Mode]) -> Vec<String> {
    let base: Vec<String> = ms.iter().map(|m| mode_name(coords, m)).collect();
    unique_names(&base)
}

/// On tires: the first-order state space about straight running from the
/// static equilibrium at every speed.
fn on_tires(
    m: &Model,
    spec: &ModelSpec,
    opts: &StabilityOptions,
) -> Result<Stability, AnalysisError> {
    let steer = m.internal(0);
    let steer_joint = coordinate_name(spec, steer);
    let q_eq = m
        .static_equilibrium(&DVector::zeros(m.n_coords()))
        .map_err(AnalysisError::Equilibrium)?;
    let speeds = opts.speeds_mps.clone();
    let (mut eig, mut modes, mut frf_rows) = (Vec::new(), Vec::new(), Vec::new());
    let mut rate_coords = Vec::new();
    for v in &speeds {
        let ss = state_space(m, &q_eq, *v, Some(&steer_joint))?;
        eig.push(ss.eigenvalues()?);
        modes.push(ss.modes(steer)?);
        if let Some(fs) = &opts.frf_hz {
            let roll = ss
                .position_of(Coord::Roll as usize)
                .ok_or(AnalysisError::NoRoll("roll is not in the state"))?;
            frf_rows.push(
                fs.iter()
                    .map(|f| ss.frequency_response(roll, *f))
                    .collect::<Result<Vec<_>, _>>()?,
            );
        }
        rate_coords = ss.rate_coords.clone();
    }
    let (crossings, weave_crossings) = tire_crossings(m, &q_eq, opts)?;
    Ok(Stability {
        coords: rate_coords.iter().map(|&c| rate_name(spec, c)).collect(),
        speeds,
        eigenvalues: eig,
        modes,
        mode_names: Vec::new(),
        crossings,
        weave_crossings,
        linearisation: Linearisation::OnTires {
            sink_m: -q_eq[Coord::Z as usize],
        },
        frf: opts.frf_hz.clone().map(|fs| FrequencyResponse {
            frequencies_hz: fs,
            response: frf_rows,
        }),
        steer_joint,
    })
}

/// Crossings of all classes and of the weave band on tires. Both scans ask
/// for the eigenvalues at the same speeds (and some of the same bisection
/// points): each speed is linearised once.
fn tire_crossings(
    m: &Model,
    q_eq: &DVector<f64>,
    opts: &StabilityOptions,
) -> Result<(Vec<Crossing>, Vec<Crossing>), AnalysisError> {
    let Some((lo, hi, n)) = scan(opts) else {
        return Ok((Vec::new(), Vec::new()));
    };
    let seen = std::cell::RefCell::new(std::collections::HashMap::new());
    let probe = |v: f64| -> Result<Vec<Complex<f64>>, DynamicsError> {
        if let Some(e) = seen.borrow().get(&v.to_bits()) {
            return Ok(Vec::clone(e));
        }
        let e = state_space(m, q_eq, v, None)?.eigenvalues()?;
        seen.borrow_mut().insert(v.to_bits(), e.clone());
        Ok(e)
    };
    let all = crossings_of(&probe, lo, hi, n, 0.0, 1e-6);
    let weave = crossings_below(&probe, lo, hi, n, 0.0, 1e-6, WOBBLE_MIN_HZ);
    Ok((all?, weave?))
}

/// With rolling contact: the benchmark form at the design position.
fn rolling(
    model: &Model,
    spec: &ModelSpec,
    opts: &StabilityOptions,
) -> Result<Stability, AnalysisError> {
    let q = DVector::zeros(model.n_coords());
    let form = benchmark_form(model, &q)?;
    let speeds = opts.speeds_mps.clone();
    let eig = speeds
        .iter()
        .map(|v| form.eigenvalues(*v))
        .collect::<Result<Vec<_>, _>>()?;
    let modes = speeds
        .iter()
        .map(|v| form.modes(*v))
        .collect::<Result<Vec<_>, _>>()?;
    let steer_joint = coordinate_name(spec, model.internal(0));
    let frf = match &opts.frf_hz {
        None => None,
        Some(fs) => Some(benchmark_frf(model, &form, &steer_joint, &speeds, fs)?),
    };
    let (crossings, weave_crossings) = match scan(opts) {
        Some((lo, hi, n)) => (
            form.stability_crossings(lo, hi, n)?,
            form.stability_crossings_below(lo, hi, n, WOBBLE_MIN_HZ)?,
        ),
        None => (Vec::new(), Vec::new()),
    };
    Ok(Stability {
        coords: form
            .coords
            .iter()
            .map(|&c| coordinate_name(spec, c))
            .collect(),
        speeds,
        eigenvalues: eig,
        modes,
        mode_names: Vec::new(),
        crossings,
        weave_crossings,
        linearisation: Linearisation::Benchmark(Box::new(form)),
        frf,
        steer_joint,
    })
}

/// The roll response to a unit steering torque from the benchmark form.
fn benchmark_frf(
    model: &Model,
    form: &BenchmarkForm,
    steer_joint: &str,
    speeds: &[f64],
    fs: &[f64],
) -> Result<FrequencyResponse, AnalysisError> {
    let q = DVector::zeros(model.n_coords());
    let b = load_vector(
        model,
        &q,
        &[Load::JointTorque {
            joint: steer_joint.to_string(),
            torque_nm: 1.0,
        }],
    )?;
    let roll = form
        .coords
        .iter()
        .position(|&c| c == Coord::Roll as usize)
        .ok_or(AnalysisError::NoRoll(
            "roll is not a free coordinate of the model",
        ))?;
    let response = speeds
        .iter()
        .map(|v| {
            fs.iter()
                .map(|f| form.frequency_response(*v, &b, roll, *f))
                .collect::<Result<Vec<_>, _>>()
        })
        .collect::<Result<Vec<_>, _>>()?;
    Ok(FrequencyResponse {
        frequencies_hz: fs.to_vec(),
        response,
    })
}

/// Time lag of the roll behind the steering torque, s: `−arg(φ/τ) / ω`
/// with the phase taken in (−360°, 0], i.e. the delay from a torque peak
/// to the next positive roll peak, in [0, 1/f); 0 at `f_hz ≤ 0`. The
/// phase itself is worth reporting beside it (counter-steering puts it
/// near ±180° at low frequency).
///
/// ```
/// use nalgebra::Complex;
/// // A pure delay of 0.1 s at 2 Hz: e^{−jωT}.
/// let w = 2.0 * std::f64::consts::PI * 2.0;
/// let h = Complex::from_polar(1.0, -w * 0.1);
/// assert!((trike_dynamics::analysis::stability::lag_s(h, 2.0) - 0.1).abs() < 1e-12);
/// ```
pub fn lag_s(h: Complex<f64>, f_hz: f64) -> f64 {
    if f_hz <= 0.0 {
        return 0.0;
    }
    let w = 2.0 * std::f64::consts::PI * f_hz;
    (-h.arg()).rem_euclid(2.0 * std::f64::consts::PI) / w
}

/// What a crossing means: the weave band's own (`weave_band`), a real
/// mode's (capsize when it turns unstable), or an oscillation's at any
/// frequency.
///
/// ```
/// use trike_dynamics::analysis::stability::crossing_label;
/// use trike_dynamics::linear::Crossing;
/// let c = Crossing { speed_mps: 6.0, oscillatory: false, stabilising: false };
/// assert_eq!(crossing_label(&c, false), "capsize (real mode becomes unstable)");
/// ```
pub fn crossing_label(c: &Crossing, weave_band: bool) -> &'static str {
    match (c.oscillatory, weave_band, c.stabilising) {
        (true, true, true) => "weave (oscillation below 4 Hz becomes stable)",
        (true, true, false) => "an oscillation below 4 Hz becomes unstable",
        (true, false, true) => {
            "an oscillation, some at 4 Hz or more (wheel spin, wobble), becomes stable"
        }
        (true, false, false) => {
            "an oscillation, some at 4 Hz or more (wheel spin, wobble), becomes unstable"
        }
        (false, _, true) => "real mode becomes stable",
        (false, _, false) => "capsize (real mode becomes unstable)",
    }
}

/// Which state a class of modes is in at one end of the range.
fn state_of(x: Option<f64>) -> &'static str {
    match x {
        Some(x) if x > 0.0 => "unstable",
        Some(_) => "stable",
        None => "absent",
    }
}

impl Stability {
    /// The wobble at every speed where one is named.
    pub fn wobble(&self) -> Vec<WobblePoint> {
        self.speeds
            .iter()
            .zip(&self.modes)
            .filter_map(|(v, ms)| {
                ms.iter()
                    .find(|m| m.kind == ModeKind::Wobble)
                    .map(|m| WobblePoint {
                        speed_mps: *v,
                        frequency_hz: m.frequency_hz(),
                        damping_ratio: m.damping_ratio(),
                    })
            })
            .collect()
    }

    /// The weave speed: the first weave-band oscillation turning stable,
    /// m/s.
    pub fn weave_speed(&self) -> Option<f64> {
        self.weave_crossings
            .iter()
            .find(|c| c.oscillatory && c.stabilising)
            .map(|c| c.speed_mps)
    }

    /// The capsize speed: the first real mode turning unstable, m/s.
    pub fn capsize_speed(&self) -> Option<f64> {
        self.crossings
            .iter()
            .find(|c| !c.oscillatory && !c.stabilising)
            .map(|c| c.speed_mps)
    }

    /// Largest real part, 1/s, of the weave-band oscillations (below
    /// [`WOBBLE_MIN_HZ`]) and of the real modes at speed index `k`, modes
    /// of magnitude below 1e-6 left out (conserved quantities).
    pub fn largest_real(&self, k: usize) -> (Option<f64>, Option<f64>) {
        let w_max = 2.0 * std::f64::consts::PI * WOBBLE_MIN_HZ;
        let mut out = (None::<f64>, None::<f64>);
        for z in self.eigenvalues.get(k).into_iter().flatten() {
            if z.norm() <= 1e-6 {
                continue;
            }
            let slot = if z.im.abs() > 1e-6 {
                if z.im.abs() >= w_max {
                    continue;
                }
                &mut out.0
            } else {
                &mut out.1
            };
            *slot = Some(slot.map_or(z.re, |x| x.max(z.re)));
        }
        out
    }

    /// What the range says when it holds no weave or no capsize crossing:
    /// whether the mode class is stable or unstable all through it, so a
    /// crossing outside the range is never silently hidden.
    pub fn outside_range_notes(&self) -> Vec<String> {
        let (Some(v0), Some(v1)) = (self.speeds.first(), self.speeds.last()) else {
            return Vec::new();
        };
        let last = self.speeds.len() - 1;
        let ((w0, r0), (w1, r1)) = (self.largest_real(0), self.largest_real(last));
        let mut notes = Vec::new();
        if self.weave_speed().is_none() {
            notes.push(format!(
                "no weave crossing in {v0}–{v1} m/s: the weave band (oscillations below {} Hz) is {} at {v0} m/s and {} at {v1} m/s{}",
                WOBBLE_MIN_HZ,
                state_of(w0),
                state_of(w1),
                if w1.is_some_and(|x| x > 0.0) {
                    "; a crossing, if any, lies above the range (widen --speeds)"
                } else {
                    ""
                }
            ));
        }
        if self.capsize_speed().is_none() && self.speeds.len() > 1 {
            let real_crossings = self.crossings.iter().filter(|c| !c.oscillatory).count();
            notes.push(format!(
                "no capsize crossing (a real mode turning unstable) in {v0}–{v1} m/s: the largest real mode is {} at {v0} m/s and {} at {v1} m/s ({real_crossings} real-mode crossing(s) in the range); a capsize speed, if any, lies outside it (widen --speeds)",
                state_of(r0),
                state_of(r1),
            ));
        }
        notes
    }

    /// Every crossing with its label, by speed: the weave band's own, the
    /// real modes', and the crossings of all oscillations that the weave
    /// band does not share (a wheel-spin mode settling at walking pace).
    pub fn labelled_crossings(&self) -> Vec<LabelledCrossing> {
        let mut out: Vec<LabelledCrossing> = self
            .weave_crossings
            .iter()
            .filter(|c| c.oscillatory)
            .map(|c| LabelledCrossing {
                crossing: *c,
                label: crossing_label(c, true),
            })
            .collect();
        for c in &self.crossings {
            let shared = c.oscillatory
                && self
                    .weave_crossings
                    .iter()
                    .any(|w| w.oscillatory && (w.speed_mps - c.speed_mps).abs() < 1e-4);
            if !shared {
                out.push(LabelledCrossing {
                    crossing: *c,
                    label: crossing_label(c, false),
                });
            }
        }
        out.sort_by(|a, b| a.crossing.speed_mps.total_cmp(&b.crossing.speed_mps));
        out
    }
}
