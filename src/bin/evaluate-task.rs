//! Evaluates a method on a task's episodes by chaining its skills along the task plan, and
//! reports each stage's progressive completion rate (mean and standard error over episodes).

use std::path::PathBuf;
use std::process::ExitCode;

use clap::Parser;
use indicatif::ProgressBar;
use m3::chain::{Method, run_episode, stages};
use m3::episode::{Split, Task, read_episodes, split_path};

#[derive(Parser, Debug)]
#[command(about = "Chain a method's skills along a HAB task's plan and report progressive completion")]
struct Args {
    #[arg(long, value_enum, default_value_t = Task::TidyHouse)]
    task: Task,
    /// Method config (TOML).
    #[arg(long, default_value = "configs/methods/oracle.toml")]
    method: PathBuf,
    #[arg(long, value_enum, default_value_t = Split::CrossConfiguration)]
    split: Split,
    /// How many of the split's episodes (from the first).
    #[arg(long, default_value_t = 5)]
    episodes: usize,
    /// Write every episode's result and the table as JSON here (atomically).
    #[arg(long)]
    json: Option<PathBuf>,
}

fn run(args: &Args) -> m3::cli::Outcome {
    let method = Method::from_file(&args.method)?;
    let path = split_path(std::path::Path::new("episodes"), args.task, args.split);
    let episodes = read_episodes(&path)?;
    let episodes = &episodes[..args.episodes.min(episodes.len())];
    let bar = ProgressBar::new(episodes.len() as u64);
    let mut results = Vec::new();
    for episode in episodes {
        results.push(run_episode(episode, &method)?);
        bar.inc(1);
    }
    bar.finish_and_clear();
    let names: Vec<String> = stages(args.task).into_iter().map(|s| s.name).collect();
    let n = results.len().max(1) as f64;
    let mut table = format!("| stage | completion ({} episodes, {}) | standard error |\n|---|---|---|\n", results.len(), method.name);
    let mut rates = Vec::new();
    for (i, name) in names.iter().enumerate() {
        let p = results.iter().filter(|r| r.stages_completed > i).count() as f64 / n;
        let se = (p * (1.0 - p) / n).sqrt();
        rates.push(serde_json::json!({ "stage": name, "completion": p, "standard_error": se }));
        table.push_str(&format!("| {name} | {:.1}% | {:.1}% |\n", 100.0 * p, 100.0 * se));
    }
    if let Some(json) = &args.json {
        let report = serde_json::json!({ "task": args.task, "split": args.split, "method": method.name, "stages": rates, "episodes": results });
        m3::io::write_atomic(json, serde_json::to_string_pretty(&report).expect("plain data serializes").as_bytes())?;
    }
    Ok(table.trim_end().to_string())
}

fn main() -> ExitCode {
    m3::cli::finish(run(&Args::parse()))
}
