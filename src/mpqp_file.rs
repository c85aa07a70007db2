//! The `mpqp-v1` interchange format: one mpQP as a JSON object.
//!
//! Keys: `format` (= "mpqp-v1"), `name`, `description`, `H`, `f`, `F`, `G`,
//! `w`, `S`, `equalities` (optional), `theta_A`, `theta_b`; information
//! only, kept as opaque JSON: `reference`, `meta`, `truth`; sequence files
//! add `thetas` and `z_ref`. Matrices are arrays of rows. Any other key is
//! kept and reported as a warning (it is most likely a typo).
//!
//! JSON has no NaN; Python's `json` module writes `NaN` and `Infinity`
//! anyway, so the reader accepts those tokens and lets validation reject them
//! with the field's name instead of failing with a syntax error.

use std::path::Path;

use nalgebra::{DMatrix, DVector};
use serde_json::{Map, Value};

use crate::error::ProblemError;
use crate::mpqp::{Mpqp, MpqpData};
use crate::tolerances::Tolerances;

/// The format tag this reader accepts and the writer emits.
pub const MPQP_FORMAT: &str = "mpqp-v1";

const KNOWN_KEYS: &[&str] = &[
    "format",
    "name",
    "description",
    "H",
    "f",
    "F",
    "G",
    "w",
    "S",
    "equalities",
    "theta_A",
    "theta_b",
    "reference",
    "meta",
    "truth",
    "thetas",
    "z_ref",
];

/// An mpqp-v1 file: the validated problem plus its information-only keys.
#[derive(Debug, Clone)]
pub struct MpqpFile {
    pub name: String,
    pub description: String,
    pub problem: Mpqp,
    /// What other tools reported (opaque).
    pub reference: Option<Value>,
    /// How the problem was made (opaque).
    pub meta: Option<Value>,
    /// Consensus region counts (opaque).
    pub truth: Option<Value>,
    /// Sequence files: the parameter sequence.
    pub thetas: Option<Vec<DVector<f64>>>,
    /// Sequence files: the reference optimum per QP, `None` where infeasible.
    pub z_ref: Option<Vec<Option<DVector<f64>>>>,
    /// Unknown top-level keys, kept so that writing the file loses nothing.
    pub extra: Map<String, Value>,
    /// Human-readable warnings (unknown keys).
    pub warnings: Vec<String>,
}

impl MpqpFile {
    /// Wraps a problem with a name, no information keys.
    pub fn new(name: impl Into<String>, description: impl Into<String>, problem: Mpqp) -> Self {
        Self {
            name: name.into(),
            description: description.into(),
            problem,
            reference: None,
            meta: None,
            truth: None,
            thetas: None,
            z_ref: None,
            extra: Map::new(),
            warnings: Vec::new(),
        }
    }

    /// Reads and validates a file.
    pub fn read(path: impl AsRef<Path>, tol: &Tolerances) -> Result<Self, ProblemError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|e| ProblemError::Io {
            path: path.display().to_string(),
            reason: e.to_string(),
        })?;
        Self::from_json_str(&text, tol).map_err(|e| match e {
            ProblemError::Parse { what, reason } => ProblemError::Parse {
                what: format!("{}: {what}", path.display()),
                reason,
            },
            other => other,
        })
    }

    /// Parses and validates the JSON text of an mpqp-v1 file.
    pub fn from_json_str(text: &str, tol: &Tolerances) -> Result<Self, ProblemError> {
        let value = parse_json_lenient(text)?;
        Self::from_value(value, tol)
    }

    /// Validates an already parsed JSON object.
    pub fn from_value(value: Value, tol: &Tolerances) -> Result<Self, ProblemError> {
        let Value::Object(mut obj) = value else {
            return Err(ProblemError::Parse {
                what: "mpqp-v1".into(),
                reason: "the top level must be a JSON object".into(),
            });
        };
        match obj.get("format") {
            Some(Value::String(s)) if s == MPQP_FORMAT => {}
            Some(other) => {
                return Err(ProblemError::invalid(
                    "format",
                    format!("expected \"{MPQP_FORMAT}\", found {other}"),
                ))
            }
            None => return Err(missing("format")),
        }
        let h = matrix(&obj, "H", None)?;
        let n = h.nrows();
        let f = vector(&obj, "f")?;
        let g = matrix(&obj, "G", Some(n))?;
        let w = vector(&obj, "w")?;
        let theta_b = vector(&obj, "theta_b")?;
        // p comes from F, or from theta_A when F has no rows to tell.
        let f_theta_raw = obj.get("F").ok_or_else(|| missing("F"))?;
        let p_hint = first_row_len(f_theta_raw)
            .or_else(|| obj.get("theta_A").and_then(first_row_len))
            .or_else(|| obj.get("S").and_then(first_row_len));
        let f_theta = matrix(&obj, "F", p_hint)?;
        let p = f_theta.ncols();
        let s_theta = matrix(&obj, "S", Some(p))?;
        let theta_a = matrix(&obj, "theta_A", Some(p))?;
        let equalities = match obj.get("equalities") {
            None | Some(Value::Null) => Vec::new(),
            Some(Value::Array(items)) => items
                .iter()
                .enumerate()
                .map(|(i, v)| {
                    v.as_u64().map(|u| u as usize).ok_or_else(|| {
                        ProblemError::invalid(
                            "equalities",
                            format!("entry {i} is not a row index: {v}"),
                        )
                    })
                })
                .collect::<Result<_, _>>()?,
            Some(other) => {
                return Err(ProblemError::invalid(
                    "equalities",
                    format!("expected an array of row indices, found {other}"),
                ))
            }
        };
        let data = MpqpData {
            h,
            f,
            f_theta,
            g,
            w,
            s_theta,
            equalities,
            theta_a,
            theta_b,
        };
        let problem = Mpqp::new(data, tol)?;
        let thetas = match obj.get("thetas") {
            None | Some(Value::Null) => None,
            Some(v) => {
                let rows = rows_of(v, "thetas")?;
                let mut out = Vec::with_capacity(rows.len());
                for (k, row) in rows.iter().enumerate() {
                    let t = numbers(row, &format!("thetas[{k}]"))?;
                    if t.len() != p {
                        return Err(ProblemError::DimensionMismatch {
                            field: format!("thetas[{k}]"),
                            expected: crate::mpqp::entries(p),
                            got: crate::mpqp::entries(t.len()),
                        });
                    }
                    let t = DVector::from_vec(t);
                    problem
                        .check_theta(&t)
                        .map_err(|_| ProblemError::NonFinite {
                            field: format!("thetas[{k}]"),
                            index: "?".into(),
                            value: f64::NAN,
                        })?;
                    out.push(t);
                }
                Some(out)
            }
        };
        let z_ref = match obj.get("z_ref") {
            None | Some(Value::Null) => None,
            Some(v) => {
                let rows = rows_of(v, "z_ref")?;
                let mut out = Vec::with_capacity(rows.len());
                for (k, row) in rows.iter().enumerate() {
                    if row.is_null() {
                        out.push(None);
                        continue;
                    }
                    let z = numbers(row, &format!("z_ref[{k}]"))?;
                    if z.len() != n {
                        return Err(ProblemError::DimensionMismatch {
                            field: format!("z_ref[{k}]"),
                            expected: crate::mpqp::entries(n),
                            got: crate::mpqp::entries(z.len()),
                        });
                    }
                    out.push(Some(DVector::from_vec(z)));
                }
                Some(out)
            }
        };
        if let (Some(t), Some(z)) = (&thetas, &z_ref) {
            if t.len() != z.len() {
                return Err(ProblemError::DimensionMismatch {
                    field: "z_ref".into(),
                    expected: format!("{} entries (one per theta)", t.len()),
                    got: crate::mpqp::entries(z.len()),
                });
            }
        }
        let name = match obj.get("name") {
            Some(Value::String(s)) => s.clone(),
            None => String::new(),
            Some(other) => {
                return Err(ProblemError::invalid(
                    "name",
                    format!("expected a string, found {other}"),
                ))
            }
        };
        let description = match obj.get("description") {
            Some(Value::String(s)) => s.clone(),
            None => String::new(),
            Some(other) => {
                return Err(ProblemError::invalid(
                    "description",
                    format!("expected a string, found {other}"),
                ))
            }
        };
        let reference = obj.remove("reference");
        let meta = obj.remove("meta");
        let truth = obj.remove("truth");
        let mut extra = Map::new();
        let mut warnings = Vec::new();
        for (k, v) in obj {
            if !KNOWN_KEYS.contains(&k.as_str()) {
                warnings.push(format!(
                    "unknown top-level key `{k}` kept as opaque JSON (a typo?)"
                ));
                extra.insert(k, v);
            }
        }
        Ok(Self {
            name,
            description,
            problem,
            reference,
            meta,
            truth,
            thetas,
            z_ref,
            extra,
            warnings,
        })
    }

    /// The file as a JSON object, keys in the documented order.
    pub fn to_value(&self) -> Value {
        let d = self.problem.data();
        let mut obj = Map::new();
        obj.insert("format".into(), Value::String(MPQP_FORMAT.into()));
        obj.insert("name".into(), Value::String(self.name.clone()));
        obj.insert(
            "description".into(),
            Value::String(self.description.clone()),
        );
        obj.insert("H".into(), matrix_value(&d.h));
        obj.insert("f".into(), vector_value(&d.f));
        obj.insert("F".into(), matrix_value(&d.f_theta));
        obj.insert("G".into(), matrix_value(&d.g));
        obj.insert("w".into(), vector_value(&d.w));
        obj.insert("S".into(), matrix_value(&d.s_theta));
        obj.insert("equalities".into(), Value::from(d.equalities.clone()));
        obj.insert("theta_A".into(), matrix_value(&d.theta_a));
        obj.insert("theta_b".into(), vector_value(&d.theta_b));
        for (key, v) in [
            ("reference", &self.reference),
            ("meta", &self.meta),
            ("truth", &self.truth),
        ] {
            if let Some(v) = v {
                obj.insert(key.into(), v.clone());
            }
        }
        if let Some(t) = &self.thetas {
            obj.insert(
                "thetas".into(),
                Value::Array(t.iter().map(vector_value).collect()),
            );
        }
        if let Some(z) = &self.z_ref {
            obj.insert(
                "z_ref".into(),
                Value::Array(
                    z.iter()
                        .map(|z| z.as_ref().map_or(Value::Null, vector_value))
                        .collect(),
                ),
            );
        }
        for (k, v) in &self.extra {
            obj.insert(k.clone(), v.clone());
        }
        Value::Object(obj)
    }

    /// Writes the file as pretty JSON.
    pub fn write(&self, path: impl AsRef<Path>) -> Result<(), ProblemError> {
        let path = path.as_ref();
        let text =
            serde_json::to_string_pretty(&self.to_value()).map_err(|e| ProblemError::Parse {
                what: "mpqp-v1".into(),
                reason: e.to_string(),
            })?;
        std::fs::write(path, text + "\n").map_err(|e| ProblemError::Io {
            path: path.display().to_string(),
            reason: e.to_string(),
        })
    }
}

/// A matrix as a JSON array of rows.
pub fn matrix_value(m: &DMatrix<f64>) -> Value {
    Value::Array(
        (0..m.nrows())
            .map(|i| Value::Array((0..m.ncols()).map(|j| number_value(m[(i, j)])).collect()))
            .collect(),
    )
}

/// A vector as a JSON array.
pub fn vector_value(v: &DVector<f64>) -> Value {
    Value::Array(v.iter().map(|x| number_value(*x)).collect())
}

fn number_value(x: f64) -> Value {
    serde_json::Number::from_f64(x).map_or(Value::Null, Value::Number)
}

/// Parses JSON, accepting the non-standard tokens `NaN`, `Infinity` and
/// `-Infinity` outside strings (they become sentinel strings that the number
/// readers turn back into non-finite values). A key that appears twice in
/// one object is an error: JSON readers disagree on which value wins.
pub fn parse_json_lenient(text: &str) -> Result<Value, ProblemError> {
    match serde_json::from_str::<Unique>(text) {
        Ok(v) => Ok(v.0),
        Err(first) => {
            if let Some(err) = duplicate_key_error(&first) {
                return Err(err);
            }
            let replaced = replace_nonfinite_tokens(text);
            match serde_json::from_str::<Unique>(&replaced) {
                Ok(v) => Ok(v.0),
                Err(second) => Err(duplicate_key_error(&second).unwrap_or(ProblemError::Parse {
                    what: "not valid JSON".into(),
                    reason: first.to_string(),
                })),
            }
        }
    }
}

/// Marks the error of a repeated key so that it can be told from syntax errors.
const DUPLICATE_KEY: &str = "duplicate key ";

fn duplicate_key_error(e: &serde_json::Error) -> Option<ProblemError> {
    let text = e.to_string();
    let rest = text.strip_prefix(DUPLICATE_KEY)?;
    let (key, place) = rest.split_once('\u{1f}')?;
    Some(ProblemError::Invalid {
        field: key.to_string(),
        reason: format!(
            "duplicate key{place} (JSON readers disagree on which value wins; keep one)"
        ),
    })
}

/// A JSON value whose objects have distinct keys.
struct Unique(Value);

impl<'de> serde::Deserialize<'de> for Unique {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        d.deserialize_any(UniqueVisitor).map(Unique)
    }
}

struct UniqueVisitor;

impl<'de> serde::de::Visitor<'de> for UniqueVisitor {
    type Value = Value;

    fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        f.write_str("a JSON value")
    }
    fn visit_bool<E>(self, v: bool) -> Result<Value, E> {
        Ok(Value::Bool(v))
    }
    fn visit_i64<E>(self, v: i64) -> Result<Value, E> {
        Ok(Value::from(v))
    }
    fn visit_u64<E>(self, v: u64) -> Result<Value, E> {
        Ok(Value::from(v))
    }
    fn visit_f64<E>(self, v: f64) -> Result<Value, E> {
        Ok(number_value(v))
    }
    fn visit_str<E>(self, v: &str) -> Result<Value, E> {
        Ok(Value::String(v.to_string()))
    }
    fn visit_string<E>(self, v: String) -> Result<Value, E> {
        Ok(Value::String(v))
    }
    fn visit_unit<E>(self) -> Result<Value, E> {
        Ok(Value::Null)
    }
    fn visit_none<E>(self) -> Result<Value, E> {
        Ok(Value::Null)
    }
    fn visit_seq<A: serde::de::SeqAccess<'de>>(self, mut seq: A) -> Result<Value, A::Error> {
        let mut items = Vec::new();
        while let Some(Unique(v)) = seq.next_element()? {
            items.push(v);
        }
        Ok(Value::Array(items))
    }
    fn visit_map<A: serde::de::MapAccess<'de>>(self, mut map: A) -> Result<Value, A::Error> {
        let mut obj = Map::new();
        while let Some(key) = map.next_key::<String>()? {
            if obj.contains_key(&key) {
                // serde_json appends " at line L column C" to the message.
                return Err(serde::de::Error::custom(format!(
                    "{DUPLICATE_KEY}{key}\u{1f}"
                )));
            }
            let Unique(v) = map.next_value()?;
            obj.insert(key, v);
        }
        Ok(Value::Object(obj))
    }
}

/// A serde message about a value of the document, with the sentinels of
/// `NaN` and the infinities named as the file wrote them.
pub fn describe_value_error(message: &str) -> String {
    let mut text = message.to_string();
    for (token, name) in [
        (NAN_TOKEN, "NaN"),
        (NEG_INF_TOKEN, "-Infinity"),
        (INF_TOKEN, "Infinity"),
    ] {
        let shown = format!("invalid type: string {token}");
        text = text.replace(&shown, &format!("{name} is not a finite number"));
        text = text.replace(token, name);
    }
    text
}

const NAN_TOKEN: &str = "\"__empc_NaN__\"";
const INF_TOKEN: &str = "\"__empc_Infinity__\"";
const NEG_INF_TOKEN: &str = "\"__empc_-Infinity__\"";

fn replace_nonfinite_tokens(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    let mut in_string = false;
    let mut escaped = false;
    let mut rest = text;
    while let Some(c) = rest.chars().next() {
        if in_string {
            out.push(c);
            if escaped {
                escaped = false;
            } else if c == '\\' {
                escaped = true;
            } else if c == '"' {
                in_string = false;
            }
            rest = &rest[c.len_utf8()..];
            continue;
        }
        if c == '"' {
            in_string = true;
        } else if rest.starts_with("-Infinity") {
            out.push_str(NEG_INF_TOKEN);
            rest = &rest["-Infinity".len()..];
            continue;
        } else if rest.starts_with("Infinity") {
            out.push_str(INF_TOKEN);
            rest = &rest["Infinity".len()..];
            continue;
        } else if rest.starts_with("NaN") {
            out.push_str(NAN_TOKEN);
            rest = &rest["NaN".len()..];
            continue;
        }
        out.push(c);
        rest = &rest[c.len_utf8()..];
    }
    out
}

fn missing(field: &str) -> ProblemError {
    ProblemError::Parse {
        what: format!("field `{field}`"),
        reason: "missing".into(),
    }
}

fn first_row_len(v: &Value) -> Option<usize> {
    v.as_array()?.first()?.as_array().map(|r| r.len())
}

fn rows_of<'a>(v: &'a Value, field: &str) -> Result<&'a Vec<Value>, ProblemError> {
    v.as_array().ok_or_else(|| {
        ProblemError::invalid(field, format!("expected an array, found {}", kind(v)))
    })
}

fn kind(v: &Value) -> &'static str {
    match v {
        Value::Null => "null",
        Value::Bool(_) => "a boolean",
        Value::Number(_) => "a number",
        Value::String(_) => "a string",
        Value::Array(_) => "an array",
        Value::Object(_) => "an object",
    }
}

/// Reads one number; `field` names it, and is only called for an error (a
/// 3000 x 3000 H has nine million entries to name).
fn number(v: &Value, field: impl FnOnce() -> String) -> Result<f64, ProblemError> {
    match v {
        Value::Number(x) => x
            .as_f64()
            .ok_or_else(|| ProblemError::invalid(field(), format!("{x} is not a double"))),
        Value::String(s) if s == &NAN_TOKEN[1..NAN_TOKEN.len() - 1] => Ok(f64::NAN),
        Value::String(s) if s == &INF_TOKEN[1..INF_TOKEN.len() - 1] => Ok(f64::INFINITY),
        Value::String(s) if s == &NEG_INF_TOKEN[1..NEG_INF_TOKEN.len() - 1] => {
            Ok(f64::NEG_INFINITY)
        }
        other => Err(ProblemError::invalid(
            field(),
            format!("expected a number, found {}", kind(other)),
        )),
    }
}

fn numbers(v: &Value, field: &str) -> Result<Vec<f64>, ProblemError> {
    rows_of(v, field)?
        .iter()
        .enumerate()
        .map(|(i, x)| number(x, || format!("{field}[{i}]")))
        .collect()
}

fn vector(obj: &Map<String, Value>, field: &str) -> Result<DVector<f64>, ProblemError> {
    let v = obj.get(field).ok_or_else(|| missing(field))?;
    Ok(DVector::from_vec(numbers(v, field)?))
}

/// Reads an array of rows. `cols` gives the column count for an empty
/// matrix (and is checked against nonempty ones by the caller's validation).
fn matrix(
    obj: &Map<String, Value>,
    field: &str,
    cols: Option<usize>,
) -> Result<DMatrix<f64>, ProblemError> {
    let v = obj.get(field).ok_or_else(|| missing(field))?;
    let rows = rows_of(v, field)?;
    if rows.is_empty() {
        return Ok(DMatrix::zeros(0, cols.unwrap_or(0)));
    }
    let mut data: Vec<Vec<f64>> = Vec::with_capacity(rows.len());
    for (i, row) in rows.iter().enumerate() {
        let r = numbers(row, &format!("{field}[{i}]"))?;
        if let Some(first) = data.first() {
            if r.len() != first.len() {
                return Err(ProblemError::DimensionMismatch {
                    field: field.into(),
                    expected: format!("{} entries in every row", first.len()),
                    got: format!("{} entries in row {i}", r.len()),
                });
            }
        }
        data.push(r);
    }
    let ncols = data[0].len();
    Ok(DMatrix::from_fn(data.len(), ncols, |i, j| data[i][j]))
}

#[cfg(test)]
mod tests {
    use super::*;

    const SMALL: &str = r#"{"format": "mpqp-v1", "name": "t", "H": [[1,0],[0,1]], "f": [0,0],
        "F": [[1],[0]], "G": [[1,0],[0,1]], "w": [1,1], "S": [[0],[0]],
        "theta_A": [[1],[-1]], "theta_b": [1,1]}"#;

    #[test]
    fn round_trip() {
        let tol = Tolerances::default();
        let file = MpqpFile::from_json_str(SMALL, &tol).unwrap();
        assert_eq!(file.problem.n(), 2);
        let again = MpqpFile::from_value(file.to_value(), &tol).unwrap();
        assert_eq!(again.problem, file.problem);
    }

    #[test]
    fn nan_token_is_named_by_field() {
        let tol = Tolerances::default();
        let text = SMALL.replace("\"f\": [0,0]", "\"f\": [0,NaN]");
        match MpqpFile::from_json_str(&text, &tol) {
            Err(ProblemError::NonFinite { field, .. }) => assert_eq!(field, "f"),
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn missing_ragged_and_unknown() {
        let tol = Tolerances::default();
        let text = SMALL.replace("\"w\": [1,1],", "");
        assert!(
            matches!(MpqpFile::from_json_str(&text, &tol), Err(ProblemError::Parse { ref what, .. }) if what.contains("`w`"))
        );
        let text = SMALL.replace("\"G\": [[1,0],[0,1]]", "\"G\": [[1,0],[0]]");
        assert!(
            matches!(MpqpFile::from_json_str(&text, &tol), Err(ProblemError::DimensionMismatch { ref field, .. }) if field == "G")
        );
        let text = SMALL.replace("\"name\": \"t\"", "\"name\": \"t\", \"Hh\": 1");
        let file = MpqpFile::from_json_str(&text, &tol).unwrap();
        assert_eq!(file.warnings.len(), 1);
        assert!(matches!(
            MpqpFile::from_json_str("{not json", &tol),
            Err(ProblemError::Parse { .. })
        ));
    }
}
