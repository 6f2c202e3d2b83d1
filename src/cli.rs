//! What every binary does at the end: print its summary line, or its error on one line.

use std::process::ExitCode;

/// The result of a binary's work: a summary line for stdout, or an error for stderr.
pub type Outcome = Result<String, Box<dyn std::error::Error>>;

/// Prints the summary (if any) or `error: …`, and gives the exit code.
pub fn finish(outcome: Outcome) -> ExitCode {
    match outcome {
        Ok(summary) => {
            if !summary.is_empty() {
                println!("{summary}");
            }
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}
