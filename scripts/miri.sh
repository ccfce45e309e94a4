#!/usr/bin/env bash
# Runs the unit tests of the library modules that hold `unsafe` code under Miri, which
# reports undefined behaviour (out-of-bounds or misaligned access, use of uninitialised
# memory, data races) as it interprets them.
#
# One pass, compiled with AVX2, BMI1/2, LZCNT and FMA enabled, so that `is_x86_feature_detected!`
# answers yes under Miri and the vector paths run through Miri's emulation of the intrinsics;
# each such path's test also runs the portable code and holds the two to the same bits, so the
# portable paths run too. The tests are the modules' own, with case counts scaled down under
# `cfg(miri)` where they hold millions of cases.
#
# What Miri does not run, and what covers it instead:
# - the AVX-512 kernel of `fit::radial` (not enabled here, as few CPUs have it): its test
#   `kernels_and_threads_agree` holds it to the portable kernel's sums where the CPU has it;
# - the operating-system calls (`madvise` in `io::store`, skipped under Miri as the hint changes
#   no byte; signals, pipes, terminals and serial ports in `io::atomic::unix` and `serial`;
#   `fcntl` in the CLI): Miri cannot call foreign functions; the hostile and recording tests
#   exercise them on the real system.
set -euo pipefail
cd "$(dirname "$0")/.."

if ! rustup toolchain list | grep -q '^nightly'; then
    rustup toolchain install nightly --profile minimal
fi
rustup +nightly component list --installed | grep -q '^miri' || rustup +nightly component add miri rust-src

# The modules whose code holds `unsafe`, by their test paths.
modules=(io::number io::store io::parallel allan::dev fit::quadric fit::radial fit::orthogonal)
# Tests of those modules too large to interpret (hundreds of thousands of generated lines or
# a line of a mebibyte): the code they run is also run, on fewer cases, by the block reader's
# test (`blocks_give_exactly_the_row_by_row_result`: the threaded merge, the fused and vector
# row parsers, the one-number line reader) and by the parser's own tests.
skips=(
    millions_of_random_decimals_agree_with_std_bit_for_bit
    fused_rows_agree_with_the_simple_parser
    fused_decimal_rows_agree_with_the_row_by_row_parser
    rate_logs_give_exactly_the_row_by_row_result
    vector_rows_agree_with_the_simple_parser
    a_line_over_a_mebibyte_is_refused_at_its_number
)
skip_args=()
for t in "${skips[@]}"; do skip_args+=(--skip "$t"); done

export MIRIFLAGS="${MIRIFLAGS:--Zmiri-disable-isolation}"
export RUSTFLAGS="-C target-feature=+avx2,+bmi1,+bmi2,+lzcnt,+fma"
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-target/miri-avx2}"
cargo +nightly miri test -p imucal --lib -- "${modules[@]}" "${skip_args[@]}"
