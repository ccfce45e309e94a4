#!/bin/sh
# The ellipsoid fits' accuracy against the Cramer-Rao bound (derived in
# crates/imucal/src/fit/ellipsoid.rs, `crlb`), by Monte Carlo with known truth: per scenario
# (full sphere, 120-degree cap, hemisphere, 60-degree cap, flat vehicle), noise (0.5, 2, 10 %
# of the field) and sample count (300, 2000), each method's RMS offset and matrix error over
# the bound, its reported over actual error, the share of truths within one reported standard
# error, the largest error in standard errors, the shares beyond 2 and 3 standard errors
# beside a Gaussian's (with the chance of as many for honest errors), and the trials refused
# (exit 3); then the same for the robust losses (huber, cauchy) with 5 % gross outliers.
#
#   bench/fit_accuracy.sh [TRIALS_AT_300 [TRIALS_AT_2000]]     (defaults 200 and 60)
#   IMUCAL_ACCURACY_ONLY=hemisphere bench/fit_accuracy.sh      (one scenario)
set -e
cd "$(dirname "$0")/.."
exec cargo run --quiet --release -p imucal --example fit_accuracy -- "$@"
