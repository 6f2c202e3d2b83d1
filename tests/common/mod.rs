//! What the environment tests share: a skill config with cheap observations, and an oracle run.

#![allow(dead_code)] // each test file uses what it needs

use std::path::Path;

use m3::oracle::Oracle;
use m3::task::{EnvConfig, RearrangeEnv, StepResult};

/// `configs/skills/{name}.toml` with state sensors only (no rendering: the tests stay fast).
pub fn skill_config(name: &str) -> EnvConfig {
    let mut config = EnvConfig::from_file(Path::new(&format!("configs/skills/{name}.toml"))).unwrap();
    config.observation.sensors = vec![m3::task::Sensor::ArmJoints, m3::task::Sensor::Holding, m3::task::Sensor::GoalInBase];
    config
}

/// Runs the config's oracle on the episode `seed` starts; returns the last step.
pub fn run_oracle(env: &mut RearrangeEnv, seed: u64) -> StepResult {
    env.reset(Some(seed)).unwrap();
    let mut oracle = Oracle::for_config(env.config());
    loop {
        let action = oracle.act(env.state().unwrap());
        let result = env.step(&action).unwrap();
        if result.terminated || result.truncated {
            return result;
        }
    }
}

/// Runs `configs/skills/{skill}.toml`'s oracle for the first `steps` steps from the start
/// `seed`; returns the actions it took and the collision force accumulated meanwhile.
pub fn oracle_first_steps(skill: &str, seed: u64, steps: usize) -> (Vec<Vec<f32>>, f64) {
    let mut env = RearrangeEnv::new(skill_config(skill)).unwrap();
    env.reset(Some(seed)).unwrap();
    let mut oracle = Oracle::for_config(env.config());
    let actions: Vec<Vec<f32>> = (0..steps)
        .map(|_| {
            let action = oracle.act(env.state().unwrap());
            env.step(&action).unwrap();
            action
        })
        .collect();
    (actions, env.state().unwrap().force.accumulated)
}

/// Runs `configs/skills/{skill}.toml`'s oracle from each of `seeds` and asserts that it succeeds.
pub fn oracle_succeeds_from(skill: &str, seeds: &[u64]) {
    let mut env = RearrangeEnv::new(skill_config(skill)).unwrap();
    for &seed in seeds {
        let result = run_oracle(&mut env, seed);
        assert!(result.info.success, "start {seed}: {:?} after {} steps", result.info.failure, env.state().unwrap().steps);
    }
}

/// A training run small enough for a test, on the skill config's own episodes: `envs` ×
/// `steps` per update for `updates` updates, a GRU of 32, a checkpoint every update, no periodic
/// evaluation and a final one of 4 episodes.
pub fn small_train_config(envs: usize, steps: usize, updates: u64) -> m3::rl::config::TrainConfig {
    use m3::rl::config::{EpisodeSource, TrainConfig};
    let mut config = TrainConfig { episodes: EpisodeSource::Skill, checkpoint_every: 1, ..TrainConfig::default() };
    config.ppo.num_envs = envs;
    config.ppo.steps = steps;
    config.total_steps = (envs * steps) as u64 * updates;
    config.policy.hidden = 32;
    config.evaluation.every = 0;
    config.evaluation.final_episodes = 4;
    config
}

/// Training `configs/skills/{skill}.toml` with `train` on 2 threads, writing to `out`.
pub fn train_options(skill: &str, train: m3::rl::config::TrainConfig, out: &Path, seed: u64) -> m3::rl::train::TrainOptions {
    let skill_path = std::path::PathBuf::from(format!("configs/skills/{skill}.toml"));
    let skill = EnvConfig::from_file(&skill_path).unwrap();
    m3::rl::train::TrainOptions { skill_path, skill, train, seed, out: out.to_path_buf(), resume: false, overwrite: false, threads: 2, stop_after: None }
}
