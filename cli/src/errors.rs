//! One error style for every command.
//!
//! ```text
//! error: FILE: field `X`: what is wrong (expected ..., found ...)
//! hint: the likely cause, when one is known
//! ```
//!
//! The readers here wrap the library readers of the three public formats
//! (mpqp-v1 problems and sequences, empc-partition-v1, empc-trace-v1): every
//! message names the file, unknown keys are warned about by every command
//! that reads the file, and a hint is added where the cause is guessable: a
//! file of another format (a partition where a problem is expected, ...),
//! a near-miss key name (`thetaA` for `theta_A`). Errors of backends
//! (plotters, the image encoder, the OS) are folded into one line.

use std::fmt;
use std::path::Path;

use empc::trace::{Trace, TRACE_FORMAT};
use empc::{MpqpFile, Tolerances};
use empc_regions::Partition;
use serde_json::Value;

use crate::output::{bad_input, CliError};
use crate::progress::Progress;

/// An error with a hint line: `error: {message}` then `hint: {hint}`.
#[derive(Debug)]
pub struct Hinted {
    pub message: String,
    pub hint: String,
}

impl fmt::Display for Hinted {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.message)
    }
}

impl std::error::Error for Hinted {}

/// The three file kinds a command reads, for the wrong-kind hints.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FileKind {
    Problem,
    Partition,
    Trace,
}

impl FileKind {
    fn from_format(format: &str) -> Option<Self> {
        match format {
            empc::mpqp_file::MPQP_FORMAT => Some(Self::Problem),
            empc_regions::partition::PARTITION_FORMAT => Some(Self::Partition),
            TRACE_FORMAT => Some(Self::Trace),
            _ => None,
        }
    }

    fn describe(self) -> &'static str {
        match self {
            Self::Problem => "a problem file (mpqp-v1)",
            Self::Partition => "a partition file (empc-partition-v1)",
            Self::Trace => "a homotopy trace (empc-trace-v1)",
        }
    }

    /// Where a file of this kind goes on the command line.
    fn where_it_goes(self) -> &'static str {
        match self {
            Self::Problem => "give it as FILE to info, regions, solve, verify or oass",
            Self::Partition => {
                "give it with `--partition` (verify) or as PARTITION to plot, html or locate"
            }
            Self::Trace => "give it with `--trace`",
        }
    }
}

/// Problem files above this size get a progress line while they are read.
const PROGRESS_FROM_BYTES: usize = 8_000_000;

/// Reads a problem or sequence file: one-style errors with hints, and the
/// unknown-key warnings printed on stderr.
pub fn read_problem(path: &Path, tol: &Tolerances) -> Result<MpqpFile, CliError> {
    let text = read_text(path)?;
    // Parsing and validating a large problem takes seconds (a 3000 x 3000 H
    // is 200 MB of JSON and a Cholesky factorization): say so.
    let progress = (text.len() > PROGRESS_FROM_BYTES).then(|| {
        let progress = Progress::new("read", None);
        progress.message(format!(
            "parsing and validating {} ({} MB)",
            path.display(),
            text.len() / 1_000_000
        ));
        progress
    });
    let file = MpqpFile::from_json_str(&text, tol);
    if let Some(progress) = progress {
        progress.finish();
    }
    let file = file.map_err(|e| file_error(path, &text, FileKind::Problem, &e.to_string()))?;
    warn_unknown(path, &file.warnings);
    Ok(file)
}

/// Reads a partition file, with the same errors and warnings.
pub fn read_partition(path: &Path) -> Result<Partition, CliError> {
    let text = read_text(path)?;
    let partition = Partition::from_json(&text, &Tolerances::default())
        .map_err(|e| file_error(path, &text, FileKind::Partition, &e.to_string()))?;
    warn_unknown(path, &partition.problem.warnings);
    if let Some(warning) = partition.incomplete_warning() {
        eprintln!("{warning}");
    }
    Ok(partition)
}

/// Reads a trace file, with the same errors and warnings.
pub fn read_trace(path: &Path) -> Result<Trace, CliError> {
    let text = read_text(path)?;
    let (trace, warnings) = Trace::from_json_str_with_warnings(&text)
        .map_err(|e| file_error(path, &text, FileKind::Trace, &e.to_string()))?;
    warn_unknown(path, &warnings);
    Ok(trace)
}

fn read_text(path: &Path) -> Result<String, CliError> {
    std::fs::read_to_string(path).map_err(|e| {
        bad_input(anyhow::anyhow!(
            "{}: {}",
            path.display(),
            one_line(&e.to_string())
        ))
    })
}

fn warn_unknown(path: &Path, warnings: &[String]) {
    for w in warnings {
        eprintln!("warning: {}: {w}", path.display());
    }
}

/// `FILE: message`, with a hint when the text shows a likely cause.
fn file_error(path: &Path, text: &str, expected: FileKind, message: &str) -> CliError {
    let message = format!("{}: {}", path.display(), one_line(message));
    match hint(text, expected, &message) {
        Some(hint) => bad_input(Hinted { message, hint }),
        None => bad_input(anyhow::anyhow!(message)),
    }
}

/// A likely cause: the file is of another known kind, or a missing key has
/// a near miss among the file's keys.
fn hint(text: &str, expected: FileKind, message: &str) -> Option<String> {
    let value = empc::mpqp_file::parse_json_lenient(text).ok()?;
    let obj = value.as_object()?;
    if let Some(found) = obj
        .get("format")
        .and_then(Value::as_str)
        .and_then(FileKind::from_format)
    {
        if found != expected {
            return Some(format!(
                "this is {}, not {}: {}",
                found.describe(),
                expected.describe(),
                found.where_it_goes()
            ));
        }
    }
    let missing = missing_field(message)?;
    let near = obj
        .keys()
        .filter(|k| k.as_str() != missing)
        .find(|k| is_near_miss(k, missing))?;
    Some(format!(
        "did you mean `{missing}`? the file has a key `{near}`"
    ))
}

/// The X of "field `X`: missing".
fn missing_field(message: &str) -> Option<&str> {
    let end = message.find("`: missing")?;
    let start = message[..end].rfind('`')? + 1;
    Some(&message[start..end])
}

/// Same letters up to case and `_`/`-`, or at most two edits apart for
/// names longer than two letters.
pub fn is_near_miss(candidate: &str, wanted: &str) -> bool {
    let norm = |s: &str| -> String {
        s.chars()
            .filter(|c| *c != '_' && *c != '-')
            .flat_map(char::to_lowercase)
            .collect()
    };
    let (a, b) = (norm(candidate), norm(wanted));
    a == b || (b.len() > 2 && edit_distance(&a, &b) <= 2)
}

/// Levenshtein distance (names are short).
fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut row: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut diagonal = row[0];
        row[0] = i + 1;
        for (j, cb) in b.iter().enumerate() {
            let above = row[j + 1];
            row[j + 1] = (above + 1)
                .min(row[j] + 1)
                .min(diagonal + usize::from(ca != *cb));
            diagonal = above;
        }
    }
    row[b.len()]
}

/// Folds a backend message into one line: newlines become `; ` and Rust
/// Debug dumps of OS errors (`Os { code: 2, kind: NotFound, message: "No
/// such file or directory" }`) become their message.
pub fn one_line(message: &str) -> String {
    let mut text = message.replace('\n', "; ");
    while let Some(start) = text.find("Os { code:") {
        let Some(len) = text[start..].find(" }") else {
            break;
        };
        let dump = &text[start..start + len + 2];
        let inner = dump
            .split("message: \"")
            .nth(1)
            .and_then(|m| m.split('"').next())
            .unwrap_or("operating-system error")
            .to_string();
        text.replace_range(start..start + len + 2, &inner);
    }
    // What wrapped the dump (`ImageError(IoError(...))`) says nothing more.
    for wrapper in ["ImageError(", "IoError(", "BackendError(", "DrawingError("] {
        while let Some(start) = text.find(wrapper) {
            text.replace_range(start..start + wrapper.len(), "");
            if let Some(close) = text[start..].find(')') {
                text.remove(start + close);
            }
        }
    }
    text
}

/// The one error for a problem whose QP is infeasible for every parameter of
/// its parameter set (exit 2 from every command).
pub fn empty_feasible_set(path: &Path) -> CliError {
    bad_input(Hinted {
        message: format!(
            "{}: fields `G`, `w`, `S`, `theta_A`, `theta_b`: the QP is infeasible for every theta of the parameter set (the feasible parameter set is empty)",
            path.display()
        ),
        hint: "look for contradictory rows of G (z1 <= -1 together with z1 >= 1, say); `empc info FILE` describes the sets".into(),
    })
}

/// Checks that some theta of the parameter set gives a feasible QP.
pub fn require_feasible(path: &Path, qp: &empc::Mpqp, tol: &Tolerances) -> Result<(), CliError> {
    match qp.feasible_parameter_summary(FEASIBILITY_RADIUS_CAP, tol) {
        Some(_) => Ok(()),
        None => Err(empty_feasible_set(path)),
    }
}

/// Radius cap of the feasibility LP (only emptiness is asked).
const FEASIBILITY_RADIUS_CAP: f64 = 1.0;

/// The one wording of a wrong-length parameter on the command line.
pub fn check_theta_len(
    flag: &str,
    theta: &nalgebra::DVector<f64>,
    p: usize,
) -> Result<(), CliError> {
    if theta.len() == p {
        return Ok(());
    }
    Err(bad_input(anyhow::anyhow!(
        "{flag}: wrong length (expected {}, the problem's parameter count p, found {})",
        entries(p),
        theta.len()
    )))
}

/// `1 entry`, `3 entries`.
pub fn entries(n: usize) -> String {
    plural(n, "entry", "entries")
}

/// `n` with the noun in the right number.
pub fn plural(n: usize, one: &str, many: &str) -> String {
    format!("{n} {}", if n == 1 { one } else { many })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn near_misses() {
        assert!(is_near_miss("thetaA", "theta_A"));
        assert!(is_near_miss("theta_a", "theta_A"));
        assert!(is_near_miss("thetas_b", "theta_b"));
        assert!(!is_near_miss("G", "H"));
        assert!(!is_near_miss("description", "theta_A"));
    }

    #[test]
    fn missing_field_is_found_in_the_message() {
        assert_eq!(
            missing_field("p.json: field `theta_A`: missing"),
            Some("theta_A")
        );
        assert_eq!(missing_field("p.json: field `H`: not symmetric"), None);
    }

    #[test]
    fn debug_dumps_become_one_line() {
        let text = r#"drawing failed: ImageError(IoError(Os { code: 2, kind: NotFound, message: "No such file or directory" }))"#;
        assert_eq!(one_line(text), "drawing failed: No such file or directory");
        assert_eq!(one_line("a\nb"), "a; b");
    }

    #[test]
    fn plurals() {
        assert_eq!(entries(1), "1 entry");
        assert_eq!(entries(2), "2 entries");
        assert_eq!(plural(1, "trace", "traces"), "1 trace");
    }
}
