//! Trapezoid-rule integration, as MATLAB's `cumtrapz`, and checks on the time axis.
//!
//! For samples `y_i` at times `t_i` the running integral is
//! `A_0 = 0`, `A_i = A_{i-1} + (t_i − t_{i-1}) (y_i + y_{i-1}) / 2`.
//! The rule is exact for signals that are straight lines between samples (any degree-1
//! polynomial), and its error for a smooth signal is `−(Δt²/12) (y'(t_n) − y'(t_0))`.

use crate::error::{Error, Result};
use crate::warning::Warning;

/// Running trapezoid integral of `y` over the time stamps `t` (seconds); same length as `y`,
/// starting at 0. The result's unit is `y`'s unit times seconds (deg for deg/s).
///
/// `t` and `y` must have the same length (the shorter one bounds the result). Validate `t`
/// first with [`check_time_stamps`]: this function integrates whatever it is given.
pub fn cumtrapz(t: &[f64], y: &[f64]) -> Vec<f64> {
    let n = t.len().min(y.len());
    let mut out = Vec::with_capacity(n);
    let mut acc = 0.0;
    for i in 0..n {
        if i > 0 {
            acc += 0.5 * (t[i] - t[i - 1]) * (y[i] + y[i - 1]);
        }
        out.push(acc);
    }
    out
}

/// Running trapezoid integral of `y` sampled every `dt` seconds (MATLAB `dt*cumtrapz(y)`).
pub fn cumtrapz_uniform(dt: f64, y: &[f64]) -> Vec<f64> {
    let mut out = Vec::with_capacity(y.len());
    let mut acc = 0.0;
    for i in 0..y.len() {
        if i > 0 {
            acc += 0.5 * dt * (y[i] + y[i - 1]);
        }
        out.push(acc);
    }
    out
}

/// The rate time stamps `t` (seconds) give against the rate `given_hz` a user also gave: a
/// warning when they differ by more than 5 % (the time stamps are what is used).
pub fn rate_mismatch(t: &[f64], given_hz: f64) -> Option<Warning> {
    if t.len() < 2 {
        return None;
    }
    let measured_hz = (t.len() - 1) as f64 / (t[t.len() - 1] - t[0]);
    ((measured_hz / given_hz - 1.0).abs() > 0.05).then_some(Warning::RateMismatch {
        measured_hz,
        given_hz,
    })
}

/// Checks that time stamps (seconds) are finite and strictly increasing.
///
/// The error names `source` and the 1-based data row (the n-th row of numbers the reader
/// kept, after any dropped start-up zero rows) where the stamps repeat or go backwards, with
/// both values, so the user can find the glitch in the log.
pub fn check_time_stamps(source: &str, t: &[f64]) -> Result<()> {
    for (i, v) in t.iter().enumerate() {
        if !v.is_finite() {
            return Err(Error::Input(format!(
                "{source}: time stamp of data row {} is {v}, not a number of seconds",
                i + 1
            )));
        }
    }
    for (i, w) in t.windows(2).enumerate() {
        let row = i + 2;
        if w[1] == w[0] {
            return Err(Error::Input(format!(
                "{source}: duplicated time stamp at data row {row}: t = {} s, the same as row {}; \
                 remove the repeated row or give --rate HZ instead of --time-column",
                w[1],
                row - 1
            )));
        }
        if w[1] < w[0] {
            return Err(Error::Input(format!(
                "{source}: time stamps go backwards at data row {row}: t = {} s after {} s at row {}; \
                 the log is not monotonic (wrapped counter or interleaved records?)",
                w[1],
                w[0],
                row - 1
            )));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn time_stamps_far_from_the_given_rate_are_warned_of() {
        let t: Vec<f64> = (0..101).map(|i| f64::from(i) / 50.0).collect();
        assert_eq!(rate_mismatch(&t, 51.0), None);
        assert_eq!(rate_mismatch(&t[..1], 10.0), None);
        match rate_mismatch(&t, 10.0) {
            Some(Warning::RateMismatch {
                measured_hz,
                given_hz,
            }) => assert!((measured_hz - 50.0).abs() < 1e-9 && given_hz == 10.0),
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn exact_on_degree_one_with_uneven_steps() {
        // y = 3 − 2t integrates to 3t − t² from 0; the trapezoid rule is exact for lines.
        let t = [0.0, 0.1, 0.35, 0.4, 1.0, 1.7, 2.25];
        let y: Vec<f64> = t.iter().map(|t| 3.0 - 2.0 * t).collect();
        let a = cumtrapz(&t, &y);
        for (ti, ai) in t.iter().zip(&a) {
            assert!((ai - (3.0 * ti - ti * ti)).abs() < 1e-14, "{ti}: {ai}");
        }
    }

    #[test]
    fn uniform_exact_on_degree_one() {
        // y = 0.5 + 4t at 50 Hz: integral 0.5t + 2t².
        let dt = 0.02;
        let y: Vec<f64> = (0..500).map(|i| 0.5 + 4.0 * (i as f64 * dt)).collect();
        let a = cumtrapz_uniform(dt, &y);
        for (i, ai) in a.iter().enumerate() {
            let t = i as f64 * dt;
            assert!((ai - (0.5 * t + 2.0 * t * t)).abs() < 1e-11, "{i}: {ai}");
        }
    }

    #[test]
    fn quadratic_error_matches_the_textbook_term() {
        // y = t² on [0, 1] with step h: trapezoid gives 1/3 + h²/6 (error h²/12 · (y'(1) − y'(0))).
        let h = 0.01;
        let y: Vec<f64> = (0..=100).map(|i| (i as f64 * h).powi(2)).collect();
        let a = cumtrapz_uniform(h, &y);
        assert!((a[100] - (1.0 / 3.0 + h * h / 6.0)).abs() < 1e-13);
    }

    #[test]
    fn time_stamp_errors_say_where() {
        assert!(check_time_stamps("f", &[0.0, 0.1, 0.2]).is_ok());
        let e = check_time_stamps("f.csv", &[0.0, 0.1, 0.1, 0.3]).unwrap_err();
        let m = e.to_string();
        assert!(m.contains("duplicated") && m.contains("row 3"), "{m}");
        let e = check_time_stamps("f.csv", &[0.0, 0.1, 0.2, 0.15]).unwrap_err();
        let m = e.to_string();
        assert!(m.contains("backwards") && m.contains("row 4"), "{m}");
        assert_eq!(e.exit_code(), 2);
        assert!(check_time_stamps("f", &[0.0, f64::NAN]).is_err());
    }
}
