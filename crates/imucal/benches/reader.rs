//! Reader throughput: bytes per second through the streaming reader on a 9-column integer
//! CSV (the shape of a 9-DoF IMU log), the whole-table reader, `read_path` of the file
//! `bench/fit_vs_scipy.py` reads (10^6 rows of three integers, 17 MB), `read_path_vec3s` of
//! 10^7 such rows (170 MB), `read_path` of a one-column rate file as numpy's `savetxt(fmt=
//! "%.17g")` writes it (the file `bench/allan_vs_allantools.py` reads, 10^6 lines), and the
//! number parser alone on integers and on 17-digit decimals.
//!
//! Run: `cargo bench -p imucal --bench reader`.

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use imucal::io::number::parse_number;
use imucal::io::{for_each_row, read_bytes, read_path, read_path_vec3s, ReadOptions};

/// `rows` lines of `cols` signed integers, uniform in `-half..span - half`, from a fixed
/// LCG started at `seed` (no I/O, no rand).
fn lcg_int_csv(rows: usize, cols: usize, seed: u64, span: u64, half: i64) -> Vec<u8> {
    let mut x = seed;
    let mut out = Vec::with_capacity(rows * cols * 6);
    for _ in 0..rows {
        for c in 0..cols {
            x = x
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            let v = ((x >> 33) % span) as i64 - half;
            out.extend_from_slice(v.to_string().as_bytes());
            out.push(if c + 1 == cols { b'\n' } else { b',' });
        }
    }
    out
}

/// `rows` lines of nine signed integers in IMU ranges (16-bit counts).
fn imu_csv(rows: usize) -> Vec<u8> {
    lcg_int_csv(rows, 9, 42, 65536, 32768)
}

/// `rows` lines of three integers of about the spread of `round(normal(0, 9000))` (the fit
/// benchmark's tumble file): uniform in ±24000, about 17 bytes a line.
fn fit_csv(rows: usize) -> Vec<u8> {
    lcg_int_csv(rows, 3, 1, 48001, 24000)
}

/// A `rows` x 3 integer CSV written to a temporary directory of its own (page cache warm):
/// the directory (to remove afterwards), the file and its size in bytes.
fn temp_fit_file(rows: usize, name: &str) -> (std::path::PathBuf, std::path::PathBuf, u64) {
    let data = fit_csv(rows);
    let dir =
        std::env::temp_dir().join(format!("imucal-reader-bench-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(name);
    std::fs::write(&path, &data).unwrap();
    (dir, path, data.len() as u64)
}

/// `n` values of a gyro-like rate (±0.03, from a fixed LCG) with 17 significant digits, as
/// numpy's `%.17g` prints them (`0.0033156174779407103`, `-0.008212197640776837`).
fn rate_values(n: usize) -> Vec<String> {
    let mut x: u64 = 7;
    (0..n)
        .map(|_| {
            x = x
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            let v = ((x >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 0.06;
            let decimals = (16 - v.abs().log10().floor() as i32).max(0) as usize;
            format!("{v:.decimals$}")
        })
        .collect()
}

/// `read_path` of a one-column file of 10^6 17-digit rates (about 22 MB): the read `imucal
/// allan` does.
fn read_path_rate_file(c: &mut Criterion) {
    let text: String = rate_values(1_000_000)
        .iter()
        .map(|v| v.clone() + "\n")
        .collect();
    let dir = std::env::temp_dir().join(format!("imucal-reader-bench-rate-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("rate1e6.txt");
    std::fs::write(&path, &text).unwrap();
    let mut g = c.benchmark_group("read_path");
    g.throughput(Throughput::Bytes(text.len() as u64));
    g.sample_size(20);
    g.bench_function("1e6 x 1 17-digit rate file", |b| {
        b.iter(|| black_box(read_path(&path, &ReadOptions::default()).unwrap().rows()))
    });
    g.finish();
    std::fs::remove_dir_all(&dir).unwrap();
}

/// `read_path` of a 10^6 x 3 integer CSV written to a temporary directory (page cache warm).
fn read_path_fit_file(c: &mut Criterion) {
    let (dir, path, bytes) = temp_fit_file(1_000_000, "fit1e6.csv");
    let mut g = c.benchmark_group("read_path");
    g.throughput(Throughput::Bytes(bytes));
    g.sample_size(20);
    g.bench_function("1e6 x 3 int csv", |b| {
        b.iter(|| black_box(read_path(&path, &ReadOptions::default()).unwrap().rows()))
    });
    // Straight into the 3-vectors a fit takes (what `imucal fit` reads with).
    g.bench_function("1e6 x 3 int csv, into 3-vectors", |b| {
        b.iter(|| {
            black_box(
                read_path_vec3s(&path, &ReadOptions::default())
                    .unwrap()
                    .samples
                    .len(),
            )
        })
    });
    // The same file row by row into three columns: what `read_path` did before it parsed
    // blocks on two threads, measured alongside it (the machine's load varies).
    g.bench_function("1e6 x 3 int csv, row by row", |b| {
        b.iter(|| {
            let file = std::fs::File::open(&path).unwrap();
            let mut cols = vec![Vec::new(); 3];
            for_each_row("bench", file, &ReadOptions::default(), |row| {
                for (c, v) in cols.iter_mut().zip(row.values) {
                    c.push(*v);
                }
                Ok(())
            })
            .unwrap();
            black_box(cols)
        })
    });
    g.finish();
    std::fs::remove_dir_all(&dir).unwrap();
}

/// `read_path_vec3s` (what `fit`, `apply`, `report`, `gyro` and `naive minmax` read with) of
/// a 10^7 x 3 integer CSV (about 170 MB): the "any command's read of a 1e7 x 3 log" figure.
fn read_path_1e7(c: &mut Criterion) {
    let (dir, path, bytes) = temp_fit_file(10_000_000, "log1e7.csv");
    let mut g = c.benchmark_group("read_path_1e7");
    g.throughput(Throughput::Bytes(bytes));
    g.sample_size(10);
    g.bench_function("1e7 x 3 int csv, into 3-vectors", |b| {
        b.iter(|| {
            black_box(
                read_path_vec3s(&path, &ReadOptions::default())
                    .unwrap()
                    .samples
                    .len(),
            )
        })
    });
    g.finish();
    std::fs::remove_dir_all(&dir).unwrap();
}

fn reader(c: &mut Criterion) {
    let data = imu_csv(200_000);
    let mut g = c.benchmark_group("reader");
    g.throughput(Throughput::Bytes(data.len() as u64));
    g.sample_size(10);
    g.bench_function("for_each_row 9-col int csv", |b| {
        b.iter(|| {
            let mut sum = 0.0;
            let report = for_each_row("bench", &data[..], &ReadOptions::default(), |row| {
                sum += row.values[0];
                Ok(())
            })
            .unwrap();
            black_box((sum, report.data_rows))
        })
    });
    g.bench_function("read_bytes 9-col int csv", |b| {
        b.iter(|| {
            black_box(
                read_bytes("bench", &data, &ReadOptions::default())
                    .unwrap()
                    .rows(),
            )
        })
    });
    g.finish();

    let tokens: Vec<&[u8]> = data
        .split(|&b| b == b',' || b == b'\n')
        .filter(|t| !t.is_empty())
        .take(100_000)
        .collect();
    let mut g = c.benchmark_group("number");
    g.throughput(Throughput::Elements(tokens.len() as u64));
    g.bench_function("parse_number ints", |b| {
        b.iter(|| tokens.iter().map(|t| parse_number(t).unwrap()).sum::<f64>())
    });
    g.bench_function("str::parse ints", |b| {
        b.iter(|| {
            tokens
                .iter()
                .map(|t| std::str::from_utf8(t).unwrap().parse::<f64>().unwrap())
                .sum::<f64>()
        })
    });
    let rates = rate_values(100_000);
    g.bench_function("parse_number 17-digit decimals", |b| {
        b.iter(|| {
            rates
                .iter()
                .map(|t| parse_number(t.as_bytes()).unwrap())
                .sum::<f64>()
        })
    });
    g.bench_function("str::parse 17-digit decimals", |b| {
        b.iter(|| rates.iter().map(|t| t.parse::<f64>().unwrap()).sum::<f64>())
    });
    g.finish();
}

criterion_group!(
    benches,
    read_path_fit_file,
    read_path_rate_file,
    read_path_1e7,
    reader
);
criterion_main!(benches);
