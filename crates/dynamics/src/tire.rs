//! Tire force models behind one trait ([`TireModel`]): a linear tire for
//! validation and the Magic Formula motorcycle tire (MF-MC) with a separate
//! camber term, combined slip, aligning moment and load- and speed-dependent
//! relaxation.
//!
//! Conventions (ISO 8855 wheel axes): `x` along the wheel's heading on the
//! road, `y` to its left in the road plane, `z` up. Inputs: the vertical
//! load `Fz ≥ 0` (N), the longitudinal slip `κ = −v_sx / |V|`, the side
//! slip `tan α = −v_sy / |V|` (`v_s` the slip velocity of the contact
//! point, `V` the wheel's forward speed), and the inclination `γ`, positive
//! when the wheel's top leans to the left (+y): a positive `α` or `γ` pushes
//! the tire to the left. Outputs: `Fx`, `Fy` (N) on the tire at the contact
//! point and the aligning moment `Mz` (N·m) about the road normal. The
//! overturning moment is not a fitted output: it comes from the contact
//! point moving around the toroidal crown with camber (the dynamics applies
//! the forces there).
//!
//! The MF-MC equations follow Pacejka, *Tire and Vehicle Dynamics* (2nd ed.
//! 2006, §11.5) in the form identified for motorcycle tires by Evangelou
//! (PhD thesis, Imperial College London 2004, ch. 9) and Sharp, Evangelou &
//! Limebeer (Multibody System Dynamics 12, 2004): written in the SAE axes of
//! those sources (y right) and converted here (`Fy`, `Mz` and the arguments
//! change sign). All angles in radians.
//!
//! Invariants (tested): zero load gives zero force; a symmetric parameter
//! set (`pEy3 = 0`) gives pure-slip forces odd in `(α, γ)` jointly; forces at a reference point
//! equal the formulas evaluated by hand; small-slip slopes equal the
//! cornering and camber stiffnesses.

use crate::DynamicsError;

/// Slip state of one tire.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct TireInput {
    /// Vertical load, N (≥ 0; 0 when the tire is off the road).
    pub fz_n: f64,
    /// Longitudinal slip κ.
    pub kappa: f64,
    /// Side slip α, rad (positive: the contact slides to the right).
    pub alpha_rad: f64,
    /// Inclination γ, rad (positive: top leaning left).
    pub gamma_rad: f64,
    /// Forward speed of the wheel, m/s (≥ 0; relaxation lengths may depend
    /// on it).
    pub speed_mps: f64,
}

/// Forces of one tire at its contact point, ISO wheel axes.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct TireForces {
    /// Longitudinal force, N.
    pub fx_n: f64,
    /// Lateral force, N.
    pub fy_n: f64,
    /// Aligning moment about the road normal, N·m.
    pub mz_nm: f64,
}

/// A tire force model.
pub trait TireModel: std::fmt::Debug + Send + Sync {
    /// Forces for a slip state.
    fn forces(&self, input: &TireInput) -> TireForces;
    /// Relaxation lengths `(σ_x, σ_y)`, m (> 0), at a load and speed: the
    /// slips lag their steady values with time constant `σ / V`.
    fn relaxation_lengths(&self, fz_n: f64, speed_mps: f64) -> (f64, f64);
    /// Radial stiffness, N/m (> 0).
    fn radial_stiffness_n_per_m(&self) -> f64;
    /// Radial damping, N·s/m (≥ 0).
    fn radial_damping_n_s_per_m(&self) -> f64;
    /// Cornering and camber stiffness at a load, N/rad (`∂Fy/∂α`,
    /// `∂Fy/∂γ` at zero slip and camber).
    fn stiffness(&self, fz_n: f64) -> (f64, f64);
}

fn check(what: &str, x: f64, positive: bool) -> Result<(), DynamicsError> {
    if !x.is_finite() {
        return Err(DynamicsError::NotFinite {
            what: what.into(),
            value: x,
        });
    }
    if (positive && x <= 0.0) || x < 0.0 {
        return Err(DynamicsError::InvalidOption(format!(
            "{what} must be {} (got {x})",
            if positive { "positive" } else { "≥ 0" }
        )));
    }
    Ok(())
}

/// A linear tire: forces proportional to the load, the slips and the
/// camber, `Fx = Fz k_κ κ`, `Fy = Fz (k_α α + k_γ γ)`, `Mz = −t Fz k_α α`
/// (pneumatic trail `t` acting on the slip force only), constant relaxation
/// lengths. Made very stiff it approaches rolling without slip.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinearTire {
    /// Cornering stiffness per unit load, 1/rad.
    pub cornering_per_rad: f64,
    /// Camber stiffness per unit load, 1/rad.
    pub camber_per_rad: f64,
    /// Longitudinal slip stiffness per unit load.
    pub longitudinal: f64,
    /// Pneumatic trail, m.
    pub trail_m: f64,
    /// Relaxation length, m (both directions).
    pub relaxation_m: f64,
    /// Radial stiffness, N/m.
    pub radial_n_per_m: f64,
    /// Radial damping, N·s/m.
    pub radial_damping_n_s_per_m: f64,
}

impl LinearTire {
    /// Checks the parameters: stiffnesses > 0 (camber and trail ≥ 0),
    /// finite.
    pub fn validate(&self) -> Result<(), DynamicsError> {
        check("cornering stiffness", self.cornering_per_rad, true)?;
        check("camber stiffness", self.camber_per_rad, false)?;
        check("longitudinal slip stiffness", self.longitudinal, true)?;
        check("pneumatic trail", self.trail_m, false)?;
        check("relaxation length", self.relaxation_m, true)?;
        check("radial stiffness", self.radial_n_per_m, true)?;
        check("radial damping", self.radial_damping_n_s_per_m, false)
    }
}

impl TireModel for LinearTire {
    fn forces(&self, i: &TireInput) -> TireForces {
        let fz = i.fz_n.max(0.0);
        let fy_slip = fz * self.cornering_per_rad * i.alpha_rad;
        TireForces {
            fx_n: fz * self.longitudinal * i.kappa,
            fy_n: fy_slip + fz * self.camber_per_rad * i.gamma_rad,
            mz_nm: -self.trail_m * fy_slip,
        }
    }
    fn relaxation_lengths(&self, _fz: f64, _v: f64) -> (f64, f64) {
        (self.relaxation_m, self.relaxation_m)
    }
    fn radial_stiffness_n_per_m(&self) -> f64 {
        self.radial_n_per_m
    }
    fn radial_damping_n_s_per_m(&self) -> f64 {
        self.radial_damping_n_s_per_m
    }
    fn stiffness(&self, fz: f64) -> (f64, f64) {
        (fz * self.cornering_per_rad, fz * self.camber_per_rad)
    }
}

/// Coefficients of the Magic Formula motorcycle tire (MF-MC) in the
/// Evangelou (2004) form, SAE axes, radians. Names as in the MF `.tir`
/// convention (`p…` force, `q…` moment, `r…` combined-slip coefficients).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[allow(missing_docs)]
pub struct MagicFormulaParams {
    /// Nominal load `Fz0`, N.
    pub fz0_n: f64,
    /// Length scale `R0` of the aligning moment, m.
    pub r0_m: f64,
    pub p_cx1: f64,
    pub p_dx1: f64,
    pub p_dx2: f64,
    pub p_ex1: f64,
    pub p_ex2: f64,
    pub p_ex3: f64,
    pub p_ex4: f64,
    pub p_kx1: f64,
    pub p_kx2: f64,
    pub p_kx3: f64,
    pub p_cy1: f64,
    pub p_dy1: f64,
    pub p_dy2: f64,
    pub p_dy3: f64,
    pub p_ey1: f64,
    pub p_ey2: f64,
    pub p_ey3: f64,
    pub p_ey4: f64,
    pub p_ky1: f64,
    pub p_ky2: f64,
    pub p_ky3: f64,
    pub p_ky4: f64,
    pub p_ky5: f64,
    pub p_cy2: f64,
    pub p_ky6: f64,
    pub p_ky7: f64,
    pub p_ey5: f64,
    pub q_hz3: f64,
    pub q_hz4: f64,
    pub q_bz1: f64,
    pub q_bz2: f64,
    pub q_bz3: f64,
    pub q_bz5: f64,
    pub q_bz6: f64,
    pub q_cz1: f64,
    pub q_dz1: f64,
    pub q_dz2: f64,
    pub q_dz3: f64,
    pub q_dz4: f64,
    pub q_ez1: f64,
    pub q_ez2: f64,
    pub q_ez3: f64,
    pub q_ez5: f64,
    pub q_bz9: f64,
    pub q_bz10: f64,
    pub q_dz8: f64,
    pub q_dz9: f64,
    pub q_dz10: f64,
    pub q_dz11: f64,
    pub r_bx1: f64,
    pub r_bx2: f64,
    pub r_cx1: f64,
    pub r_by1: f64,
    pub r_by2: f64,
    pub r_by3: f64,
    pub r_cy1: f64,
    /// Side-slip relaxation `σ_y = K_yα (c0 + c1 V + c2 V²)`, m/N, V in m/s.
    pub relax_c0: f64,
    pub relax_c1: f64,
    pub relax_c2: f64,
    /// Longitudinal relaxation length, m.
    pub relax_x_m: f64,
    /// Radial stiffness, N/m.
    pub radial_n_per_m: f64,
    /// Radial damping, N·s/m.
    pub radial_damping_n_s_per_m: f64,
}

impl MagicFormulaParams {
    /// Names of every coefficient, as in coefficient files.
    pub const NAMES: [&'static str; 64] = [
        "fz0_n",
        "r0_m",
        "p_cx1",
        "p_dx1",
        "p_dx2",
        "p_ex1",
        "p_ex2",
        "p_ex3",
        "p_ex4",
        "p_kx1",
        "p_kx2",
        "p_kx3",
        "p_cy1",
        "p_dy1",
        "p_dy2",
        "p_dy3",
        "p_ey1",
        "p_ey2",
        "p_ey3",
        "p_ey4",
        "p_ky1",
        "p_ky2",
        "p_ky3",
        "p_ky4",
        "p_ky5",
        "p_cy2",
        "p_ky6",
        "p_ky7",
        "p_ey5",
        "q_hz3",
        "q_hz4",
        "q_bz1",
        "q_bz2",
        "q_bz3",
        "q_bz5",
        "q_bz6",
        "q_cz1",
        "q_dz1",
        "q_dz2",
        "q_dz3",
        "q_dz4",
        "q_ez1",
        "q_ez2",
        "q_ez3",
        "q_ez5",
        "q_bz9",
        "q_bz10",
        "q_dz8",
        "q_dz9",
        "q_dz10",
        "q_dz11",
        "r_bx1",
        "r_bx2",
        "r_cx1",
        "r_by1",
        "r_by2",
        "r_by3",
        "r_cy1",
        "relax_c0",
        "relax_c1",
        "relax_c2",
        "relax_x_m",
        "radial_n_per_m",
        "radial_damping_n_s_per_m",
    ];

    /// The coefficient called `name` ([`MagicFormulaParams::NAMES`]).
    pub fn coefficient_mut(&mut self, name: &str) -> Option<&mut f64> {
        Some(match name {
            "fz0_n" => &mut self.fz0_n,
            "r0_m" => &mut self.r0_m,
            "p_cx1" => &mut self.p_cx1,
            "p_dx1" => &mut self.p_dx1,
            "p_dx2" => &mut self.p_dx2,
            "p_ex1" => &mut self.p_ex1,
            "p_ex2" => &mut self.p_ex2,
            "p_ex3" => &mut self.p_ex3,
            "p_ex4" => &mut self.p_ex4,
            "p_kx1" => &mut self.p_kx1,
            "p_kx2" => &mut self.p_kx2,
            "p_kx3" => &mut self.p_kx3,
            "p_cy1" => &mut self.p_cy1,
            "p_dy1" => &mut self.p_dy1,
            "p_dy2" => &mut self.p_dy2,
            "p_dy3" => &mut self.p_dy3,
            "p_ey1" => &mut self.p_ey1,
            "p_ey2" => &mut self.p_ey2,
            "p_ey3" => &mut self.p_ey3,
            "p_ey4" => &mut self.p_ey4,
            "p_ky1" => &mut self.p_ky1,
            "p_ky2" => &mut self.p_ky2,
            "p_ky3" => &mut self.p_ky3,
            "p_ky4" => &mut self.p_ky4,
            "p_ky5" => &mut self.p_ky5,
            "p_cy2" => &mut self.p_cy2,
            "p_ky6" => &mut self.p_ky6,
            "p_ky7" => &mut self.p_ky7,
            "p_ey5" => &mut self.p_ey5,
            "q_hz3" => &mut self.q_hz3,
            "q_hz4" => &mut self.q_hz4,
            "q_bz1" => &mut self.q_bz1,
            "q_bz2" => &mut self.q_bz2,
            "q_bz3" => &mut self.q_bz3,
            "q_bz5" => &mut self.q_bz5,
            "q_bz6" => &mut self.q_bz6,
            "q_cz1" => &mut self.q_cz1,
            "q_dz1" => &mut self.q_dz1,
            "q_dz2" => &mut self.q_dz2,
            "q_dz3" => &mut self.q_dz3,
            "q_dz4" => &mut self.q_dz4,
            "q_ez1" => &mut self.q_ez1,
            "q_ez2" => &mut self.q_ez2,
            "q_ez3" => &mut self.q_ez3,
            "q_ez5" => &mut self.q_ez5,
            "q_bz9" => &mut self.q_bz9,
            "q_bz10" => &mut self.q_bz10,
            "q_dz8" => &mut self.q_dz8,
            "q_dz9" => &mut self.q_dz9,
            "q_dz10" => &mut self.q_dz10,
            "q_dz11" => &mut self.q_dz11,
            "r_bx1" => &mut self.r_bx1,
            "r_bx2" => &mut self.r_bx2,
            "r_cx1" => &mut self.r_cx1,
            "r_by1" => &mut self.r_by1,
            "r_by2" => &mut self.r_by2,
            "r_by3" => &mut self.r_by3,
            "r_cy1" => &mut self.r_cy1,
            "relax_c0" => &mut self.relax_c0,
            "relax_c1" => &mut self.relax_c1,
            "relax_c2" => &mut self.relax_c2,
            "relax_x_m" => &mut self.relax_x_m,
            "radial_n_per_m" => &mut self.radial_n_per_m,
            "radial_damping_n_s_per_m" => &mut self.radial_damping_n_s_per_m,
            _ => return None,
        })
    }
}

/// The MF-MC tire.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MagicFormulaTire {
    /// Its coefficients.
    pub p: MagicFormulaParams,
}

/// `B x − E (B x − atan(B x))`.
fn shape(b: f64, e: f64, x: f64) -> f64 {
    let bx = b * x;
    bx - e * (bx - bx.atan())
}

/// Pure-slip values in SAE axes for `(β, γ)` (side slip and camber, SAE
/// signs) and κ.
#[derive(Debug, Clone, Copy)]
struct Pure {
    fx0: f64,
    fy0: f64,
    fy0_no_camber: f64,
    kx: f64,
    ky0: f64,
    by: f64,
    cy: f64,
}

impl MagicFormulaTire {
    /// Checks the parameters: positive nominal load, length scale, relaxation
    /// and radial stiffness, finite coefficients, `pCy1 + pCy2 < 2` (the sine
    /// argument stays monotonic).
    pub fn new(p: MagicFormulaParams) -> Result<Self, DynamicsError> {
        check("nominal load Fz0", p.fz0_n, true)?;
        check("aligning-moment length R0", p.r0_m, true)?;
        check("longitudinal relaxation length", p.relax_x_m, true)?;
        check("radial stiffness", p.radial_n_per_m, true)?;
        check("radial damping", p.radial_damping_n_s_per_m, false)?;
        let all = [
            p.p_cx1, p.p_dx1, p.p_dx2, p.p_ex1, p.p_ex2, p.p_ex3, p.p_ex4, p.p_kx1, p.p_kx2,
            p.p_kx3, p.p_cy1, p.p_dy1, p.p_dy2, p.p_dy3, p.p_ey1, p.p_ey2, p.p_ey3, p.p_ey4,
            p.p_ky1, p.p_ky2, p.p_ky3, p.p_ky4, p.p_ky5, p.p_cy2, p.p_ky6, p.p_ky7, p.p_ey5,
            p.q_hz3, p.q_hz4, p.q_bz1, p.q_bz2, p.q_bz3, p.q_bz5, p.q_bz6, p.q_cz1, p.q_dz1,
            p.q_dz2, p.q_dz3, p.q_dz4, p.q_ez1, p.q_ez2, p.q_ez3, p.q_ez5, p.q_bz9, p.q_bz10,
            p.q_dz8, p.q_dz9, p.q_dz10, p.q_dz11, p.r_bx1, p.r_bx2, p.r_cx1, p.r_by1, p.r_by2,
            p.r_by3, p.r_cy1, p.relax_c0, p.relax_c1, p.relax_c2,
        ];
        if let Some(x) = all.iter().find(|x| !x.is_finite()) {
            return Err(DynamicsError::NotFinite {
                what: "Magic Formula coefficient".into(),
                value: *x,
            });
        }
        if p.p_cx1 <= 0.0 || p.p_cy1 <= 0.0 || p.p_dx1 <= 0.0 || p.p_dy1 <= 0.0 {
            return Err(DynamicsError::InvalidOption(
                "Magic Formula: pCx1, pCy1, pDx1 and pDy1 must be positive".into(),
            ));
        }
        if p.p_cy1 + p.p_cy2 >= 2.0 {
            return Err(DynamicsError::InvalidOption(format!(
                "Magic Formula: pCy1 + pCy2 = {} must be below 2",
                p.p_cy1 + p.p_cy2
            )));
        }
        Ok(MagicFormulaTire { p })
    }

    /// Cornering stiffness at zero camber `K_yα(Fz)`, N/rad.
    pub fn cornering_stiffness(&self, fz: f64, gamma: f64) -> f64 {
        let p = &self.p;
        let g2 = gamma * gamma;
        p.p_ky1 * p.fz0_n * (p.p_ky2 * (fz / ((p.p_ky3 + p.p_ky4 * g2) * p.fz0_n)).atan()).sin()
            / (1.0 + p.p_ky5 * g2)
    }

    fn pure(&self, fz: f64, kappa: f64, beta: f64, gamma: f64) -> Pure {
        let p = &self.p;
        let dfz = (fz - p.fz0_n) / p.fz0_n;
        // Longitudinal.
        let cx = p.p_cx1;
        let dx = (p.p_dx1 + p.p_dx2 * dfz) * fz;
        let kx = fz * (p.p_kx1 + p.p_kx2 * dfz) * (p.p_kx3 * dfz).exp();
        let bx = if cx * dx != 0.0 { kx / (cx * dx) } else { 0.0 };
        let ex = ((p.p_ex1 + p.p_ex2 * dfz + p.p_ex3 * dfz * dfz)
            * (1.0 - p.p_ex4 * kappa.signum()))
        .min(1.0);
        let fx0 = dx * (cx * shape(bx, ex, kappa).atan()).sin();
        // Lateral with the camber term inside the sine.
        let g2 = gamma * gamma;
        let dy = p.p_dy1 * (p.p_dy2 * dfz).exp() / (1.0 + p.p_dy3 * g2) * fz;
        let ky = self.cornering_stiffness(fz, gamma);
        let ky0 = self.cornering_stiffness(fz, 0.0);
        let cy = p.p_cy1;
        let by = if cy * dy != 0.0 { ky / (cy * dy) } else { 0.0 };
        let ey = (p.p_ey1 + p.p_ey2 * g2 + (p.p_ey3 + p.p_ey4 * gamma) * beta.signum()).min(1.0);
        let kyg = (p.p_ky6 + p.p_ky7 * dfz) * fz;
        let cg = p.p_cy2;
        let bg = if cg * dy != 0.0 { kyg / (cg * dy) } else { 0.0 };
        let eg = p.p_ey5.min(1.0);
        let slip = cy * shape(by, ey, beta).atan();
        let fy0 = dy * (slip + cg * shape(bg, eg, gamma).atan()).sin();
        // Camber-free side force (for the pneumatic trail).
        let dy0 = p.p_dy1 * (p.p_dy2 * dfz).exp() * fz;
        let by0 = if cy * dy0 != 0.0 {
            ky0 / (cy * dy0)
        } else {
            0.0
        };
        let ey0 = (p.p_ey1 + p.p_ey3 * beta.signum()).min(1.0);
        let fy0_no_camber = dy0 * (cy * shape(by0, ey0, beta).atan()).sin();
        Pure {
            fx0,
            fy0,
            fy0_no_camber,
            kx,
            ky0,
            by,
            cy,
        }
    }

    /// Forces in SAE axes (`β` = SAE side slip, `γ` SAE camber).
    fn forces_sae(&self, fz: f64, kappa: f64, beta: f64, gamma: f64) -> TireForces {
        let p = &self.p;
        if fz <= 0.0 {
            return TireForces::default();
        }
        let pure = self.pure(fz, kappa, beta, gamma);
        let dfz = (fz - p.fz0_n) / p.fz0_n;
        // Combined slip: cosine weighting (≥ 0).
        let bxa = p.r_bx1 * (p.r_bx2 * kappa).atan().cos();
        let gxa = (p.r_cx1 * (bxa * beta).atan()).cos().max(0.0);
        let byk = p.r_by1 * (p.r_by2 * (beta - p.r_by3)).atan().cos();
        let gyk = (p.r_cy1 * (byk * kappa).atan()).cos().max(0.0);
        let fx = gxa * pure.fx0;
        let fy = gyk * pure.fy0;
        // Aligning moment: pneumatic trail on the camber-free side force plus
        // the residual (camber) moment.
        let alpha = beta.atan();
        let ag = gamma.abs();
        let bt = (p.q_bz1 + p.q_bz2 * dfz + p.q_bz3 * dfz * dfz)
            * (1.0 + p.q_bz5 * ag + p.q_bz6 * gamma * gamma);
        let ct = p.q_cz1;
        let dt = fz
            * (p.r0_m / p.fz0_n)
            * (p.q_dz1 + p.q_dz2 * dfz)
            * (1.0 + p.q_dz3 * ag + p.q_dz4 * gamma * gamma);
        let et = ((p.q_ez1 + p.q_ez2 * dfz + p.q_ez3 * dfz * dfz)
            * (1.0 + p.q_ez5 * gamma * std::f64::consts::FRAC_2_PI * (bt * ct * beta).atan()))
        .min(1.0);
        let beta_r = beta + (p.q_hz3 + p.q_hz4 * dfz) * gamma;
        let br = p.q_bz9 + p.q_bz10 * pure.by * pure.cy;
        let dr = fz
            * p.r0_m
            * ((p.q_dz8 + p.q_dz9 * dfz) * gamma + (p.q_dz10 + p.q_dz11 * dfz) * gamma * ag)
            * alpha.cos();
        let k2 = if pure.ky0 != 0.0 {
            (pure.kx / pure.ky0 * kappa).powi(2)
        } else {
            0.0
        };
        let bt_eq = beta.signum() * (beta * beta + k2).sqrt();
        let br_eq = beta_r.signum() * (beta_r * beta_r + k2).sqrt();
        let trail = dt * (ct * shape(bt, et, bt_eq).atan()).cos() * alpha.cos();
        let mzr = dr / (1.0 + (br * br_eq).powi(2)).sqrt();
        let mz = -trail * gyk * pure.fy0_no_camber + mzr;
        TireForces {
            fx_n: fx,
            fy_n: fy,
            mz_nm: mz,
        }
    }
}

impl TireModel for MagicFormulaTire {
    fn forces(&self, i: &TireInput) -> TireForces {
        // ISO → SAE: side slip and camber change sign; Fy and Mz back.
        let f = self.forces_sae(i.fz_n.max(0.0), i.kappa, -i.alpha_rad, -i.gamma_rad);
        TireForces {
            fx_n: f.fx_n,
            fy_n: -f.fy_n,
            mz_nm: -f.mz_nm,
        }
    }
    fn relaxation_lengths(&self, fz: f64, v: f64) -> (f64, f64) {
        let p = &self.p;
        let ky = self.cornering_stiffness(fz.max(0.0), 0.0);
        let sy = ky * (p.relax_c0 + p.relax_c1 * v + p.relax_c2 * v * v);
        (p.relax_x_m, sy.max(1e-3))
    }
    fn radial_stiffness_n_per_m(&self) -> f64 {
        self.p.radial_n_per_m
    }
    fn radial_damping_n_s_per_m(&self) -> f64 {
        self.p.radial_damping_n_s_per_m
    }
    fn stiffness(&self, fz: f64) -> (f64, f64) {
        let p = &self.p;
        let dfz = (fz - p.fz0_n) / p.fz0_n;
        (
            self.cornering_stiffness(fz, 0.0),
            (p.p_ky6 + p.p_ky7 * dfz) * fz,
        )
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::expect_used)]
    use super::*;

    /// The front 120/70 ZR17 set of `configs/tires/evangelou_120_70_zr17.toml`.
    pub(crate) fn front() -> MagicFormulaParams {
        MagicFormulaParams {
            fz0_n: 1100.0,
            r0_m: 0.06,
            p_cx1: 1.6064,
            p_dx1: 1.3806,
            p_dx2: -0.041429,
            p_ex1: 0.0263,
            p_ex2: 0.27056,
            p_ex3: -0.076882,
            p_ex4: 1.1268,
            p_kx1: 25.939,
            p_kx2: -4.2327,
            p_kx3: 0.33686,
            p_cy1: 0.83266,
            p_dy1: 1.3,
            p_ey1: -1.2556,
            p_ey2: -3.2068,
            p_ey4: -3.9975,
            p_ky1: 22.841,
            p_ky2: 2.1578,
            p_ky3: 2.5058,
            p_ky4: -0.08088,
            p_ky5: -0.22882,
            p_cy2: 0.86765,
            p_ky6: 0.69677,
            p_ky7: -0.03077,
            p_ey5: -15.815,
            q_hz3: -0.0037886,
            q_hz4: -0.01557,
            q_bz1: 10.486,
            q_bz2: -0.0011536,
            q_bz5: -0.68973,
            q_bz6: 1.0411,
            q_cz1: 1.0917,
            q_dz1: 0.19796,
            q_dz2: 0.065629,
            q_dz3: 0.2199,
            q_dz4: 0.21866,
            q_ez1: -0.91586,
            q_ez2: 0.11625,
            q_ez3: -0.0024085,
            q_ez5: 1.4387,
            q_bz9: 27.445,
            q_bz10: -1.0792,
            q_dz8: 0.3682,
            q_dz9: 0.1218,
            q_dz10: 0.25439,
            q_dz11: -0.17873,
            r_bx1: 13.476,
            r_bx2: 11.354,
            r_cx1: 1.1231,
            r_by1: 7.7856,
            r_by2: 8.1697,
            r_by3: -0.05914,
            r_cy1: 1.0533,
            relax_c0: 8.633e-6,
            relax_c1: 3.725e-8,
            relax_c2: 8.389e-10,
            relax_x_m: 0.1,
            radial_n_per_m: 1.3e5,
            radial_damping_n_s_per_m: 200.0,
            ..Default::default()
        }
    }

    fn input(fz: f64, kappa: f64, alpha: f64, gamma: f64) -> TireInput {
        TireInput {
            fz_n: fz,
            kappa,
            alpha_rad: alpha,
            gamma_rad: gamma,
            speed_mps: 10.0,
        }
    }

    #[test]
    fn pure_lateral_force_equals_the_formula_by_hand() {
        // Fz = Fz0 (dfz = 0), α = 0.05 rad (ISO: β_SAE = −0.05), γ = 0:
        // Ky = pKy1 Fz0 sin(pKy2 atan(1/pKy3)), Dy = pDy1 Fz0,
        // By = Ky/(Cy Dy), Ey = pEy1 − pEy4·0 + … with sgn β = −1 → pEy1,
        // Fy_SAE = Dy sin(Cy atan(By β − Ey(By β − atan By β))).
        let t = MagicFormulaTire::new(front()).unwrap();
        let p = front();
        let fz = p.fz0_n;
        let ky = p.p_ky1 * fz * (p.p_ky2 * (1.0 / p.p_ky3).atan()).sin();
        let dy = p.p_dy1 * fz;
        let by = ky / (p.p_cy1 * dy);
        let beta = -0.05;
        let ey = p.p_ey1;
        let x = by * beta;
        let fy_sae = dy * (p.p_cy1 * (x - ey * (x - x.atan())).atan()).sin();
        let f = t.forces(&input(fz, 0.0, 0.05, 0.0));
        assert!(
            (f.fy_n + fy_sae).abs() < 1e-9 * fy_sae.abs(),
            "{} {}",
            f.fy_n,
            fy_sae
        );
        assert!(f.fy_n > 0.0, "a positive α pushes the tire left");
        assert_eq!(f.fx_n, 0.0);
        // Cornering stiffness: normalised ≈ 16.7 /rad at Fz0 (set A, §6 of
        // the notes in docs/tires.md).
        assert!((ky / fz - 16.7).abs() < 0.1, "{}", ky / fz);
        let slope = (t.forces(&input(fz, 0.0, 1e-6, 0.0)).fy_n
            - t.forces(&input(fz, 0.0, -1e-6, 0.0)).fy_n)
            / 2e-6;
        assert!((slope - ky).abs() < 1e-4 * ky, "{slope} {ky}");
    }

    #[test]
    fn pure_longitudinal_force_equals_the_formula_by_hand() {
        let t = MagicFormulaTire::new(front()).unwrap();
        let p = front();
        let fz = 800.0;
        let dfz = (fz - p.fz0_n) / p.fz0_n;
        let kappa = 0.04;
        let dx = (p.p_dx1 + p.p_dx2 * dfz) * fz;
        let kx = fz * (p.p_kx1 + p.p_kx2 * dfz) * (p.p_kx3 * dfz).exp();
        let bx = kx / (p.p_cx1 * dx);
        let ex = ((p.p_ex1 + p.p_ex2 * dfz + p.p_ex3 * dfz * dfz) * (1.0 - p.p_ex4)).min(1.0);
        let x = bx * kappa;
        let fx = dx * (p.p_cx1 * (x - ex * (x - x.atan())).atan()).sin();
        let f = t.forces(&input(fz, kappa, 0.0, 0.0));
        assert!((f.fx_n - fx).abs() < 1e-9 * fx, "{} {fx}", f.fx_n);
        assert!(f.fy_n.abs() < 1e-12);
        // Traction peak about 1.35 Fz.
        let peak = (1..200)
            .map(|k| t.forces(&input(fz, 0.005 * k as f64, 0.0, 0.0)).fx_n)
            .fold(0.0, f64::max);
        assert!((1.25..1.45).contains(&(peak / fz)), "{}", peak / fz);
    }

    #[test]
    fn camber_thrust_points_to_the_lean_and_forces_are_odd() {
        let t = MagicFormulaTire::new(front()).unwrap();
        let fz = 1000.0;
        // Leaning left (γ > 0): thrust to the left.
        let f = t.forces(&input(fz, 0.0, 0.0, 0.3));
        assert!(f.fy_n > 0.0, "{f:?}");
        // Pure camber thrust at 30° ≈ 0.5 Fz for this tire.
        let g30 = t
            .forces(&input(t.p.fz0_n, 0.0, 0.0, 30f64.to_radians()))
            .fy_n
            / t.p.fz0_n;
        assert!((0.4..0.6).contains(&g30), "{g30}");
        // Joint mirror symmetry (pEy3 = 0 here): F(−α, −γ) = −F(α, γ) in
        // pure slip (the combined-slip weighting has a fitted shift rBy3).
        for (a, g, k) in [(0.02, 0.1, 0.0), (-0.1, 0.5, 0.0), (0.2, -0.7, 0.0)] {
            let p = t.forces(&input(fz, k, a, g));
            let m = t.forces(&input(fz, k, -a, -g));
            assert!(
                (p.fy_n + m.fy_n).abs() < 1e-9 * p.fy_n.abs().max(1.0),
                "{p:?} {m:?}"
            );
            assert!(
                (p.mz_nm + m.mz_nm).abs() < 1e-9 * p.mz_nm.abs().max(1e-3),
                "{p:?} {m:?}"
            );
            assert!(
                (p.fx_n - m.fx_n).abs() < 1e-9 * p.fx_n.abs().max(1.0),
                "{p:?} {m:?}"
            );
        }
        // Camber stiffness: slope at γ = 0 equals pKy6 Fz0 at Fz0.
        let fz0 = t.p.fz0_n;
        let s = (t.forces(&input(fz0, 0.0, 0.0, 1e-6)).fy_n
            - t.forces(&input(fz0, 0.0, 0.0, -1e-6)).fy_n)
            / 2e-6;
        assert!((s - t.p.p_ky6 * fz0).abs() < 1e-3 * s, "{s}");
        assert_eq!(t.stiffness(fz0).1, t.p.p_ky6 * fz0);
    }

    /// The one mirror asymmetry of the published sets: the combined-slip
    /// weighting `G_yk` has its peak shifted to side slip `r_By3` (−0.059
    /// in Evangelou's fit), so with longitudinal slip F(−α, −γ) ≠ −F(α, γ).
    /// With `r_By3 = 0` the tire is exactly odd in combined slip too. This
    /// is what keeps the trikes on these tires from mirroring a left and a
    /// right manoeuvre to better than 1e-8 (docs/routes.md).
    #[test]
    fn the_combined_slip_shift_is_the_tires_only_mirror_asymmetry() {
        let odd_error = |t: &MagicFormulaTire| {
            let mut worst = 0.0_f64;
            for (a, g, k) in [(0.02, 0.1, 0.01), (-0.1, 0.5, 0.05), (0.2, -0.7, -0.03)] {
                let p = t.forces(&input(1000.0, k, a, g));
                let m = t.forces(&input(1000.0, k, -a, -g));
                worst = worst
                    .max((p.fy_n + m.fy_n).abs() / p.fy_n.abs())
                    .max((p.fx_n - m.fx_n).abs() / p.fx_n.abs());
            }
            worst
        };
        let shipped = MagicFormulaTire::new(front()).unwrap();
        assert!(shipped.p.r_by3 != 0.0);
        assert!(odd_error(&shipped) > 1e-3, "{}", odd_error(&shipped));
        let mut p = front();
        p.r_by3 = 0.0;
        let centred = MagicFormulaTire::new(p).unwrap();
        assert!(odd_error(&centred) < 1e-12, "{}", odd_error(&centred));
    }

    #[test]
    fn zero_load_gives_zero_force_and_combined_slip_reduces_both() {
        let t = MagicFormulaTire::new(front()).unwrap();
        assert_eq!(t.forces(&input(0.0, 0.1, 0.1, 0.3)), TireForces::default());
        assert_eq!(t.forces(&input(-5.0, 0.1, 0.1, 0.3)), TireForces::default());
        let l = LinearTire {
            cornering_per_rad: 15.0,
            camber_per_rad: 0.8,
            longitudinal: 20.0,
            trail_m: 0.03,
            relaxation_m: 0.1,
            radial_n_per_m: 1e5,
            radial_damping_n_s_per_m: 100.0,
        };
        l.validate().unwrap();
        assert_eq!(l.forces(&input(0.0, 0.1, 0.1, 0.3)), TireForces::default());
        let f = l.forces(&input(1000.0, 0.01, 0.02, 0.1));
        assert_eq!(
            (f.fx_n, f.fy_n),
            (1000.0 * 20.0 * 0.01, 1000.0 * (15.0 * 0.02 + 0.8 * 0.1))
        );
        assert!((f.mz_nm + 0.03 * 1000.0 * 15.0 * 0.02).abs() < 1e-12);
        // Braking while cornering: each force below its pure-slip value.
        let fz = 1000.0;
        let pure_y = t.forces(&input(fz, 0.0, 0.05, 0.0)).fy_n;
        let pure_x = t.forces(&input(fz, -0.05, 0.0, 0.0)).fx_n;
        let both = t.forces(&input(fz, -0.05, 0.05, 0.0));
        assert!(
            both.fy_n.abs() < pure_y.abs() && both.fx_n.abs() < pure_x.abs(),
            "{both:?}"
        );
        // Relaxation: σ_y = Ky (c0 + c1 V + c2 V²) ≈ 0.16–0.19 m at Fz0.
        let (_, sy) = t.relaxation_lengths(t.p.fz0_n, 10.0);
        assert!((0.14..0.2).contains(&sy), "{sy}");
    }

    #[test]
    fn bad_parameters_are_errors() {
        let mut p = front();
        p.fz0_n = 0.0;
        assert!(MagicFormulaTire::new(p).is_err());
        let mut p = front();
        p.p_cy2 = 1.5;
        assert!(MagicFormulaTire::new(p).is_err());
        let mut p = front();
        p.q_bz1 = f64::NAN;
        assert!(MagicFormulaTire::new(p).is_err());
        let l = LinearTire {
            cornering_per_rad: -1.0,
            camber_per_rad: 0.0,
            longitudinal: 1.0,
            trail_m: 0.0,
            relaxation_m: 0.1,
            radial_n_per_m: 1.0,
            radial_damping_n_s_per_m: 0.0,
        };
        assert!(l.validate().is_err());
    }
}

/// A tire parameter set of either kind (plain data, comparable).
#[derive(Debug, Clone, PartialEq)]
pub enum TireSet {
    /// [`LinearTire`].
    Linear(LinearTire),
    /// [`MagicFormulaTire`] (boxed: 60 coefficients).
    MagicFormula(Box<MagicFormulaTire>),
}

impl TireModel for TireSet {
    fn forces(&self, i: &TireInput) -> TireForces {
        match self {
            TireSet::Linear(t) => t.forces(i),
            TireSet::MagicFormula(t) => t.forces(i),
        }
    }
    fn relaxation_lengths(&self, fz: f64, v: f64) -> (f64, f64) {
        match self {
            TireSet::Linear(t) => t.relaxation_lengths(fz, v),
            TireSet::MagicFormula(t) => t.relaxation_lengths(fz, v),
        }
    }
    fn radial_stiffness_n_per_m(&self) -> f64 {
        match self {
            TireSet::Linear(t) => t.radial_stiffness_n_per_m(),
            TireSet::MagicFormula(t) => t.radial_stiffness_n_per_m(),
        }
    }
    fn radial_damping_n_s_per_m(&self) -> f64 {
        match self {
            TireSet::Linear(t) => t.radial_damping_n_s_per_m(),
            TireSet::MagicFormula(t) => t.radial_damping_n_s_per_m(),
        }
    }
    fn stiffness(&self, fz: f64) -> (f64, f64) {
        match self {
            TireSet::Linear(t) => t.stiffness(fz),
            TireSet::MagicFormula(t) => t.stiffness(fz),
        }
    }
}
