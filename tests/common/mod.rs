//! What the environment tests share: a skill config with cheap observations, and an oracle run.

#![allow(dead_code)] // each test file uses what it needs

use std::path::Path;

use m3::task::oracle::Oracle;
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
