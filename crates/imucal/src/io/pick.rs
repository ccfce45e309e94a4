//! The x, y, z columns a command reads when no `--columns` is given: those named for its
//! sensor (`gx`, `gy`, `gz`; `Accel_x`, `Accel_y`, `Accel_z`; `w_RS_S_x`, ...), when the file
//! has more than three data columns and the names leave no doubt.

use crate::core::SensorKind;

/// Three columns named alike with a final x, y, z (any case), as indices, and the sensor the
/// shared part of their names says (`None`: it says none, e.g. `x`, `y`, `z`).
#[derive(Debug, Clone, PartialEq)]
pub(super) struct Triple {
    /// The columns of x, y and z (0-based, among the file's numeric columns).
    pub at: [usize; 3],
    /// The sensor the names point to.
    pub sensor: Option<SensorKind>,
}

/// The sensor a name's prefix (before its axis letter) points to: its first word that says
/// one (`a`, `acc...`, `linear`; `g`, `w`, `gyr...`, `omega`, `angular...`; `m`, `mag...`,
/// `compass`), words split at anything but letters and digits.
fn sensor_of(prefix: &str) -> Option<SensorKind> {
    prefix
        .to_ascii_lowercase()
        .split(|c: char| !c.is_ascii_alphanumeric())
        .find_map(|w| match w {
            "a" | "linear" | "lin" => Some(SensorKind::Accel),
            "g" | "w" | "omega" | "rate" => Some(SensorKind::Gyro),
            "m" | "b" | "compass" => Some(SensorKind::Mag),
            w if w.starts_with("acc") => Some(SensorKind::Accel),
            w if w.starts_with("gyr") || w.starts_with("angular") => Some(SensorKind::Gyro),
            w if w.starts_with("mag") => Some(SensorKind::Mag),
            _ => None,
        })
}

/// The triples among `names` (the columns in `among` only), in the order of their x column.
pub(super) fn triples(names: &[String], among: &[usize]) -> Vec<Triple> {
    let split = |i: usize| -> Option<(String, char)> {
        let l = names[i].to_ascii_lowercase();
        let axis = l.chars().last()?;
        matches!(axis, 'x' | 'y' | 'z').then(|| (l[..l.len() - 1].to_string(), axis))
    };
    let find = |prefix: &str, axis: char| {
        among
            .iter()
            .copied()
            .find(|&i| split(i).is_some_and(|(p, a)| p == prefix && a == axis))
    };
    among
        .iter()
        .filter_map(|&x| {
            let (prefix, 'x') = split(x)? else {
                return None;
            };
            (find(&prefix, 'x') == Some(x)).then_some(())?;
            Some(Triple {
                at: [x, find(&prefix, 'y')?, find(&prefix, 'z')?],
                sensor: sensor_of(&names[x][..names[x].len() - 1]),
            })
        })
        .collect()
}

/// What to read when no columns are given: `Ok(Some(triple, why))` picks three, `Ok(None)`
/// reads every data column (as before), `Err(message)` refuses (the names leave two choices).
/// `data` are the data columns (all but the time column); `three`: the command needs x, y, z.
pub(super) fn pick(
    names: &[String],
    fields: &[usize],
    data: &[usize],
    sensor: Option<SensorKind>,
    three: bool,
) -> Result<Option<([usize; 3], String)>, String> {
    if data.len() <= 3 || !(three || sensor.is_some()) {
        return Ok(None);
    }
    let all = triples(names, data);
    let list = |ts: &[&Triple]| {
        ts.iter()
            .map(|t| {
                let n: Vec<&str> = t.at.iter().map(|&i| names[i].as_str()).collect();
                let f: Vec<String> = t.at.iter().map(|&i| fields[i].to_string()).collect();
                format!("{} (--columns {})", n.join(","), f.join(","))
            })
            .collect::<Vec<_>>()
            .join(" and ")
    };
    let chosen = |t: &Triple, why: String| {
        let n: Vec<&str> = t.at.iter().map(|&i| names[i].as_str()).collect();
        let f: Vec<String> = t.at.iter().map(|&i| fields[i].to_string()).collect();
        Ok(Some((
            t.at,
            format!(
                "read columns {} (fields {}) of {}: {why}; choose others with --columns",
                n.join(", "),
                f.join(", "),
                data.len()
            ),
        )))
    };
    let named: Vec<&Triple> = all
        .iter()
        .filter(|t| sensor.is_some() && t.sensor == sensor)
        .collect();
    match (sensor, &named[..]) {
        (Some(s), [one]) => return chosen(one, format!("named for the {}", noun(s))),
        (Some(s), [_, _, ..]) => {
            return Err(format!(
                "{} column triples are named for the {}: {}; choose one with --columns",
                named.len(),
                noun(s),
                list(&named)
            ))
        }
        _ => {}
    }
    // None named for the sensor (or no sensor given): the only triple of the file, if it
    // names no other sensor.
    let open: Vec<&Triple> = all.iter().collect();
    match &open[..] {
        [one] if one.sensor.is_none() || sensor.is_none() => {
            chosen(one, "the only x, y, z columns".to_string())
        }
        [_, _, ..] if three => Err(format!(
            "{} column triples could be the x, y, z read: {}; choose one with --columns{}",
            open.len(),
            list(&open),
            if sensor.is_none() && open.iter().any(|t| t.sensor.is_some()) {
                " (or name the sensor with --sensor where the command takes it)"
            } else {
                ""
            }
        )),
        _ => Ok(None),
    }
}

/// `accelerometer`, `gyroscope`, `magnetometer`.
fn noun(s: SensorKind) -> &'static str {
    match s {
        SensorKind::Accel => "accelerometer",
        SensorKind::Gyro => "gyroscope",
        SensorKind::Mag => "magnetometer",
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn names(n: &[&str]) -> Vec<String> {
        n.iter().map(|s| s.to_string()).collect()
    }

    #[test]
    fn triples_and_their_sensors() {
        let n = names(&[
            "timestamp",
            "w_RS_S_x",
            "w_RS_S_y",
            "w_RS_S_z",
            "a_RS_S_x",
            "a_RS_S_y",
            "a_RS_S_z",
        ]);
        let t = triples(&n, &(0..7).collect::<Vec<_>>());
        assert_eq!(
            t,
            [
                Triple {
                    at: [1, 2, 3],
                    sensor: Some(SensorKind::Gyro)
                },
                Triple {
                    at: [4, 5, 6],
                    sensor: Some(SensorKind::Accel)
                },
            ]
        );
        let n = names(&[
            "t", "mx", "my", "mz", "Accel_X", "Accel_Y", "Accel_Z", "x", "y", "z",
        ]);
        let s: Vec<_> = triples(&n, &(0..10).collect::<Vec<_>>())
            .iter()
            .map(|t| t.sensor)
            .collect();
        assert_eq!(s, [Some(SensorKind::Mag), Some(SensorKind::Accel), None]);
    }

    #[test]
    fn picks_or_refuses() {
        let n = names(&["t", "ax", "ay", "az", "mx", "my", "mz"]);
        let f: Vec<usize> = (1..=7).collect();
        let data: Vec<usize> = (1..7).collect();
        let (at, why) = pick(&n, &f, &data, Some(SensorKind::Mag), true)
            .unwrap()
            .unwrap();
        assert_eq!(at, [4, 5, 6]);
        assert!(
            why.contains("mx, my, mz (fields 5, 6, 7)") && why.contains("magnetometer"),
            "{why}"
        );
        let e = pick(&n, &f, &data, None, true).unwrap_err();
        assert!(
            e.contains("ax,ay,az (--columns 2,3,4) and mx,my,mz (--columns 5,6,7)"),
            "{e}"
        );
        assert_eq!(pick(&n, &f, &data, None, false), Ok(None));
        assert_eq!(pick(&n, &f, &data, Some(SensorKind::Gyro), false), Ok(None));
        let two = names(&["ax", "ay", "az", "acc_x", "acc_y", "acc_z"]);
        let e = pick(
            &two,
            &f,
            &(0..6).collect::<Vec<_>>(),
            Some(SensorKind::Accel),
            false,
        );
        assert!(e
            .unwrap_err()
            .contains("2 column triples are named for the accelerometer"));
        let xyz = names(&["time", "x", "y", "z", "temp"]);
        let (at, _) = pick(
            &xyz,
            &f,
            &(0..5).collect::<Vec<_>>(),
            Some(SensorKind::Gyro),
            false,
        )
        .unwrap()
        .unwrap();
        assert_eq!(at, [1, 2, 3]);
    }
}
