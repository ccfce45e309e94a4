//! A least-squares straight line through a series: the trend of a bias, the drift rate of an
//! angle.

/// `y ≈ intercept + slope · t`, fitted by least squares.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LineFit {
    /// Value at `t = 0`, in `y`'s unit.
    pub intercept: f64,
    /// Change of `y` per unit of `t` (per second when `t` is in seconds).
    pub slope: f64,
}

/// Least-squares line through `(t_i, y_i)`. Centred sums keep it accurate for time stamps with
/// a large offset. `None` when fewer than two points or all `t` are equal (no slope is
/// determined).
///
/// `slope = Σ (t − t̄)(y − ȳ) / Σ (t − t̄)²`, `intercept = ȳ − slope · t̄`.
pub fn linear_fit(t: &[f64], y: &[f64]) -> Option<LineFit> {
    let [fit] = linear_fits(t, y.as_chunks::<1>().0);
    fit
}

/// [`linear_fit`] of each component of `y` against `t`, in one pass over the samples: the
/// same sums in the same order, so each line is, bit for bit, the one `linear_fit` gives for
/// that component as its own series.
pub fn linear_fits<const N: usize>(t: &[f64], y: &[[f64; N]]) -> [Option<LineFit>; N] {
    let n = t.len().min(y.len());
    if n < 2 {
        return [None; N];
    }
    let nf = n as f64;
    let tm = t[..n].iter().sum::<f64>() / nf;
    let ym: [f64; N] = std::array::from_fn(|k| y[..n].iter().map(|v| v[k]).sum::<f64>() / nf);
    let (mut stt, mut sty) = (0.0, [0.0; N]);
    for i in 0..n {
        let dt = t[i] - tm;
        stt += dt * dt;
        for k in 0..N {
            sty[k] += dt * (y[i][k] - ym[k]);
        }
    }
    if stt <= 0.0 {
        return [None; N];
    }
    std::array::from_fn(|k| {
        let slope = sty[k] / stt;
        Some(LineFit {
            intercept: ym[k] - slope * tm,
            slope,
        })
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn recovers_an_exact_line_with_offset_time() {
        let t: Vec<f64> = (0..100).map(|i| 1.0e6 + 0.02 * i as f64).collect();
        let y: Vec<f64> = t.iter().map(|t| -2.5 + 0.75 * (t - 1.0e6)).collect();
        let f = linear_fit(&t, &y).unwrap();
        assert!((f.slope - 0.75).abs() < 1e-9);
        assert!((f.intercept + 0.75 * 1.0e6 + 2.5).abs() < 1e-3);
    }

    #[test]
    fn closed_form_three_points() {
        // (0,0), (1,1), (2,3): slope 1.5, intercept −1/6.
        let f = linear_fit(&[0.0, 1.0, 2.0], &[0.0, 1.0, 3.0]).unwrap();
        assert!((f.slope - 1.5).abs() < 1e-15);
        assert!((f.intercept + 1.0 / 6.0).abs() < 1e-15);
    }

    /// Each component's line is bit for bit the one-series fit of that component.
    #[test]
    fn three_components_give_the_bits_of_three_fits() {
        let t: Vec<f64> = (0..1000)
            .map(|i| 0.02 * i as f64 + 1e-7 * (i % 7) as f64)
            .collect();
        let y: Vec<[f64; 3]> = t
            .iter()
            .map(|t| [t.sin(), 0.3 - 2.0 * t, (3.0 * t).cos() * t])
            .collect();
        let three = linear_fits(&t, &y);
        for (k, fit) in three.iter().enumerate() {
            let one: Vec<f64> = y.iter().map(|v| v[k]).collect();
            assert_eq!(*fit, linear_fit(&t, &one), "component {k}");
        }
        assert_eq!(linear_fits(&[1.0, 1.0], &[[0.0; 3], [1.0; 3]]), [None; 3]);
    }

    #[test]
    fn undetermined() {
        assert!(linear_fit(&[1.0], &[2.0]).is_none());
        assert!(linear_fit(&[1.0, 1.0], &[2.0, 3.0]).is_none());
    }
}
