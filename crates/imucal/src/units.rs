//! Physical units of calibration files and export targets, and conversions between them.
//!
//! Each unit belongs to a [`Dim`] (acceleration, angular rate, magnetic flux density) and has a
//! factor to that dimension's base unit: m/s² (standard gravity `g = 9.80665 m/s²`), rad/s,
//! and µT (`1 gauss = 100 µT`, `1 mGauss = 0.1 µT`). Raw counts (`LSB`) have no dimension.

use crate::core::SensorKind;

/// Standard gravity, m/s² per g (the value ArduPilot, PX4 and imucal use).
pub const STANDARD_GRAVITY: f64 = 9.806_65;

/// What a unit measures.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Dim {
    /// Acceleration; base unit m/s².
    Accel,
    /// Angular rate; base unit rad/s.
    Rate,
    /// Magnetic flux density; base unit µT.
    Mag,
}

impl Dim {
    /// The dimension a sensor measures.
    pub fn of(kind: SensorKind) -> Dim {
        match kind {
            SensorKind::Accel => Dim::Accel,
            SensorKind::Gyro => Dim::Rate,
            SensorKind::Mag => Dim::Mag,
        }
    }

    fn name(self) -> &'static str {
        match self {
            Dim::Accel => "an acceleration (g, m/s^2)",
            Dim::Rate => "an angular rate (deg/s, rad/s)",
            Dim::Mag => "a magnetic field (µT, nT, gauss, mGauss)",
        }
    }
}

/// The dimension of `unit` and its factor to the base unit, or `None` for a unit that is not
/// physical (`LSB`, `field units`) or not known.
pub fn parse(unit: &str) -> Option<(Dim, f64)> {
    let u = unit.trim();
    Some(match u {
        "g" | "g0" => (Dim::Accel, STANDARD_GRAVITY),
        "m/s^2" | "m/s2" | "m/s²" | "m s^-2" => (Dim::Accel, 1.0),
        "deg/s" | "dps" | "°/s" => (Dim::Rate, std::f64::consts::PI / 180.0),
        "rad/s" => (Dim::Rate, 1.0),
        "uT" | "µT" | "μT" | "microtesla" => (Dim::Mag, 1.0),
        "nT" => (Dim::Mag, 1e-3),
        "mT" => (Dim::Mag, 1e3),
        "gauss" | "Gauss" | "G" | "Gs" => (Dim::Mag, 100.0),
        "mGauss" | "mgauss" | "mGs" | "milligauss" => (Dim::Mag, 0.1),
        _ => return None,
    })
}

/// The one spelling imucal writes for `unit`: `µT` (MICRO SIGN) for the spellings of a
/// microtesla that [`parse`] reads (`uT`, `μT` with the Greek mu, `microtesla`, written by
/// earlier versions and by hand), `deg/s` for `dps` and `°/s`; any other unit unchanged.
pub fn canonical(unit: &str) -> String {
    match unit.trim() {
        "uT" | "µT" | "μT" | "microtesla" => "µT".into(),
        "deg/s" | "dps" | "°/s" => "deg/s".into(),
        _ => unit.to_string(),
    }
}

/// The factor that converts a value in `from` to `to` (`x_to = factor · x_from`), or a
/// message saying why it cannot (unknown unit, different dimensions).
pub fn factor(from: &str, to: &str) -> Result<f64, String> {
    if from == to {
        return Ok(1.0);
    }
    let (df, ff) = parse(from).ok_or_else(|| not_physical(from))?;
    let (dt, ft) = parse(to).ok_or_else(|| not_physical(to))?;
    if df != dt {
        return Err(format!(
            "cannot convert {from} ({}) to {to} ({})",
            df.name(),
            dt.name()
        ));
    }
    Ok(ff / ft)
}

/// The factor from `unit` to `to`, checking that `unit` measures what `kind` measures.
pub fn factor_for(kind: SensorKind, from: &str, to: &str) -> Result<f64, String> {
    let f = factor(from, to)?;
    match parse(from) {
        Some((d, _)) if d != Dim::of(kind) => Err(format!(
            "a {kind} calibration in {from}: expected {}",
            Dim::of(kind).name()
        )),
        _ => Ok(f),
    }
}

fn not_physical(unit: &str) -> String {
    format!(
        "{unit:?} is not a physical unit imucal can convert (known: g, m/s^2, deg/s, rad/s, µT, nT, gauss, mGauss)"
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn conversions() {
        assert_eq!(factor("gauss", "uT").unwrap(), 100.0);
        assert!((factor("uT", "mGauss").unwrap() - 10.0).abs() < 1e-12);
        assert!((factor("g", "m/s^2").unwrap() - 9.80665).abs() < 1e-15);
        assert!((factor("deg/s", "rad/s").unwrap() - 0.017453292519943295).abs() < 1e-17);
        assert!(factor("g", "uT").is_err());
        assert!(factor("field units", "uT").is_err());
        assert!(factor_for(SensorKind::Mag, "g", "g").is_err());
        assert_eq!(factor("LSB", "LSB").unwrap(), 1.0);
    }

    #[test]
    fn one_spelling_for_each_unit() {
        for u in ["uT", "µT", "\u{3bc}T", " microtesla "] {
            assert_eq!(canonical(u), "\u{b5}T", "{u:?}");
        }
        assert_eq!(canonical("dps"), "deg/s");
        assert_eq!(canonical("°/s"), "deg/s");
        for u in ["g", "m/s^2", "rad/s", "LSB", "field units", "nT", "mGauss"] {
            assert_eq!(canonical(u), u);
        }
        // What is written is read as the same unit.
        assert_eq!(parse(&canonical("uT")), parse("uT"));
    }
}
