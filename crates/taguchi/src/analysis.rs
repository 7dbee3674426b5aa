//! Factor assignment, response tables, ranks, optimum, additive-model
//! prediction.
//!
//! ## Tie rules
//! Two numbers are *tied* when they differ by at most
//! `1e-9 · (1 + max |value|)`; the tolerance keeps results independent of
//! the order in which the runs were summed.
//! * **Rank**: factors are ranked by decreasing delta; a group of deltas
//!   tied with the group's largest is ranked in the order the factors were
//!   assigned (earlier factor = better rank). Ranks are always `1..=n`.
//! * **Optimum level**: the level with the largest (or smallest) mean; among
//!   tied levels the lowest level number wins.

use crate::array::OrthogonalArray;
use crate::error::{Result, TaguchiError, finite};

/// A factor assigned to a column of the array.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Factor {
    /// Factor name, unique within the design.
    pub name: String,
    /// Column of the array (0-based).
    pub column: usize,
    /// Number of levels of that column.
    pub levels: u8,
}

/// An orthogonal array with named factors assigned to some of its columns.
#[derive(Debug, Clone, PartialEq)]
pub struct Design {
    array: OrthogonalArray,
    factors: Vec<Factor>,
}

impl Design {
    /// Assigns `names` to the first `names.len()` columns.
    pub fn new(array: OrthogonalArray, names: &[&str]) -> Result<Design> {
        let cols: Vec<(&str, usize)> = names.iter().enumerate().map(|(i, n)| (*n, i + 1)).collect();
        Design::with_columns(array, &cols)
    }

    /// Assigns each `(name, column)` pair; columns are **1-based** as in the
    /// printed catalogue.
    pub fn with_columns(array: OrthogonalArray, assignment: &[(&str, usize)]) -> Result<Design> {
        if assignment.is_empty() {
            return Err(TaguchiError::Shape(
                "a design needs at least one factor".into(),
            ));
        }
        let mut factors: Vec<Factor> = Vec::with_capacity(assignment.len());
        for &(name, col) in assignment {
            if col == 0 || col > array.columns() {
                return Err(TaguchiError::NoSuchColumn {
                    column: col,
                    columns: array.columns(),
                });
            }
            if name.is_empty() {
                return Err(TaguchiError::InvalidArgument("empty factor name".into()));
            }
            if factors.iter().any(|f| f.name == name) {
                return Err(TaguchiError::InvalidArgument(format!(
                    "factor `{name}` is assigned twice"
                )));
            }
            if let Some(f) = factors.iter().find(|f| f.column == col - 1) {
                return Err(TaguchiError::InvalidArgument(format!(
                    "column {col} already holds factor `{}`",
                    f.name
                )));
            }
            factors.push(Factor {
                name: name.to_string(),
                column: col - 1,
                levels: array.levels()[col - 1],
            });
        }
        Ok(Design { array, factors })
    }

    /// The array.
    pub fn array(&self) -> &OrthogonalArray {
        &self.array
    }

    /// The factors, in assignment order.
    pub fn factors(&self) -> &[Factor] {
        &self.factors
    }

    /// Index of a factor by name.
    pub fn factor_index(&self, name: &str) -> Result<usize> {
        self.factors
            .iter()
            .position(|f| f.name == name)
            .ok_or_else(|| TaguchiError::UnknownFactor(name.to_string()))
    }

    /// Levels (1-based) of every factor in `run` (0-based).
    pub fn run_levels(&self, run: usize) -> Option<Vec<u8>> {
        self.factors
            .iter()
            .map(|f| self.array.level(run, f.column))
            .collect()
    }

    /// The run (0-based) that realises `combination` (one level per factor),
    /// if the array contains it.
    pub fn run_of(&self, combination: &[u8]) -> Option<usize> {
        let cols: Vec<usize> = self.factors.iter().map(|f| f.column).collect();
        if combination.len() != cols.len() {
            return None;
        }
        self.array.find_run(&cols, combination)
    }

    /// Checks that `combination` has one in-range level per factor.
    pub fn check_combination(&self, combination: &[u8]) -> Result<()> {
        if combination.len() != self.factors.len() {
            return Err(TaguchiError::Shape(format!(
                "a combination needs {} levels, got {}",
                self.factors.len(),
                combination.len()
            )));
        }
        for (f, &l) in self.factors.iter().zip(combination) {
            if l == 0 || l > f.levels {
                return Err(TaguchiError::LevelOutOfRange {
                    what: format!("factor `{}`", f.name),
                    level: l,
                    max: f.levels,
                });
            }
        }
        Ok(())
    }

    /// Formats a combination as `A1B4C4` style (factor names followed by
    /// levels).
    pub fn label(&self, combination: &[u8]) -> String {
        self.factors
            .iter()
            .zip(combination)
            .map(|(f, l)| format!("{}{l}", f.name))
            .collect()
    }

    /// Parses a combination label such as `A4B4C4D4E4` — the inverse of
    /// [`Design::label`]: factor names in any order (the longest name that
    /// matches first at each position), each followed by its level, every
    /// factor exactly once; whitespace is ignored.
    ///
    /// ```
    /// use trike_taguchi::{analysis::Design, array::OrthogonalArray};
    /// let d = Design::new(OrthogonalArray::by_name("L9(3^4)")?, &["A", "B", "C", "D"])?;
    /// assert_eq!(d.parse_combination("A2 B3 C1 D2")?, vec![2, 3, 1, 2]);
    /// assert_eq!(d.parse_combination("D2C1B3A2")?, vec![2, 3, 1, 2]);
    /// assert!(d.parse_combination("A2B3C1").is_err());
    /// assert!(d.parse_combination("A2B3C1D4").is_err());
    /// # Ok::<(), trike_taguchi::TaguchiError>(())
    /// ```
    pub fn parse_combination(&self, text: &str) -> Result<Vec<u8>> {
        let bad = |m: String| TaguchiError::InvalidArgument(format!("`{text}`: {m}"));
        let t: String = text.chars().filter(|c| !c.is_whitespace()).collect();
        let mut names: Vec<(usize, &str)> = self
            .factors
            .iter()
            .enumerate()
            .map(|(i, f)| (i, f.name.as_str()))
            .collect();
        names.sort_by_key(|(_, n)| std::cmp::Reverse(n.len()));
        let all = || {
            self.factors
                .iter()
                .map(|f| f.name.as_str())
                .collect::<Vec<_>>()
                .join(", ")
        };
        let mut levels: Vec<Option<u8>> = vec![None; self.factors.len()];
        let mut rest = t.as_str();
        while !rest.is_empty() {
            let (i, name) = names
                .iter()
                .find(|(_, n)| rest.starts_with(n))
                .copied()
                .ok_or_else(|| {
                    bad(format!(
                        "`{rest}` does not start with a factor name ({})",
                        all()
                    ))
                })?;
            rest = &rest[name.len()..];
            let digits: String = rest.chars().take_while(char::is_ascii_digit).collect();
            rest = &rest[digits.len()..];
            let f = &self.factors[i];
            let level = digits
                .parse::<u8>()
                .ok()
                .filter(|&l| l >= 1 && l <= f.levels)
                .ok_or_else(|| {
                    bad(format!(
                        "{name} needs a level 1..={} after it, found `{digits}`",
                        f.levels
                    ))
                })?;
            if levels[i].replace(level).is_some() {
                return Err(bad(format!("{name} is given twice")));
            }
        }
        let missing: Vec<&str> = self
            .factors
            .iter()
            .zip(&levels)
            .filter(|(_, l)| l.is_none())
            .map(|(f, _)| f.name.as_str())
            .collect();
        if !missing.is_empty() {
            return Err(bad(format!(
                "no level for {} (give every factor, e.g. {})",
                missing.join(", "),
                self.label(&vec![1; self.factors.len()])
            )));
        }
        Ok(levels.into_iter().flatten().collect())
    }

    /// Checks there is one value per run, all finite.
    pub(crate) fn check_values(&self, values: &[f64]) -> Result<()> {
        if values.len() != self.array.runs() {
            return Err(TaguchiError::Shape(format!(
                "{} has {} runs but {} values were given",
                self.array.name(),
                self.array.runs(),
                values.len()
            )));
        }
        for (i, &v) in values.iter().enumerate() {
            finite(|| format!("value of run {}", i + 1), v)?;
        }
        Ok(())
    }
}

/// Tie tolerance for a set of values (module docs).
pub(crate) fn tie_tol(values: impl Iterator<Item = f64>) -> f64 {
    1e-9 * (1.0 + values.fold(0.0f64, |m, v| m.max(v.abs())))
}

/// Ranks (1 = largest) of `values` under the module's tie rule; always a
/// permutation of `1..=n`. Values are sorted in decreasing order; a group of
/// consecutive values within the tie tolerance of the group's first value
/// is ordered by index.
pub(crate) fn ranks_desc(values: &[f64]) -> Vec<usize> {
    let tol = tie_tol(values.iter().copied());
    let mut order: Vec<usize> = (0..values.len()).collect();
    order.sort_by(|&a, &b| values[b].total_cmp(&values[a]).then(a.cmp(&b)));
    let mut start = 0;
    while start < order.len() {
        let head = values[order[start]];
        let mut end = start + 1;
        while end < order.len() && head - values[order[end]] <= tol {
            end += 1;
        }
        order[start..end].sort_unstable();
        start = end;
    }
    let mut ranks = vec![0; values.len()];
    for (pos, &i) in order.iter().enumerate() {
        ranks[i] = pos + 1;
    }
    ranks
}

/// Effect of one factor in a response table.
#[derive(Debug, Clone, PartialEq)]
pub struct FactorEffect {
    /// Factor name.
    pub name: String,
    /// Column of the array (1-based, as printed).
    pub column: usize,
    /// Mean of the values at each level (index 0 = level 1).
    pub level_means: Vec<f64>,
    /// `max − min` of the level means.
    pub delta: f64,
    /// Rank by delta (1 = largest; tie rule in the module docs).
    pub rank: usize,
}

/// Response table: mean value per factor level (of SN ratios or of means).
#[derive(Debug, Clone, PartialEq)]
pub struct ResponseTable {
    /// Mean over all runs.
    pub grand_mean: f64,
    /// One entry per factor, in assignment order.
    pub factors: Vec<FactorEffect>,
}

impl ResponseTable {
    /// Response table of one value per run (`values[run]`).
    pub fn compute(design: &Design, values: &[f64]) -> Result<ResponseTable> {
        design.check_values(values)?;
        let n = values.len() as f64;
        let grand_mean = values.iter().sum::<f64>() / n;
        let mut factors: Vec<FactorEffect> = design
            .factors
            .iter()
            .map(|f| {
                let l = usize::from(f.levels);
                let mut sum = vec![0.0; l];
                let mut count = vec![0usize; l];
                for (r, &v) in values.iter().enumerate() {
                    let lev = usize::from(design.array.rows()[r][f.column]) - 1;
                    sum[lev] += v;
                    count[lev] += 1;
                }
                let level_means: Vec<f64> = sum
                    .iter()
                    .zip(&count)
                    .map(|(s, &c)| if c == 0 { f64::NAN } else { s / c as f64 })
                    .collect();
                let max = level_means
                    .iter()
                    .copied()
                    .fold(f64::NEG_INFINITY, f64::max);
                let min = level_means.iter().copied().fold(f64::INFINITY, f64::min);
                FactorEffect {
                    name: f.name.clone(),
                    column: f.column + 1,
                    level_means,
                    delta: max - min,
                    rank: 0,
                }
            })
            .collect();
        if let Some(f) = factors
            .iter()
            .find(|f| f.level_means.iter().any(|m| m.is_nan()))
        {
            return Err(TaguchiError::Shape(format!(
                "factor `{}` has a level that never occurs in the array",
                f.name
            )));
        }
        let deltas: Vec<f64> = factors.iter().map(|f| f.delta).collect();
        for (f, r) in factors.iter_mut().zip(ranks_desc(&deltas)) {
            f.rank = r;
        }
        Ok(ResponseTable {
            grand_mean,
            factors,
        })
    }

    /// Level (1-based) of each factor with the largest mean — the optimum
    /// for an SN table.
    pub fn best_levels_max(&self) -> Vec<u8> {
        self.extreme(true)
    }

    /// Level (1-based) of each factor with the smallest mean (e.g. to
    /// minimise a raw response).
    pub fn best_levels_min(&self) -> Vec<u8> {
        self.extreme(false)
    }

    fn extreme(&self, max: bool) -> Vec<u8> {
        self.factors
            .iter()
            .map(|f| {
                let tol = tie_tol(f.level_means.iter().copied());
                let mut best = 0usize;
                for (i, &m) in f.level_means.iter().enumerate().skip(1) {
                    let b = f.level_means[best];
                    let better = if max { m > b + tol } else { m < b - tol };
                    if better {
                        best = i;
                    }
                }
                best as u8 + 1
            })
            .collect()
    }

    /// Additive-model prediction at `combination` (one level per factor)
    /// using every factor: `ȳ + Σ (m_f,l − ȳ)`.
    pub fn predict(&self, combination: &[u8]) -> Result<f64> {
        let all: Vec<usize> = (0..self.factors.len()).collect();
        self.predict_with(combination, &all)
    }

    /// Additive-model prediction using only the factors at `factor_indices`
    /// (e.g. the unpooled ones); the others sit at the grand mean.
    pub fn predict_with(&self, combination: &[u8], factor_indices: &[usize]) -> Result<f64> {
        if combination.len() != self.factors.len() {
            return Err(TaguchiError::Shape(format!(
                "a combination needs {} levels, got {}",
                self.factors.len(),
                combination.len()
            )));
        }
        let mut v = self.grand_mean;
        for &i in factor_indices {
            let f = self
                .factors
                .get(i)
                .ok_or_else(|| TaguchiError::Shape(format!("no factor with index {i}")))?;
            let l = combination[i];
            let m = f
                .level_means
                .get(usize::from(l).wrapping_sub(1))
                .ok_or_else(|| TaguchiError::LevelOutOfRange {
                    what: format!("factor `{}`", f.name),
                    level: l,
                    max: f.level_means.len() as u8,
                })?;
            v += m - self.grand_mean;
        }
        Ok(v)
    }
}

/// An additive-model prediction and whether the combination is a run of the
/// array.
#[derive(Debug, Clone, PartialEq)]
pub struct Prediction {
    /// Levels (1-based), one per factor.
    pub combination: Vec<u8>,
    /// Label such as `A4B4C4D4E4`.
    pub label: String,
    /// Predicted value.
    pub value: f64,
    /// The run (0-based) that realises the combination, if any.
    pub run: Option<usize>,
}

/// Predicts `combination` from `table` with the factors `factor_indices`
/// and looks it up among the runs of `design`.
pub fn predict(
    design: &Design,
    table: &ResponseTable,
    combination: &[u8],
    factor_indices: &[usize],
) -> Result<Prediction> {
    design.check_combination(combination)?;
    Ok(Prediction {
        combination: combination.to_vec(),
        label: design.label(combination),
        value: table.predict_with(combination, factor_indices)?,
        run: design.run_of(combination),
    })
}
