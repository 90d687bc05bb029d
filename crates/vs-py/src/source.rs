//! Where a scenario or a campaign comes from (a file, a bundled name or a
//! TOML text), and the overrides of its keys given from Python.
//!
//! Overrides are applied to the parsed TOML table and the result is parsed
//! and validated by `vs-sim` as a file would be, so that a bad value gets the
//! same error as on the command line (naming the key).

use crate::errors::{Kind, raise, sim_to_py, value_error};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};
use std::io::Read as _;
use std::path::{Path, PathBuf};
use toml::{Table, Value};
use vs_sim::Scenario;
use vs_sim::bundled;

/// Largest scenario file read, bytes: the simulator's own limit on the files
/// it reads (`vs_sim`'s `MAX_FILE_BYTES`, 1 MiB).
const MAX_FILE_BYTES: u64 = 1 << 20;

/// Deepest nesting of an override value (lists and dicts): far more than any
/// scenario key needs, and no recursion on a self-referencing list.
const MAX_DEPTH: usize = 16;

/// A scenario's text and the path that names it in errors and anchors its
/// relative URDF paths.
#[derive(Clone, Debug)]
pub struct Source {
    /// The TOML text.
    pub text: String,
    /// The path naming it (`bundled/<name>.toml` for a bundled scenario).
    pub path: PathBuf,
}

/// Whether `arg` looks like a path rather than a bare name.
pub fn looks_like_path(arg: &Path) -> bool {
    arg.components().count() > 1 || arg.extension().is_some()
}

/// Reads a text file of at most `MAX_FILE_BYTES` bytes, as `vs-sim` does.
fn read_text(path: &Path) -> PyResult<String> {
    let file = std::fs::File::open(path).map_err(|e| sim_to_py(vs_sim::SimError::io(path, e)))?;
    let mut text = String::new();
    file.take(MAX_FILE_BYTES + 1)
        .read_to_string(&mut text)
        .map_err(|e| value_error(format!("{}: {e}", path.display())))?;
    if text.len() as u64 > MAX_FILE_BYTES {
        return Err(value_error(format!(
            "{}: larger than {MAX_FILE_BYTES} bytes",
            path.display()
        )));
    }
    Ok(text)
}

/// A scenario named by a file path (when that file exists) or by the name
/// of a bundled scenario: `NotFoundError` when it is neither (the message
/// lists the bundled names when `arg` is a bare name).
pub fn scenario_source(arg: &Path) -> PyResult<Source> {
    if arg.is_file() {
        return Ok(Source {
            text: read_text(arg)?,
            path: arg.to_path_buf(),
        });
    }
    if let Some(f) = arg.to_str().and_then(bundled::scenario) {
        return Ok(Source {
            text: f.text.to_string(),
            path: f.path(),
        });
    }
    if looks_like_path(arg) {
        return Err(raise(
            Kind::NotFound,
            format!("scenario file {}: no such file", arg.display()),
        ));
    }
    let names: Vec<&str> = bundled::SCENARIOS.iter().map(|f| f.name).collect();
    Err(raise(
        Kind::NotFound,
        format!(
            "{}: no such file, and no bundled scenario of that name (bundled: {})",
            arg.display(),
            names.join(", ")
        ),
    ))
}

impl Source {
    /// The scenario with `overrides` (dotted key, value) applied, parsed and
    /// validated; also returns the text that was parsed (the file's own
    /// without overrides).
    pub fn scenario(&self, overrides: &[(String, Value)]) -> PyResult<(Scenario, String)> {
        if overrides.is_empty() {
            let scn = Scenario::from_str_at(&self.text, &self.path).map_err(sim_to_py)?;
            return Ok((scn, self.text.clone()));
        }
        // a text that does not parse gets the scenario parser's error
        let mut table: Table = match toml::from_str(&self.text) {
            Ok(t) => t,
            Err(_) => {
                return Err(sim_to_py(
                    Scenario::from_str_at(&self.text, &self.path)
                        .err()
                        .unwrap_or_else(|| vs_sim::SimError::Parse {
                            path: self.path.clone(),
                            message: "not a TOML table".to_string(),
                        }),
                ));
            }
        };
        for (key, value) in overrides {
            set_dotted(&mut table, key, value.clone())?;
        }
        let text = toml::to_string(&table)
            .map_err(|e| value_error(format!("{}: TOML encoding: {e}", self.path.display())))?;
        let scn = Scenario::from_str_at(&text, &self.path).map_err(sim_to_py)?;
        Ok((scn, text))
    }
}

/// Sets `key` (dot-separated; a numeric part indexes an array, such as
/// `task.0.desired_c_m_o`) in `root`, creating the tables on the way.
pub fn set_dotted(root: &mut Table, key: &str, value: Value) -> PyResult<()> {
    let parts: Vec<&str> = key.split('.').collect();
    if parts.iter().any(|p| p.is_empty()) {
        return Err(value_error(format!(
            "override `{key}`: a key is dot-separated names (such as `control.gain`)"
        )));
    }
    let (last, path) = parts.split_last().ok_or_else(|| value_error("empty key"))?;
    let mut root_value = Value::Table(std::mem::take(root));
    let result = set_in(&mut root_value, path, last, value, key);
    if let Value::Table(t) = root_value {
        *root = t;
    }
    result
}

fn set_in(root: &mut Value, path: &[&str], last: &str, value: Value, key: &str) -> PyResult<()> {
    let mut cur = root;
    for (i, part) in path.iter().enumerate() {
        cur = child(cur, part, &path[..i].join("."), key)?;
    }
    match cur {
        Value::Table(t) => {
            t.insert(last.to_string(), value);
        }
        Value::Array(a) => {
            let i = index(last, a.len(), key)?;
            a[i] = value;
        }
        _ => {
            return Err(value_error(format!(
                "override `{key}`: `{}` is not a table",
                path.join(".")
            )));
        }
    }
    Ok(())
}

/// The entry `part` of the table or array `v`, a new table when a table has
/// none.
fn child<'a>(v: &'a mut Value, part: &str, here: &str, key: &str) -> PyResult<&'a mut Value> {
    match v {
        Value::Table(t) => Ok(t
            .entry(part.to_string())
            .or_insert_with(|| Value::Table(Table::new()))),
        Value::Array(a) => {
            let i = index(part, a.len(), key)?;
            Ok(&mut a[i])
        }
        _ => Err(value_error(format!(
            "override `{key}`: `{here}` is not a table"
        ))),
    }
}

fn index(part: &str, len: usize, key: &str) -> PyResult<usize> {
    match part.parse::<usize>() {
        Ok(i) if i < len => Ok(i),
        _ => Err(value_error(format!(
            "override `{key}`: `{part}` is not an index of an array of {len} entries"
        ))),
    }
}

/// A Python value as a TOML value: bool, int, finite float, str, list or
/// tuple, dict with str keys, or anything with `tolist()` (numpy arrays and
/// scalars).
pub fn to_toml(obj: &Bound<'_, PyAny>, key: &str) -> PyResult<Value> {
    to_toml_at(obj, key, 0)
}

fn to_toml_at(obj: &Bound<'_, PyAny>, key: &str, depth: usize) -> PyResult<Value> {
    if depth > MAX_DEPTH {
        return Err(value_error(format!(
            "override `{key}`: nested deeper than {MAX_DEPTH} levels"
        )));
    }
    if obj.is_instance_of::<PyBool>() {
        return Ok(Value::Boolean(obj.extract()?));
    }
    if obj.is_instance_of::<PyInt>() {
        return obj.extract::<i64>().map(Value::Integer).map_err(|_| {
            value_error(format!(
                "override `{key}`: {obj} is outside the 64-bit integers"
            ))
        });
    }
    if obj.is_instance_of::<PyFloat>() {
        let v: f64 = obj.extract()?;
        if !v.is_finite() {
            return Err(value_error(format!("override `{key}`: {v} is not finite")));
        }
        return Ok(Value::Float(v));
    }
    if let Ok(s) = obj.cast::<PyString>() {
        return Ok(Value::String(s.to_str()?.to_string()));
    }
    if let Ok(d) = obj.cast::<PyDict>() {
        let mut t = Table::new();
        for (k, v) in d.iter() {
            let name: String = k.extract().map_err(|_| {
                value_error(format!("override `{key}`: a table's keys are strings"))
            })?;
            let sub = to_toml_at(&v, &format!("{key}.{name}"), depth + 1)?;
            t.insert(name, sub);
        }
        return Ok(Value::Table(t));
    }
    if obj.is_instance_of::<PyList>() || obj.is_instance_of::<PyTuple>() {
        let mut a = Vec::new();
        for (i, v) in obj.try_iter()?.enumerate() {
            a.push(to_toml_at(&v?, &format!("{key}[{i}]"), depth + 1)?);
        }
        return Ok(Value::Array(a));
    }
    if obj.hasattr("tolist")? {
        let plain = obj.call_method0("tolist")?;
        if !plain.is(obj) {
            return to_toml_at(&plain, key, depth + 1);
        }
    }
    Err(value_error(format!(
        "override `{key}`: a {} cannot be written in TOML (bool, int, float, str, list, dict)",
        obj.get_type().name()?
    )))
}

/// The overrides of a call: the dict of dotted keys first, then the keyword
/// arguments (a `__` in a keyword's name stands for a dot, and a dict value
/// sets the keys it holds, `control={"gain": 0.5}` as `control.gain`).
pub fn collect_overrides(
    overrides: Option<&Bound<'_, PyDict>>,
    kwargs: Option<&Bound<'_, PyDict>>,
) -> PyResult<Vec<(String, Value)>> {
    let mut out = Vec::new();
    if let Some(d) = overrides {
        for (k, v) in d.iter() {
            let key: String = k
                .extract()
                .map_err(|_| value_error("overrides: the keys are dotted key strings"))?;
            out.push((key.clone(), to_toml(&v, &key)?));
        }
    }
    if let Some(d) = kwargs {
        for (k, v) in d.iter() {
            let key = k.extract::<String>()?.replace("__", ".");
            flatten(&key, &v, &mut out, 0)?;
        }
    }
    Ok(out)
}

/// A keyword's value: a dict sets each of its keys below `key`.
fn flatten(
    key: &str,
    v: &Bound<'_, PyAny>,
    out: &mut Vec<(String, Value)>,
    depth: usize,
) -> PyResult<()> {
    if let (Ok(d), true) = (v.cast::<PyDict>(), depth < MAX_DEPTH) {
        for (k, sub) in d.iter() {
            let name: String = k.extract().map_err(|_| {
                value_error(format!("override `{key}`: a table's keys are strings"))
            })?;
            flatten(&format!("{key}.{name}"), &sub, out, depth + 1)?;
        }
        return Ok(());
    }
    out.push((key.to_string(), to_toml(v, key)?));
    Ok(())
}
