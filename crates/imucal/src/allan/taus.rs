//! Tau grids: which averaging factors `m` (tau = m·tau0) to compute.

use crate::{Error, Result};

use super::dev::Kind;

/// A tau grid as the user names it.
#[derive(Debug, Clone, PartialEq)]
pub enum TauGrid {
    /// Powers of two: m = 1, 2, 4, 8, … (the default).
    Octave,
    /// 1-2-5 per decade: m = 1, 2, 5, 10, 20, 50, …
    Decade,
    /// About `n` values of m spaced evenly in log(m) from 1 to the largest m (rounded to integers,
    /// duplicates removed, so fewer than `n` at short logs).
    Log(usize),
    /// Every m from 1 to the largest (cost grows as N²; see [`cost_seconds`]).
    All,
    /// Explicit taus in seconds; each must be a whole multiple of tau0.
    List(Vec<f64>),
}

impl TauGrid {
    /// Parses `octave`, `decade`, `log:N`, `all`, or a comma-separated list of taus in seconds.
    pub fn parse(s: &str) -> std::result::Result<TauGrid, String> {
        match s {
            "octave" => return Ok(TauGrid::Octave),
            "decade" => return Ok(TauGrid::Decade),
            "all" => return Ok(TauGrid::All),
            _ => {}
        }
        if let Some(n) = s.strip_prefix("log:") {
            return match n.parse::<usize>() {
                Ok(n) if n >= 1 => Ok(TauGrid::Log(n)),
                _ => Err(format!(
                    "log:{n}: expected a positive number of taus, e.g. log:100"
                )),
            };
        }
        let list: std::result::Result<Vec<f64>, _> =
            s.split(',').map(|t| t.trim().parse::<f64>()).collect();
        match list {
            Ok(v) if !v.is_empty() && v.iter().all(|t| t.is_finite() && *t > 0.0) => {
                Ok(TauGrid::List(v))
            }
            _ => Err(format!(
                "{s:?}: expected octave, decade, log:N, all, or taus in seconds like 1,10,100"
            )),
        }
    }
}

/// The largest m a grid goes to: enough terms that the estimate means something
/// (at least 4 non-overlapping Allan intervals, i.e. m ≤ (N−1)/4; (N−1)/5 for Hadamard).
pub fn grid_max_m(kind: Kind, n_phase: usize) -> usize {
    let span = n_phase.saturating_sub(1);
    span / (kind.difference_order() + 2)
}

/// The averaging factors of `grid` for `n_phase` phase samples spaced `tau0` s.
///
/// Errors: [`Error::Degenerate`] when the log is too short for any tau of the grid (or for a
/// listed tau), [`Error::Input`] when a listed tau is not a multiple of tau0.
pub fn factors(grid: &TauGrid, kind: Kind, n_phase: usize, tau0: f64) -> Result<Vec<usize>> {
    let max = grid_max_m(kind, n_phase);
    let span_s = n_phase.saturating_sub(1) as f64 * tau0;
    let min_samples = kind.difference_order() + 3;
    if max == 0 {
        return Err(Error::Degenerate(format!(
            "the log is too short for {}: {} s of data ({n_phase} phase samples); \
             the shortest tau ({tau0} s) needs at least {min_samples} samples; record a longer log",
            kind.name(),
            fmt_s(span_s),
        )));
    }
    let ms: Vec<usize> = match grid {
        TauGrid::Octave => std::iter::successors(Some(1usize), |m| m.checked_mul(2))
            .take_while(|m| *m <= max)
            .collect(),
        TauGrid::Decade => {
            let mut v = Vec::new();
            let mut base = 1usize;
            'outer: loop {
                for k in [1, 2, 5] {
                    let m = base.saturating_mul(k);
                    if m > max {
                        break 'outer;
                    }
                    v.push(m);
                }
                base = base.saturating_mul(10);
            }
            v
        }
        // As many taus as asked or more than there are: every one (the cap that keeps
        // `log:10000000000000` from allocating the request).
        TauGrid::Log(n) if *n >= max => (1..=max).collect(),
        TauGrid::Log(n) => {
            let lmax = (max as f64).ln();
            let mut v: Vec<usize> = (0..*n)
                .map(|i| {
                    let f = if *n == 1 {
                        0.0
                    } else {
                        i as f64 / (*n - 1) as f64
                    };
                    ((f * lmax).exp().round() as usize).clamp(1, max)
                })
                .collect();
            v.dedup();
            v
        }
        TauGrid::All => (1..=max).collect(),
        TauGrid::List(taus) => {
            let mut v = Vec::with_capacity(taus.len());
            for &t in taus {
                let mf = t / tau0;
                let m = mf.round();
                if m < 1.0 || (mf - m).abs() > 1e-6 * mf.max(1.0) {
                    return Err(Error::Input(format!(
                        "tau {t} s is not a whole multiple of the sample interval {tau0} s"
                    )));
                }
                let m = m as usize;
                if m > kind.max_m(n_phase) {
                    let need = (kind.difference_order() * m + 1) as f64 * tau0;
                    return Err(Error::Degenerate(format!(
                        "the log is too short for {} at tau = {t} s: it spans {} s, and tau = {t} s \
                         needs at least {} s; record a longer log or ask for shorter taus",
                        kind.name(),
                        fmt_s(span_s),
                        fmt_s(need)
                    )));
                }
                v.push(m);
            }
            v
        }
    };
    Ok(ms)
}

/// Estimated single-core seconds to compute the averaging factors `ms` on `n_phase` samples:
/// the kernels run at roughly 1e9 phase terms per second, and factor `m` costs about
/// `N − 2m` terms (so `--taus all`, every m up to M, costs about `N·M − M²`).
pub fn cost_seconds(kind: Kind, n_phase: usize, ms: &[usize]) -> f64 {
    let n = n_phase as f64;
    let terms: f64 = ms.iter().map(|&m| (n - 2.0 * m as f64).max(0.0)).sum();
    let per_term = match kind {
        Kind::Totdev => 4e-9,
        Kind::Mdev | Kind::Tdev => 2e-9,
        _ => 1e-9,
    };
    terms * per_term
}

fn fmt_s(s: f64) -> String {
    format!("{:.6}", s)
        .trim_end_matches('0')
        .trim_end_matches('.')
        .to_string()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grids() {
        let n = 1001;
        assert_eq!(
            factors(&TauGrid::Octave, Kind::Oadev, n, 1.0).unwrap(),
            vec![1, 2, 4, 8, 16, 32, 64, 128]
        );
        assert_eq!(
            factors(&TauGrid::Decade, Kind::Oadev, n, 1.0).unwrap(),
            vec![1, 2, 5, 10, 20, 50, 100, 200]
        );
        let log = factors(&TauGrid::Log(10), Kind::Oadev, n, 1.0).unwrap();
        assert_eq!(log.first(), Some(&1));
        assert_eq!(log.last(), Some(&250));
        assert!(log.windows(2).all(|w| w[0] < w[1]));
        assert_eq!(
            factors(&TauGrid::All, Kind::Hdev, n, 1.0).unwrap().len(),
            200
        );
        assert_eq!(
            factors(&TauGrid::List(vec![0.5, 2.0]), Kind::Oadev, n, 0.5).unwrap(),
            vec![1, 4]
        );
    }

    #[test]
    fn parse() {
        assert_eq!(TauGrid::parse("log:100"), Ok(TauGrid::Log(100)));
        assert_eq!(TauGrid::parse("1,10"), Ok(TauGrid::List(vec![1.0, 10.0])));
        assert!(TauGrid::parse("log:0").is_err());
        assert!(TauGrid::parse("fast").is_err());
        assert!(TauGrid::parse("1,-2").is_err());
    }

    #[test]
    fn too_short_is_degenerate() {
        let e = factors(&TauGrid::Octave, Kind::Oadev, 4, 1.0).unwrap_err();
        assert!(matches!(e, Error::Degenerate(_)), "{e}");
        let e = factors(&TauGrid::List(vec![100.0]), Kind::Oadev, 101, 1.0).unwrap_err();
        assert!(e.to_string().contains("tau = 100 s"), "{e}");
        let e = factors(&TauGrid::List(vec![1.5]), Kind::Oadev, 101, 1.0).unwrap_err();
        assert!(matches!(e, Error::Input(_)), "{e}");
    }
}
