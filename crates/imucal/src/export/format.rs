//! The names of the formats `imucal export` writes and `imucal compare` reads: what every
//! format module and both dispatches ([`super::export()`], [`super::import()`]) share.

/// The formats `imucal export` writes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Format {
    /// A C header for `float` firmware.
    C,
    /// The C header with an `int16_t` apply function and an Arduino sketch example.
    Arduino,
    /// An ArduPilot parameter file.
    Ardupilot,
    /// A PX4 parameter file (QGroundControl's format).
    Px4,
    /// A MATLAB script with `magcal`'s `A` and `b`.
    Matlab,
    /// Magneto's printed result.
    Magneto,
    /// C initialisers for x-io Technologies' Fusion library.
    Fusion,
    /// Kalibr's `imu.yaml` noise model, from an Allan analysis.
    Kalibr,
    /// imucal's own calibration file.
    Json,
}

impl Format {
    /// Every format, in the order the docs list them.
    pub const ALL: [Format; 9] = [
        Format::C,
        Format::Arduino,
        Format::Ardupilot,
        Format::Px4,
        Format::Matlab,
        Format::Magneto,
        Format::Fusion,
        Format::Kalibr,
        Format::Json,
    ];

    /// The name on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Format::C => "c",
            Format::Arduino => "arduino",
            Format::Ardupilot => "ardupilot",
            Format::Px4 => "px4",
            Format::Matlab => "matlab",
            Format::Magneto => "magneto",
            Format::Fusion => "fusion",
            Format::Kalibr => "kalibr",
            Format::Json => "json",
        }
    }

    /// Parses [`Format::name`] (case-insensitive).
    pub fn from_name(name: &str) -> Option<Format> {
        let n = name.to_ascii_lowercase();
        Format::ALL.into_iter().find(|f| f.name() == n)
    }

    /// The customary file extension.
    pub fn extension(self) -> &'static str {
        match self {
            Format::C | Format::Arduino | Format::Fusion => "h",
            Format::Ardupilot => "param",
            Format::Px4 => "params",
            Format::Matlab => "m",
            Format::Magneto => "txt",
            Format::Kalibr => "yaml",
            Format::Json => "json",
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip() {
        for f in Format::ALL {
            assert_eq!(Format::from_name(f.name()), Some(f));
        }
        assert_eq!(Format::from_name("ArduPilot"), Some(Format::Ardupilot));
        assert_eq!(Format::from_name("csv"), None);
    }
}
