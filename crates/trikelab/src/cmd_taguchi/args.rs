//! The arguments of `trike taguchi array` and `trike taguchi analyze`.

use clap::{Args, Subcommand, ValueEnum};
use std::path::PathBuf;
use trike_taguchi::sn::SnKind;

/// `trike taguchi`.
#[derive(Debug, Args)]
pub struct TaguchiArgs {
    /// What to do.
    #[command(subcommand)]
    pub command: TaguchiCommand,
}

/// Subcommands of `trike taguchi`.
#[derive(Debug, Subcommand)]
pub enum TaguchiCommand {
    /// Print a catalogue orthogonal array, e.g. `L16(4^5)`.
    Array(ArrayArgs),
    /// Analyse the responses of an experiment run on a catalogue array.
    Analyze(AnalyzeArgs),
}

/// Output format of `trike taguchi array`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum ArrayFormat {
    /// Comma-separated, header `run,1,2,…`.
    Csv,
    /// JSON object with name, levels and rows.
    Json,
}

/// Output format of `trike taguchi analyze`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum AnalyzeFormat {
    /// Human-readable tables.
    Text,
    /// JSON for programs.
    Json,
    /// SVG main-effects plot of the mean SN ratio (one row per response).
    Svg,
}

/// SN ratio kind on the command line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum SnArg {
    /// Smaller the better.
    Smaller,
    /// Larger the better.
    Larger,
    /// Nominal the best, 10·log10(ȳ²/s²) (Minitab's "Nominal is best (II)",
    /// its default).
    Nominal,
    /// Nominal the best, −10·log10(s²) (Minitab's "Nominal is best (I)").
    NominalVariance,
}

impl SnArg {
    /// The library's SN kind.
    pub fn kind(self) -> SnKind {
        match self {
            SnArg::Smaller => SnKind::SmallerTheBetter,
            SnArg::Larger => SnKind::LargerTheBetter,
            SnArg::Nominal => SnKind::NominalTheBest,
            SnArg::NominalVariance => SnKind::NominalTheBestVariance,
        }
    }
    /// The name printed in reports.
    pub fn label(self) -> &'static str {
        match self {
            SnArg::Smaller => "smaller-the-better",
            SnArg::Larger => "larger-the-better",
            SnArg::Nominal => "nominal-the-best II, 10·log10(ȳ²/s²)",
            SnArg::NominalVariance => "nominal-the-best I, −10·log10(s²)",
        }
    }
}

/// `trike taguchi array`.
#[derive(Debug, Args)]
pub struct ArrayArgs {
    /// Array name, e.g. `L8(2^7)`, `L16(4^5)`, `L18(2^1 3^7)`, `L36(2^11 3^12)`.
    pub name: String,
    /// Output format.
    #[arg(long, value_enum, default_value_t = ArrayFormat::Csv)]
    pub format: ArrayFormat,
}

/// `trike taguchi analyze`.
#[derive(Debug, Args)]
pub struct AnalyzeArgs {
    /// Array the experiment was run on.
    #[arg(long)]
    pub array: String,
    /// Worksheet (CSV): a header row, then one row per run or per
    /// observation; factor columns named after the factors, a `run` column
    /// optional.
    #[arg(long)]
    pub data: PathBuf,
    /// SN ratio to compute.
    #[arg(long, value_enum)]
    pub sn: SnArg,
    /// Factor names assigned to columns 1, 2, … (comma-separated; default:
    /// A, B, C, … on every column). Worksheet columns with these names hold
    /// the factor levels (1, 2, …).
    #[arg(long, value_delimiter = ',')]
    pub factors: Vec<String>,
    /// Response column to analyse (repeatable; default: every numeric
    /// column that is not a factor or `run`).
    #[arg(long = "response", value_name = "NAME")]
    pub responses: Vec<String>,
    /// Field separator: `,`, `;`, `tab` or `|` (default: detected from the
    /// header line).
    #[arg(long)]
    pub delimiter: Option<String>,
    /// Factors to pool into the error (comma-separated).
    #[arg(long, value_delimiter = ',')]
    pub pool: Vec<String>,
    /// Pool every factor whose SS is below this percentage of the total
    /// (0–100).
    #[arg(long, conflicts_with = "pool", allow_negative_numbers = true)]
    pub pool_below: Option<f64>,
    /// Predict SN and mean at this combination, e.g. `A4B4C4D4E4` (every
    /// factor, a run of the array or not).
    #[arg(long)]
    pub predict: Option<String>,
    /// Number of confirmation runs r for the confirmation interval
    /// (half width √(F·V_e·(1/n_eff + 1/r))).
    #[arg(long, default_value_t = 1)]
    pub confirm_runs: usize,
    /// Significance level of the confidence intervals.
    #[arg(long, default_value_t = 0.05)]
    pub alpha: f64,
    /// Output format.
    #[arg(long, value_enum, default_value_t = AnalyzeFormat::Text)]
    pub format: AnalyzeFormat,
}
