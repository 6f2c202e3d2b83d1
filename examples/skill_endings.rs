//! How a trained skill's episodes end, one line per episode, for reading what a recipe has
//! still to fix: the ending (success, the failure's words, the time limit), the steps, the
//! return, and where the robot stood at the end: its geodesic distance to the goal (navigation's
//! region or point) and its angle to the target, the hand's distance to the target and to rest.
//!
//! ```sh
//! cargo run --release --example skill_endings -- configs/skills/navigate_region.toml checkpoints/recipe/baseline/navigate_region/seed0/checkpoint.safetensors 50
//! ```
//!
//! The policy acts with its most likely action on the skill config's own episodes, from seeds
//! 0, 1, …: the starts of `run-oracle` with the same seeds, not the held-out evaluation's.
//! `--sample` draws its actions as training does; `--train-split` takes the starts from the
//! train split beside the config's episodes (where training and held-out success part, the two
//! tell the policy's mean action from the scenes it has not seen).

use std::path::Path;
use std::process::ExitCode;

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use m3::rl::act::Acting;
use m3::rl::checkpoint::load_policy;
use m3::task::state::Distances;
use m3::task::{EnvConfig, RearrangeEnv};

fn run() -> Result<(), Box<dyn std::error::Error>> {
    let (flags, args): (Vec<String>, Vec<String>) = std::env::args().skip(1).partition(|a| a.starts_with("--"));
    let (Some(config), Some(checkpoint)) = (args.first(), args.get(1)) else {
        return Err("usage: skill_endings SKILL_CONFIG CHECKPOINT [EPISODES] [--sample] [--train-split]".into());
    };
    let episodes: u64 = args.get(2).map_or(Ok(20), |n| n.parse())?;
    let mut skill = EnvConfig::from_file(Path::new(config))?;
    let (policy, observation) = load_policy(Path::new(checkpoint), Path::new(config), &skill, false, "pass the skill config it was trained for")?;
    skill.observation = observation;
    if flags.iter().any(|f| f == "--train-split") {
        skill.episodes = skill.episodes.with_file_name("train.jsonl.gz");
    }
    // Sampled actions, as training acts, instead of the most likely one, as evaluations do.
    let mut sampling = flags.iter().any(|f| f == "--sample").then(|| ChaCha8Rng::seed_from_u64(0));
    if let Some(unknown) = flags.iter().find(|f| !["--sample", "--train-split"].contains(&f.as_str())) {
        return Err(format!("unknown flag {unknown}").into());
    }
    let mut env = RearrangeEnv::new(skill)?;
    println!("seed,ending,steps,return,geodesic_m,angle_rad,ee_to_target_m,ee_to_rest_m");
    let mut successes = 0;
    for seed in 0..episodes {
        let mut observation = env.reset(Some(seed))?;
        let mut acting = Acting::new(&policy, 1);
        let mut total = 0.0;
        let result = loop {
            let inputs = acting.inputs(std::slice::from_ref(&observation));
            let action = acting.decide(&policy, &inputs, sampling.as_mut())?.actions.remove(0);
            let result = env.step(&action)?;
            total += result.reward;
            if result.terminated || result.truncated {
                break result;
            }
            observation = result.observation;
        };
        let s = env.state().expect("an episode ran");
        let d = Distances::of(s);
        let ending = if result.info.success { "success" } else { result.info.failure.unwrap_or("time limit") };
        successes += usize::from(result.info.success);
        println!("{seed},{ending},{},{total:.3},{:.3},{:.3},{:.3},{:.3}", s.steps, d.geodesic, d.angle, d.ee_to_target, d.ee_to_rest);
    }
    eprintln!("{successes} of {episodes} succeeded");
    Ok(())
}

fn main() -> ExitCode {
    match run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("skill_endings: {e}");
            ExitCode::FAILURE
        }
    }
}
