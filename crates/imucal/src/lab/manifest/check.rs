//! The lab manifest's checks: each step's table checked on its own (unknown keys with "did
//! you mean", a bad value named with its key and what it must be, a table of sensors split
//! into its sensors), so that a typo fails only its step, as a [`StepProblem`]. Above
//! `schema.rs` (the keys) and `input.rs` (the input options); `mod.rs` calls it.

use std::path::Path;

use serde::de::DeserializeOwned;

use super::input::{InputOptions, INPUT_KEYS};
use super::schema::step_keys;

/// A step the manifest names but that cannot be used, and why.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct StepProblem {
    /// The step (`gyro_drift`, `tumble.mag`...), or the unknown key.
    pub step: String,
    /// What is wrong, in words.
    pub message: String,
}

/// Unknown keys in a step's table, as "did you mean" messages. (serde cannot do this for us:
/// `deny_unknown_fields` does not work together with the flattened [`InputOptions`].) In a
/// table of sensors (`six_position`, `tumble`) only the sensor names are checked here; each
/// sensor's own table is checked as the step `six_position.accel` etc.
fn unknown_keys(path: &Path, step: &str, value: &toml::Value) -> Vec<StepProblem> {
    let Some(table) = value.as_table() else {
        return Vec::new();
    };
    let own: Vec<&str> = match step {
        "six_position" | "tumble" => vec!["accel", "mag"],
        "defaults" => INPUT_KEYS.to_vec(),
        _ => step_keys(step).iter().chain(INPUT_KEYS).copied().collect(),
    };
    table
        .keys()
        .filter(|key| !own.contains(&key.as_str()))
        .map(|key| {
            let hint = closest(key, &own)
                .map(|s| format!(" (did you mean `{s}`?)"))
                .unwrap_or_default();
            StepProblem {
                step: step.to_string(),
                message: format!(
                    "{}: [{step}]: unknown key `{key}`{hint}; keys are {}",
                    path.display(),
                    own.join(", ")
                ),
            }
        })
        .collect()
}

/// The two sensor tables of `[six_position]` or `[tumble]`, each parsed on its own: a bad
/// one fails only itself.
pub(super) fn sensors<T: DeserializeOwned>(
    path: &Path,
    name: &str,
    value: Option<toml::Value>,
    problems: &mut Vec<StepProblem>,
) -> (Option<T>, Option<T>) {
    let Some(value) = value else {
        return (None, None);
    };
    let Some(table) = value.as_table() else {
        problems.push(StepProblem {
            step: name.to_string(),
            message: format!(
                "{}: [{name}] must be a table holding [{name}.accel] and/or [{name}.mag]",
                path.display()
            ),
        });
        return (None, None);
    };
    problems.extend(unknown_keys(path, name, &value));
    let mut one = |sensor: &str| {
        let full = format!("{name}.{sensor}");
        step(path, &full, table.get(sensor).cloned(), problems)
    };
    (one("accel"), one("mag"))
}

pub(super) fn step<T: DeserializeOwned>(
    path: &Path,
    name: &str,
    value: Option<toml::Value>,
    problems: &mut Vec<StepProblem>,
) -> Option<T> {
    let value = value?;
    if !value.is_table() {
        problems.push(StepProblem {
            step: name.to_string(),
            message: format!(
                "{}: [{name}] must be a table (a `[{name}]` header followed by keys), found {}",
                path.display(),
                value.type_str()
            ),
        });
        return None;
    }
    let unknown = unknown_keys(path, name, &value);
    if !unknown.is_empty() {
        problems.extend(unknown);
        return None;
    }
    // Each key on its own first, so a bad value is named with its key and what it must be.
    if let Some(table) = value.as_table() {
        for (key, v) in table {
            let mut one = toml::Table::new();
            one.insert(key.clone(), v.clone());
            let one = toml::Value::Table(one);
            let checked = if INPUT_KEYS.contains(&key.as_str()) {
                one.try_into::<InputOptions>().map(drop)
            } else {
                one.try_into::<T>().map(drop)
            };
            if let Err(e) = checked {
                let msg = e.message().trim().to_string();
                if !msg.starts_with("missing field") {
                    problems.push(StepProblem {
                        step: name.to_string(),
                        message: format!(
                            "{}: [{name}]: `{key}` = {}: {msg}",
                            path.display(),
                            show(v)
                        ),
                    });
                    return None;
                }
            }
        }
    }
    match value.try_into::<T>() {
        Ok(v) => Some(v),
        Err(e) => {
            problems.push(problem(path, name, &e));
            None
        }
    }
}

/// A manifest value as the user wrote it (near enough), for messages.
fn show(v: &toml::Value) -> String {
    match v {
        toml::Value::String(s) => format!("{s:?}"),
        toml::Value::Integer(i) => i.to_string(),
        toml::Value::Float(f) => f.to_string(),
        toml::Value::Boolean(b) => b.to_string(),
        toml::Value::Datetime(d) => d.to_string(),
        toml::Value::Array(a) => format!("an array of {}", a.len()),
        toml::Value::Table(_) => "a table".to_string(),
    }
}

fn problem(path: &Path, name: &str, e: &toml::de::Error) -> StepProblem {
    StepProblem {
        step: name.to_string(),
        message: format!("{}: [{name}]: {}", path.display(), e.message().trim()),
    }
}

/// The candidate within edit distance 3 of `word`, if any (for "did you mean").
pub(super) fn closest<'a>(word: &str, candidates: &[&'a str]) -> Option<&'a str> {
    candidates
        .iter()
        .map(|c| (levenshtein(word, c), *c))
        .filter(|(d, _)| *d <= 3)
        .min()
        .map(|(_, c)| c)
}

pub(super) fn levenshtein(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut prev: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut cur = vec![i + 1];
        for (j, cb) in b.iter().enumerate() {
            let sub = prev[j] + usize::from(ca != *cb);
            cur.push(sub.min(prev[j + 1] + 1).min(cur[j] + 1));
        }
        prev = cur;
    }
    prev[b.len()]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lab::manifest::STEPS;

    #[test]
    fn edit_distance() {
        assert_eq!(levenshtein("kitten", "sitting"), 3);
        assert_eq!(levenshtein("", "abc"), 3);
        assert_eq!(closest("allen", STEPS), Some("allan"));
        assert_eq!(closest("zzzzzzzzzz", STEPS), None);
    }
}
