//! Where parameter values come from, and who is to blame for a bad one.
//!
//! A part (vehicle, battery catalogue, economics) is an embedded preset, a TOML file, or a
//! JSON file: `raps params` output (its `vehicle`, `banks` or `economics` member is taken)
//! or the part alone. `--set path=value` and flags such as `--fuel-price` then change single
//! values. When a value is out of range, [`blame`] names the last override that set it, or
//! else the file, line and field it came from.

use super::validate::Violation;
use crate::error::{InputError, read_text, toml_error};
use serde::de::DeserializeOwned;
use std::path::Path;

/// The text of one part and where it came from.
#[derive(Debug, Clone)]
pub struct Source {
    /// The file (a user path, or `src/presets/NAME.toml` for an embedded preset).
    pub label: String,
    pub text: String,
    pub json: bool,
}

/// The text of a part: preset `arg` (default the first preset) or the file `arg`.
pub fn open(
    arg: Option<&str>,
    presets: &[(&str, &str)],
    what: &'static str,
) -> Result<Source, InputError> {
    let name = arg.unwrap_or(presets[0].0);
    if let Some((n, t)) = presets.iter().find(|(n, _)| *n == name) {
        return Ok(Source {
            label: format!("src/presets/{n}.toml"),
            text: t.to_string(),
            json: false,
        });
    }
    let p = Path::new(name);
    if !p.is_file() {
        return Err(InputError::UnknownName {
            what,
            name: name.into(),
            known: presets
                .iter()
                .map(|(n, _)| *n)
                .collect::<Vec<_>>()
                .join(", "),
        });
    }
    let text = read_text(p)?;
    let json = p
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("json"))
        || text.trim_start().starts_with('{');
    Ok(Source {
        label: p.display().to_string(),
        text,
        json,
    })
}

/// Checks a part's text against its type `T` (errors name the line and key) and returns it
/// as a TOML value for the overrides. A JSON file's `member` is taken when it has one
/// (`raps params` output), else the whole file.
pub fn read<T: DeserializeOwned>(src: &Source, member: &str) -> Result<toml::Value, InputError> {
    if !src.json {
        toml::from_str::<T>(&src.text).map_err(|e| toml_error(&src.label, &src.text, &e))?;
        return src
            .text
            .parse::<toml::Table>()
            .map(toml::Value::Table)
            .map_err(|e| toml_error(&src.label, &src.text, &e));
    }
    let root: serde_json::Value = serde_json::from_str(&src.text)
        .map_err(|e| InputError::field(&src.label, e.line() as u64, "(json)", json_message(&e)))?;
    let (value, at) = match root.get(member) {
        Some(v) if root.is_object() => (v.clone(), format!("`{member}`: ")),
        _ => (root, String::new()),
    };
    serde_json::from_value::<T>(value.clone())
        .map_err(|e| InputError::file(&src.label, format!("{at}{e}")))?;
    toml::Value::try_from(&value).map_err(|e| {
        InputError::file(
            &src.label,
            format!("{at}{e} (every parameter needs a value; null is not one)"),
        )
    })
}

fn json_message(e: &serde_json::Error) -> String {
    let s = e.to_string();
    match s.rfind(" at line ") {
        Some(i) => s[..i].to_string(),
        None => s,
    }
}

/// The 1-based line of the value at `path` (`body.cargo_mass_kg`, `bank.NAME.price_money`,
/// `driveline.gear_ratios[2]`) in a TOML text, when it can be found.
pub fn line_of(src: &Source, path: &str) -> Option<u64> {
    use toml::de::{DeTable, DeValue};
    if src.json {
        return None;
    }
    let doc = DeTable::parse(&src.text).ok()?;
    let mut span = doc.span();
    let mut node: Option<&DeValue> = None;
    let mut table: &DeTable = doc.get_ref();
    for seg in path.split('.') {
        let (key, index) = match seg.split_once('[') {
            Some((k, rest)) => (k, rest.trim_end_matches(']').parse::<usize>().ok()),
            None => (seg, None),
        };
        let here = match node {
            Some(DeValue::Array(a)) => a.iter().find(|e| {
                matches!(e.get_ref(), DeValue::Table(t)
                    if t.iter().any(|(k, v)| k.get_ref() == "name"
                        && matches!(v.get_ref(), DeValue::String(s) if s == key)))
            })?,
            _ => table
                .iter()
                .find(|(k, _)| k.get_ref() == key)
                .map(|(_, v)| v)?,
        };
        let here = match (index, here.get_ref()) {
            (Some(i), DeValue::Array(a)) => a.get(i)?,
            _ => here,
        };
        span = here.span();
        node = Some(here.get_ref());
        if let DeValue::Table(t) = here.get_ref() {
            table = t;
        }
    }
    let start = span.start.min(src.text.len());
    Some(src.text[..start].matches('\n').count() as u64 + 1)
}

/// Applies one `a.b.c=value` override. Array-of-table entries are picked by their `name`.
/// Returns the path it set, and the same path with array entries by index
/// (`banks.bank.NAME.name` and `banks.bank[5].name`), so a check that names an entry by its
/// index (as it must when the entry's name is what is wrong) is blamed on this `--set`.
pub fn apply_set(root: &mut toml::Value, spec: &str) -> Result<(String, String), InputError> {
    let (path, raw) = spec.split_once('=').ok_or_else(|| {
        InputError::value("--set", format!("expected `path=value`, found `{spec}`"))
    })?;
    let path = path.trim();
    let keys: Vec<&str> = path.split('.').collect();
    let raw = raw.trim();
    let value: toml::Value = format!("v = {raw}")
        .parse::<toml::Table>()
        .ok()
        .and_then(|mut t| t.remove("v"))
        .unwrap_or_else(|| toml::Value::String(raw.to_string()));
    let mut node = root;
    // The same path with array entries by index (`banks.bank[5].name`), as checks name them.
    let mut indexed = String::new();
    for (i, key) in keys.iter().enumerate() {
        let last = i + 1 == keys.len();
        if !matches!(node, toml::Value::Array(_)) {
            if !indexed.is_empty() {
                indexed.push('.');
            }
            indexed.push_str(key);
        }
        let here = keys[..=i].join(".");
        let at = format!("--set {here}");
        node = match node {
            toml::Value::Table(t) if last => {
                let v = match t.get(*key) {
                    None => {
                        return Err(InputError::value(
                            at,
                            format!(
                                "no such parameter; known here: {}",
                                t.keys().cloned().collect::<Vec<_>>().join(", ")
                            ),
                        ));
                    }
                    Some(old) if old.is_float() && value.is_integer() => {
                        toml::Value::Float(value.as_integer().unwrap_or(0) as f64)
                    }
                    Some(old) if std::mem::discriminant(old) != std::mem::discriminant(&value) => {
                        return Err(InputError::value(
                            at,
                            format!(
                                "expected a {} like the current `{old}`, found `{raw}`",
                                old.type_str()
                            ),
                        ));
                    }
                    Some(_) => value.clone(),
                };
                t.insert(key.to_string(), v);
                return Ok((path.to_string(), indexed));
            }
            toml::Value::Table(t) => t
                .get_mut(*key)
                .ok_or_else(|| InputError::value(at, "no such parameter group"))?,
            toml::Value::Array(a) if !last => {
                let k = a
                    .iter()
                    .position(|e| e.get("name").and_then(|n| n.as_str()) == Some(key))
                    .ok_or_else(|| InputError::value(at, format!("no entry named `{key}`")))?;
                indexed.push_str(&format!("[{k}]"));
                &mut a[k]
            }
            _ => return Err(InputError::value(at, "not a parameter group")),
        };
    }
    Err(InputError::value(
        format!("--set {path}"),
        "expected a path to a single value",
    ))
}

/// Sets the number at `path` (which exists: a flag's own parameter).
pub fn set_number(root: &mut toml::Value, path: &str, value: f64) {
    let mut node = root;
    let keys: Vec<&str> = path.split('.').collect();
    for (i, key) in keys.iter().enumerate() {
        let toml::Value::Table(t) = node else { return };
        if i + 1 == keys.len() {
            t.insert(key.to_string(), toml::Value::Float(value));
            return;
        }
        let Some(next) = t.get_mut(*key) else { return };
        node = next;
    }
}

/// `a.b[2].c` → `a.b.c`: the path an override would name.
fn plain(path: &str) -> String {
    let mut out = String::with_capacity(path.len());
    let mut depth = 0;
    for c in path.chars() {
        match c {
            '[' => depth += 1,
            ']' => depth -= 1,
            _ if depth == 0 => out.push(c),
            _ => {}
        }
    }
    out
}

/// The error for violation `v` of part `part`: blamed on the last override (`origins`: path
/// and label, in order) that set a value the rule involves, else on the file and line.
pub fn blame(part: &str, src: &Source, v: &Violation, origins: &[(String, String)]) -> InputError {
    let full = |p: &str| format!("{part}.{}", plain(p));
    // Each path plain (`bank.name`) and with its indices (`bank[5].name`, which a `--set`
    // through a named entry also records).
    let involved: Vec<String> = std::iter::once(&v.path)
        .chain(&v.related)
        .flat_map(|p| [full(p), format!("{part}.{p}")])
        .collect();
    for (path, label) in origins.iter().rev() {
        let hit = involved.iter().any(|c| {
            c == path || c.starts_with(&format!("{path}.")) || path.starts_with(&format!("{c}."))
        });
        if hit {
            let message = if full(&v.path) == *path && !v.path.contains('[') {
                v.expected.clone()
            } else {
                format!("{part}.{}: {}", v.path, v.expected)
            };
            return InputError::value(label, message);
        }
    }
    match line_of(src, &v.path) {
        Some(line) => InputError::field(&src.label, line, &v.path, &v.expected),
        None => InputError::file(&src.label, format!("field `{}`: {}", v.path, v.expected)),
    }
}
