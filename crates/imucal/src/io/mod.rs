//! Reading raw logs and writing outputs.
//!
//! [`read_path`] reads a log as the user saved it and returns a [`Table`] of the selected
//! columns in physical units (after `scale`), with a [`ReadReport`] of what was understood and
//! what was skipped; [`read_path_vec3s`] reads three selected columns straight into 3-vectors
//! (a [`Vec3Log`]), the samples a fit takes. [`RowReader`] and [`for_each_row`] stream the same rows in constant memory.
//! [`write_atomic`] writes outputs so that an interrupted run never leaves a half-written file
//! in place of a good one.
//!
//! The parts: [`lines`] splits bytes into lines (LF, CRLF, CR), [`mod@line`] parses one line,
//! [`number`] parses one field, [`detect`] finds the layout, [`matlab`] reads `.m` scripts,
//! `stream` serves rows and `reader` collects them into a `store` (the body of a delimited
//! log in parallel blocks: `blocks`, `parallel`).
//!
//! # Example
//!
//! ```
//! use imucal::io::{read_bytes, ReadOptions};
//!
//! // A terminal capture: a banner, a header, counts separated by commas and spaces.
//! let log = b"=== MPU-9250 ready ===\nax, ay, az\n16384, 12, -40\n16390, 8, -35\n";
//! let opts = ReadOptions { scale: 1.0 / 16384.0, ..ReadOptions::default() };
//! let table = read_bytes("capture.txt", log, &opts)?;
//! assert_eq!(table.names, ["ax", "ay", "az"]);
//! assert_eq!(table.rows(), 2);
//! assert!((table.columns[0][0] - 1.0).abs() < 1e-12); // 16384 counts = 1 g
//! assert_eq!(table.report.skipped, 1); // the banner, listed with its line number
//! assert_eq!(table.report.skipped_lines[0].line, 1);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

mod atomic;
mod blocks;
mod decimal;
pub mod decode;
pub mod detect;
mod fused_row;
pub mod inspect;
pub mod line;
pub mod lines;
pub mod matlab;
pub mod number;
#[cfg(target_arch = "x86_64")]
mod number_lines;
mod outpath;
mod parallel;
mod pick;
mod reader;
pub mod record;
mod shape;
mod small;
mod store;
mod stream;
mod table;
#[cfg(test)]
mod trickle;

pub use atomic::{
    is_stdio, note_stdout_closed, remove_temp_files, remove_temp_files_on_signals,
    stdout_holds_output, write_atomic, AtomicFile,
};
pub use outpath::{check_output_dir, check_outputs, same_file};
pub use reader::{open_path, read_bytes, read_from, read_path, read_path_vec3s};
pub use small::{not_a_file, read_small_file, SMALL_FILE_MAX};
pub use stream::{for_each_row, Row, RowReader};
pub use table::{
    check_rate, check_time_scale, counted, lines_not_data, max_values_from_env, set_max_values,
    ArrayInfo, ColumnSel, LateKinds, ReadError, ReadOptions, ReadReport, RecordKind, Scalar,
    SkippedColumn, SkippedLine, Table, Vec3Log, MAX_COLUMNS, MAX_VALUES, RATE_HZ, SKIPPED_KEPT,
    TIME_SCALE,
};
