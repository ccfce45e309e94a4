#!/usr/bin/env bash
# Runs the unit tests of the library modules that hold `unsafe` code under Miri, which
# reports undefined behaviour (out-of-bounds or misaligned access, use of uninitialised
# memory, data races) as it interprets them.
#
# One pass, compiled with AVX2, BMI1/2, LZCNT and FMA enabled, so that `is_x86_feature_detected!`
# answers yes under Miri and the vector paths run through Miri's emulation of the intrinsics;
# each such path's test also runs the portable code and holds the two to the same bits, so the
# portable paths run too. The tests are the modules' own, with sizes scaled down under
# `cfg(miri)` where they are large; the list below names which run (give test names to run
# others: `scripts/miri.sh io::parallel::tests::blocks_give_exactly_the_row_by_row_result`).
#
# What Miri does not run, and what covers it instead:
# - the AVX-512 kernel of `fit::radial` (not enabled here, as few CPUs have it): its test
#   `kernels_and_threads_agree` holds it to the portable kernel's sums where the CPU has it;
# - the tests named as not yet run below;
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

# The tests of the modules holding `unsafe` that Miri interprets in CI's time: the number
# parser and the one-number line reader (its AVX2 path), the store's room, the reader's room
# and row bounds, the blocked phase integration on several threads, and the Allan kernels'
# and phase fill's AVX2 paths held to the portable bits.
tests=(
    io::number::tests::agrees_with_std_bit_for_bit
    io::number::tests::a_line_of_one_number_is_read_with_its_end
    io::number::tests::rejects_what_is_not_a_finite_number
    io::number_lines::tests::taken_lines_give_the_bits_of_parse_number
    io::number_lines::tests::other_lines_are_left_to_the_caller
    io::number_lines::tests::crlf_lines_are_counted_and_scale_applies
    io::store::tests::columns_and_rows_hold_the_same_rows
    io::store::tests::a_large_room_is_zeros_after_the_rows
    io::parallel::tests::the_room_follows_the_lines_seen
    io::parallel::tests::the_row_bound_holds_for_the_densest_rows
    allan::dev::tests::blocked_phase_is_exact_on_integers
    allan::dev::tests::blocked_phase_matches_sequential_integration
    allan::dev::tests::counts_and_limits
    allan::dev::tests::simd_kernels_equal_portable_ones
    allan::dev::tests::vector_phase_fill_gives_the_bits_of_the_portable_one
)
# Not yet run here, as they take minutes each under Miri (scripts/miri.sh -- NAME runs one):
# the block reader's threaded merge (io::parallel blocks_give_exactly_the_row_by_row_result),
# the fit kernels' comparisons with the portable ones (fit::quadric avx2_kernel_equals_portable,
# fit::radial kernels_and_threads_agree), the octave sweeps, and the generated-line tests of
# io::parallel and io::number (hundreds of thousands of lines). fit::orthogonal's vector feet
# use inline assembly, which Miri cannot run: vectorised_feet_match_the_reference holds them
# to the portable feet on the real CPU.
if [ $# -gt 0 ]; then tests=("$@"); fi

export MIRIFLAGS="${MIRIFLAGS:--Zmiri-disable-isolation}"
export RUSTFLAGS="-C target-feature=+avx2,+bmi1,+bmi2,+lzcnt,+fma"
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-target/miri-avx2}"
cargo +nightly miri test -p imucal --lib -- --exact "${tests[@]}"
