//! Runs a subtask's scripted oracle on sampled initial states and reports how often it
//! succeeds: the proof that the subtask can be done and its success check fires.

use std::collections::BTreeMap;
use std::path::PathBuf;
use std::process::ExitCode;

use clap::Parser;
use indicatif::ProgressBar;
use m3::oracle::Oracle;
use m3::task::{EnvConfig, RearrangeEnv};

#[derive(Parser, Debug)]
#[command(about = "Run the oracle of a skill config on sampled initial states and report its success rate")]
struct Args {
    /// Skill config (TOML).
    #[arg(default_value = "configs/skills/pick_mobile.toml")]
    config: PathBuf,
    /// Number of initial states.
    #[arg(long, default_value_t = 100)]
    runs: usize,
    /// Seed of the first initial state (run i uses seed + i).
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Also print each run's seed, ending and steps, one line per run.
    #[arg(long)]
    list: bool,
}

fn run(args: &Args) -> m3::cli::Outcome {
    let config = EnvConfig::from_file(&args.config)?;
    let fresh_oracle = Oracle::for_config(&config);
    let mut env = RearrangeEnv::new(config)?;
    let bar = ProgressBar::new(args.runs as u64);
    let (mut successes, mut steps) = (0, 0);
    let mut endings: BTreeMap<String, usize> = BTreeMap::new();
    for i in 0..args.runs {
        env.reset(Some(args.seed + i as u64))?;
        let mut oracle = fresh_oracle.clone();
        loop {
            let action = oracle.act(env.state().expect("reset made a state"));
            let result = env.step(&action)?;
            if result.terminated || result.truncated {
                steps += env.state().map_or(0, |s| s.steps);
                let ending = match (result.info.success, result.info.failure) {
                    (true, _) => "success".to_string(),
                    (false, Some(failure)) => failure.to_string(),
                    (false, None) => "time limit".to_string(),
                };
                if args.list {
                    bar.suspend(|| m3::cli::print_line(&format!("seed {} {ending} {}", args.seed + i as u64, env.state().map_or(0, |s| s.steps))))?;
                }
                successes += usize::from(result.info.success);
                *endings.entry(ending).or_default() += 1;
                break;
            }
        }
        bar.inc(1);
    }
    bar.finish_and_clear();
    let endings: Vec<String> = endings.iter().map(|(k, v)| format!("{k} {v}")).collect();
    Ok(format!(
        "{}: oracle succeeded in {successes}/{} runs ({:.0}%), {:.0} steps on average; endings: {}",
        args.config.display(), args.runs, 100.0 * successes as f64 / args.runs as f64,
        steps as f64 / args.runs as f64, endings.join(", ")
    ))
}

fn main() -> ExitCode {
    m3::cli::finish(run(&Args::parse()))
}
