//! What every binary does at the end: print its summary line, or its error on one line.

use std::io::Write;
use std::process::ExitCode;

use crate::distributed::Workers;

/// The result of a binary's work: a summary line for stdout, or an error for stderr.
pub type Outcome = Result<String, Box<dyn std::error::Error>>;

/// Prints the summary (if any) or `error: …`, and gives the exit code. A stdout closed early
/// (piped into `head`) is an error like any other, not a panic.
pub fn finish(outcome: Outcome) -> ExitCode {
    match outcome.and_then(|summary| Ok(print_line(&summary)?)) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

/// `finish` for one of several workers: an error names the worker and ends the whole job (the
/// others would wait for it forever), leaving the files as the last atomic write left them.
pub fn finish_together(outcome: Outcome, workers: &dyn Workers) -> ExitCode {
    match outcome {
        Err(e) if workers.count() > 1 => {
            eprintln!("error on worker {} of {}: {e}", workers.rank(), workers.count());
            workers.abort(1)
        }
        outcome => finish(outcome),
    }
}

/// Writes `line` and a newline to stdout (nothing for an empty line): unlike `println!`, a
/// closed stdout gives an error.
pub fn print_line(line: &str) -> std::io::Result<()> {
    if line.is_empty() {
        return Ok(());
    }
    writeln!(std::io::stdout().lock(), "{line}")
}
