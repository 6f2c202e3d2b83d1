//! Draws a training run's learning curve (DIR/learning_curve.png from DIR/log.csv), e.g. of a
//! run still in progress; `train-skill` draws it itself when a run finishes.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::Parser;

#[derive(Parser, Debug)]
#[command(about = "Draw a training run's learning curve (success rate and return against steps) from its log.csv")]
struct Args {
    /// The run's output directory (train-skill --out).
    dir: PathBuf,
    /// The chart's title (default: the directory).
    #[arg(long)]
    title: Option<String>,
}

fn run(args: &Args) -> m3::cli::Outcome {
    let title = args.title.clone().unwrap_or_else(|| args.dir.display().to_string());
    let path = m3::rl::log::plot_learning_curve(&args.dir, &title)?;
    Ok(format!("wrote {}", path.display()))
}

fn main() -> ExitCode {
    m3::cli::finish(run(&Args::parse()))
}
