//! Exit codes and error reporting shared by all subcommands.
//!
//! One rule for every command (docs/cli.md has the table): 0 success, 1 a
//! check or a result failed (a verification, an infeasible or interrupted
//! path, a disagreement with a reference, an output that could not be
//! written), 2 bad input or usage (a file that does not parse or validate, a
//! flag out of range, a problem that is infeasible for every parameter).

use std::process::ExitCode;

/// Exit code for bad input (unreadable file, invalid problem, bad argument).
pub const EXIT_BAD_INPUT: u8 = 2;
/// Exit code for a check that failed (verification).
pub const EXIT_CHECK_FAILED: u8 = 1;

/// An error that ends a subcommand, with the exit code it maps to.
#[derive(Debug)]
pub enum CliError {
    /// The user's input is at fault: exit code 2.
    BadInput(anyhow::Error),
    /// Something else failed (writing an output file, say): exit code 1.
    Failed(anyhow::Error),
}

impl CliError {
    /// Prints the error in the one style of `crate::errors` (`error:` and
    /// the message with its causes on one line, then a `hint:` line where a
    /// cause is guessed) and returns the exit code.
    pub fn report(self) -> ExitCode {
        let (err, code) = match self {
            CliError::BadInput(e) => (e, EXIT_BAD_INPUT),
            CliError::Failed(e) => (e, EXIT_CHECK_FAILED),
        };
        eprintln!("error: {}", crate::errors::one_line(&format!("{err:#}")));
        if let Some(hinted) = err
            .chain()
            .find_map(|e| e.downcast_ref::<crate::errors::Hinted>())
        {
            eprintln!("hint: {}", hinted.hint);
        }
        ExitCode::from(code)
    }
}

/// Maps a library error on user input to exit code 2.
pub fn bad_input<E: Into<anyhow::Error>>(e: E) -> CliError {
    CliError::BadInput(e.into())
}

/// Maps any other error to exit code 1.
pub fn failed<E: Into<anyhow::Error>>(e: E) -> CliError {
    CliError::Failed(e.into())
}

/// Parses `a,b,c` into numbers, naming the flag on error.
#[allow(dead_code)] // used by the subcommands that take --theta
pub fn parse_vector(flag: &str, text: &str) -> Result<nalgebra::DVector<f64>, CliError> {
    let values: Result<Vec<f64>, _> = text.split(',').map(|s| s.trim().parse::<f64>()).collect();
    match values {
        Ok(v) if v.iter().all(|x| x.is_finite()) => Ok(nalgebra::DVector::from_vec(v)),
        _ => Err(CliError::BadInput(anyhow::anyhow!(
            "{flag}: expected comma-separated finite numbers, got `{text}`"
        ))),
    }
}

/// Prints a serializable value as pretty JSON on stdout.
pub fn print_json<T: serde::Serialize>(value: &T) -> Result<(), CliError> {
    let text = serde_json::to_string_pretty(value).map_err(failed)?;
    println!("{text}");
    Ok(())
}

/// A clap value parser for a count in `MIN..=MAX`: `--paths
/// 18446744073709551615` is refused by the parser (exit 2) instead of
/// reaching an allocation.
pub fn bounded<const MIN: usize, const MAX: usize>(text: &str) -> Result<usize, String> {
    let value: usize = text
        .trim()
        .parse()
        .map_err(|_| format!("expected a whole number in {MIN}..={MAX}, found `{text}`"))?;
    if (MIN..=MAX).contains(&value) {
        Ok(value)
    } else {
        Err(format!("{value} is outside {MIN}..={MAX}"))
    }
}

/// A clap value parser for a finite number above zero.
pub fn positive_finite(text: &str) -> Result<f64, String> {
    match text.trim().parse::<f64>() {
        Ok(v) if v.is_finite() && v > 0.0 => Ok(v),
        _ => Err(format!("expected a finite number above 0, found `{text}`")),
    }
}

/// A clap value parser for a finite number at or above zero.
pub fn nonnegative_finite(text: &str) -> Result<f64, String> {
    match text.trim().parse::<f64>() {
        Ok(v) if v.is_finite() && v >= 0.0 => Ok(v),
        _ => Err(format!(
            "expected a finite number at or above 0, found `{text}`"
        )),
    }
}

/// Largest `--threads` of any command (more threads than this only add
/// overhead, and a million of them would never start).
pub const MAX_THREADS: usize = 256;
/// Largest `--grid` (points per parameter of the feasible-set measurement).
pub const MAX_GRID: usize = 201;
/// Largest prediction horizon of the built-in traffic2d example (the
/// partition grows fast with it).
pub const MAX_HORIZON: usize = 20;

/// A number as people read it: six significant digits, plain notation for
/// magnitudes in [1e-4, 1e6) and scientific otherwise, no trailing zeros
/// (`12.5`, `-0.000312`, `3.2e-9`, `0`).
pub fn format_number(x: f64) -> String {
    if x == 0.0 || !x.is_finite() {
        return if x == 0.0 { "0".into() } else { x.to_string() };
    }
    let magnitude = x.abs();
    if !(1e-4..1e6).contains(&magnitude) {
        let text = format!("{x:.5e}");
        let (mantissa, exponent) = text.split_once('e').unwrap_or((&text, "0"));
        return format!("{}e{exponent}", trim_zeros(mantissa));
    }
    let digits = (5 - magnitude.log10().floor() as i32).max(0) as usize;
    trim_zeros(&format!("{x:.digits$}")).to_string()
}

fn trim_zeros(text: &str) -> &str {
    if text.contains('.') {
        text.trim_end_matches('0').trim_end_matches('.')
    } else {
        text
    }
}

/// A vector as `[a, b, c]` with [`format_number`].
pub fn format_numbers<'a>(values: impl IntoIterator<Item = &'a f64>) -> String {
    let parts: Vec<String> = values.into_iter().map(|v| format_number(*v)).collect();
    format!("[{}]", parts.join(", "))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_read_well() {
        assert_eq!(format_number(0.0), "0");
        assert_eq!(format_number(12.5), "12.5");
        assert_eq!(format_number(-0.000312), "-0.000312");
        assert_eq!(format_number(3.2e-9), "3.2e-9");
        assert_eq!(format_number(1.0 / 3.0), "0.333333");
        assert_eq!(format_number(123456.789), "123457");
        assert_eq!(format_number(2.5e7), "2.5e7");
        assert_eq!(format_numbers(&[1.0, 2.25]), "[1, 2.25]");
    }

    #[test]
    fn bounded_values() {
        assert_eq!(bounded::<1, 10>("3"), Ok(3));
        assert!(bounded::<1, 10>("0").is_err());
        assert!(bounded::<1, 10>("18446744073709551616").is_err());
        assert!(bounded::<1, 10>("-1").is_err());
        assert!(positive_finite("inf").is_err());
        assert!(nonnegative_finite("NaN").is_err());
    }
}
