//! Autopilot parameter files: `NAME,VALUE` or `NAME VALUE` (ArduPilot's Mission Planner and
//! MAVProxy), QGroundControl's tab-separated `VEHICLE COMPONENT NAME VALUE TYPE`, and PX4's
//! `param show` console listing (`x + NAME [i,j] : VALUE`). `#` starts a comment.

use std::collections::BTreeMap;

use crate::error::{Error, Result};

/// The parameters of a file, by name, with the 1-based line each was read from.
#[derive(Debug, Clone, Default, PartialEq)]
pub(crate) struct Params {
    values: BTreeMap<String, (f64, usize)>,
}

impl Params {
    /// Reads every `NAME … VALUE` line; a line that names a parameter but has no number after
    /// it is an error naming the line. Lines without a parameter name are skipped. A name set
    /// twice keeps its last value, as the autopilots do when they load a file.
    pub fn parse(what: &str, text: &str) -> Result<Params> {
        let mut values = BTreeMap::new();
        for (i, raw) in text.lines().enumerate() {
            let line = raw.split('#').next().unwrap_or("");
            let tokens: Vec<&str> = line
                .split(|c: char| c == ',' || c.is_whitespace())
                .filter(|t| !t.is_empty())
                .collect();
            let Some(at) = tokens.iter().position(|t| is_name(t)) else {
                continue;
            };
            let value = tokens[at + 1..]
                .iter()
                .find_map(|t| t.parse::<f64>().ok().filter(|v| v.is_finite()));
            match value {
                Some(v) => {
                    values.insert(tokens[at].to_string(), (v, i + 1));
                }
                None => {
                    return Err(Error::Input(format!(
                        "{what}: line {}: parameter {} has no finite numeric value: {:?}",
                        i + 1,
                        tokens[at],
                        raw.trim()
                    )))
                }
            }
        }
        Ok(Params { values })
    }

    /// The value of `name`, if the file sets it.
    pub fn get(&self, name: &str) -> Option<f64> {
        self.values.get(name).map(|v| v.0)
    }

    /// Three parameters `prefix{X,Y,Z}suffix`, each `default` when absent; `None` when none of
    /// them is set.
    pub fn xyz(&self, prefix: &str, suffix: &str, default: f64) -> Option<[f64; 3]> {
        let names = ["X", "Y", "Z"].map(|a| format!("{prefix}{a}{suffix}"));
        if names.iter().all(|n| self.get(n).is_none()) {
            return None;
        }
        Some(names.map(|n| self.get(&n).unwrap_or(default)))
    }
}

/// A parameter name: an upper-case letter, then upper-case letters, digits and `_`, with at
/// least one `_` (so that `x`, `+` and numbers in PX4's listing are not taken for names).
fn is_name(t: &str) -> bool {
    let mut chars = t.chars();
    chars.next().is_some_and(|c| c.is_ascii_uppercase())
        && t.contains('_')
        && chars.all(|c| c.is_ascii_uppercase() || c.is_ascii_digit() || c == '_')
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_every_dialect() {
        let text = "# comment\nCOMPASS_OFS_X,12.5\nCOMPASS_OFS_Y  -3\n\
                    1\t1\tCAL_MAG0_XOFF\t0.25\t9\n\
                    x + CAL_MAG0_YOFF [63,129] : -0.1947\nnot a parameter line\n";
        let p = Params::parse("t", text).unwrap();
        assert_eq!(p.get("COMPASS_OFS_X"), Some(12.5));
        assert_eq!(p.get("COMPASS_OFS_Y"), Some(-3.0));
        assert_eq!(p.get("CAL_MAG0_XOFF"), Some(0.25));
        assert_eq!(p.get("CAL_MAG0_YOFF"), Some(-0.1947));
        assert_eq!(p.xyz("COMPASS_OFS_", "", 0.0), Some([12.5, -3.0, 0.0]));
        assert_eq!(p.xyz("COMPASS_DIA_", "", 1.0), None);
        let e = Params::parse("f.param", "A\nCOMPASS_OFS_Z,abc\n").unwrap_err();
        assert!(e.to_string().contains("f.param: line 2"), "{e}");
    }
}
