//! Draws a training run's learning curve (DIR/learning_curve.png from DIR/log.csv), e.g. of a
//! run still in progress; `train-skill` draws it itself when a run finishes. With `--out`,
//! several runs together in one picture, one line per run (recipe arms, seeds).

use std::path::PathBuf;
use std::process::ExitCode;

use clap::Parser;

#[derive(Parser, Debug)]
#[command(about = "Draw a training run's learning curve (success rate and return against steps) from its log.csv, or several runs' together")]
struct Args {
    /// The runs' output directories (train-skill --out); several need --out.
    #[arg(required = true)]
    dirs: Vec<PathBuf>,
    /// Draw the runs together into this PNG, each line named by its directory (without it, the
    /// one run's DIR/learning_curve.png).
    #[arg(long)]
    out: Option<PathBuf>,
    /// The chart's title (default: the directory, or "training runs").
    #[arg(long)]
    title: Option<String>,
}

fn run(args: &Args) -> m3::cli::Outcome {
    match (&args.out, args.dirs.as_slice()) {
        (None, [dir]) => {
            let title = args.title.clone().unwrap_or_else(|| dir.display().to_string());
            let path = m3::rl::log::plot_learning_curve(dir, &title)?;
            Ok(format!("wrote {}", path.display()))
        }
        (None, _) => Err("several runs are drawn together: name the picture with --out".into()),
        (Some(out), dirs) => {
            let runs: Vec<(String, &std::path::Path)> = dirs.iter().map(|d| (d.display().to_string(), d.as_path())).collect();
            let title = args.title.clone().unwrap_or_else(|| "training runs".into());
            m3::rl::log::plot_runs_together(&runs, out, &title)?;
            Ok(format!("wrote {}", out.display()))
        }
    }
}

fn main() -> ExitCode {
    m3::cli::finish(run(&Args::parse()))
}
