//! The front ends' one entry point: each continuum subcommand and shell run as a function from
//! plain serde input (the CLI's flags, by the same names) to a JSON report `{input, result}`.
//! The `bubbly` CLI and the Python package both call these, so they check the same ranges, say
//! the same messages and give the same numbers.
//!
//! Errors distinguish the user's input ([`ApiError::Input`], a one-line message naming the flag
//! as `--name`) from other failures; a run that did not converge is not an error: its
//! [`Report::not_converged`] says why.

pub mod continuum;
pub mod shell;

use serde::de::DeserializeOwned;
use serde_json::{Map, Value, json};

/// Why a call gave no report.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ApiError {
    /// The input is outside its domain (the message names the flag).
    #[error("{0}")]
    Input(String),
    /// Anything else.
    #[error("{0}")]
    Failed(String),
    /// The run stopped right after its `checkpoints`-th checkpoint, as asked (a test hook that
    /// stands for a kill).
    #[error("halted after checkpoint {checkpoints}")]
    Halted { checkpoints: usize },
}

pub type Result<T> = std::result::Result<T, ApiError>;

/// One call's report: the inputs as given, the result, and whether every minimisation converged.
#[derive(Debug, Clone, PartialEq)]
pub struct Report {
    pub input: Value,
    pub result: Value,
    /// `Some(why)` when a minimisation stopped unconverged (the CLI's exit code 3).
    pub not_converged: Option<String>,
}

impl Report {
    /// `{"version", "input", "result"}`: what `--json` prints.
    pub fn envelope(&self) -> Value {
        json!({ "version": env!("CARGO_PKG_VERSION"), "input": self.input, "result": self.result })
    }
}

pub(crate) fn input(msg: impl std::fmt::Display) -> ApiError {
    ApiError::Input(msg.to_string())
}

pub(crate) fn failed(msg: impl std::fmt::Display) -> ApiError {
    ApiError::Failed(msg.to_string())
}

/// `--name`, the CLI's flag of the snake_case field `name`.
pub fn flag(name: &str) -> String {
    format!("--{}", name.replace('_', "-"))
}

/// The field names serde's derive gives struct `T`, read from its `Deserialize` (the derive hands
/// them to `deserialize_struct`): the input types are the one declaration of the options, so a
/// new field is known wherever its struct is, with no list to keep beside it.
pub fn field_names<T: DeserializeOwned>() -> &'static [&'static str] {
    use serde::de::{self, Visitor};
    struct Capture<'a>(&'a mut &'static [&'static str]);
    impl<'de> de::Deserializer<'de> for Capture<'_> {
        type Error = de::value::Error;
        fn deserialize_any<V: Visitor<'de>>(
            self,
            _: V,
        ) -> std::result::Result<V::Value, Self::Error> {
            Err(de::Error::custom("not a struct"))
        }
        fn deserialize_struct<V: Visitor<'de>>(
            self,
            _: &'static str,
            fields: &'static [&'static str],
            _: V,
        ) -> std::result::Result<V::Value, Self::Error> {
            *self.0 = fields;
            // Nothing to build: the names were all we wanted.
            Err(de::Error::custom("fields read"))
        }
        serde::forward_to_deserialize_any! {
            bool i8 i16 i32 i64 i128 u8 u16 u32 u64 u128 f32 f64 char str string bytes byte_buf
            option unit unit_struct newtype_struct seq tuple tuple_struct map enum identifier
            ignored_any
        }
    }
    let mut fields: &'static [&'static str] = &[];
    let _ = T::deserialize(Capture(&mut fields));
    fields
}

/// The first of `keys` that is not a field of `T`, and the field nearest to it in spelling (what
/// a misspelt key most likely meant), as clap's "a similar argument exists".
pub fn unknown_field<'k, T: DeserializeOwned>(
    keys: impl IntoIterator<Item = &'k str>,
) -> Option<(&'k str, Option<&'static str>)> {
    let fields = field_names::<T>();
    let k = keys.into_iter().find(|k| !fields.contains(k))?;
    // At most two edits, or a third of the name's length for long names.
    let most = (k.chars().count() / 3).max(2);
    let near = fields
        .iter()
        .map(|f| (edits(k, f), *f))
        .filter(|&(d, _)| d <= most)
        .min_by_key(|&(d, _)| d)
        .map(|(_, f)| f);
    Some((k, near))
}

/// Levenshtein distance between `a` and `b` (characters inserted, deleted or replaced).
fn edits(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut row: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut diag = row[0];
        row[0] = i + 1;
        for j in 0..b.len() {
            let up = row[j + 1];
            row[j + 1] = (diag + usize::from(ca != b[j])).min(row[j] + 1).min(up + 1);
            diag = up;
        }
    }
    row[b.len()]
}

/// `T` from keyword arguments (field name → JSON value: what the Python package's keyword calls
/// send), with the CLI's kind of one-line errors: an unknown key is named (with the nearest
/// field), and each value is parsed alone first so that a bad one names its flag (serde's own
/// message names neither). `T` must default every field (`#[serde(default)]`).
pub fn from_keywords<T: DeserializeOwned>(kw: &Map<String, Value>) -> Result<T> {
    if let Some((k, near)) = unknown_field::<T>(kw.keys().map(String::as_str)) {
        let hint = near.map_or(String::new(), |n| format!("; did you mean '{n}'?"));
        return Err(input(format!(
            "unknown option '{k}' (no {}){hint}",
            flag(k)
        )));
    }
    for (k, v) in kw {
        let alone = Value::Object(Map::from_iter([(k.clone(), v.clone())]));
        if let Err(e) = serde_json::from_value::<T>(alone) {
            return Err(input(bad_value(k, v, &e.to_string())));
        }
    }
    serde_json::from_value(Value::Object(kw.clone())).map_err(input)
}

/// serde's message for the bad value `v` of field `name`, in the CLI's words: an unknown variant
/// lists the possible values as the flag spells them (`average-all`, which serde reads too).
fn bad_value(name: &str, v: &Value, msg: &str) -> String {
    let shown = match v {
        Value::String(s) => format!("'{s}'"),
        v => v.to_string(),
    };
    let expected = msg
        .strip_prefix("unknown variant ")
        .and_then(|m| m.split_once(", expected"));
    if let Some((_, list)) = expected {
        let mut values: Vec<String> = Vec::new();
        for s in list.split('`').skip(1).step_by(2) {
            let s = s.replace('_', "-");
            if !values.contains(&s) {
                values.push(s);
            }
        }
        return format!(
            "invalid value {shown} for '{}'; possible values: {}",
            flag(name),
            values.join(", ")
        );
    }
    // A wrong type or out-of-range number: serde names Rust's types ("usize"); say what to give.
    let wanted = msg
        .strip_prefix("invalid type: ")
        .or_else(|| msg.strip_prefix("invalid value: "))
        .and_then(|m| m.split_once(", expected "));
    if let Some((_, what)) = wanted {
        return format!(
            "invalid value {shown} for '{}': expected {}",
            flag(name),
            plain(what)
        );
    }
    format!("invalid value {shown} for '{}': {msg}", flag(name))
}

/// A Rust type in serde's "expected …" as a user would say it.
fn plain(what: &str) -> String {
    match what {
        "usize" | "u64" | "u32" | "u16" | "u8" => "a whole number ≥ 0".into(),
        "isize" | "i64" | "i32" => "a whole number".into(),
        "f64" | "f32" => "a number".into(),
        "a boolean" => "true or false".into(),
        "a string" => "text".into(),
        w if w.starts_with("a sequence") => "a list".into(),
        w if w.starts_with("struct ") || w.starts_with("a map") => "a table of options".into(),
        w => w.to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(serde::Deserialize, Debug, Default)]
    #[serde(default)]
    #[allow(dead_code)]
    struct Opts {
        refine: Option<usize>,
        gamma: Option<f64>,
        collapses: Option<bool>,
    }

    fn says(k: &str, v: Value) -> String {
        let kw = Map::from_iter([(k.to_string(), v)]);
        from_keywords::<Opts>(&kw).unwrap_err().to_string()
    }

    /// A value of the wrong type names the flag and what to give, not Rust's type names.
    #[test]
    fn wrong_types_name_the_flag_and_what_it_takes() {
        let e = says("refine", Value::from("two"));
        assert!(
            e.contains("'two' for '--refine': expected a whole number ≥ 0"),
            "{e}"
        );
        let e = says("refine", Value::from(-1));
        assert!(
            e.contains("-1 for '--refine': expected a whole number ≥ 0"),
            "{e}"
        );
        let e = says("gamma", Value::from(vec![1.0]));
        assert!(e.contains("for '--gamma': expected a number"), "{e}");
        let e = says("collapses", Value::from("yes"));
        assert!(
            e.contains("for '--collapses': expected true or false"),
            "{e}"
        );
        assert!(!e.contains("usize") && !e.contains('\n'), "{e}");
    }
}

/// A number as a message shows it: plain when moderate, in exponent form when huge or tiny.
pub fn num(v: f64) -> String {
    if v != 0.0 && v.is_finite() && !(1e-4..1e6).contains(&v.abs()) {
        format!("{v:e}")
    } else {
        v.to_string()
    }
}

/// Tensions (units of Γ_l) accepted by every call: 10^-2 to 10^2 times the lateral tension covers
/// every epithelium the model describes; beyond, the cells' aspect ratio exceeds ~100 and the
/// continuum descents stop unconverged (measured: `bubbly tip --gamma 1000` before this bound).
pub const TENSION_RANGE: (f64, f64) = (1e-2, 1e2);

/// `--NAME` must be a finite number in [lo, hi].
pub fn in_range(name: &str, v: f64, lo: f64, hi: f64) -> Result<()> {
    if v.is_finite() && v >= lo && v <= hi {
        Ok(())
    } else {
        Err(input(format!(
            "--{name} must be in [{}, {}], got {}",
            num(lo),
            num(hi),
            num(v)
        )))
    }
}

/// `--NAME` must be a finite number in (0, hi].
pub fn positive_up_to(name: &str, v: f64, hi: f64) -> Result<()> {
    if v.is_finite() && v > 0.0 && v <= hi {
        Ok(())
    } else {
        Err(input(format!(
            "--{name} must be in (0, {}], got {}",
            num(hi),
            num(v)
        )))
    }
}

/// A tension flag.
pub fn tension(name: &str, v: f64) -> Result<()> {
    in_range(name, v, TENSION_RANGE.0, TENSION_RANGE.1)
}

/// An optional tension flag.
pub fn tension_opt(name: &str, v: Option<f64>) -> Result<()> {
    v.map_or(Ok(()), |g| tension(name, g))
}
