//! A skill environment on a fixed action sequence, for the Python package's tests and benchmark:
//!
//! ```sh
//! cargo run --release --example fixed_actions -- trace CONFIG SEED STEPS [TRAIN_CONFIG]
//! cargo run --release --example fixed_actions -- rate CONFIG TRAIN_CONFIG NUM_ENVS THREADS STEPS
//! ```
//!
//! `trace` runs one episode from SEED, one JSON line per step with the reward's bits, what
//! python/tests/test_env.py compares the Python environment with to the last bit. `rate` times a
//! `VectorEnv` of NUM_ENVS on THREADS threads from seed 0 (steps per second) and the median
//! `RearrangeEnv::step` over STEPS (µs), as scripts/bench-python.py times the Python side: one JSON line.
//!
//! Step k's action for environment i: continuous values ((3k + 5j + 7i) mod 11) / 5 − 1 in float32
//! for j = 0..10, or the discrete index (3k + 7i) mod 20 (python/tests/conftest.py's fixed_action).

use std::path::Path;
use std::process::ExitCode;
use std::time::Instant;

use m3::rl::config::TrainConfig;
use m3::task::{ActionSpace, EnvConfig, RearrangeEnv, VectorEnv};

fn action(space: ActionSpace, step: usize, env: usize) -> Vec<f32> {
    match space {
        ActionSpace::Discrete { n } => vec![((3 * step + 7 * env) % n) as f32],
        ActionSpace::Continuous { dim } => (0..dim).map(|j| ((3 * step + 5 * j + 7 * env) % 11) as f32 / 5.0 - 1.0).collect(),
    }
}

fn environment(config: &str, train: Option<&String>) -> Result<EnvConfig, Box<dyn std::error::Error>> {
    let config = EnvConfig::from_file(Path::new(config))?;
    Ok(match train {
        Some(train) => TrainConfig::from_file(Path::new(train))?.environment(&config)?,
        None => config,
    })
}

fn trace(config: &str, seed: &str, steps: &str, train: Option<&String>) -> Result<(), Box<dyn std::error::Error>> {
    let config = environment(config, train)?;
    let space = config.action_space();
    let mut env = RearrangeEnv::new(config)?;
    env.reset(Some(seed.parse()?))?;
    for step in 0..steps.parse()? {
        let result = env.step(&action(space, step, 0))?;
        println!(
            "{{\"reward_bits\": \"{:016x}\", \"terminated\": {}, \"truncated\": {}}}",
            result.reward.to_bits(),
            result.terminated,
            result.truncated
        );
        if result.terminated || result.truncated {
            break;
        }
    }
    Ok(())
}

fn rate(config: &str, train: &String, num_envs: &str, threads: &str, steps: &str) -> Result<(), Box<dyn std::error::Error>> {
    let config = environment(config, Some(train))?;
    let (num_envs, threads, steps): (usize, usize, usize) = (num_envs.parse()?, threads.parse()?, steps.parse()?);
    let space = config.action_space();
    let actions: Vec<Vec<Vec<f32>>> = (0..steps).map(|k| (0..num_envs).map(|i| action(space, k, i)).collect()).collect();
    let mut envs = VectorEnv::new(&config, num_envs, threads, 0)?;
    envs.restart_with_seed(0)?;
    let start = Instant::now();
    for step in &actions {
        envs.step(step)?;
    }
    let vector_rate = (steps * num_envs) as f64 / start.elapsed().as_secs_f64();
    drop(envs);

    let mut env = RearrangeEnv::new(config)?;
    env.reset(Some(0))?;
    let mut times = Vec::with_capacity(steps);
    for step in 0..steps {
        let action = action(space, step, 0);
        let start = Instant::now();
        let result = env.step(&action)?;
        times.push(start.elapsed().as_secs_f64());
        if result.terminated || result.truncated {
            env.reset(None)?;
        }
    }
    times.sort_by(f64::total_cmp);
    let median_step = times[times.len() / 2];
    println!("{{\"vector_steps_per_second\": {vector_rate:.1}, \"single_step_us\": {:.2}}}", median_step * 1e6);
    Ok(())
}

fn run() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    match &args[1..] {
        [mode, config, seed, steps, rest @ ..] if mode == "trace" && rest.len() <= 1 => trace(config, seed, steps, rest.first()),
        [mode, config, train, num_envs, threads, steps] if mode == "rate" => rate(config, train, num_envs, threads, steps),
        _ => Err("usage: fixed_actions trace CONFIG SEED STEPS [TRAIN_CONFIG] | rate CONFIG TRAIN_CONFIG NUM_ENVS THREADS STEPS".into()),
    }
}

fn main() -> ExitCode {
    match run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("fixed_actions: {e}");
            ExitCode::FAILURE
        }
    }
}
