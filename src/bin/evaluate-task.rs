//! Evaluates methods on a task's episodes by chaining their skills along the task plan, and
//! reports each stage's progressive completion rate (mean and standard error over the runs:
//! training seeds × evaluation seeds) as a Markdown table, a JSON file and a plot like the
//! paper's (one line per method). Built with the `mpi` feature and started by `mpirun -np N`,
//! its N processes share the episodes and rank 0 writes the same report.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::Parser;
use indicatif::{ProgressBar, ProgressStyle};
use m3::chain::journal::Journal;
use m3::chain::evaluate::evaluate_together;
use m3::chain::runner::run_episode_watched;
use m3::chain::video::Recorder;
use m3::chain::Method;
use m3::distributed::{Workers, threads_per_worker};
use m3::episode::{Split, Task, read_episodes, split_path};
use m3::rundir::{Claim, RunLock};

#[derive(Parser, Debug)]
#[command(
    about = "Chain methods' skills along a HAB task's plan and report progressive completion",
    after_help = "With the mpi feature, `mpirun -np N evaluate-task ...` shares the episodes among N processes (docs/distributed.md)."
)]
struct Args {
    #[arg(long, value_enum, default_value_t = Task::TidyHouse)]
    task: Task,
    /// Method config (TOML); repeat to compare methods on the same episodes. A method whose
    /// config lists training seeds runs once per seed.
    #[arg(long, default_values = ["configs/methods/oracle.toml"])]
    method: Vec<PathBuf>,
    #[arg(long, value_enum, default_value_t = Split::CrossConfiguration)]
    split: Split,
    /// How many of the split's episodes (from the first).
    #[arg(long, default_value_t = 5, value_parser = clap::value_parser!(u64).range(1..))]
    episodes: u64,
    /// Only these training seeds of the methods' checkpoints, comma-separated (default: every
    /// seed each method config lists; a method without checkpoints runs once either way).
    #[arg(long, value_delimiter = ',')]
    training_seeds: Option<Vec<u64>>,
    /// Evaluation seeds, comma-separated: each draws the robot's start in every episode (the
    /// paper: 3, each with every training seed).
    #[arg(long, value_delimiter = ',', default_values_t = [0u64])]
    seeds: Vec<u64>,
    /// Directory of the report: TASK_SPLIT.md (the stage table, and how each kind of skill's
    /// runs ended), .json (every stage's rate, every run and episode) and .png (completion per
    /// stage, one line per method), written atomically.
    #[arg(long, default_value = "out/evaluation")]
    out: PathBuf,
    /// Episodes run at a time, each on its own thread (default: every core, shared among the
    /// processes on this machine under mpirun). The report does not depend on it.
    #[arg(long)]
    threads: Option<usize>,
    /// Journal each episode run's result in OUT/journal as it ends and take the runs already
    /// journaled there, so an evaluation stopped midway goes on where it stopped (the journal
    /// goes once the report is written).
    #[arg(long)]
    resume: bool,
    /// Also film the first episode of the first method (its first training and evaluation
    /// seeds) as a GIF here: third-person RGB beside head depth.
    #[arg(long)]
    video: Option<PathBuf>,
    /// Control steps between video frames (30 per second of the episode).
    #[arg(long, default_value_t = 8)]
    video_every: usize,
    /// At most this many frames (the video stops there; the episode runs on).
    #[arg(long, default_value_t = 300)]
    video_frames: usize,
}

fn run(args: &Args, workers: &dyn Workers) -> m3::cli::Outcome {
    // The report's directory is claimed (and so known to be writable) before anything runs; its
    // older reports are replaced.
    let _lock = if workers.is_leader() { Some(RunLock::claim(&args.out, Claim::Overwrite, &[])?) } else { None };
    // Every method loads (and every checkpoint is checked) before anything runs.
    let methods = args.method.iter().map(|p| Method::for_task(p, args.task, args.training_seeds.as_deref())).collect::<Result<Vec<_>, _>>()?;
    let path = split_path(std::path::Path::new("episodes"), args.task, args.split);
    let episodes = read_episodes(&path)?;
    let episodes = &episodes[..(args.episodes as usize).min(episodes.len())];
    let total: usize = methods.iter().map(|m| m.len() * args.seeds.len() * episodes.len()).sum();
    // The leader's bar counts its share of the episodes.
    let share = (total + workers.count() - 1 - workers.rank()) / workers.count();
    let bar = if workers.is_leader() { ProgressBar::new(share as u64) } else { ProgressBar::hidden() };
    bar.set_style(ProgressStyle::with_template("{bar:30} {pos}/{len} episodes {elapsed_precise} (eta {eta}) {msg}").expect("a valid template"));
    let threads = threads_per_worker(args.threads, workers);
    let journal = args.resume.then(|| args.out.join("journal"));
    let report = evaluate_together(args.task, args.split, &methods, episodes, &args.seeds, workers, threads, journal.as_deref(), |method, left| {
        bar.set_message(method.to_string());
        bar.inc(1);
        bar.set_length(bar.position() + left as u64);
    })?;
    bar.finish_and_clear();
    let Some(report) = report else { return Ok(String::new()) };
    let stem = report.write(&args.out)?;
    if let Some(journal) = &journal {
        Journal::remove(journal, args.task, args.split)?;
    }
    let mut filmed = String::new();
    if let (Some(path), Some(method), Some(episode)) = (&args.video, methods.first().and_then(|m| m.first()), episodes.first()) {
        let mut recorder = Recorder::new(args.video_every, args.video_frames);
        run_episode_watched(episode, method, args.seeds[0], &mut |state| recorder.watch(state))?;
        recorder.write_gif(path)?;
        filmed = format!("; {} frames of episode {} filmed to {}", recorder.frames(), episode.episode_id, path.display());
    }
    Ok(format!("{}\nwritten to {}.{{md,json,png}}{filmed}", report.table().trim_end(), stem.display()))
}

fn main() -> ExitCode {
    m3::cli::main_of_worker(run)
}
