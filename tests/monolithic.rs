//! The monolithic baseline: its environment pays each step by the subtask under way and moves
//! its goal on to s* once the target is held; its oracle fetches a target the whole way; the
//! chaining runner applies it to each target in turn; its method configs are checked.

mod common;

use std::path::Path;

use m3::chain::MethodConfig;
use m3::chain::{Method, run_episode};
use m3::episode::{Task, read_episodes};
use m3::task::monolithic::{MonolithicConfig, Phase, phase};
use m3::oracle::Oracle;
use m3::task::state::Distances;
use m3::task::{RearrangeEnv, SubtaskConfig};

fn monolithic_config(env: &RearrangeEnv) -> MonolithicConfig {
    match &env.config().subtask {
        SubtaskConfig::Monolithic(c) => c.clone(),
        other => panic!("mono_tidy_house.toml is a {} config", other.name()),
    }
}

#[test]
fn every_step_pays_the_reward_of_the_subtask_under_way_and_the_oracle_succeeds() {
    let mut env = RearrangeEnv::new(common::skill_config("mono_tidy_house")).unwrap();
    let config = monolithic_config(&env);
    let slack = config.pick.slack;
    let mut successes = 0;
    for seed in 0..3 {
        env.reset(Some(seed)).unwrap();
        let start_goal = env.state().unwrap().goal;
        let mut oracle = Oracle::for_config(env.config());
        let mut first_seen: Vec<Phase> = Vec::new();
        let mut checked = [0usize; 4];
        loop {
            let state = env.state().unwrap();
            let (before, delivering, held_before) = (Distances::of(state), state.delivering, state.grasp.held());
            let now = phase(&config, delivering, &before);
            if !first_seen.contains(&now) {
                first_seen.push(now);
            }
            let result = env.step(&oracle.act(state)).unwrap();
            let state = env.state().unwrap();
            let after = Distances::of(state);
            // Steps that grasp, release or end are paid bonuses on top; the others exactly the
            // phase's distance term (no collision term: the config sets it to zero).
            if state.grasp.held() == held_before && !result.terminated && !result.truncated {
                let progress = if before.geodesic.is_finite() && after.geodesic.is_finite() { before.geodesic - after.geodesic } else { 0.0 };
                let (expected, index) = match now {
                    Phase::ToObject => (progress, 0),
                    Phase::Pick => (4.0 * (before.ee_to_target - after.ee_to_target), 1),
                    Phase::ToGoal => (progress, 2),
                    Phase::Place if held_before.is_some() => (4.0 * (before.target_to_goal - after.target_to_goal), 3),
                    Phase::Place => (4.0 * (before.ee_to_rest - after.ee_to_rest), 3),
                };
                assert!((result.reward - (expected - slack)).abs() < 1e-9, "{}: reward {} for {}", now.name(), result.reward, expected - slack);
                checked[index] += 1;
            }
            if held_before.is_none() && state.holding_target() {
                assert!(state.delivering, "the goal moves on once the target is held");
                assert_ne!(state.goal, start_goal, "the goal sensors now show s*");
                assert!(result.reward >= 1.0 - slack - 0.5, "the grasp earns Pick's bonus: {}", result.reward);
            }
            if result.terminated || result.truncated {
                successes += usize::from(result.info.success);
                if result.info.success {
                    assert_eq!(first_seen, vec![Phase::ToObject, Phase::Pick, Phase::ToGoal, Phase::Place], "seed {seed}");
                    assert!(checked.iter().all(|&n| n > 0), "every phase's reward was checked: {checked:?}");
                    assert!(state.grasp.held().is_none() && state.target_to_goal() <= 0.15);
                }
                break;
            }
        }
    }
    assert!(successes >= 2, "the oracle fetched {successes} of 3 targets");
}

#[test]
fn the_runner_applies_the_baseline_to_each_target_in_turn() {
    let method = Method::from_file(Path::new("configs/methods/mono_oracle.toml")).unwrap();
    let episode = read_episodes(Path::new("episodes/tidy_house/cross_configuration.jsonl.gz")).unwrap().remove(0);
    let result = run_episode(&episode, &method, 0).unwrap();
    let steps: Vec<&str> = result.outcomes.iter().map(|o| o.step.as_str()).collect();
    assert_eq!(steps, ["Monolithic(s0^1 → s*^1)", "Monolithic(s0^2 → s*^2)", "Monolithic(s0^3 → s*^3)", "Monolithic(s0^4 → s*^4)", "Monolithic(s0^5 → s*^5)"]);
    assert_eq!(result.stages, 10);
    assert!(result.stages_completed >= 2, "the oracle moves the first object at least: {result:?}");
    assert!(result.steps <= 5000);
    assert_eq!(run_episode(&episode, &method, 0).unwrap(), result, "the same episode runs the same way");
}

#[test]
fn a_trained_monolithic_policy_runs_from_its_checkpoint() {
    let dir = std::env::temp_dir().join(format!("m3-mono-{}", std::process::id()));
    let mut train = common::small_train_config(2, 4, 1);
    train.observation.depth = m3::rl::config::DepthChoice::Laser;
    train.observation.laser_beams = Some(8);
    train.evaluation.final_episodes = 1;
    let mut options = common::train_options("mono_tidy_house", train, &dir.join("mono"), 0);
    options.skill.max_steps = 40;
    m3::rl::train::train(&options, |_| {}).unwrap();
    let checkpoint = m3::rl::train::checkpoint_path(&dir.join("mono"));
    let method = dir.join("mono.toml");
    std::fs::write(
        &method,
        format!("name = \"mono\"\n[monolithic.tidy_house]\nskill = \"configs/skills/mono_tidy_house.toml\"\ncheckpoint = \"{}\"\n", checkpoint.display()),
    )
    .unwrap();
    let method = Method::from_file(&method).unwrap();
    let episode = read_episodes(Path::new("episodes/tidy_house/cross_configuration.jsonl.gz")).unwrap().remove(0);
    let result = run_episode(&episode, &method, 0).unwrap();
    assert_eq!(result.outcomes.len(), 5);
    assert!(result.outcomes.iter().all(|o| o.steps <= 1000), "each target's run stops at the skill's maximum steps");
    assert_eq!(run_episode(&episode, &method, 0).unwrap(), result, "a trained policy acts deterministically");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn monolithic_method_configs_are_checked() {
    let dir = std::env::temp_dir().join(format!("m3-mono-methods-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let write = |name: &str, text: String| {
        let path = dir.join(name);
        std::fs::write(&path, text).unwrap();
        path
    };
    let entry = |task: &str| format!("[monolithic.{task}]\nskill = \"configs/skills/mono_tidy_house.toml\"\n");
    let set_table = write("set_table.toml", format!("name = \"mono\"\n{}", entry("set_table")));
    let text = Method::from_file(&set_table).err().unwrap().to_string();
    assert!(text.contains("set_table's plan opens and closes containers") && !text.contains('\n'), "{text}");
    let modular = std::fs::read_to_string("configs/methods/oracle.toml").unwrap();
    let both = write("both.toml", format!("{modular}\n{}", entry("tidy_house")));
    let text = Method::from_file(&both).err().unwrap().to_string();
    assert_eq!(text, format!("method config {}: a method has [skills] or [monolithic], not both", both.display()));
    let neither = write("neither.toml", "name = \"nothing\"\n".into());
    assert!(Method::from_file(&neither).err().unwrap().to_string().contains("needs [skills]"));
    let wrong_kind = write("wrong.toml", format!("name = \"mono\"\n{}", entry("tidy_house").replace("mono_tidy_house", "pick_mobile")));
    let text = Method::from_file(&wrong_kind).err().unwrap().to_string();
    assert!(text.ends_with("configs/skills/pick_mobile.toml is a pick skill, where a monolithic skill belongs"), "{text}");
    // The CPU-budget baseline trains one policy per task it covers.
    let cpu = MethodConfig::from_file(Path::new("configs/methods/cpu/mono.toml")).unwrap();
    let learned = cpu.learned_skills(Task::TidyHouse);
    assert_eq!(learned.len(), 1);
    assert_eq!(learned[0].0, Path::new("configs/skills/mono_tidy_house.toml"));
    assert!(cpu.learned_skills(Task::SetTable).is_empty());
    std::fs::remove_dir_all(&dir).unwrap();
}
