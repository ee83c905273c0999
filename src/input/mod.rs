//! Input: world files (`worlds/*.toml`, the format in [`file`]) and `--set KEY=VALUE`
//! overrides, read and checked into a [`RunConfig`](crate::params::RunConfig) ([`build`]).
//! Every error names the file, the key, what is wrong and what would be valid. Robot
//! descriptions (URDF) are read into a serial chain by [`urdf`].

mod build;
mod check;
pub mod file;
pub mod urdf;
pub mod urdf_check;

use file::{CaseSpec, ModelFile, WorldFile, REMOVED, RENAMED};
use serde::Deserialize;
use std::path::{Path, PathBuf};

/// An error in a world file or an override: file, key, what is wrong and what would be valid.
#[derive(Debug, thiserror::Error)]
pub enum WorldError {
    /// The file cannot be read.
    #[error("{file}: cannot read")]
    Io {
        /// The file.
        file: String,
        /// Why.
        source: std::io::Error,
    },
    /// The file is not valid TOML or has an unknown or mistyped key.
    #[error("{file}: {message}")]
    Parse {
        /// The file.
        file: String,
        /// toml's message, with the line and the key.
        message: String,
    },
    /// A key has an impossible value.
    #[error("{file}: key `{key}`: {problem}")]
    Invalid {
        /// The file.
        file: String,
        /// The key, dotted (`controller.target.zeta`).
        key: String,
        /// What is wrong, and what would be valid.
        problem: String,
    },
    /// No world of that name; the available ones are listed.
    #[error("unknown world `{name}`; available: {available}")]
    Unknown {
        /// The name asked for.
        name: String,
        /// The worlds there are.
        available: String,
    },
    /// A `--set KEY=VALUE` cannot be applied.
    #[error("--set {arg}: {problem}")]
    Override {
        /// The `KEY=VALUE` as given.
        arg: String,
        /// What is wrong, and what would be valid.
        problem: String,
    },
}

/// A world file read from disk, with where it came from.
#[derive(Clone, Debug)]
pub struct World {
    /// The world's name (its file's stem).
    pub name: String,
    /// The file it was read from.
    pub path: PathBuf,
    /// Its contents, with the overrides applied.
    pub spec: WorldFile,
    /// The case this is, for a world with `[[case]]`s.
    pub case: Option<CaseSpec>,
    /// The `KEY=VALUE` overrides applied to the file, in order (the case's, then the user's).
    pub overrides: Vec<String>,
}

/// The folder that holds the shipped worlds.
/// `worlds/` in the current directory if there is one (a user running from the repository or
/// a copy of it), else the one beside the sources this binary was built from.
pub fn worlds_dir() -> PathBuf {
    let here = PathBuf::from("worlds");
    if here.is_dir() {
        return here;
    }
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("worlds")
}

/// (name, description) of every world in `worlds/`.
pub fn list_worlds() -> Vec<(String, String)> {
    let mut out = Vec::new();
    if let Ok(rd) = std::fs::read_dir(worlds_dir()) {
        for e in rd.flatten() {
            let p = e.path();
            if p.extension().is_some_and(|x| x == "toml") {
                let name = p
                    .file_stem()
                    .map(|s| s.to_string_lossy().into_owned())
                    .unwrap_or_default();
                let desc = World::load(&p, &[])
                    .map(|w| w.spec.description)
                    .unwrap_or_else(|e| format!("(invalid: {e})"));
                out.push((name, desc));
            }
        }
    }
    out.sort();
    out
}

/// Parses `KEY=VALUE` into a dotted key and a TOML value (a bare word is taken as a string).
fn parse_override(arg: &str) -> Result<(Vec<String>, toml::Value), WorldError> {
    let (key, value) = arg.split_once('=').ok_or_else(|| WorldError::Override {
        arg: arg.into(),
        problem: "expected KEY=VALUE, e.g. rates.steps_per_control=4".into(),
    })?;
    let parsed = format!("v = {value}")
        .parse::<toml::Table>()
        .ok()
        .and_then(|mut t| t.remove("v"))
        .unwrap_or_else(|| toml::Value::String(value.to_string()));
    let path: Vec<String> = key.trim().split('.').map(str::to_string).collect();
    if path.iter().any(|p| p.is_empty()) {
        return Err(WorldError::Override {
            arg: arg.into(),
            problem: "empty key segment".into(),
        });
    }
    if let Some((_, new)) = RENAMED.iter().find(|(old, _)| *old == path.join(".")) {
        return Err(WorldError::Override {
            arg: arg.into(),
            problem: format!("`{}` was renamed: use `{new}`", path.join(".")),
        });
    }
    if let Some((_, instead)) = REMOVED.iter().find(|(old, _)| *old == path.join(".")) {
        return Err(WorldError::Override {
            arg: arg.into(),
            problem: format!("`{}` was removed: {instead}", path.join(".")),
        });
    }
    Ok((path, parsed))
}

fn set_dotted(
    table: &mut toml::Table,
    path: &[String],
    value: toml::Value,
    arg: &str,
) -> Result<(), WorldError> {
    let (last, parents) = path.split_last().ok_or_else(|| WorldError::Override {
        arg: arg.into(),
        problem: "empty key".into(),
    })?;
    let mut cur = table;
    for p in parents {
        let entry = cur
            .entry(p.clone())
            .or_insert_with(|| toml::Value::Table(toml::Table::new()));
        cur = entry.as_table_mut().ok_or_else(|| WorldError::Override {
            arg: arg.into(),
            problem: format!("`{p}` is not a table"),
        })?;
    }
    cur.insert(last.clone(), value);
    Ok(())
}

impl World {
    /// Resolves a name from `worlds/` or a path to a file.
    pub fn resolve(name_or_path: &str) -> Result<PathBuf, WorldError> {
        let p = Path::new(name_or_path);
        if p.is_file() {
            return Ok(p.to_path_buf());
        }
        let candidate = worlds_dir().join(format!("{name_or_path}.toml"));
        if candidate.is_file() {
            return Ok(candidate);
        }
        let available = list_worlds()
            .into_iter()
            .map(|(n, _)| n)
            .collect::<Vec<_>>()
            .join(", ");
        Err(WorldError::Unknown {
            name: name_or_path.into(),
            available,
        })
    }

    /// Reads a world file and applies `--set KEY=VALUE` overrides before deserializing.
    pub fn load(path: &Path, overrides: &[String]) -> Result<World, WorldError> {
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|source| WorldError::Io {
            file: file.clone(),
            source,
        })?;
        let mut table = text.parse::<toml::Table>().map_err(|e| WorldError::Parse {
            file: file.clone(),
            message: e.to_string().trim_end().to_string(),
        })?;
        refuse_renamed(&table, &file)?;
        let spec = if overrides.is_empty() {
            // From the text, so that an error carries its line and column.
            toml::from_str::<WorldFile>(&text).map_err(|e| WorldError::Parse {
                file: file.clone(),
                message: e.to_string().trim_end().to_string(),
            })?
        } else {
            for arg in overrides {
                let (key, value) = parse_override(arg)?;
                set_dotted(&mut table, &key, value, arg)?;
            }
            WorldFile::deserialize(toml::Value::Table(table)).map_err(|e| WorldError::Parse {
                file: format!("{file} (with --set {})", overrides.join(" ")),
                message: e.to_string().trim_end().to_string(),
            })?
        };
        let name = path
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "world".into());
        Ok(World {
            name,
            path: path.to_path_buf(),
            spec,
            case: None,
            overrides: overrides.to_vec(),
        })
    }

    /// The runs a world file stands for: itself, or one world per `[[case]]`, each with the
    /// case's settings and then `overrides` applied.
    pub fn load_cases(path: &Path, overrides: &[String]) -> Result<Vec<World>, WorldError> {
        let base = World::load(path, overrides)?;
        if base.spec.case.is_empty() {
            return Ok(vec![base]);
        }
        let mut out: Vec<World> = Vec::new();
        for (i, case) in base.spec.case.iter().enumerate() {
            let key = format!("case[{i}].name");
            let ok = !case.name.is_empty()
                && case
                    .name
                    .chars()
                    .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-');
            if !ok {
                return Err(base.invalid(
                    &key,
                    format!(
                        "`{}` must be non-empty letters, digits, `_` or `-` (it prefixes entity paths)",
                        case.name
                    ),
                ));
            }
            if out
                .iter()
                .any(|w| w.case.as_ref().is_some_and(|c| c.name == case.name))
            {
                return Err(base.invalid(&key, format!("`{}` names two cases", case.name)));
            }
            if let Some(e) = &case.expect_fault {
                let key = format!("case[{i}].expect_fault");
                let window = e.from_s.is_finite() && e.to_s.is_finite() && e.from_s <= e.to_s;
                if !window {
                    return Err(base.invalid(
                        &key,
                        format!(
                            "from_s ≤ to_s, both finite (got {} and {})",
                            e.from_s, e.to_s
                        ),
                    ));
                }
                if e.joint.is_some_and(|j| !(2..=3).contains(&j)) {
                    return Err(base.invalid(&key, "joint must be 2 or 3"));
                }
            }
            // The case's chain's overrides, then its own (a case may depart from its chain by
            // name), then the user's.
            let mut case = case.clone();
            if let Some(chain) = case.chain {
                let mut sets: Vec<String> = chain.sets().iter().map(|s| s.to_string()).collect();
                sets.append(&mut case.set);
                case.set = sets;
            }
            let sets: Vec<String> = case.set.iter().chain(overrides).cloned().collect();
            let mut w = World::load(path, &sets)?;
            w.case = Some(case);
            out.push(w);
        }
        Ok(out)
    }

    /// A file the world names (`model.file`, `arm.urdf`): as given if it is absolute or exists
    /// from the current directory, else from the world file's folder (if it is there).
    pub fn beside(&self, name: &str) -> PathBuf {
        let given = PathBuf::from(name);
        if given.is_absolute() || given.is_file() {
            given
        } else {
            self.path
                .parent()
                .map(|d| d.join(&given))
                .filter(|p| p.is_file())
                .unwrap_or(given)
        }
    }

    /// The model file `model.file` names, read and parsed (None when there is none).
    pub fn model_file(&self) -> Result<Option<ModelFile>, WorldError> {
        // `model.file = ""` names no file (a case's way back to the description alone).
        let Some(name) = self
            .spec
            .model
            .as_ref()
            .and_then(|m| m.file.as_ref())
            .filter(|f| !f.is_empty())
        else {
            return Ok(None);
        };
        let path = self.beside(name);
        let text = std::fs::read_to_string(&path).map_err(|e| {
            self.invalid(
                "model.file",
                format!(
                    "cannot read {}: {e} (write one with `cargo run -- identify --world NAME --model-out {}`, or give an existing file)",
                    path.display(),
                    path.display()
                ),
            )
        })?;
        toml::from_str::<ModelFile>(&text)
            .map(Some)
            .map_err(|e| WorldError::Parse {
                file: path.display().to_string(),
                message: e.to_string().trim_end().to_string(),
            })
    }

    /// An error about `key` of this world's file.
    pub fn invalid(&self, key: &str, problem: impl Into<String>) -> WorldError {
        WorldError::Invalid {
            file: self.path.display().to_string(),
            key: key.into(),
            problem: readable_numbers(&problem.into()),
        }
    }
}

/// `problem` with every number of more than 12 digits (a `{}` or `{:.4}` of 1e300 prints 301)
/// written in scientific form, `1e300`; the rest unchanged.
pub fn readable_numbers(problem: &str) -> String {
    let mut out = String::with_capacity(problem.len());
    let mut num = String::new();
    let flush = |num: &mut String, out: &mut String| {
        let digits = num.chars().filter(char::is_ascii_digit).count();
        match num.parse::<f64>() {
            Ok(x) if digits > 12 && x.is_finite() => {
                out.push_str(&format!("{x:.4e}").replace(".0000e", "e"))
            }
            _ => out.push_str(num),
        }
        num.clear();
    };
    for c in problem.chars() {
        if c.is_ascii_digit() || (c == '.' && !num.is_empty() && !num.contains('.')) {
            num.push(c);
        } else {
            flush(&mut num, &mut out);
            out.push(c);
        }
    }
    flush(&mut num, &mut out);
    out
}

/// A key of [`RENAMED`] in the file is refused with the name to use now, one of [`REMOVED`]
/// with what to do instead; so is the old
/// `expect_fault = true` of a case, with the form that names the fault.
fn refuse_renamed(table: &toml::Table, file: &str) -> Result<(), WorldError> {
    if let Some(cases) = table.get("case").and_then(toml::Value::as_array) {
        for (i, c) in cases.iter().enumerate() {
            if c.get("expect_fault").is_some_and(toml::Value::is_bool) {
                return Err(WorldError::Invalid {
                    file: file.to_string(),
                    key: format!("case[{i}].expect_fault"),
                    problem: "name the fault and when it comes: expect_fault = { kind = \"joint-range\", joint = 3, from_s = 7.0, to_s = 8.0 } (kinds: non-finite, joint-range, energy-growth; joint optional)".into(),
                });
            }
        }
    }
    let renamed = RENAMED
        .iter()
        .map(|(old, new)| (old, format!("was renamed: use `{new}`")));
    let removed = REMOVED
        .iter()
        .map(|(old, instead)| (old, format!("was removed: {instead}")));
    for (old, problem) in renamed.chain(removed) {
        let mut at = Some(table);
        let parts: Vec<&str> = old.split('.').collect();
        let (last, parents) = parts.split_last().unwrap_or((&"", &[]));
        for p in parents {
            at = at.and_then(|t| t.get(*p)).and_then(toml::Value::as_table);
        }
        if at.is_some_and(|t| t.contains_key(*last)) {
            return Err(WorldError::Invalid {
                file: file.to_string(),
                key: old.to_string(),
                problem,
            });
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::readable_numbers;

    #[test]
    fn long_numbers_are_written_in_scientific_form() {
        let huge = format!("X0 = ({:.4}, {:.4}) m is {} m", -0.15, -1e300, 1e300);
        assert_eq!(
            readable_numbers(&huge),
            "X0 = (-0.1500, -1e300) m is 1e300 m"
        );
        assert_eq!(
            readable_numbers(&format!("{:.4}", 123456789012345.0)),
            "1.2346e14"
        );
        // Short numbers, versions and times stay as written.
        let plain = "at t = 0.000 s, 12 bits, 0.36.3, 3.1416 rad.";
        assert_eq!(readable_numbers(plain), plain);
    }
}
