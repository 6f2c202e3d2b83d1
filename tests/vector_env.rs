//! The vector environment: several environments on several threads, auto-reset, and results
//! that do not depend on the number of threads.

use m3::task::{EnvConfig, VectorEnv};

fn config(max_steps: usize) -> EnvConfig {
    let mut config = EnvConfig::from_file(std::path::Path::new("configs/skills/pick_mobile.toml")).unwrap();
    config.observation.sensors.retain(|s| !matches!(s, m3::task::Sensor::HeadDepth | m3::task::Sensor::ArmDepth));
    config.max_steps = max_steps;
    config
}

fn actions(t: usize, n: usize) -> Vec<Vec<f32>> {
    (0..n).map(|i| (0..10).map(|j| if j == 9 { 0.0 } else { (((t + i * 3 + j) % 5) as f32 - 2.0) * 0.3 }).collect()).collect()
}

type Trace = Vec<(Vec<f32>, f64, bool, bool, bool)>;

/// The first observations, then 9 steps of fixed actions (episodes of 4 steps reset themselves).
fn trace(vector: &mut VectorEnv, first: Vec<m3::task::Observation>) -> Trace {
    let mut trace: Trace = first.into_iter().map(|o| (o.state, 0.0, false, false, false)).collect();
    for t in 0..9 {
        for step in vector.step(&actions(t, 3)).unwrap() {
            let r = step.result;
            trace.push((r.observation.state, r.reward, r.terminated, r.truncated, step.final_observation.is_some()));
        }
    }
    trace
}

fn run(threads: usize) -> Trace {
    let mut vector = VectorEnv::new(&config(4), 3, threads, 9).unwrap();
    let first = vector.reset().unwrap();
    trace(&mut vector, first)
}

#[test]
fn a_restarted_vector_repeats_a_new_ones_episodes() {
    let mut vector = VectorEnv::new(&config(4), 3, 2, 9).unwrap();
    let first = vector.reset().unwrap();
    let fresh = trace(&mut vector, first);
    let first = vector.restart().unwrap();
    assert_eq!(trace(&mut vector, first), fresh, "the same starts and steps after a restart");
    assert_eq!(run(2), fresh);
}

#[test]
fn a_vector_restarted_with_a_seed_repeats_a_new_one_of_that_seed() {
    let mut vector = VectorEnv::new(&config(4), 3, 2, 5).unwrap();
    let first = vector.restart_with_seed(9).unwrap();
    assert_eq!(trace(&mut vector, first), run(2), "the episodes of a new vector of seed 9");
    let first = vector.restart().unwrap();
    assert_eq!(trace(&mut vector, first), run(2), "a restart keeps the seed a restart_with_seed gave");
}

#[test]
fn results_do_not_depend_on_the_number_of_threads_and_episodes_reset_themselves() {
    let one = run(1);
    let two = run(2);
    assert_eq!(one, two);
    // 3 initial observations, then 9 steps × 3 environments; the time limit is 4 steps.
    let steps = &one[3..];
    for (k, (_, _, terminated, truncated, has_final)) in steps.iter().enumerate() {
        let t = k / 3 + 1;
        if !terminated {
            assert_eq!(*truncated, t % 4 == 0, "step {t} of environment {}", k % 3);
        }
        assert_eq!(*has_final, *terminated || *truncated, "an ended episode hands over its last observation");
    }
}

#[test]
fn a_wrong_number_of_actions_is_an_error() {
    let mut vector = VectorEnv::new(&config(10), 2, 2, 1).unwrap();
    vector.reset().unwrap();
    let text = vector.step(&actions(0, 3)).unwrap_err().to_string();
    assert_eq!(text, "invalid action: 3 actions for 2 environments");
    assert!(vector.step(&actions(0, 2)).is_ok(), "the vector stays usable");
    let mut bad = actions(0, 2);
    bad[1][2] = f32::NAN;
    let text = vector.step(&bad).unwrap_err().to_string();
    assert_eq!(text, "invalid action: environment 1: action value 2 is NaN");
    assert!(vector.step(&actions(1, 2)).is_ok(), "no environment moved, and all still step");
}

#[test]
fn a_missing_episode_file_fails_when_the_vector_env_is_built_and_an_empty_set_is_refused() {
    let mut missing = config(4);
    missing.episodes = std::env::temp_dir().join("m3-vector-env-no-such-file.jsonl.gz");
    let message = VectorEnv::new(&missing, 3, 2, 0).err().unwrap().to_string();
    assert!(message.contains(&missing.episodes.display().to_string()) && !message.contains('\n'), "{message}");
    let empty: std::sync::Arc<[m3::episode::Episode]> = Vec::new().into();
    let message = m3::task::RearrangeEnv::with_episodes(config(4), empty).err().unwrap().to_string();
    assert!(message.ends_with("holds no episodes") && !message.contains('\n'), "{message}");
}
