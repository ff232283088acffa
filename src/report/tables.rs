//! Table definitions shared by the report pages and the terminal: each result's table is
//! defined once here (its rows, their labels and values), and each medium only formats it.

use crate::robust::montecarlo::{Figure, RobustSummary};
use crate::robust::stats::Quantiles;
use crate::tune::TuneStatus;

/// One row of the Monte Carlo quantile table of a [`RobustSummary`]: the figure, its label,
/// its nominal value, its quantiles over the samples, and the decimals a report page shows.
#[derive(Debug, Clone, Copy)]
pub(crate) struct QuantileRow<'a> {
    /// The figure of the row.
    pub figure: Figure,
    /// Its label, with its unit.
    pub label: &'static str,
    /// Its value on the nominal model (`None`: none, e.g. an unbounded margin).
    pub nominal: Option<f64>,
    /// Its quantiles over the samples.
    pub quantiles: &'a Quantiles,
    /// Decimals on a report page (the terminal shows four throughout).
    pub digits: usize,
}

/// The label and the page's decimals of `figure`'s row.
fn row_of(figure: Figure) -> (&'static str, usize) {
    match figure {
        Figure::SpectralRadius => ("spectral radius", 4),
        Figure::SettlingS => ("settling time [s]", 2),
        Figure::MaxBiasDeg => ("max |β| [deg]", 3),
        Figure::WrongWayDeg => ("wrong-way swing [deg]", 3),
        Figure::RippleDeg => ("ripple [deg]", 4),
        Figure::GainMarginUpper => ("upper gain margin", 3),
        Figure::GainMarginLower => ("lower gain margin", 3),
        Figure::PhaseMarginDeg => ("phase margin [deg]", 2),
        Figure::DelayMarginS => ("delay margin [s]", 4),
        Figure::DiskMargin => ("disk margin", 3),
    }
}

/// The quantile table of `s`: one row per figure of [`Figure::ALL`], in that order. The
/// terminal (`bauv robust`) shows every row; a robustness report page shows the rows of the
/// figures it also draws as CDFs.
pub(crate) fn quantile_rows(s: &RobustSummary) -> impl Iterator<Item = QuantileRow<'_>> {
    Figure::ALL.into_iter().map(move |figure| {
        let (label, digits) = row_of(figure);
        QuantileRow {
            figure,
            label,
            nominal: s.nominal.value(figure),
            quantiles: s.quantiles.of(figure),
            digits,
        }
    })
}

/// The margins table of one loop ([`crate::margins::Margins`]): its figures in order, each
/// a column of the paper report's margins table and a line of `bauv analyze` (after the
/// line on closed-loop stability, which is the last column on the page). The delay-margin
/// column holds the sampled-data delay margin and PM/ω_c, which the terminal shows on two
/// lines ("delay margin" and "delay margin PM/ω_c").
pub const MARGIN_COLUMNS: [&str; 8] = [
    "phase margin",
    "gain margin, lower",
    "gain margin, upper",
    "delay margin",
    "disk margin α",
    "|S| peak",
    "|T| peak",
    "closed loop",
];

/// The index of each column of [`MARGIN_COLUMNS`].
#[derive(Debug, Clone, Copy)]
pub enum MarginColumn {
    /// Phase margin and its gain crossover.
    Phase,
    /// Lower gain margin and its phase crossover.
    GainLower,
    /// Upper gain margin and its phase crossover.
    GainUpper,
    /// Sampled-data delay margin, then PM/ω_c.
    Delay,
    /// Disk margin α, its frequency, gain range and phase.
    Disk,
    /// Peak of |S|.
    SensitivityPeak,
    /// Peak of |T|.
    ComplementaryPeak,
    /// Closed-loop stability at gain 1.
    ClosedLoop,
}

impl MarginColumn {
    /// The column's label.
    pub fn label(self) -> &'static str {
        MARGIN_COLUMNS[self as usize]
    }
}

/// A tuning's status in words, as its table's first row reads on the page and the terminal
/// (`bauv tune`).
pub fn tune_status_words(status: TuneStatus) -> &'static str {
    match status {
        TuneStatus::Met => "all specs met",
        TuneStatus::NotMet => "specs not met",
        TuneStatus::Infeasible => "infeasible",
        TuneStatus::NoStabilizingDesign => "no stabilizing design",
    }
}
