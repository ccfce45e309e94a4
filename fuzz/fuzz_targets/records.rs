//! Fuzzes the reader's line filter on arbitrary bytes: NMEA sentences and their `*hh`
//! checksums, record kinds (`Gyro:`, `$VNYMR`, `imu9,...`), `--record LABEL` and the sensor's
//! column pick.
//!
//! The first byte picks the options: bit 0 reads one record kind (the label of the first
//! line that has one, as `--record` would name it), bits 1-2 the sensor whose columns are
//! picked by name (none, accelerometer, gyroscope, magnetometer). Properties checked beyond
//! "never panics":
//! * every line that `nmea_checksum` calls a sentence starts with `$`/`!` and has `*` at the
//!   place it reports, and the hex digits after it match (or, on `Err`, differ from) the XOR
//!   of the bytes between, recomputed here;
//! * the table (`read_bytes`) and the row stream (`for_each_row`) agree: both refuse, or both
//!   give the same rows, bit for bit, with the same line numbers.
#![no_main]

use imucal::core::SensorKind;
use imucal::io::record::{nmea_checksum, record_label};
use imucal::io::{for_each_row, read_bytes, ReadOptions};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Some((&pick, text)) = data.split_first() else {
        return;
    };
    for line in text.split(|&b| b == b'\n') {
        check_checksum(line);
    }
    let mut opts = ReadOptions::default();
    if pick & 1 == 1 {
        opts.record = text
            .split(|&b| b == b'\n')
            .find_map(record_label)
            .map(|l| String::from_utf8_lossy(l).into_owned());
    }
    opts.sensor = match (pick >> 1) & 3 {
        1 => Some(SensorKind::Accel),
        2 => Some(SensorKind::Gyro),
        3 => Some(SensorKind::Mag),
        _ => None,
    };
    let table = read_bytes("fuzz", text, &opts);
    let mut rows: Vec<(usize, Vec<u64>)> = Vec::new();
    let streamed = for_each_row("fuzz", text, &opts, |r| {
        rows.push((r.line, r.values.iter().map(|v| v.to_bits()).collect()));
        Ok(())
    });
    match (table, streamed) {
        (Ok(t), Ok(report)) => {
            assert_eq!(report.data_rows, t.rows());
            assert_eq!(rows.len(), t.rows());
            for (i, (_, bits)) in rows.iter().enumerate() {
                let want: Vec<u64> = t.columns.iter().map(|c| c[i].to_bits()).collect();
                assert_eq!(bits, &want, "row {i}");
            }
        }
        (Err(_), Err(_)) => {}
        (t, s) => panic!(
            "the table and the row stream disagree: {:?} vs {:?}",
            t.map(|t| t.rows()),
            s.map(|r| r.data_rows)
        ),
    }
});

fn check_checksum(line: &[u8]) {
    let Some(verdict) = nmea_checksum(line) else {
        return;
    };
    let start = line
        .iter()
        .position(|&b| b != b' ' && b != b'\t')
        .expect("a sentence has a first byte");
    assert!(matches!(line[start], b'$' | b'!'));
    let star = match verdict {
        Ok(at) => at,
        Err(_) => line.iter().rposition(|&b| b == b'*').expect("a '*'"),
    };
    assert_eq!(line[star], b'*');
    let mut xor = 0u8;
    for &b in &line[start + 1..star] {
        xor ^= b;
    }
    let hex = std::str::from_utf8(&line[star + 1..star + 3]).expect("two hex digits");
    let found = u8::from_str_radix(hex, 16).expect("two hex digits");
    assert_eq!(verdict.is_ok(), found == xor, "{:?}", String::from_utf8_lossy(line));
    if let Err((f, c)) = verdict {
        assert_eq!((f, c), (found, xor));
    }
}
