//! The library's verdicts on data: every warning a result can carry, as a typed value.
//!
//! A fit, a gyro estimate or a reader judges the data it was given next to the result it
//! computes (a fit's [`crate::fit::ellipsoid::EllipsoidFit::warnings`], an ellipse's
//! [`crate::fit::ellipse::EllipseFit::warnings`], a still log's
//! [`crate::gyro::Stillness::warnings`], ...) and returns the verdicts as [`Warning`]s: the
//! command line prints each one's text after `warning:`, the lab stores it in its summary
//! and report, and any other caller gets the same words for the same event. Each text says
//! what was seen (with its figures) and what to do about it; [`Warning::kind`] is a stable
//! id for programs that sort or count warnings.
//!
//! This module sits on the bottom floor with [`crate::stats`] and [`crate::units`]: it
//! imports nothing of the modules that construct its values.

use std::fmt;

use serde::{Serialize, Serializer};

/// Where the user sets what a warning's advice names: command-line options or the lab's
/// manifest keys.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Settings {
    /// `imucal` options (`--scale`, `--profile`, `--angle`).
    Options,
    /// The lab manifest's keys (`scale`, `profile`, `angle`).
    Manifest,
}

/// Which gate dropped a hand tumble's moving samples.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum MotionGate {
    /// The gyro gate: samples taken while the angular rate exceeded `max_dps` deg/s.
    Gyro {
        /// The largest angular rate kept, deg/s.
        max_dps: f64,
    },
    /// The stillness gate: samples whose centred window of `window` samples scattered more
    /// than the sensor's noise.
    Still {
        /// The window, samples.
        window: usize,
    },
}

/// What to change so that a simulation's counts stay within the profile's range.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SaturationRemedy {
    /// Choose a profile with a wider range (`sim multipos`).
    WiderProfile,
    /// Lower the turns' peak rate below the profile's range (`sim turns`).
    LowerPeakRate,
}

/// What a six-position log's scatter was judged against.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ScatterReference {
    /// The datasheet's noise of one reading (the profile's noise figure at the log's rate).
    Datasheet,
    /// The median scatter of the other five positions.
    OtherPositions,
}

/// The side of the sphere no sample of a tumble faced, in words.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct MissingSide {
    /// The direction in the sensor's axes (`+z axis`, `direction (0.71, 0.00, -0.71)`).
    pub direction: String,
    /// The rotation that brings it in (`rotate the sensor about its x or y axis`).
    pub rotation: String,
}

/// One verdict on the data behind a result: data was dropped, or the result should be
/// doubted. Its [`Display`](fmt::Display) text is the message (what was seen, with the
/// figures, and what to do); serialised, a warning is that text.
#[derive(Debug, Clone, PartialEq)]
pub enum Warning {
    /// Ellipsoid fit: samples farther from the ellipsoid than `sigmas` robust noise standard
    /// deviations, fitted without a robust loss or rejection.
    Outliers {
        /// Samples that look like outliers.
        outliers: usize,
        /// Samples fitted.
        samples: usize,
        /// The outlier threshold, robust noise standard deviations.
        sigmas: f64,
    },
    /// Ellipsoid fit: the orthogonal residual is more than 3 times the noise the samples
    /// themselves show (motion, spikes, a wrong model).
    ResidualAboveNoise {
        /// The residual, RMS per axis, input units.
        residual: f64,
        /// The noise it is compared with, input units.
        noise: f64,
        /// True when `noise` is the local scatter of successive samples, false when it is the
        /// typical sample's distance from the ellipsoid.
        local: bool,
    },
    /// Ellipsoid fit constrained by the known field: the largest relative standard error is
    /// above the limit at which the samples alone are refused, because of the tolerance of
    /// the nominal sensitivity and the field (fractions).
    ToleranceDominates {
        /// The largest relative standard error of the fit.
        relative_std: f64,
        /// The limit at which the samples alone are refused.
        limit: f64,
        /// The constraint target's relative tolerance.
        tolerance: f64,
    },
    /// Ellipsoid fit: saturated samples were dropped (`--drop-saturated`).
    SaturatedDropped {
        /// Samples dropped.
        count: usize,
    },
    /// A simulated tumble's samples were clamped at the profile's full scale.
    Clamped {
        /// Samples with a saturated axis.
        count: usize,
    },
    /// Some of a simulation's counts saturated.
    SomeSaturated {
        /// What to change.
        remedy: SaturationRemedy,
    },
    /// A hand tumble's samples taken while the sensor moved were dropped before the fit.
    MotionDropped {
        /// The gate that dropped them.
        gate: MotionGate,
        /// Samples dropped.
        dropped: usize,
        /// Samples before the gate.
        of: usize,
    },
    /// A tumble's coverage of the sphere has gaps (10 % of its equal-area regions or more).
    CoverageGaps {
        /// Regions without a sample.
        empty: usize,
        /// Regions in all.
        regions: usize,
        /// `empty / regions`.
        gap_share: f64,
        /// The side no sample faced, when the gaps lie on one side.
        missing: Option<MissingSide>,
    },
    /// Ellipse fit: the corrected radius varies by more than 20 % (std/mean).
    RadiusVaries {
        /// `100 · std / mean` of the corrected radius.
        percent: f64,
    },
    /// Ellipse fit: the points cover less than a full turn, so part of the ellipse is
    /// extrapolated.
    ArcGap {
        /// The angle the points cover, degrees.
        coverage_deg: f64,
    },
    /// Gyro turn: the scale factor is more than 10 % from 1 (a wrong unit or angle).
    ScaleFactorOff {
        /// The scale factor measured.
        scale_factor: f64,
        /// Where the unit and the angle are set.
        settings: Settings,
    },
    /// Still gyro log: the rate wanders far more than its sample-to-sample noise.
    Wanders {
        /// `x`, `y` or `z`, or the one axis of a single-axis log.
        axis: String,
        /// `std / diff_noise`.
        ratio: f64,
        /// The rate's standard deviation.
        std: f64,
        /// The sample-to-sample noise.
        diff_noise: f64,
    },
    /// Still gyro log: the rate trends over the log (warm-up, slow rotation).
    Trending {
        /// `x`, `y` or `z`, or the one axis of a single-axis log.
        axis: String,
        /// The rate's change over the log.
        change: f64,
        /// `|change| / std`.
        ratio: f64,
    },
    /// Still gyro log: the noise is far above the datasheet's.
    NoisierThanDatasheet {
        /// `x`, `y` or `z`, or the one axis of a single-axis log.
        axis: String,
        /// The rate's standard deviation.
        std: f64,
        /// `std / datasheet`.
        ratio: f64,
        /// The datasheet's per-sample noise.
        datasheet: f64,
    },
    /// A log's time stamps give a rate more than 5 % from the one given; the time stamps are
    /// used.
    RateMismatch {
        /// The rate the time stamps give, Hz.
        measured_hz: f64,
        /// The rate given, Hz.
        given_hz: f64,
    },
    /// Alignment: samples left out because the accelerometer's norm was off 1 g (the board
    /// moved) or the magnetometer's off the local field (a disturbance).
    AlignSamplesDropped {
        /// Samples whose accelerometer norm was off.
        moving: usize,
        /// Samples whose magnetometer norm was off.
        disturbed: usize,
        /// Samples given.
        of: usize,
    },
    /// Alignment: the axes found differ from the sensor profile's data-sheet axes.
    AlignAxesDiffer {
        /// The axes found (`+x,-y,-z`).
        found: String,
        /// The profile's axes.
        expected: String,
        /// The profile's name.
        profile: String,
    },
    /// Alignment: the rotation is poorly determined about one direction.
    AlignWeak {
        /// Standard deviation about the worst direction, degrees.
        std_deg: f64,
        /// That direction in the accelerometer's frame (unit).
        direction: [f64; 3],
    },
    /// Alignment: the angle between up and the field still varies after alignment.
    AlignSpread {
        /// Standard deviation of the up–field angle, degrees.
        spread_deg: f64,
    },
    /// Six-position: one position scatters far more than a resting sensor (the sensor moved
    /// or vibrated during part of it, which shifts its mean).
    PositionNotStill {
        /// `x+`, `x−`, ... `z−`.
        position: &'static str,
        /// The position's standard deviation, input units.
        std: f64,
        /// What it is compared with, input units.
        reference: f64,
        /// `std / reference`.
        ratio: f64,
        /// Whether `reference` is the datasheet's noise or the other positions' scatter.
        against: ScatterReference,
    },
    /// Naive min/max: the calibrated norm varies more (relative to its mean) than the raw
    /// norm did.
    NormSpreadWorse {
        /// `std / mean` of the raw norm.
        before: f64,
        /// `std / mean` of the calibrated norm.
        after: f64,
    },
    /// Allan deviation of a "still" log: the rate follows a straight line over the log far
    /// beyond the scatter of its block means about it (warm-up, temperature drift).
    AllanTrend {
        /// The axis.
        axis: String,
        /// The line's change of rate over the log, in `unit`.
        change: f64,
        /// `|change|` over the scatter of the block means about the line.
        ratio: f64,
        /// The rate unit.
        unit: String,
    },
    /// Allan deviation of a "still" log: the mean rate jumps between neighbouring blocks far
    /// beyond how such jumps scatter elsewhere in the log (motion, a knock, spikes).
    AllanMotion {
        /// The axis.
        axis: String,
        /// Blocks whose jump is beyond the limit.
        blocks: usize,
        /// Length of a block, s.
        block_s: f64,
        /// Start of the largest jump, s from the start of the log.
        at_s: f64,
        /// The largest jump, in `unit`.
        jump: f64,
        /// The largest jump over the robust standard deviation of the jumps.
        ratio: f64,
        /// The rate unit.
        unit: String,
    },
    /// Ellipsoid fit: the raw values look already calibrated (the fit is a pure scale
    /// within its standard errors and their length is a reference's).
    AlreadyCalibrated {
        /// The raw values' radius, `unit`.
        radius: f64,
        /// The raw values' unit.
        unit: String,
        /// The reference length it matches, in words.
        reference: String,
        /// The fit's largest departure from a pure scale, standard errors (the offset's
        /// alone when `scatter` is set).
        sigmas: f64,
        /// When the matrix was judged by the norms' scatter: the relative scatter (std/mean)
        /// of the calibrated and of the raw norms.
        scatter: Option<[f64; 2]>,
    },
    /// A log of still poses leaves a wide cap of directions without a pose.
    PoseGap {
        /// Distinct poses.
        poses: usize,
        /// The angular radius of the largest cap without a pose, degrees.
        gap_deg: f64,
        /// The centre of that cap, and the rotation that brings it in.
        missing: MissingSide,
        /// The opposite direction, in words, about which the poses lie.
        covered: String,
    },
    /// A fit's standard errors rest on few degrees of freedom (barely more equations than
    /// parameters): the residual scatter that scales them is itself poorly known.
    FewDegreesOfFreedom {
        /// The sensor fitted (`accelerometer`, `gyroscope`).
        sensor: &'static str,
        /// What gave the equations, counted (`10 still poses`, `9 turns`).
        from: String,
        /// The fit's parameters.
        params: usize,
        /// Equations less parameters.
        dof: usize,
        /// What to record instead.
        advice: &'static str,
    },
    /// Multi-position: gyro samples inside the turns between poses reached the gyroscope's
    /// full scale (clipped) and were integrated as if true.
    SaturatedInTurns {
        /// Samples clipped.
        samples: usize,
        /// Turns holding one or more.
        turns: usize,
        /// Turns in all.
        of: usize,
    },
    /// Tumble in the lab: the least-squares calibration's RMS norm error is not below the
    /// naive (min/max) one's, which a tumble covering the sphere never gives.
    LeastSquaresNotBetter {
        /// RMS of `|v| − field` after the least-squares calibration, `unit`.
        ls_rms: f64,
        /// The same after the naive calibration, `unit`.
        naive_rms: f64,
        /// The calibrated unit (`g`, `µT`).
        unit: String,
    },
    /// Allan deviation in the lab: the largest angle random walk is more than
    /// [`crate::gyro::still::NOISE_LIMIT`] times the profile's datasheet noise density.
    ArwAboveDatasheet {
        /// The largest angle random walk of the three axes, (deg/s)/√Hz.
        arw: f64,
        /// `arw` over the datasheet's noise density.
        ratio: f64,
        /// The profile's name.
        profile: String,
        /// The datasheet's noise density, (deg/s)/√Hz.
        datasheet: f64,
    },
}

impl Warning {
    /// A stable snake_case id of the warning's event, for programs (`outliers`,
    /// `residual_above_noise`, ...).
    pub fn kind(&self) -> &'static str {
        match self {
            Warning::Outliers { .. } => "outliers",
            Warning::ResidualAboveNoise { .. } => "residual_above_noise",
            Warning::ToleranceDominates { .. } => "tolerance_dominates",
            Warning::SaturatedDropped { .. } => "saturated_dropped",
            Warning::Clamped { .. } => "clamped",
            Warning::SomeSaturated { .. } => "some_saturated",
            Warning::MotionDropped { .. } => "motion_dropped",
            Warning::CoverageGaps { .. } => "coverage_gaps",
            Warning::RadiusVaries { .. } => "radius_varies",
            Warning::ArcGap { .. } => "arc_gap",
            Warning::ScaleFactorOff { .. } => "scale_factor_off",
            Warning::Wanders { .. } => "wanders",
            Warning::Trending { .. } => "trending",
            Warning::NoisierThanDatasheet { .. } => "noisier_than_datasheet",
            Warning::RateMismatch { .. } => "rate_mismatch",
            Warning::AlignSamplesDropped { .. } => "align_samples_dropped",
            Warning::AlignAxesDiffer { .. } => "align_axes_differ",
            Warning::AlignWeak { .. } => "align_weak",
            Warning::AlignSpread { .. } => "align_spread",
            Warning::PositionNotStill { .. } => "position_not_still",
            Warning::NormSpreadWorse { .. } => "norm_spread_worse",
            Warning::AllanTrend { .. } => "allan_trend",
            Warning::AllanMotion { .. } => "allan_motion",
            Warning::AlreadyCalibrated { .. } => "already_calibrated",
            Warning::PoseGap { .. } => "pose_gap",
            Warning::FewDegreesOfFreedom { .. } => "few_degrees_of_freedom",
            Warning::SaturatedInTurns { .. } => "saturated_in_turns",
            Warning::LeastSquaresNotBetter { .. } => "least_squares_not_better",
            Warning::ArwAboveDatasheet { .. } => "arw_above_datasheet",
        }
    }
}

impl fmt::Display for Warning {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Warning::Outliers {
                outliers,
                samples,
                sigmas,
            } => write!(
                f,
                "{outliers} of {samples} samples look like outliers (farther from the ellipsoid \
                 than {sigmas} robust noise standard deviations); refit with --reject 3 or \
                 --robust cauchy"
            ),
            Warning::ResidualAboveNoise {
                residual,
                noise,
                local,
            } => {
                let what = if *local {
                    "the samples' own local scatter"
                } else {
                    "the typical sample's distance from the ellipsoid"
                };
                write!(
                    f,
                    "the residual ({residual:.3e} per axis, input units) is {:.0} times the noise \
                     that {what} shows ({noise:.3e}): the sensor moved while recording, or some \
                     samples are outliers; for a hand tumble fit only still samples with --still \
                     20, else refit with --reject 3 or --robust cauchy",
                    residual / noise
                )
            }
            Warning::ToleranceDominates {
                relative_std,
                limit,
                tolerance,
            } => write!(
                f,
                "the largest relative standard error, {:.1} %, is above the {:.0} % at which \
                 the samples alone are refused: it comes from the {:.2} % tolerance of the \
                 sensor's nominal sensitivity and the field, not from the samples, which leave \
                 that scale free; a better-known sensitivity (--gain-tolerance) or more \
                 orientations narrow it",
                100.0 * relative_std,
                100.0 * limit,
                100.0 * tolerance,
            ),
            Warning::SaturatedDropped { count } => write!(
                f,
                "dropped {count} saturated sample(s) (--drop-saturated); the rest were fitted"
            ),
            Warning::Clamped { count } => write!(
                f,
                "{count} samples saturated (clamped at the profile's full scale)"
            ),
            Warning::SomeSaturated { remedy } => f.write_str(match remedy {
                SaturationRemedy::WiderProfile => {
                    "some samples saturated: choose a profile with a wider range"
                }
                SaturationRemedy::LowerPeakRate => {
                    "some samples saturated: lower --peak-rate below the profile's range"
                }
            }),
            Warning::MotionDropped { gate, dropped, of } => {
                let kept = of - dropped;
                match gate {
                    MotionGate::Gyro { max_dps } => write!(
                        f,
                        "--gyro-max {max_dps} deg/s: dropped {dropped} of {of} samples taken \
                         while the sensor turned; fitting the {kept} still ones"
                    ),
                    MotionGate::Still { window } => write!(
                        f,
                        "--still {window}: dropped {dropped} of {of} samples taken while the \
                         sensor moved; fitting the {kept} still ones"
                    ),
                }
            }
            Warning::CoverageGaps {
                empty,
                regions,
                gap_share,
                missing,
            } => {
                write!(
                    f,
                    "{empty} of {regions} equal-area regions of the sphere have no sample ({:.0} \
                     % gaps)",
                    100.0 * gap_share
                )?;
                match missing {
                    Some(side) => write!(
                        f,
                        ": no sample had the field along the sensor's {}; {} until that side has \
                         faced the field",
                        side.direction, side.rotation
                    ),
                    None => f.write_str(
                        ", around the directions recorded; turn the sensor through the \
                         orientations it missed",
                    ),
                }
            }
            Warning::RadiusVaries { percent } => write!(
                f,
                "the corrected radius varies by {percent:.0}% (std/mean): the points do not lie \
                 on one ellipse; check the columns and the log"
            ),
            Warning::ArcGap { coverage_deg } => write!(
                f,
                "the points cover {coverage_deg:.0} degrees of a turn: the ellipse is \
                 extrapolated over a {:.0}-degree gap; turn the sensor through a full circle for \
                 a reliable fit",
                360.0 - coverage_deg
            ),
            Warning::ScaleFactorOff {
                scale_factor,
                settings,
            } => {
                let (unit, angle) = match settings {
                    Settings::Options => ("--scale/--profile", "--angle"),
                    Settings::Manifest => ("the manifest's `scale`/`profile`", "`angle`"),
                };
                write!(
                    f,
                    "scale factor {scale_factor:.4} is more than 10% from 1: check {unit} \
                     (BNO055 raw is 16 LSB per deg/s, InvenSense parts 131) and {angle}"
                )
            }
            Warning::Wanders {
                axis,
                ratio,
                std,
                diff_noise,
            } => write!(
                f,
                "axis {axis}: not still: the rate wanders {ratio:.1}x more than its \
                 sample-to-sample noise (std {std:.4} vs {diff_noise:.4}): the sensor was \
                 probably moving"
            ),
            Warning::Trending {
                axis,
                change,
                ratio,
            } => write!(
                f,
                "axis {axis}: not still: the rate changes by {change:.4} over the log, \
                 {ratio:.1}x its noise: it is trending (warm-up, slow rotation?)"
            ),
            Warning::NoisierThanDatasheet {
                axis,
                std,
                ratio,
                datasheet,
            } => write!(
                f,
                "axis {axis}: std {std:.4} is {ratio:.1}x the datasheet noise {datasheet:.4}: \
                 check the scale / profile, vibration, or that the sensor was still"
            ),
            Warning::RateMismatch {
                measured_hz,
                given_hz,
            } => write!(
                f,
                "the time stamps give {measured_hz:.3} Hz but --rate is {given_hz} Hz; using \
                 the time stamps"
            ),
            Warning::AlignSamplesDropped {
                moving,
                disturbed,
                of,
            } => write!(
                f,
                "{moving} of {of} samples left out because the accelerometer's norm was off its \
                 median (the board was moving) and {disturbed} because the magnetometer's was \
                 (a magnetic disturbance); turn the board slowly, away from iron and motors"
            ),
            Warning::AlignAxesDiffer {
                found,
                expected,
                profile,
            } => write!(
                f,
                "the magnetometer's axes map to the accelerometer's as {found}, but the \
                 {profile} data sheet says {expected}: check --accel-columns and \
                 --mag-columns, or whether the board remaps its axes"
            ),
            Warning::AlignWeak { std_deg, direction } => write!(
                f,
                "the rotation about the direction ({:.2}, {:.2}, {:.2}) of the \
                 accelerometer's frame is uncertain by {std_deg:.2} deg: tilt the board so \
                 that gravity takes more directions, then align again",
                direction[0], direction[1], direction[2]
            ),
            Warning::AlignSpread { spread_deg } => write!(
                f,
                "the angle between up and the field still varies by {spread_deg:.2} deg (std) \
                 after alignment: motion, magnetic disturbances or a calibration that does not \
                 fit; the standard errors include this scatter"
            ),
            Warning::PositionNotStill {
                position,
                std,
                reference,
                ratio,
                against,
            } => {
                let what = match against {
                    ScatterReference::Datasheet => "the datasheet's noise",
                    ScatterReference::OtherPositions => "the other positions' median scatter",
                };
                write!(
                    f,
                    "position {position} is not still: it scatters {ratio:.1}x {what} (std \
                     {std:.4} against {reference:.4} input units): the sensor moved or \
                     vibrated while it was recorded, which shifts its mean; record \
                     {position} again with the board at rest"
                )
            }
            Warning::NormSpreadWorse { before, after } => write!(
                f,
                "the min/max calibration makes the norm spread worse: std/mean of |v| is \
                 {:.2} % after it against {:.2} % in the raw data; one spike or saturated \
                 sample set a min or a max, or an axis never reached ±field: look at the log \
                 (imucal inspect) and calibrate with imucal fit",
                100.0 * after,
                100.0 * before
            ),
            Warning::AllanTrend {
                axis,
                change,
                ratio,
                unit,
            } => write!(
                f,
                "axis {axis}: not still: the rate changes by {change:.4} {unit} over the log \
                 along a straight line, {ratio:.0}x the scatter of its block means about that \
                 line (more than a random walk of the bias gives): warm-up or temperature \
                 drift; the long-tau end of the curve measures that trend, not the sensor's \
                 noise; record after warm-up, at a steady temperature"
            ),
            Warning::AllanMotion {
                axis,
                blocks,
                block_s,
                at_s,
                jump,
                ratio,
                unit,
            } => write!(
                f,
                "axis {axis}: not still: the {block_s:.2} s mean rate jumps by {jump:.4} \
                 {unit} at {at_s:.1} s, {ratio:.0}x the spread such jumps have while the \
                 sensor rests (from the log's jumps and its sample-to-sample noise; \
                 {blocks} jump(s) beyond 10x): the sensor moved or was knocked, or the log \
                 holds spikes; record the sensor untouched (or cut those stretches out)"
            ),
            Warning::AlreadyCalibrated {
                radius,
                unit,
                reference,
                sigmas,
                scatter,
            } => {
                let length = format!(
                    "the raw values have length {} {unit}, {reference}",
                    five_digits(*radius)
                );
                match scatter {
                    None => write!(
                        f,
                        "these values look already calibrated: the fit is a pure scale (no \
                         offset, equal gains, no cross-coupling) within {sigmas:.1} standard \
                         errors, and {length}; they were calibrated or normalised before they \
                         were logged, so this calibration is the identity and says nothing of \
                         the sensor's own errors: to calibrate the sensor, log its raw values \
                         (before any on-board or logger calibration); to use these values, apply \
                         no calibration"
                    ),
                    Some([after, before]) => write!(
                        f,
                        "these values look already calibrated: the fitted offset is zero within \
                         {sigmas:.1} standard errors, the fitted matrix leaves the norms as \
                         scattered as they were ({:.1} % of their length, {:.1} % raw), and \
                         {length}; they were calibrated before they were logged, or the log's \
                         motion hides the sensor's errors, and this calibration is no better \
                         than none: fit only still samples (--still 20) to tell; to calibrate \
                         the sensor, log its raw values (before any on-board or logger \
                         calibration)",
                        100.0 * after,
                        100.0 * before
                    ),
                }
            }
            Warning::PoseGap {
                poses,
                gap_deg,
                missing,
                covered,
            } => write!(
                f,
                "{poses} poses cover the directions within {:.0} deg of the sensor's {covered}: \
                 no pose had the field within {gap_deg:.0} deg of its {}; add poses with that \
                 side facing the field ({}, holding it still in each)",
                180.0 - gap_deg,
                missing.direction,
                missing.rotation.trim_end_matches(',')
            ),
            Warning::FewDegreesOfFreedom {
                sensor,
                from,
                params,
                dof,
                advice,
            } => write!(
                f,
                "the {sensor}'s standard errors rest on {dof} degree{} of freedom ({from} for \
                 its {params} parameters): the residual scatter that scales them is itself \
                 known only to about {:.0} %, so they may be several times too small; {advice}",
                if *dof == 1 { "" } else { "s" },
                100.0 / (2.0 * (*dof).max(1) as f64).sqrt()
            ),
            Warning::SaturatedInTurns { samples, turns, of } => write!(
                f,
                "{samples} gyro sample{} in {turns} of the {of} turns reached the gyroscope's \
                 full scale (clipped) and were integrated as if true: those turns come out \
                 short and bias the gyroscope's scale; turn more slowly between poses (or \
                 choose a wider gyro range) and record again",
                if *samples == 1 { "" } else { "s" }
            ),
            Warning::LeastSquaresNotBetter {
                ls_rms,
                naive_rms,
                unit,
            } => write!(
                f,
                "the least-squares calibration's RMS norm error ({ls_rms:.4} {unit}) is not below \
                 the naive one ({naive_rms:.4} {unit}); the tumble may not cover enough directions"
            ),
            Warning::ArwAboveDatasheet {
                arw,
                ratio,
                profile,
                datasheet,
            } => write!(
                f,
                "the angle random walk ({arw:.4} (deg/s)/√Hz) is {ratio:.1} times the {profile} \
                 datasheet's {datasheet} (deg/s)/√Hz: check the profile or scale, or vibration \
                 during the log"
            ),
        }
    }
}

/// `x` to five significant digits (no exponent): `1.0002`, `41306`.
fn five_digits(x: f64) -> String {
    let mag = if x == 0.0 || !x.is_finite() {
        0
    } else {
        x.abs().log10().floor() as i32
    };
    format!("{x:.*}", (4 - mag).clamp(0, 12) as usize)
}

/// A warning serialises as its text (the `warnings` fields of `--json` output are lists of
/// messages).
impl Serialize for Warning {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_str(self)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn kinds_are_distinct_snake_case_ids() {
        let all = [
            Warning::Outliers {
                outliers: 1,
                samples: 2,
                sigmas: 5.0,
            },
            Warning::ResidualAboveNoise {
                residual: 3.0,
                noise: 0.5,
                local: true,
            },
            Warning::ToleranceDominates {
                relative_std: 0.1,
                limit: 0.04,
                tolerance: 0.1,
            },
            Warning::SaturatedDropped { count: 3 },
            Warning::Clamped { count: 3 },
            Warning::SomeSaturated {
                remedy: SaturationRemedy::WiderProfile,
            },
            Warning::MotionDropped {
                gate: MotionGate::Still { window: 20 },
                dropped: 1,
                of: 2,
            },
            Warning::CoverageGaps {
                empty: 50,
                regions: 100,
                gap_share: 0.5,
                missing: None,
            },
            Warning::RadiusVaries { percent: 30.0 },
            Warning::ArcGap {
                coverage_deg: 180.0,
            },
            Warning::ScaleFactorOff {
                scale_factor: 2.0,
                settings: Settings::Options,
            },
            Warning::Wanders {
                axis: "x".into(),
                ratio: 9.0,
                std: 1.0,
                diff_noise: 0.1,
            },
            Warning::Trending {
                axis: "y".into(),
                change: 1.0,
                ratio: 9.0,
            },
            Warning::NoisierThanDatasheet {
                axis: "z".into(),
                std: 1.0,
                ratio: 9.0,
                datasheet: 0.1,
            },
            Warning::RateMismatch {
                measured_hz: 1.0,
                given_hz: 2.0,
            },
            Warning::AlignSamplesDropped {
                moving: 1,
                disturbed: 2,
                of: 9,
            },
            Warning::AlignAxesDiffer {
                found: "+x,+y,+z".into(),
                expected: "+x,-y,-z".into(),
                profile: "icm20948".into(),
            },
            Warning::AlignWeak {
                std_deg: 2.0,
                direction: [0.0, 0.0, 1.0],
            },
            Warning::AlignSpread { spread_deg: 3.0 },
            Warning::PositionNotStill {
                position: "x+",
                std: 1.0,
                reference: 0.1,
                ratio: 10.0,
                against: ScatterReference::OtherPositions,
            },
            Warning::NormSpreadWorse {
                before: 0.01,
                after: 0.02,
            },
            Warning::AllanTrend {
                axis: "x".into(),
                change: 1.0,
                ratio: 30.0,
                unit: "deg/s".into(),
            },
            Warning::AllanMotion {
                axis: "x".into(),
                blocks: 1,
                block_s: 1.0,
                at_s: 3.0,
                jump: 1.0,
                ratio: 30.0,
                unit: "deg/s".into(),
            },
            Warning::AlreadyCalibrated {
                radius: 1.0,
                unit: "g".into(),
                reference: "1".into(),
                sigmas: 0.5,
                scatter: None,
            },
            Warning::PoseGap {
                poses: 30,
                gap_deg: 110.0,
                missing: MissingSide {
                    direction: "-z axis".into(),
                    rotation: "rotate the sensor about its x or y axis".into(),
                },
                covered: "+z axis".into(),
            },
            Warning::FewDegreesOfFreedom {
                sensor: "accelerometer",
                from: "10 still poses".into(),
                params: 9,
                dof: 1,
                advice: "record more",
            },
            Warning::SaturatedInTurns {
                samples: 3,
                turns: 1,
                of: 9,
            },
            Warning::LeastSquaresNotBetter {
                ls_rms: 0.2,
                naive_rms: 0.1,
                unit: "g".into(),
            },
            Warning::ArwAboveDatasheet {
                arw: 0.1,
                ratio: 10.0,
                profile: "mpu9250".into(),
                datasheet: 0.01,
            },
        ];
        let kinds: std::collections::BTreeSet<_> = all.iter().map(Warning::kind).collect();
        assert_eq!(kinds.len(), all.len());
        assert!(kinds
            .iter()
            .all(|k| k.chars().all(|c| c.is_ascii_lowercase() || c == '_')));
    }

    /// The lab's tumble and Allan verdicts keep the words they had when the lab wrote them.
    #[test]
    fn the_labs_least_squares_and_arw_verdicts_read_as_before() {
        let ls = Warning::LeastSquaresNotBetter {
            ls_rms: 0.12345,
            naive_rms: 0.1,
            unit: "g".into(),
        };
        assert_eq!(
            ls.to_string(),
            "the least-squares calibration's RMS norm error (0.1235 g) is not below the naive \
             one (0.1000 g); the tumble may not cover enough directions"
        );
        let arw = Warning::ArwAboveDatasheet {
            arw: 0.08,
            ratio: 8.0,
            profile: "mpu9250".into(),
            datasheet: 0.01,
        };
        assert_eq!(
            arw.to_string(),
            "the angle random walk (0.0800 (deg/s)/√Hz) is 8.0 times the mpu9250 datasheet's \
             0.01 (deg/s)/√Hz: check the profile or scale, or vibration during the log"
        );
    }

    #[test]
    fn a_warning_serialises_as_its_text() {
        let w = Warning::ArcGap {
            coverage_deg: 200.0,
        };
        assert_eq!(
            serde_json::to_string(&w).unwrap(),
            format!("\"{w}\""),
            "the JSON of a warning is its message"
        );
        assert!(w.to_string().contains("160-degree gap"), "{w}");
    }

    #[test]
    fn the_scale_factor_advice_names_where_the_user_sets_it() {
        let at = |settings| {
            Warning::ScaleFactorOff {
                scale_factor: 1.5,
                settings,
            }
            .to_string()
        };
        assert!(at(Settings::Options).contains("check --scale/--profile"));
        assert!(at(Settings::Options).ends_with("and --angle"));
        assert!(at(Settings::Manifest).contains("the manifest's `scale`/`profile`"));
    }
}
