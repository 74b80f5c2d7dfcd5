//! Reading a model config: TOML parsing with errors that name the file, key and line, a
//! `base` config the file changes (so a config names only what differs, and a new parameter
//! does not break it), and `--set` overrides checked against the type of the value they
//! replace.

use super::checks::validate;
use super::schema::{Config, CONFIG_TABLES};
use super::LoadedConfig;
use crate::error::InputError;
use std::path::Path;

/// Read a TOML config, apply `key=value` overrides, parse and validate it.
pub fn load_config(path: &Path, sets: &[String]) -> Result<LoadedConfig, InputError> {
    let source = path.display().to_string();
    let text = crate::error::read_text(path)
        .map_err(|e| InputError::new(&source, "", format!("cannot read config: {e}")))?;
    parse_config(&source, &text, sets)
}

/// How many `base` configs may stand under one another.
pub const MAX_BASE_DEPTH: usize = 8;

/// `load_config` on text already in memory (`source` names it in errors, and a `base` is read
/// relative to its directory).
pub fn parse_config(source: &str, text: &str, sets: &[String]) -> Result<LoadedConfig, InputError> {
    let has_base = toml::from_str::<toml::Table>(text)
        .map(|t| t.contains_key("base"))
        .unwrap_or(false);
    let config: Config = if has_base {
        let mut table = layered_table(source, text, &mut Vec::new())?;
        for set in sets {
            apply_set(&mut table, set)?;
        }
        from_merged(&format!("{source} (over its base)"), &table)?
    } else if sets.is_empty() {
        toml::from_str(text).map_err(|e| toml_error_in(source, text, &e, CONFIG_TABLES))?
    } else {
        let mut table: toml::Table =
            toml::from_str(text).map_err(|e| toml_error_in(source, text, &e, CONFIG_TABLES))?;
        for set in sets {
            apply_set(&mut table, set)?;
        }
        let merged =
            toml::to_string(&table).map_err(|e| InputError::new(source, "", e.to_string()))?;
        toml::from_str(&merged).map_err(|e| {
            // Line numbers of the re-serialised text mean nothing to the user: key only.
            let at = toml_error_in(source, &merged, &e, CONFIG_TABLES);
            let msg = e.message().trim().to_string();
            InputError::new(
                format!("{source} (with --set overrides)"),
                at.key,
                crate::error::excerpt(&msg, 300),
            )
        })?
    };
    validate(source, &config)?;
    Ok(LoadedConfig {
        source: source.to_string(),
        config,
    })
}

/// A merged table into a `Config`; errors name the key (line numbers of a re-serialised text
/// would mean nothing to the user).
fn from_merged(source: &str, table: &toml::Table) -> Result<Config, InputError> {
    let merged = toml::to_string(table).map_err(|e| InputError::new(source, "", e.to_string()))?;
    toml::from_str(&merged).map_err(|e| {
        let at = toml_error_in(source, &merged, &e, CONFIG_TABLES);
        let msg = e.message().trim().to_string();
        InputError::new(source, at.key, crate::error::excerpt(&msg, 300))
    })
}

/// The config's table over its `base` (itself read the same way, relative to this file's
/// directory): tables merge key by key, any other value (numbers, lists, the `[[cases]]`,
/// `[[risks]]` and `[[limits]]` arrays) replaces the base's whole. A key the base does not have
/// is refused, naming this file, the key and its line.
fn layered_table(
    source: &str,
    text: &str,
    chain: &mut Vec<std::path::PathBuf>,
) -> Result<toml::Table, InputError> {
    let mut table: toml::Table =
        toml::from_str(text).map_err(|e| toml_error_in(source, text, &e, CONFIG_TABLES))?;
    let Some(base) = table.remove("base") else {
        return Ok(table);
    };
    let line = line_of(text, "base")
        .map(|l| format!(" (line {l})"))
        .unwrap_or_default();
    let bad = |msg: String| InputError::new(source, "base", format!("{msg}{line}"));
    let name = base
        .as_str()
        .ok_or_else(|| bad("must be the base config's file name (a string)".into()))?;
    let path = Path::new(source)
        .parent()
        .unwrap_or(Path::new("."))
        .join(name);
    let id = std::fs::canonicalize(&path).unwrap_or_else(|_| path.clone());
    if chain.contains(&id) {
        return Err(bad(format!(
            "{} is already a base of this config: the bases form a loop",
            path.display()
        )));
    }
    if chain.len() >= MAX_BASE_DEPTH {
        return Err(bad(format!("more than {MAX_BASE_DEPTH} base configs deep")));
    }
    chain.push(id);
    let base_text = crate::error::read_text(&path).map_err(|e| {
        bad(format!(
            "cannot read the base config {}: {e}",
            path.display()
        ))
    })?;
    let mut merged = layered_table(&path.display().to_string(), &base_text, chain)?;
    known_keys(source, text, &table, &merged, "")?;
    merge_into(&mut merged, table);
    Ok(merged)
}

/// Every key of `child` exists in `base` (tables compared key by key).
fn known_keys(
    source: &str,
    text: &str,
    child: &toml::Table,
    base: &toml::Table,
    prefix: &str,
) -> Result<(), InputError> {
    for (k, v) in child {
        let key = if prefix.is_empty() {
            k.clone()
        } else {
            format!("{prefix}.{k}")
        };
        match (v, base.get(k)) {
            (_, None) => {
                let line = line_of(text, &key)
                    .map(|l| format!(" (line {l})"))
                    .unwrap_or_default();
                return Err(InputError::new(
                    source,
                    &key,
                    format!("unknown field `{k}`: the base config has no such key{line}"),
                ));
            }
            (toml::Value::Table(c), Some(toml::Value::Table(b))) => {
                known_keys(source, text, c, b, &key)?
            }
            _ => {}
        }
    }
    Ok(())
}

fn merge_into(base: &mut toml::Table, child: toml::Table) {
    for (k, v) in child {
        match (base.get_mut(&k), v) {
            (Some(toml::Value::Table(b)), toml::Value::Table(c)) => merge_into(b, c),
            (_, v) => {
                base.insert(k, v);
            }
        }
    }
}

/// The line of a dotted key in a TOML text: `key = ...` under its table's header, or the
/// header of a table that is the key.
fn line_of(text: &str, dotted: &str) -> Option<usize> {
    let (table, last) = match dotted.rsplit_once('.') {
        Some((t, l)) => (t, l),
        None => ("", dotted),
    };
    let mut current = String::new();
    for (n, raw) in text.lines().enumerate() {
        let line = raw.trim();
        if line.starts_with('[') {
            current = line
                .trim_start_matches('[')
                .split(']')
                .next()
                .unwrap_or("")
                .trim()
                .to_string();
            if current == dotted {
                return Some(n + 1);
            }
            continue;
        }
        let key = line
            .split('=')
            .next()
            .unwrap_or("")
            .trim()
            .trim_matches('"');
        if current == table && key == last && line.contains('=') {
            return Some(n + 1);
        }
    }
    None
}

pub fn toml_error(source: &str, text: &str, e: &toml::de::Error) -> InputError {
    toml_error_in(source, text, e, &[])
}

/// `toml_error` for a file whose top-level tables are `roots`: a missing one is named as
/// itself. (serde's span for a field missing at the top is the whole document, the same as a
/// first table's when that is all the file holds: which one lacks it is the schema's to say.)
pub fn toml_error_in(source: &str, text: &str, e: &toml::de::Error, roots: &[&str]) -> InputError {
    // serde names a missing field in the message ("missing field `mass_kg`") and the span points
    // at its table; for an unknown field or a bad value the span points at the offending line.
    let msg = e.message().trim().to_string();
    let Some(span) = e.span() else {
        let key = msg.split('`').nth(1).unwrap_or("").to_string();
        return InputError::new(source, key, msg);
    };
    let pos = span.start.min(text.len());
    let line_no = text[..pos].matches('\n').count() + 1;
    let here = key_at(text, pos);
    let key = match msg.strip_prefix("missing field `") {
        Some(rest) => {
            let field = rest.split('`').next().unwrap_or("");
            if roots.contains(&field) {
                field.to_string()
            } else {
                missing_key(text, pos, &here, field)
            }
        }
        None => here,
    };
    InputError::new(source, key, format!("{msg} (line {line_no})"))
}

/// The dotted key of a missing `field`, whose table's span begins at byte `pos`, at the key
/// `here`: the table named there when it is one of the document's and lacks the field (an
/// element of an array of tables by its index, `risks[2].kind`), or the value standing where
/// that table should; else the document's own field (serde's span for a field missing at the
/// top is the whole document, whose first line names nothing).
fn missing_key(text: &str, pos: usize, here: &str, field: &str) -> String {
    let Ok(doc) = text.parse::<toml::Table>() else {
        return dotted(here, field);
    };
    if here.is_empty() {
        return field.to_string();
    }
    let parts = split_key(here);
    let mut table = Some(&doc);
    for (k, part) in parts.iter().enumerate() {
        let Some(t) = table else {
            return dotted(here, field);
        };
        match t.get(part) {
            None => return field.to_string(),
            Some(toml::Value::Table(next)) => table = Some(next),
            Some(toml::Value::Array(_)) if k + 1 == parts.len() => {
                let line_start = text[..pos.min(text.len())].rfind('\n').map_or(0, |i| i + 1);
                let index = text[..line_start]
                    .lines()
                    .map(str::trim)
                    .filter(|l| l.starts_with("[[") && header_path(l) == here)
                    .count();
                return format!("{here}[{index}].{field}");
            }
            // A datetime is a table to serde (toml's private wrapper): it stands where the
            // table should. Another value at the end of the path is a key of the table
            // lacking the field (a span that starts at its first key, not its header).
            Some(toml::Value::Datetime(_)) => table = None,
            Some(_) if k + 1 == parts.len() && k > 0 => {
                return dotted(&join_key(&parts[..k]), field);
            }
            Some(_) => table = None,
        }
    }
    match table {
        // The table named at the span has the field: the one lacking it is an ancestor that
        // exists only as the parent of this table's header (serde's span for it is this
        // header), or else the document itself.
        Some(t) if t.contains_key(field) => (1..parts.len())
            .rev()
            .find(|&k| {
                table_at(&doc, &parts[..k]).is_some_and(|parent| !parent.contains_key(field))
            })
            .map_or_else(
                || field.to_string(),
                |k| dotted(&join_key(&parts[..k]), field),
            ),
        _ => dotted(here, field),
    }
}

/// The table at `path` in `doc`, if every part of it is a table.
fn table_at<'a>(doc: &'a toml::Table, path: &[String]) -> Option<&'a toml::Table> {
    path.iter()
        .try_fold(doc, |t, part| t.get(part).and_then(toml::Value::as_table))
}

/// A table header's dotted path: `[a.b]` and `[[a.b]]` are `a.b`.
fn header_path(line: &str) -> String {
    let inner = line.trim().trim_start_matches('[');
    before_unquoted(inner, ']').trim().to_string()
}

/// Parts back into a dotted key, quoting those with a dot or a space.
fn join_key(parts: &[String]) -> String {
    parts
        .iter()
        .map(|p| {
            if p.contains(['.', ' ', '"']) {
                format!("\"{p}\"")
            } else {
                p.clone()
            }
        })
        .collect::<Vec<_>>()
        .join(".")
}

fn dotted(table: &str, field: &str) -> String {
    if table.is_empty() {
        field.to_string()
    } else {
        format!("{table}.{field}")
    }
}

/// The parts of a dotted key, quotes removed (`seat."x.y"` is `seat`, `x.y`; in a basic
/// string `\"` is a quote and `\\` a backslash).
fn split_key(key: &str) -> Vec<String> {
    let mut parts = vec![String::new()];
    let mut quote = None;
    let mut escaped = false;
    for c in key.chars() {
        match (quote, c) {
            (Some('"'), c) if escaped => {
                escaped = false;
                parts.last_mut().expect("one part").push(c);
            }
            (Some('"'), '\\') => escaped = true,
            (None, '"' | '\'') => quote = Some(c),
            (Some(q), c) if c == q => quote = None,
            (None, '.') => parts.push(String::new()),
            (None, c) if c.is_whitespace() => {}
            (_, c) => parts.last_mut().expect("one part").push(c),
        }
    }
    parts
}

/// `s` up to the first `stop` outside quotes (a quoted key may hold `=` or `]`, and a basic
/// string an escaped quote).
fn before_unquoted(s: &str, stop: char) -> &str {
    let mut quote = None;
    let mut escaped = false;
    for (i, c) in s.char_indices() {
        match (quote, c) {
            (Some('"'), _) if escaped => escaped = false,
            (Some('"'), '\\') => escaped = true,
            (None, '"' | '\'') => quote = Some(c),
            (Some(q), c) if c == q => quote = None,
            (None, c) if c == stop => return &s[..i],
            _ => {}
        }
    }
    s
}

/// The dotted key at byte `pos`: a table header's path, or `table.key` for a `key = value` line.
/// (A byte-order mark before the first line is no part of it.)
fn key_at(text: &str, pos: usize) -> String {
    let line_start = text[..pos].rfind('\n').map_or(0, |i| i + 1);
    let line = text[line_start..].lines().next().unwrap_or("");
    let line = line.trim_start_matches('\u{feff}').trim();
    if line.starts_with('[') {
        return header_path(line);
    }
    let key = before_unquoted(line, '=').trim();
    match text[..line_start]
        .lines()
        .rev()
        .map(|l| l.trim_start_matches('\u{feff}').trim())
        .find(|l| l.starts_with('['))
    {
        Some(h) => format!("{}.{key}", header_path(h)),
        None => key.to_string(),
    }
}

/// Apply one `section.key=value` override to a parsed TOML table. The key must already exist;
/// the value is TOML (`1300`, `true`, `[0, 0.1]`, `"ideal"`), a bare word is taken as a string.
pub fn apply_set(table: &mut toml::Table, set: &str) -> Result<(), InputError> {
    let Some((key, raw)) = set.split_once('=') else {
        return Err(InputError::new("--set", set, "expected key=value"));
    };
    let key = key.trim();
    let raw = raw.trim();
    if key.is_empty() || raw.is_empty() {
        return Err(InputError::new(
            "--set",
            set,
            "expected key=value with a key and a value",
        ));
    }
    let shown = crate::error::excerpt(raw, 80);
    let value = parse_set_value(raw)
        .ok_or_else(|| InputError::new("--set", key, format!("cannot parse value `{shown}`")))?;
    let parts: Vec<&str> = key.split('.').collect();
    let (last, parents) = parts.split_last().expect("split yields at least one part");
    let mut node = table;
    for part in parents {
        node = match node.get_mut(*part) {
            Some(toml::Value::Table(t)) => t,
            _ => return Err(InputError::new("--set", key, "unknown key")),
        };
    }
    match node.get_mut(*last) {
        Some(toml::Value::Table(_)) => {
            Err(InputError::new("--set", key, "names a table, not a value"))
        }
        Some(slot) => {
            *slot = same_type(slot, value).ok_or_else(|| {
                InputError::new(
                    "--set",
                    key,
                    format!(
                        "`{shown}` is not {} like the config's `{}`",
                        type_name(slot),
                        crate::error::excerpt(&slot.to_string(), 80)
                    ),
                )
            })?;
            Ok(())
        }
        None => Err(InputError::new("--set", key, "unknown key")),
    }
}

/// `new` as a value of the slot's type (an integer where a float is expected becomes a float),
/// or `None` when it cannot be one: caught here, with the `--set` named, rather than by serde
/// at a line of the re-serialised config.
fn same_type(slot: &toml::Value, new: toml::Value) -> Option<toml::Value> {
    use toml::Value::*;
    match (slot, new) {
        (Float(_), Integer(i)) => Some(Float(i as f64)),
        (Float(_), v @ Float(_))
        | (Integer(_), v @ Integer(_))
        | (String(_), v @ String(_))
        | (Boolean(_), v @ Boolean(_)) => Some(v),
        (Array(old), Array(items)) => {
            let numeric = old.iter().all(|x| x.is_float() || x.is_integer());
            if numeric {
                items
                    .into_iter()
                    .map(|x| match x {
                        Integer(i) => Some(Float(i as f64)),
                        v @ Float(_) => Some(v),
                        _ => None,
                    })
                    .collect::<Option<Vec<_>>>()
                    .map(Array)
            } else {
                Some(Array(items))
            }
        }
        _ => None,
    }
}

fn type_name(v: &toml::Value) -> &'static str {
    match v {
        toml::Value::Float(_) | toml::Value::Integer(_) => "a number",
        toml::Value::String(_) => "a string",
        toml::Value::Boolean(_) => "true or false",
        toml::Value::Array(_) => "a list",
        _ => "a value",
    }
}

fn parse_set_value(raw: &str) -> Option<toml::Value> {
    let doc = format!("v = {raw}");
    match toml::from_str::<toml::Table>(&doc) {
        Ok(mut t) => t.remove("v"),
        Err(_)
            if raw
                .chars()
                .all(|ch| ch.is_ascii_alphanumeric() || ch == '_' || ch == '-') =>
        {
            Some(toml::Value::String(raw.to_string()))
        }
        Err(_) => None,
    }
}
