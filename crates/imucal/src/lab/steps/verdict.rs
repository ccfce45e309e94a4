//! The words every step's verdict shares, at the bottom of `lab/steps/`: the rating of a
//! figure against its good and fair limits ([`judged`], [`verdict_on`]), the norms of
//! samples, the axis names. Every step module above it (`ellipse`, `six_position`, `gyro`,
//! `tumble`, `allan`, `multipos`) uses it; it uses none of them.

use crate::lab::Lab;
use crate::report::Inline;
use crate::stats::{mean_std, MeanStd};

pub(super) const AXES: [&str; 3] = ["x", "y", "z"];

pub(super) fn norm(v: &[f64; 3]) -> f64 {
    (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt()
}

/// Mean and std (N − 1) of the norms of `v`.
pub fn norms(v: &[[f64; 3]]) -> MeanStd {
    mean_std(v.iter().map(norm))
}

/// Rates `value` (smaller is better): good below `good`, fair below `fair`, else check.
pub(super) fn rating(value: f64, good: f64, fair: f64) -> (bool, bool) {
    (value < good, value < fair)
}

/// The words of a rating, for the end of a verdict sentence.
pub(super) fn judged(value: f64, good: f64, fair: f64, unit: &str, advice: &str) -> String {
    if value < good {
        format!(": good (< {good}{unit})")
    } else if value < fair {
        format!(": fair (< {fair}{unit}; good is < {good}{unit})")
    } else {
        format!(": check (>= {fair}{unit}); {advice}")
    }
}

/// The limits of a figure's rating: below `good` it is good, below `fair` fair, else to
/// check, with `advice`; `unit` follows each limit in the words.
pub(super) struct Limits<'a> {
    pub(super) good: f64,
    pub(super) fair: f64,
    pub(super) unit: &'a str,
    pub(super) advice: &'a str,
}

/// One verdict on one figure: `lead`, the figure `name` = `value` (recorded), `after` (its
/// unit and words), then its rating by `limits` ([`judged`]).
pub(super) fn verdict_on(
    lab: &mut Lab,
    name: &str,
    value: f64,
    lead: &str,
    after: &str,
    limits: Limits,
) {
    let Limits {
        good,
        fair,
        unit,
        advice,
    } = limits;
    let (is_good, is_fair) = rating(value, good, fair);
    let sentence = vec![
        Inline::text(lead),
        lab.fig(name, value),
        Inline::text(&format!(
            "{after}{}",
            judged(value, good, fair, unit, advice)
        )),
    ];
    lab.verdict(name, is_good, is_fair, sentence);
}
