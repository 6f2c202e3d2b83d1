//! Generates Home Assistant Benchmark episodes: a split of a task, written atomically as
//! gzipped JSON Lines under `--out/<task>/<split>.jsonl.gz`.

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

use clap::Parser;
use indicatif::{ProgressBar, ProgressStyle};
use m3::episode::split::generate;
use m3::episode::{DEFAULT_SEED, Split, Task, split_path, write_episodes};

#[derive(Parser, Debug)]
#[command(about = "Generate HAB episodes (TidyHouse, PrepareGroceries, SetTable) for the train, cross-configuration and cross-layout splits")]
struct Args {
    /// Task to generate (all three if omitted).
    #[arg(long, value_enum)]
    task: Option<Task>,
    /// Split to generate (the two evaluation splits if omitted; train has 6400 episodes).
    #[arg(long, value_enum)]
    split: Option<Split>,
    /// Seed of the split: the same seed gives byte-identical files.
    #[arg(long, default_value_t = DEFAULT_SEED)]
    seed: u64,
    /// Generate only the first N episodes of the split (for a quick look).
    #[arg(long)]
    count: Option<usize>,
    /// Root directory of the episode files.
    #[arg(long, default_value = "episodes")]
    out: PathBuf,
}

fn run(args: &Args) -> m3::cli::Outcome {
    let tasks = args.task.map_or(Task::ALL.to_vec(), |t| vec![t]);
    let splits = args.split.map_or(vec![Split::CrossConfiguration, Split::CrossLayout], |s| vec![s]);
    for &task in &tasks {
        for &split in &splits {
            let count = args.count.unwrap_or(split.episode_count()).min(split.episode_count());
            let bar = ProgressBar::new(count as u64).with_style(
                ProgressStyle::with_template("{msg:40} [{bar:30}] {pos}/{len} episodes, {elapsed} (eta {eta})")
                    .expect("a valid template")
                    .progress_chars("=> "),
            );
            bar.set_message(format!("{} / {}", task.name(), split.name()));
            let start = Instant::now();
            let (episodes, stats) = generate(task, split, args.seed, 0..count, &|| bar.inc(1))?;
            let path = split_path(&args.out, task, split);
            write_episodes(&path, &episodes)?;
            bar.finish_and_clear();
            let (sampled, rejected) = stats.receptacles.values().fold((0, 0), |(s, r), &(a, b)| (s + a, r + b));
            m3::cli::print_line(&format!(
                "{} / {}: {} episodes in {:.1} s ({} settling runs, {} diverged; {} placements simulated, {:.1}% rejected after settling, {} refused before) -> {}",
                task.name(), split.name(), episodes.len(), start.elapsed().as_secs_f64(), stats.settle_rounds, stats.diverged,
                sampled, 100.0 * rejected as f64 / sampled.max(1) as f64, stats.refused.values().sum::<usize>(), path.display()
            ))?;
            for (receptacle, (s, r)) in &stats.receptacles {
                m3::cli::print_line(&format!("    {receptacle:20} {s:5} simulated, {r:4} rejected ({:.1}%), {:4} refused", 100.0 * *r as f64 / (*s).max(1) as f64, stats.refused.get(receptacle).unwrap_or(&0)))?;
            }
        }
    }
    Ok(String::new())
}

fn main() -> ExitCode {
    m3::cli::finish(run(&Args::parse()))
}
