//! Decimation of long series so plots stay fast and small without changing the picture.
//!
//! * Lines ([`min_max_per_column`]): for each pixel column the first, lowest, highest and last
//!   points are kept, in their original order. A polyline through them covers exactly the
//!   pixels the full line covers in that column, so an hour at 50 Hz (180 000 points) becomes
//!   at most `4 × columns` points with the same envelope.
//! * Point clouds ([`one_per_cell`]): one point per pixel-sized cell is kept; the dropped points
//!   would have been drawn over it.

/// Decimates a polyline to at most four points per pixel column (first, min, max, last).
///
/// `columns` is the plot width in pixels. Non-finite points break the line and are kept as
/// breaks. A segment whose x is not non-decreasing (a closed curve) is returned unchanged:
/// only time-like series are decimated.
pub fn min_max_per_column(points: &[[f64; 2]], columns: usize) -> Vec<[f64; 2]> {
    min_max_per_column_of(points.len(), columns, |i| points[i])
}

/// [`min_max_per_column`] of the polyline whose `i`-th of `len` points is `point(i)`: the
/// same points, without first building the whole line (an hour at 50 Hz is 180 000 points,
/// 2.9 MB per series).
pub fn min_max_per_column_of(
    len: usize,
    columns: usize,
    point: impl Fn(usize) -> [f64; 2],
) -> Vec<[f64; 2]> {
    let columns = columns.max(1);
    if len <= 4 * columns {
        return (0..len).map(point).collect();
    }
    let finite = |p: [f64; 2]| p[0].is_finite() && p[1].is_finite();
    let mut out = Vec::with_capacity(4 * columns + 8);
    let mut start = 0;
    while start < len {
        let end = (start..len).find(|&i| !finite(point(i))).unwrap_or(len);
        decimate_segment(start..end, columns, &point, &mut out);
        if end < len {
            out.push([f64::NAN, f64::NAN]);
        }
        start = end + 1;
    }
    out
}

fn decimate_segment(
    seg: std::ops::Range<usize>,
    columns: usize,
    point: &impl Fn(usize) -> [f64; 2],
    out: &mut Vec<[f64; 2]>,
) {
    let monotone = (seg.start + 1..seg.end).all(|i| point(i)[0] >= point(i - 1)[0]);
    if seg.len() <= 4 * columns || !monotone {
        out.extend(seg.map(point));
        return;
    }
    let x0 = point(seg.start)[0];
    let span = point(seg.end - 1)[0] - x0;
    if span <= 0.0 {
        // All at one x: the column is the whole segment.
        push_column(seg, point, out);
        return;
    }
    let column_of = |x: f64| (((x - x0) / span * columns as f64) as usize).min(columns - 1);
    let mut begin = seg.start;
    while begin < seg.end {
        let col = column_of(point(begin)[0]);
        let mut end = begin + 1;
        while end < seg.end && column_of(point(end)[0]) == col {
            end += 1;
        }
        push_column(begin..end, point, out);
        begin = end;
    }
}

fn push_column(
    column: std::ops::Range<usize>,
    point: &impl Fn(usize) -> [f64; 2],
    out: &mut Vec<[f64; 2]>,
) {
    let (begin, end) = (column.start, column.end);
    let (mut lo, mut hi) = (begin, begin);
    let (mut lo_y, mut hi_y) = (point(begin)[1], point(begin)[1]);
    for i in column {
        let y = point(i)[1];
        if y < lo_y {
            (lo, lo_y) = (i, y);
        }
        if y > hi_y {
            (hi, hi_y) = (i, y);
        }
    }
    let mut keep = [begin, lo, hi, end - 1];
    keep.sort_unstable();
    let mut last = usize::MAX;
    for k in keep {
        if k != last {
            out.push(point(k));
            last = k;
        }
    }
}

/// Thins a point cloud to one point per cell of a `columns × rows` grid spanning
/// `x_range × y_range` (use the plot area in pixels, or half of it for 2-pixel cells).
/// The first point in each cell is kept; points outside the ranges or non-finite are dropped
/// (they would not be drawn).
pub fn one_per_cell(
    points: &[[f64; 2]],
    columns: usize,
    rows: usize,
    x_range: (f64, f64),
    y_range: (f64, f64),
) -> Vec<[f64; 2]> {
    let (columns, rows) = (columns.max(1), rows.max(1));
    let (wx, wy) = (x_range.1 - x_range.0, y_range.1 - y_range.0);
    if !(wx > 0.0 && wy > 0.0) {
        return points.to_vec();
    }
    let mut taken = vec![false; columns * rows];
    let mut out = Vec::new();
    for p in points {
        let u = (p[0] - x_range.0) / wx * columns as f64;
        let v = (p[1] - y_range.0) / wy * rows as f64;
        if !(u >= 0.0 && v >= 0.0 && u <= columns as f64 && v <= rows as f64) {
            continue;
        }
        let cell = (v as usize).min(rows - 1) * columns + (u as usize).min(columns - 1);
        if !taken[cell] {
            taken[cell] = true;
            out.push(*p);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Per column, the decimated line has the same min and max as the full line, keeps the
    /// first and last points, and is at most 4 points per column.
    #[test]
    fn min_max_keeps_each_columns_envelope() {
        let n = 180_000;
        let pts: Vec<[f64; 2]> = (0..n)
            .map(|i| {
                let t = i as f64 / 50.0;
                let spike = if i == 123_457 { 40.0 } else { 0.0 };
                [
                    t,
                    (t * 0.7).sin() + 0.01 * ((i * 7919) % 101) as f64 + spike,
                ]
            })
            .collect();
        let cols = 800;
        let d = min_max_per_column(&pts, cols);
        assert!(d.len() <= 4 * cols, "{} points", d.len());
        assert_eq!(d[0], pts[0]);
        assert_eq!(d[d.len() - 1], pts[n - 1]);
        let span = pts[n - 1][0];
        let col = |x: f64| ((x / span * cols as f64) as usize).min(cols - 1);
        let mut full = vec![(f64::INFINITY, f64::NEG_INFINITY); cols];
        let mut dec = full.clone();
        for p in &pts {
            let c = &mut full[col(p[0])];
            *c = (c.0.min(p[1]), c.1.max(p[1]));
        }
        for p in &d {
            let c = &mut dec[col(p[0])];
            *c = (c.0.min(p[1]), c.1.max(p[1]));
        }
        assert_eq!(full, dec);
        assert!(d.iter().any(|p| p[1] > 39.0), "the spike survives");
        assert!(d.windows(2).all(|w| w[1][0] >= w[0][0]), "order kept");
    }

    #[test]
    fn min_max_keeps_breaks_and_short_or_closed_lines() {
        let short = vec![[0.0, 1.0], [1.0, 2.0]];
        assert_eq!(min_max_per_column(&short, 10), short);
        let circle: Vec<[f64; 2]> = (0..1000)
            .map(|i| {
                let a = i as f64 / 1000.0 * std::f64::consts::TAU;
                [a.cos(), a.sin()]
            })
            .collect();
        assert_eq!(min_max_per_column(&circle, 10), circle);
        let mut broken: Vec<[f64; 2]> = (0..500).map(|i| [i as f64, 0.0]).collect();
        broken.push([f64::NAN, f64::NAN]);
        broken.extend((500..1000).map(|i| [i as f64, 1.0]));
        let d = min_max_per_column(&broken, 10);
        assert_eq!(d.iter().filter(|p| p[0].is_nan()).count(), 1);
        assert!(d.len() < 100);
    }

    /// Decimating from a point function gives the points of decimating the built line.
    #[test]
    fn point_function_gives_the_points_of_the_slice() {
        let pts: Vec<[f64; 2]> = (0..50_000)
            .map(|i| {
                let y = if i == 20_000 {
                    f64::NAN
                } else {
                    ((i * 7919) % 1009) as f64
                };
                [i as f64 * 0.02, y]
            })
            .collect();
        for cols in [10, 612, 20_000] {
            let of = min_max_per_column_of(pts.len(), cols, |i| pts[i]);
            let slice = min_max_per_column(&pts, cols);
            assert_eq!(of.len(), slice.len());
            for (a, b) in of.iter().zip(&slice) {
                assert!(a == b || (a[1].is_nan() && b[1].is_nan()), "{a:?} {b:?}");
            }
        }
    }

    #[test]
    fn one_per_cell_keeps_one_point_per_cell() {
        let pts: Vec<[f64; 2]> = (0..10_000)
            .map(|i| [(i % 100) as f64 / 100.0, (i / 100) as f64 / 100.0])
            .collect();
        let d = one_per_cell(&pts, 10, 10, (0.0, 1.0), (0.0, 1.0));
        assert_eq!(d.len(), 100);
        let d = one_per_cell(&pts, 10, 10, (0.0, 0.5), (0.0, 0.5));
        assert_eq!(
            d.len(),
            100,
            "points outside are dropped, the rest fill 10x10 cells"
        );
    }
}
