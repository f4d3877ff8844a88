//! Reading a case file: the JSON text, the `--set KEY=VALUE` overrides, and errors that
//! name the field by its case-file path, say in words what it takes, and point at its
//! own line and column (or at the override that set it).
//!
//! The case's choices (`structure`, `structure.motion`, `structure.mass_motion`, `fluid`)
//! are written internally tagged (`{"model": "sph", ...}`); serde loses the path and the
//! position of an error inside such an enum, so the document is rewritten to the
//! externally tagged form (`{"sph": {...}}`) that [`crate::case`] derives before it is
//! read, and the path of an error is mapped back to the case file's.

use std::path::Path;

use anyhow::{bail, Result};
use serde::de::DeserializeOwned;
use serde_json::Value;

/// The internally tagged choices of a case file: where each stands, its tag and its
/// variants. Inner ones come first, so that they are rewritten before their parent.
const TAGGED: [(&str, &str, &str); 4] = [
    ("structure.motion", "law", "fixed, sinusoid, table"),
    ("structure.mass_motion", "law", "table, sinusoid, still"),
    ("structure", "model", "spheric_roll, prescribed, linear_roll, fmu"),
    ("fluid", "model", "sph, table, linear_sloshing, shallow_water, rigid_liquid, fmu"),
];

/// Internally tagged choices of the component crates, read as they are (an error inside
/// one names the choice, not its field): where each stands and its tag.
const INNER_TAGGED: [(&str, &str); 2] = [("fluid.damping", "model"), ("coupling.implicit.accelerator", "method")];

/// Choices of the component crates whose variants without settings take no other field
/// (serde does not refuse one beside such a variant's tag): where each stands, its tag,
/// and those variants.
const UNIT_VARIANTS: [(&str, &str, &[&str]); 1] = [("fluid.damping", "model", &["boundary_layer", "none"])];

/// Refuses a field beside the tag of a variant that takes none ([`UNIT_VARIANTS`]).
fn unit_variants(doc: &Value) -> std::result::Result<(), (Vec<Seg>, String)> {
    for (at, tag, variants) in UNIT_VARIANTS {
        let path = key_path(at);
        let Some(obj) = node_at(doc, &path).and_then(Value::as_object) else { continue };
        let Some(name) = obj.get(tag).and_then(Value::as_str).filter(|n| variants.contains(n)) else { continue };
        if let Some(k) = obj.keys().find(|k| *k != tag) {
            let mut field = path.clone();
            field.push(Seg::Key(k.clone()));
            return Err((field, format!("unknown field `{k}`: `{tag}` = \"{name}\" takes no other field")));
        }
    }
    Ok(())
}

/// Choices written as an object of one field (externally tagged): where each stands and
/// its fields.
const ONE_OF: [(&str, &[&str]); 1] = [("fluid.resolution", &["particles_across_depth", "dx"])];

/// What the whole-number fields take, in words (by case-file path; `*` is any key).
const WHOLE_NUMBERS: [(&str, &str); 8] = [
    ("fluid.cells", "a whole number from 4 to 100000"),
    ("fluid.modes", "a whole number from 1 to 200"),
    ("fluid.threads", "a whole number from 1 to 1024"),
    ("fluid.dimension", "2 or 3"),
    ("output.every", "a whole number, at least 1"),
    ("coupling.implicit.max_iterations", "a whole number, at least 1"),
    ("coupling.substeps.*", "a whole number from 1 to 1000000"),
    ("coupling.implicit.accelerator.reuse", "a whole number, 0 or more"),
];

/// One step of a path into the document.
#[derive(Clone, Debug, PartialEq)]
enum Seg {
    Key(String),
    Index(usize),
}

fn path_text(path: &[Seg]) -> String {
    let mut s = String::new();
    for seg in path {
        match seg {
            Seg::Key(k) => {
                if !s.is_empty() {
                    s.push('.');
                }
                s.push_str(k);
            }
            Seg::Index(i) => s += &format!("[{i}]"),
        }
    }
    s
}

fn key_path(key: &str) -> Vec<Seg> {
    key.split('.').map(|k| Seg::Key(k.to_string())).collect()
}

/// A bare word of `--set KEY=VALUE` that is taken as a string: letters, digits and
/// `_ . / ~ + @ -` (a name, a preset, a file), nothing that belongs to JSON syntax.
fn is_bare_word(v: &str) -> bool {
    !v.is_empty() && v.chars().all(|c| c.is_alphanumeric() || "_./~+@-".contains(c))
}

/// The value of an override: JSON when it parses, a string when it is a bare word,
/// otherwise an error naming the key.
pub fn override_value(key: &str, value: &str) -> Result<Value> {
    match serde_json::from_str::<Value>(value) {
        Ok(v) => Ok(v),
        Err(_) if is_bare_word(value) => Ok(Value::String(value.to_string())),
        Err(e) => bail!(
            "`--set {key}=...`: `{value}` is not valid JSON ({e}); a string other than a bare word is written in double quotes, e.g. {key}='\"text\"'"
        ),
    }
}

/// Rewrites the internally tagged choices to the externally tagged form.
fn to_external(doc: &mut Value) -> std::result::Result<(), (Vec<Seg>, String)> {
    for (at, tag, variants) in TAGGED {
        let path = key_path(at);
        let Some(node) = node_at_mut(doc, &path) else { continue };
        let Some(obj) = node.as_object_mut() else {
            if node.is_null() {
                continue;
            }
            return Err((path, format!("must be an object with `{tag}` (one of {variants})")));
        };
        let mut tagged_path = path.clone();
        tagged_path.push(Seg::Key(tag.to_string()));
        let name = match obj.remove(tag) {
            Some(Value::String(s)) => s,
            Some(_) => return Err((tagged_path, format!("must be a string, one of {variants}"))),
            None => return Err((path, format!("the field `{tag}` is missing (one of {variants})"))),
        };
        let rest = std::mem::take(obj);
        *node = serde_json::json!({ name: Value::Object(rest) });
    }
    Ok(())
}

fn node_at_mut<'a>(doc: &'a mut Value, path: &[Seg]) -> Option<&'a mut Value> {
    let mut node = doc;
    for seg in path {
        node = match seg {
            Seg::Key(k) => node.as_object_mut()?.get_mut(k)?,
            Seg::Index(i) => node.as_array_mut()?.get_mut(*i)?,
        };
    }
    Some(node)
}

fn node_at<'a>(doc: &'a Value, path: &[Seg]) -> Option<&'a Value> {
    let mut node = doc;
    for seg in path {
        node = match seg {
            Seg::Key(k) => node.as_object()?.get(k)?,
            Seg::Index(i) => node.as_array()?.get(*i)?,
        };
    }
    Some(node)
}

/// The path of a serde error, in the case file's terms (variant steps dropped).
fn case_path(p: &serde_path_to_error::Path) -> Vec<Seg> {
    p.iter()
        .filter_map(|s| match s {
            serde_path_to_error::Segment::Map { key } => Some(Seg::Key(key.clone())),
            serde_path_to_error::Segment::Seq { index } => Some(Seg::Index(*index)),
            _ => None,
        })
        .collect()
}

/// The text between the first pair of backticks after `prefix` in `msg`.
fn quoted_after<'a>(msg: &'a str, prefix: &str) -> Option<&'a str> {
    let rest = msg.strip_prefix(prefix)?.strip_prefix('`')?;
    rest.split('`').next()
}

/// A value as an error message shows it.
fn shown(v: &Value) -> String {
    match v {
        Value::Number(n) => n.as_f64().map(crate::num::fmt).unwrap_or_else(|| n.to_string()),
        Value::Object(_) => "an object".into(),
        Value::Array(_) => "a list".into(),
        other => other.to_string(),
    }
}

/// What a field takes, in words, from serde's expectation (`usize`, `f64`, ...) and
/// the field's path.
fn words(path: &str, expected: &str) -> String {
    let integer = matches!(expected, "usize" | "u64" | "u32" | "u16" | "u8" | "i64" | "i32");
    if integer {
        for (p, w) in WHOLE_NUMBERS {
            let hit = match p.strip_suffix('*') {
                Some(stem) => path.starts_with(stem),
                None => path == p,
            };
            if hit {
                return w.to_string();
            }
        }
    }
    match expected {
        "usize" | "u64" | "u32" | "u16" => "a whole number, 0 or more".into(),
        "u8" => "a whole number from 0 to 255".into(),
        "i64" | "i32" => "a whole number".into(),
        "f64" | "f32" => "a number".into(),
        "a boolean" => "true or false".into(),
        "a string" => "a string (in double quotes)".into(),
        "a sequence" => "a list".into(),
        "a map" => "an object".into(),
        "a string or a map" | "struct" => "an object".into(),
        other => other.trim_start_matches("struct ").to_string(),
    }
}

/// Where an error points: the field's value, the field's name, or the object it is missing from.
#[derive(Clone, Copy, PartialEq)]
enum Aim {
    Value,
    Key,
}

/// Reads `doc` (the case file `path` with `text`, after `overrides`) as a `T`: an error
/// names the field by its case-file path, says in words what it takes, and gives its line
/// and column in the file or the override that set it.
pub fn read<T: DeserializeOwned>(path: &Path, text: &str, mut doc: Value, overrides: &[String]) -> Result<T> {
    let shown_doc = doc.clone();
    let (field, msg, aim) = match unit_variants(&doc).and_then(|()| to_external(&mut doc)) {
        Err((p, m)) => (p, m, Aim::Value),
        Ok(()) => match serde_path_to_error::deserialize::<_, T>(doc) {
            Ok(v) => return Ok(v),
            Err(e) => {
                let mut field = case_path(e.path());
                let inner = e.inner().to_string();
                let field_text = path_text(&field);
                if let Some(name) = quoted_after(&inner, "unknown field ") {
                    if field.last() != Some(&Seg::Key(name.to_string())) {
                        field.push(Seg::Key(name.to_string()));
                    }
                    (field, inner, Aim::Key)
                } else if let Some(name) = quoted_after(&inner, "missing field ") {
                    (field, format!("the field `{name}` is missing"), Aim::Value)
                } else if let Some(name) = quoted_after(&inner, "unknown variant ") {
                    let expected = inner.split_once(", expected ").map_or("", |(_, w)| w).replace('`', "");
                    let tags = TAGGED.iter().map(|(at, tag, _)| (*at, *tag)).chain(INNER_TAGGED);
                    if let Some((_, tag)) = tags.into_iter().find(|(at, _)| *at == field_text) {
                        field.push(Seg::Key(tag.to_string()));
                    }
                    (field, format!("unknown variant `{name}`, expected {expected}"), Aim::Value)
                } else if let Some((_, names)) = ONE_OF.iter().find(|(at, _)| *at == field_text).filter(|_| inner.contains("map with a single key")) {
                    let list = names.iter().map(|n| format!("`{n}`")).collect::<Vec<_>>().join(" or ");
                    let keys: Vec<String> = node_at(&shown_doc, &field).and_then(Value::as_object).map(|m| m.keys().cloned().collect()).unwrap_or_default();
                    match keys.iter().find(|k| !names.contains(&k.as_str())) {
                        Some(k) => {
                            field.push(Seg::Key(k.clone()));
                            (field, format!("unknown field `{k}`, expected {list}"), Aim::Key)
                        }
                        None => (field, format!("takes one field, {list}, not {}", keys.len()), Aim::Value),
                    }
                } else if let Some((_, expected)) =
                    inner.strip_prefix("invalid type: ").or_else(|| inner.strip_prefix("invalid value: ")).and_then(|r| r.rsplit_once(", expected "))
                {
                    let v = node_at(&shown_doc, &field).map(shown).unwrap_or_default();
                    (field.clone(), format!("= {v} must be {}", words(&field_text, expected)), Aim::Value)
                } else {
                    (field, inner, Aim::Value)
                }
            }
        },
    };
    let name = path_text(&field);
    let msg = if msg.starts_with('=') { format!("`{name}` {msg}") } else if name.is_empty() { format!("the case: {msg}") } else { format!("`{name}`: {msg}") };
    // Set by an override: the last one whose key leads to the field.
    let by_override = overrides.iter().rev().find(|o| {
        let key = key_path(o.split_once('=').map_or(o.as_str(), |(k, _)| k));
        field.starts_with(&key) || key.starts_with(&field)
    });
    if let Some(o) = by_override {
        bail!("{}: {msg} (from `--set {o}`)", path.display());
    }
    match locate(text, &field, aim) {
        Some((line, col)) => bail!("{}: line {line} column {col}: {msg}", path.display()),
        None => bail!("{}: {msg}", path.display()),
    }
}

/// The line and column (from 1) of a field in the JSON text: of its value, or of its
/// name for [`Aim::Key`]; of the nearest enclosing object the text has when the field
/// is not in it.
fn locate(text: &str, field: &[Seg], aim: Aim) -> Option<(usize, usize)> {
    use jsonc_parser::ast::Value as J;
    use jsonc_parser::common::Ranged;
    let parsed = jsonc_parser::parse_to_ast(text, &Default::default(), &Default::default()).ok()?;
    let mut node = parsed.value?;
    let mut at = node.range().start;
    for (k, seg) in field.iter().enumerate() {
        let last = k + 1 == field.len();
        let next = match (seg, node) {
            (Seg::Key(key), J::Object(o)) => o.properties.into_iter().find(|p| p.name.as_str() == key).map(|p| {
                if last && aim == Aim::Key {
                    at = p.range.start;
                }
                p.value
            }),
            (&Seg::Index(i), J::Array(a)) => a.elements.into_iter().nth(i),
            _ => None,
        };
        let Some(n) = next else { break };
        if !(last && aim == Aim::Key) {
            at = n.range().start;
        }
        node = n;
    }
    let before = &text[..at.min(text.len())];
    let line = before.matches('\n').count() + 1;
    let col = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    Some((line, col))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bare_words_are_strings_and_broken_json_is_refused() {
        assert_eq!(override_value("k", "water").unwrap(), Value::String("water".into()));
        assert_eq!(override_value("k", "data/x.csv").unwrap(), Value::String("data/x.csv".into()));
        assert_eq!(override_value("k", "1e9").unwrap(), serde_json::json!(1e9));
        assert_eq!(override_value("k", "{\"a\": 1}").unwrap(), serde_json::json!({"a": 1}));
        for bad in ["{density:1}", "{", "", "a b", "[1,"] {
            let e = override_value("fluid.liquid", bad).unwrap_err().to_string();
            assert!(e.contains("fluid.liquid") && e.contains("not valid JSON"), "{bad}: {e}");
        }
    }

    #[test]
    fn positions_are_of_the_field() {
        let text = "{\n  \"a\": {\n    \"b\": 1,\n    \"c\": [0, 5]\n  }\n}";
        let f = |p: &str| key_path(p);
        assert_eq!(locate(text, &f("a.b"), Aim::Value), Some((3, 10)));
        assert_eq!(locate(text, &f("a.b"), Aim::Key), Some((3, 5)));
        let mut c1 = f("a.c");
        c1.push(Seg::Index(1));
        assert_eq!(locate(text, &c1, Aim::Value), Some((4, 14)));
        // Not in the text: its nearest enclosing object.
        assert_eq!(locate(text, &f("a.z"), Aim::Value), Some((2, 8)));
    }
}
