//! What every binary does at the start (count the cores once) and at the end (print its
//! summary line, or its error on one line).

use std::io::Write;
use std::process::ExitCode;

use crate::distributed::Workers;

/// Candle asks for its thread count on every matrix product, and without `RAYON_NUM_THREADS`
/// it counts the physical cores by reading the whole of /proc/cpuinfo each time
/// (`num_cpus::get_physical`): about 5% of an evaluation's time here, where every control step
/// runs a policy of small products one at a time, and more on a machine with more cores. This
/// sets the variable once, to the count candle would have read, after building rayon's global
/// pool at its own default size (all logical cores, which the variable would otherwise change),
/// so every thread count, and every result, stays what it was. A variable the user set is left
/// alone. Call it first in `main`, before any other thread starts.
pub fn count_cores_once() {
    if std::env::var_os("RAYON_NUM_THREADS").is_some() {
        return;
    }
    let candle_threads = candle_core::utils::get_num_threads();
    // Fails only if the pool exists already, and then its size is settled anyway.
    let _ = rayon::ThreadPoolBuilder::new().build_global();
    // SAFETY: called first in `main`, while this is the only thread reading the environment.
    unsafe { std::env::set_var("RAYON_NUM_THREADS", candle_threads.to_string()) };
}

/// The whole `main` of a binary that may run as one of several MPI workers: counts the cores
/// once, parses its arguments, joins the job (or runs alone) and finishes with `run`'s outcome.
pub fn main_of_worker<Args: clap::Parser>(run: impl FnOnce(&Args, &dyn Workers) -> Outcome) -> ExitCode {
    count_cores_once();
    let args = Args::parse();
    match crate::distributed::launch() {
        Ok(workers) => finish_together(run(&args, workers.as_ref()), workers.as_ref()),
        Err(e) => finish(Err(e.into())),
    }
}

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
