//! The whole analysis of one response of an experiment, in one call: SN
//! and mean per run, their response tables, the ANOVA of the SN (with
//! pooling) and of the observations, the optimum (greatest SN) and the
//! additive-model prediction of SN and mean at any combination, with the
//! confidence interval of the prediction and of a confirmation mean.
//!
//! This is what `trike taguchi analyze` and the design loop report for
//! each response; a program that depends on this crate alone gets the same
//! numbers.
//!
//! ```
//! use trike_taguchi::{analysis::Design, array::OrthogonalArray, anova::Pooling};
//! use trike_taguchi::experiment::ResponseAnalysis;
//! use trike_taguchi::sn::SnKind;
//! let design = Design::new(OrthogonalArray::by_name("L9(3^4)")?, &["A", "B", "C", "D"])?;
//! // y = 10 + 2·(A−1) + 1·(B−1), two replicates 0.2 apart.
//! let data: Vec<Vec<f64>> = (0..9)
//!     .map(|r| {
//!         let l = design.run_levels(r).unwrap();
//!         let y = 10.0 + 2.0 * f64::from(l[0] - 1) + f64::from(l[1] - 1);
//!         vec![y - 0.1, y + 0.1]
//!     })
//!     .collect();
//! let a = ResponseAnalysis::compute(&design, &data, SnKind::LargerTheBetter, &Pooling::Factors(vec!["D".into()]))?;
//! assert_eq!(&a.optimum_levels()[..2], &[3, 3]);
//! let p = a.predict(&design, &[3, 3, 1, 1], 0.05, 3)?;
//! assert!((p.mean - 16.0).abs() < 0.2);
//! # Ok::<(), trike_taguchi::TaguchiError>(())
//! ```
//!
//! ## Invariants
//! * The SN ANOVA is that of the SN values (one per run); the mean ANOVA
//!   is that of every observation (replicates give it a pure error).
//! * Predictions use the factors the SN ANOVA leaves unpooled, for the SN
//!   and the mean alike.

use crate::Result;
use crate::analysis::{Design, ResponseTable, predict};
use crate::anova::{Anova, ConfidenceInterval, Pooling};
use crate::sn::{SnKind, mean_per_run, sn_per_run};

/// SN and mean predicted at one combination, with the interval of the
/// predicted mean and of the mean of `r` confirmation runs (each `None`
/// when the ANOVA leaves no error to estimate it).
#[derive(Debug, Clone, PartialEq)]
pub struct Prediction {
    /// Levels, 1-based.
    pub combination: Vec<u8>,
    /// Label such as `A3B3C1D1`.
    pub label: String,
    /// The array's run with these levels (0-based), if any.
    pub run: Option<usize>,
    /// Predicted SN, dB.
    pub sn: f64,
    /// Predicted mean.
    pub mean: f64,
    /// Confidence interval of the predicted SN.
    pub ci_sn: Option<ConfidenceInterval>,
    /// Confidence interval of the predicted mean.
    pub ci_mean: Option<ConfidenceInterval>,
    /// Interval of the mean SN of the confirmation runs.
    pub confirm_sn: Option<ConfidenceInterval>,
    /// Interval of the mean of the confirmation runs.
    pub confirm_mean: Option<ConfidenceInterval>,
}

/// Everything computed for one response.
#[derive(Debug, Clone)]
pub struct ResponseAnalysis {
    /// SN per run, dB.
    pub sn: Vec<f64>,
    /// Mean per run.
    pub means: Vec<f64>,
    /// Response table of the SN.
    pub sn_table: ResponseTable,
    /// Response table of the means.
    pub mean_table: ResponseTable,
    /// ANOVA of the SN values.
    pub anova: Anova,
    /// ANOVA of the observations.
    pub anova_mean: Anova,
    /// Indices of the factors the SN ANOVA leaves unpooled.
    pub used: Vec<usize>,
}

impl ResponseAnalysis {
    /// Analyses `data` (the observations of each run, in run order).
    pub fn compute(
        design: &Design,
        data: &[Vec<f64>],
        kind: SnKind,
        pooling: &Pooling,
    ) -> Result<ResponseAnalysis> {
        let sn = sn_per_run(kind, data)?;
        let means = mean_per_run(data)?;
        let sn_table = ResponseTable::compute(design, &sn)?;
        let mean_table = ResponseTable::compute(design, &means)?;
        let anova = Anova::from_values(design, &sn, pooling)?;
        let anova_mean = Anova::compute(design, data, pooling)?;
        let used = anova.unpooled();
        Ok(ResponseAnalysis {
            sn,
            means,
            sn_table,
            mean_table,
            anova,
            anova_mean,
            used,
        })
    }

    /// Whether the SN is constant over the runs (no effects, no optimum).
    pub fn no_variation(&self) -> bool {
        self.anova.no_variation()
    }

    /// The combination of greatest SN (the first level on ties).
    pub fn optimum_levels(&self) -> Vec<u8> {
        self.sn_table.best_levels_max()
    }

    /// SN and mean predicted at `combination` from the unpooled factors,
    /// with their intervals at significance `alpha` and the interval of
    /// the mean of `confirm_runs` confirmation runs.
    pub fn predict(
        &self,
        design: &Design,
        combination: &[u8],
        alpha: f64,
        confirm_runs: usize,
    ) -> Result<Prediction> {
        let used = &self.used;
        let p = predict(design, &self.sn_table, combination, used)?;
        let mean = self.mean_table.predict_with(combination, used)?;
        let r = confirm_runs;
        Ok(Prediction {
            combination: combination.to_vec(),
            label: p.label,
            run: p.run,
            sn: p.value,
            mean,
            ci_sn: self.anova.prediction_ci(p.value, used, alpha).ok(),
            ci_mean: self.anova_mean.prediction_ci(mean, used, alpha).ok(),
            confirm_sn: self.anova.confirmation_ci(p.value, used, alpha, r).ok(),
            confirm_mean: self.anova_mean.confirmation_ci(mean, used, alpha, r).ok(),
        })
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;
    use crate::array::OrthogonalArray;

    fn design() -> Design {
        Design::new(
            OrthogonalArray::by_name("L9(3^4)").unwrap(),
            &["A", "B", "C", "D"],
        )
        .unwrap()
    }

    /// An additive response: the analysis recovers the effects exactly, the
    /// prediction at every run of the array equals that run's mean, and
    /// the optimum is the best level of each factor.
    #[test]
    fn an_additive_response_is_recovered_exactly() {
        let d = design();
        let eff = [
            [0.0, 2.0, 5.0],
            [1.0, 0.0, 3.0],
            [0.0, 0.5, 0.25],
            [0.0, 0.0, 0.0],
        ];
        let data: Vec<Vec<f64>> = (0..9)
            .map(|r| {
                let l = d.run_levels(r).unwrap();
                let y: f64 = 20.0 + (0..4).map(|k| eff[k][usize::from(l[k] - 1)]).sum::<f64>();
                vec![y - 0.5, y + 0.5]
            })
            .collect();
        let a =
            ResponseAnalysis::compute(&d, &data, SnKind::LargerTheBetter, &Pooling::None).unwrap();
        for r in 0..9 {
            let l = d.run_levels(r).unwrap();
            let p = a.predict(&d, &l, 0.05, 1).unwrap();
            assert!((p.mean - a.means[r]).abs() < 1e-9, "run {r}");
            assert_eq!(p.run, Some(r));
        }
        assert_eq!(&a.optimum_levels()[..3], &[3, 3, 2]);
        // With replicates the mean ANOVA has a pure error, so its interval exists.
        let p = a.predict(&d, &[3, 3, 2, 1], 0.05, 3).unwrap();
        assert!(p.ci_mean.is_some() && p.confirm_mean.is_some());
        let (ci, cf) = (p.ci_mean.unwrap(), p.confirm_mean.unwrap());
        assert!(
            cf.half_width > ci.half_width,
            "a confirmation mean is less certain"
        );
    }

    /// Pooling a factor removes it from the prediction.
    #[test]
    fn a_pooled_factor_is_not_used() {
        let d = design();
        let data: Vec<Vec<f64>> = (0..9)
            .map(|r| vec![10.0 + r as f64, 10.5 + r as f64])
            .collect();
        let a = ResponseAnalysis::compute(
            &d,
            &data,
            SnKind::LargerTheBetter,
            &Pooling::Factors(vec!["D".into()]),
        )
        .unwrap();
        assert_eq!(a.used, vec![0, 1, 2]);
    }
}
