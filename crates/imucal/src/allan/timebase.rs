//! The sample interval of a log given by its time stamps, for analyses that need evenly
//! spaced samples (Allan deviations): stamps that repeat, go backwards or leave a gap are
//! found and refused, naming the data row, instead of being averaged into the interval.

use crate::{Error, Result};

/// How far the stamps may stray from an even grid, in mean intervals, before the log counts
/// as having a gap. Host-stamped serial logs deliver lines in bursts (a USB packet holds
/// several), so a stamp may lag its place on the grid by a few intervals without any sample
/// being lost; a dropped stretch of samples moves every later stamp by its length.
pub const MAX_GRID_DRIFT: f64 = 10.0;

/// The mean sample interval `τ₀ = (t_last − t_first)/(N − 1)` of the time stamps `t`
/// (seconds), once they are found fit for an evenly sampled analysis:
///
/// * every stamp is finite and later than the one before ([`Error::Input`], naming the data
///   row of `source`);
/// * no stamp lies more than [`MAX_GRID_DRIFT`] intervals from the even grid
///   `t_first + i·τ₀` ([`Error::Degenerate`]: a gap or a change of rate, at the largest
///   interval, which the message names with its row, so the user can split the log there);
/// * `1/τ₀` is a rate within [`crate::io::RATE_HZ`] ([`Error::Input`]).
pub fn interval_from_timestamps(source: &str, t: &[f64]) -> Result<f64> {
    if let Some(i) = t.iter().position(|v| !v.is_finite()) {
        return Err(Error::Input(format!(
            "{source}: time stamp of data row {} is {}, not a number of seconds",
            i + 1,
            t[i]
        )));
    }
    for (i, w) in t.windows(2).enumerate() {
        if w[1] <= w[0] {
            let what = if w[1] == w[0] {
                "duplicated"
            } else {
                "going backwards"
            };
            return Err(Error::Input(format!(
                "{source}: time stamps {what} at data row {} ({} s after {} s); Allan deviations \
                 need evenly spaced samples: fix the log or give --rate",
                i + 2,
                w[1],
                w[0]
            )));
        }
    }
    if t.len() < 2 {
        return Err(Error::Degenerate(format!(
            "{source}: fewer than two time stamps"
        )));
    }
    let n = t.len();
    let span = t[n - 1] - t[0];
    let tau0 = span / (n - 1) as f64;
    let (lo, hi) = (1.0 / crate::io::RATE_HZ.1, 1.0 / crate::io::RATE_HZ.0);
    if !(tau0.is_finite() && (lo..=hi).contains(&tau0)) {
        return Err(Error::Input(format!(
            "{source}: the time stamps give a sample interval of {tau0:e} s, outside {lo:e} to \
             {hi:e} s: check the time column and --time-scale, or give --rate"
        )));
    }
    // Relative to the first stamp, so that large epoch stamps (Unix seconds) lose no digits.
    let drift = t
        .iter()
        .enumerate()
        .map(|(i, v)| ((v - t[0]) - i as f64 * tau0).abs())
        .fold(0.0, f64::max);
    if drift > MAX_GRID_DRIFT * tau0 {
        let (at, gap) = t
            .windows(2)
            .enumerate()
            .map(|(i, w)| (i + 2, w[1] - w[0]))
            .fold((0, 0.0), |best, x| if x.1 > best.1 { x } else { best });
        return Err(Error::Degenerate(format!(
            "{source}: the time stamps are not evenly spaced: the largest step is {gap:.6} s \
             (at data row {at}), {:.0} times the mean interval {tau0:.6} s, and the stamps stray \
             up to {drift:.6} s from an even grid; the log has a gap or changes its rate, and \
             Allan deviations need evenly spaced samples: split the log at data row {at} and \
             analyse each part, or give --rate HZ if the stamps themselves are wrong",
            gap / tau0
        )));
    }
    Ok(tau0)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grid(n: usize, tau: f64) -> Vec<f64> {
        (0..n).map(|i| 1.7e9 + i as f64 * tau).collect()
    }

    #[test]
    fn an_even_log_gives_its_interval() {
        let t = grid(1000, 0.01);
        let tau = interval_from_timestamps("even.csv", &t).unwrap();
        assert!((tau - 0.01).abs() < 1e-9, "{tau}");
    }

    #[test]
    fn bursts_of_lines_within_the_grid_are_not_a_gap() {
        // Lines delivered in packets of five: the stamps repeat the packet's arrival time
        // plus a microsecond each, lagging the grid by up to four intervals.
        let t: Vec<f64> = (0..2000)
            .map(|i| (i / 5 * 5) as f64 * 0.01 + (i % 5) as f64 * 1e-6)
            .collect();
        interval_from_timestamps("bursts.csv", &t).unwrap();
    }

    #[test]
    fn a_gap_is_refused_at_its_row() {
        // 360,000 samples at 100 Hz with 1000 s missing after the 100,000th.
        let mut t = grid(360_000, 0.01);
        for v in &mut t[100_000..] {
            *v += 1000.0;
        }
        let e = interval_from_timestamps("gap.csv", &t).unwrap_err();
        assert!(matches!(e, Error::Degenerate(_)), "{e}");
        let msg = e.to_string();
        assert!(msg.contains("data row 100001"), "{msg}");
        assert!(msg.contains("split the log"), "{msg}");
    }

    #[test]
    fn a_change_of_rate_is_refused() {
        let mut t = grid(1000, 0.01);
        let last = t[999];
        t.extend((1..1000).map(|i| last + i as f64 * 0.02));
        let e = interval_from_timestamps("rates.csv", &t).unwrap_err();
        assert!(e.to_string().contains("not evenly spaced"), "{e}");
    }

    #[test]
    fn backwards_and_repeated_stamps_name_the_row() {
        let e = interval_from_timestamps("b.csv", &[0.0, 0.1, 0.05]).unwrap_err();
        assert!(
            e.to_string().contains("going backwards at data row 3"),
            "{e}"
        );
        let e = interval_from_timestamps("d.csv", &[0.0, 0.1, 0.1]).unwrap_err();
        assert!(e.to_string().contains("duplicated at data row 3"), "{e}");
    }
}
