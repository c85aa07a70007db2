//! Exit codes and error reporting shared by all subcommands.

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
    /// Prints the error as one line plus its causes and returns the exit code.
    pub fn report(self) -> ExitCode {
        let (err, code) = match self {
            CliError::BadInput(e) => (e, EXIT_BAD_INPUT),
            CliError::Failed(e) => (e, EXIT_CHECK_FAILED),
        };
        eprintln!("error: {err}");
        for cause in err.chain().skip(1) {
            eprintln!("  caused by: {cause}");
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
