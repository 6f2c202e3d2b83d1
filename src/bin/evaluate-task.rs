//! Evaluates methods on a task's episodes by chaining their skills along the task plan, and
//! reports each stage's progressive completion rate (mean and standard error over episodes) as a
//! Markdown table, a JSON file and a plot like the paper's (one line per method).

use std::path::PathBuf;
use std::process::ExitCode;

use clap::Parser;
use indicatif::{ProgressBar, ProgressStyle};
use m3::chain::{Method, run_episode, stages};
use m3::episode::{Split, Task, read_episodes, split_path};
use m3::plot::{Chart, Series, line_chart};

#[derive(Parser, Debug)]
#[command(about = "Chain methods' skills along a HAB task's plan and report progressive completion")]
struct Args {
    #[arg(long, value_enum, default_value_t = Task::TidyHouse)]
    task: Task,
    /// Method config (TOML); repeat to compare methods on the same episodes.
    #[arg(long, default_values = ["configs/methods/oracle.toml"])]
    method: Vec<PathBuf>,
    #[arg(long, value_enum, default_value_t = Split::CrossConfiguration)]
    split: Split,
    /// How many of the split's episodes (from the first).
    #[arg(long, default_value_t = 5)]
    episodes: usize,
    /// Directory of the report: TASK_SPLIT.md (the table), .json (every stage's rate and every
    /// episode's steps) and .png (completion per stage, one line per method), written atomically.
    #[arg(long, default_value = "out/evaluation")]
    out: PathBuf,
}

fn run(args: &Args) -> m3::cli::Outcome {
    // Every method loads (and every checkpoint is checked) before anything runs.
    let methods = args.method.iter().map(|p| Method::from_file(p)).collect::<Result<Vec<_>, _>>()?;
    let path = split_path(std::path::Path::new("episodes"), args.task, args.split);
    let episodes = read_episodes(&path)?;
    let episodes = &episodes[..args.episodes.min(episodes.len())];
    let names: Vec<String> = stages(args.task).into_iter().map(|s| s.name).collect();
    let bar = ProgressBar::new((episodes.len() * methods.len()) as u64);
    bar.set_style(ProgressStyle::with_template("{bar:30} {pos}/{len} episodes {elapsed_precise} (eta {eta}) {msg}").expect("a valid template"));
    let mut table = format!("| stage | {} |\n|---|{}\n", methods.iter().map(|m| format!("{} ({} episodes)", m.name, episodes.len())).collect::<Vec<_>>().join(" | "), "---|".repeat(methods.len()));
    let mut rows = vec![String::new(); names.len()];
    let mut report = Vec::new();
    let mut series = Vec::new();
    for method in &methods {
        bar.set_message(method.name.clone());
        let mut results = Vec::new();
        for episode in episodes {
            results.push(run_episode(episode, method)?);
            bar.inc(1);
        }
        let n = results.len().max(1) as f64;
        let mut rates = Vec::new();
        let mut points = Vec::new();
        for (i, name) in names.iter().enumerate() {
            let p = results.iter().filter(|r| r.stages_completed > i).count() as f64 / n;
            let se = (p * (1.0 - p) / n).sqrt();
            rates.push(serde_json::json!({ "stage": name, "completion": p, "standard_error": se }));
            rows[i].push_str(&format!(" {:.1}% ± {:.1} |", 100.0 * p, 100.0 * se));
            points.push((i as f64, 100.0 * p));
        }
        report.push(serde_json::json!({ "method": method.name, "stages": rates, "episodes": results }));
        series.push(Series { name: method.name.clone(), points });
    }
    bar.finish_and_clear();
    for (name, row) in names.iter().zip(&rows) {
        table.push_str(&format!("| {name} |{row}\n"));
    }
    let stem = format!("{}_{}", args.task.name(), args.split.name());
    let json = serde_json::json!({ "task": args.task, "split": args.split, "episodes": episodes.len(), "methods": report });
    m3::io::write_atomic(&args.out.join(format!("{stem}.json")), serde_json::to_string_pretty(&json).expect("plain data serializes").as_bytes())?;
    m3::io::write_atomic(&args.out.join(format!("{stem}.md")), table.as_bytes())?;
    let title = format!("{} ({}, {} episodes)", args.task.name(), args.split.name(), episodes.len());
    let chart = Chart { title: &title, x_label: "", y_label: "progressive completion (%)", y_range: (0.0, 100.0), x_names: Some(&names) };
    line_chart(&args.out.join(format!("{stem}.png")), &chart, &series)?;
    Ok(format!("{}\nwritten to {}/{stem}.{{md,json,png}}", table.trim_end(), args.out.display()))
}

fn main() -> ExitCode {
    m3::cli::finish(run(&Args::parse()))
}
