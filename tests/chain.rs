//! The chaining runner with the oracle method and with a trained skill: every plan step runs or
//! hands over, completion is counted in order, the same episode gives the same result, bad
//! method configs and mismatched checkpoints are clear errors.

mod common;

use std::path::Path;

use m3::chain::{Method, run_episode};
use m3::episode::{Task, read_episodes};

#[test]
fn a_prepare_groceries_episode_runs_every_step_and_repeats_exactly() {
    let method = Method::from_file(Path::new("configs/methods/oracle.toml")).unwrap();
    let episode = read_episodes(Path::new("episodes/prepare_groceries/cross_configuration.jsonl.gz")).unwrap().remove(0);
    let result = run_episode(&episode, &method, 0).unwrap();
    // All twelve plan steps are accounted for: a skill that times out hands over to the next.
    assert_eq!(result.outcomes.len(), 12);
    assert_eq!(result.stages, 6);
    assert!(result.stages_completed <= result.stages);
    assert!(result.steps <= 4000, "the task's step limit holds: {}", result.steps);
    assert_eq!(run_episode(&episode, &method, 0).unwrap(), result, "the same episode runs the same way");
}

#[test]
fn physics_that_diverge_while_the_arm_resets_end_the_episode_there() {
    use m3::chain::runner::run_episode_watched;
    let method = Method::from_file(Path::new("configs/methods/oracle.toml")).unwrap();
    let episode = read_episodes(Path::new("episodes/tidy_house/cross_configuration.jsonl.gz")).unwrap().remove(0);
    let mut seen = Vec::new();
    let clean = run_episode_watched(&episode, &method, 0, &mut |s| {
        seen.push(s.steps);
        Ok(())
    })
    .unwrap();
    let first = clean.outcomes[0].steps;
    assert!(clean.outcomes.len() > 1 && seen.len() > first + 2);
    // Two steps into the arm's reset after the first skill, the velocities go bad: MuJoCo
    // throws the state away (back to the model's first state) at the next step.
    let poison = seen[first + 1];
    let mut poisoned_body = None;
    let result = run_episode_watched(&episode, &method, 0, &mut |s| {
        if s.steps == poison {
            s.scene.data.qvel_mut()[0] = f64::NAN;
            let model = &s.scene.model;
            poisoned_body = model.dof_body(0).ok().and_then(|b| model.name(m3::mujoco::ObjKind::Body, b)).map(str::to_string);
        }
        Ok(())
    })
    .unwrap();
    // The outcome says what diverged: MuJoCo's warning, naming the body the dof moves.
    let divergence = result.outcomes.last().and_then(|o| o.divergence.clone()).unwrap_or_default();
    let body = poisoned_body.expect("dof 0 belongs to a named body");
    assert_eq!(divergence, format!("bad qvel (state reset) at dof 0 ({body})"));
    let labels: Vec<(String, String)> = result.outcomes.iter().map(|o| (o.step.clone(), o.ending.to_string())).collect();
    let first_step = clean.outcomes[0].step.clone();
    let expected = vec![(first_step.clone(), "done".to_string()), (format!("arm reset after {first_step}"), "diverged".to_string())];
    assert_eq!(labels, expected, "no skill goes on in a reset world");
    assert_eq!(result.stages_completed, 0);
}

#[test]
fn a_bad_method_config_is_a_one_line_error() {
    let dir = std::env::temp_dir().join(format!("m3-methods-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let good = std::fs::read_to_string("configs/methods/oracle.toml").unwrap();
    let swapped = dir.join("swapped.toml");
    std::fs::write(&swapped, good.replace("pick = \"configs/skills/pick_mobile.toml\"", "pick = \"configs/skills/place_mobile.toml\"")).unwrap();
    let text = Method::from_file(&swapped).err().unwrap().to_string();
    assert_eq!(text, format!("method config {}: configs/skills/place_mobile.toml is a place skill, where a pick skill belongs", swapped.display()));
    let missing = dir.join("missing.toml");
    std::fs::write(&missing, good.replace("configs/skills/navigate_region.toml", "configs/skills/nowhere.toml")).unwrap();
    let text = Method::from_file(&missing).err().unwrap().to_string();
    assert!(text.starts_with("env config configs/skills/nowhere.toml: "), "{text}");
    assert!(!text.contains('\n'));
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A one-update checkpoint of `configs/skills/{skill}.toml` with the CPU budget's observation
/// choice (laser + state).
fn tiny_checkpoint(skill: &str, out: &Path) -> std::path::PathBuf {
    let mut train = common::small_train_config(2, 4, 1);
    train.observation.depth = m3::rl::config::DepthChoice::Laser;
    train.observation.laser_beams = Some(8);
    m3::rl::train::train(&common::train_options(skill, train, out, 0), |_| {}).unwrap();
    m3::rl::train::checkpoint_path(out)
}

#[test]
fn a_method_runs_a_trained_skill_from_its_checkpoint_and_refuses_a_mismatched_one() {
    let dir = std::env::temp_dir().join(format!("m3-learned-{}", std::process::id()));
    let pick = tiny_checkpoint("pick_mobile", &dir.join("pick"));
    let good = std::fs::read_to_string("configs/methods/oracle.toml").unwrap();
    let learned = dir.join("learned.toml");
    std::fs::write(&learned, format!("{good}\n[checkpoints]\npick = \"{}\"\n", pick.display())).unwrap();
    let method = Method::from_file(&learned).unwrap();
    let episode = read_episodes(Path::new("episodes/tidy_house/cross_configuration.jsonl.gz")).unwrap().remove(0);
    let result = run_episode(&episode, &method, 0).unwrap();
    assert_eq!(result.outcomes.len(), 20, "TidyHouse: five objects × navigate, pick, navigate, place");
    assert_eq!(run_episode(&episode, &method, 0).unwrap(), result, "a trained skill acts deterministically");

    // A checkpoint of another skill, in Pick's slot, is refused before anything runs; allowed
    // there by the method config, its other observations still are.
    let reach = tiny_checkpoint("reach_stationary", &dir.join("reach"));
    let wrong = dir.join("wrong.toml");
    std::fs::write(&wrong, format!("{good}\n[checkpoints]\npick = \"{}\"\n", reach.display())).unwrap();
    let text = Method::from_file(&wrong).err().unwrap().to_string();
    assert!(
        text.contains("was trained for configs/skills/reach_stationary.toml, not configs/skills/pick_mobile.toml (allow_other_skills = true in the method config chains it anyway)")
            && !text.contains('\n'),
        "{text}"
    );
    std::fs::write(&wrong, format!("allow_other_skills = true\n{good}\n[checkpoints]\npick = \"{}\"\n", reach.display())).unwrap();
    let text = Method::from_file(&wrong).err().unwrap().to_string();
    assert!(text.contains("was trained for observations") && !text.contains('\n'), "{text}");
    let missing = dir.join("missing.toml");
    std::fs::write(&missing, format!("{good}\n[checkpoints]\nplace = \"{}\"\n", dir.join("none.safetensors").display())).unwrap();
    let text = Method::from_file(&missing).err().unwrap().to_string();
    assert!(text.starts_with("checkpoint ") && text.contains("none.safetensors"), "{text}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn evaluation_with_the_same_seeds_gives_identical_json_on_any_number_of_threads_and_each_seed_its_own_start() {
    use m3::chain::evaluate::evaluate;
    use m3::episode::Split;
    let methods = vec![Method::every_seed(Path::new("configs/methods/oracle.toml")).unwrap()];
    let episodes = read_episodes(Path::new("episodes/set_table/cross_configuration.jsonl.gz")).unwrap();
    let episodes = &episodes[..1];
    let run = |threads| {
        let mut seen = 0;
        let report = evaluate(Task::SetTable, Split::CrossConfiguration, &methods, episodes, &[3, 4], threads, |_, _| seen += 1).unwrap();
        assert_eq!(seen, 2, "one call per episode run");
        report
    };
    let (first, second) = (run(1), run(2));
    assert_eq!(serde_json::to_string(&first).unwrap(), serde_json::to_string(&second).unwrap());
    let runs = &first.methods[0].runs;
    assert_eq!(runs.iter().map(|r| r.evaluation_seed).collect::<Vec<_>>(), vec![3, 4]);
    let table = first.table();
    assert_eq!(table.lines().count(), 2 + first.methods[0].stages.len(), "{table}");
    // Every plan step's run is counted once, under its kind, and its endings add up to all of them.
    let endings = first.endings_table();
    let outcomes: usize = runs.iter().flat_map(|r| &r.episodes).map(|e| e.outcomes.len()).sum();
    let rows: Vec<Vec<&str>> = endings.lines().skip(2).map(|row| row.split('|').map(str::trim).collect()).collect();
    assert_eq!(rows.iter().map(|cells| cells[3].parse::<usize>().unwrap()).sum::<usize>(), outcomes, "{endings}");
    for cells in &rows {
        let shares: f64 = cells[4..8].iter().map(|c| c.trim_end_matches('%').parse::<f64>().unwrap()).sum();
        assert!((shares - 100.0).abs() < 0.5, "{endings}");
    }
    assert!(rows.iter().any(|cells| cells[2] == "Navigate") && rows.iter().any(|cells| cells[2] == "Open_dr"), "{endings}");
    // Every plan step but the first, where it ran, is counted once, after a done step or after one not done.
    let handoffs = first.handoffs_table();
    let ran: usize = runs.iter().flat_map(|r| &r.episodes).map(|e| e.outcomes.iter().skip(1).filter(|o| o.ending != m3::chain::runner::Ending::TaskLimit).count()).sum();
    let rows: Vec<Vec<&str>> = handoffs.lines().skip(2).map(|row| row.split('|').map(str::trim).collect()).collect();
    assert_eq!(rows.iter().map(|cells| cells[3].parse::<usize>().unwrap() + cells[5].parse::<usize>().unwrap()).sum::<usize>(), ran, "{handoffs}");
    assert!(rows.iter().all(|cells| cells[4] == "—" || cells[4].ends_with('%')), "{handoffs}");

    let apartment = m3::scene::Apartment::new(episodes[0].scene.macro_id, episodes[0].scene.micro_id).unwrap();
    let (a, b) = (apartment.random_robot_start(3), apartment.random_robot_start(4));
    assert_ne!((a.x, a.y, a.yaw), (b.x, b.y, b.yaw));
    assert_eq!(apartment.random_robot_start(3), a);
}

#[test]
fn the_learned_methods_stop_at_their_first_missing_checkpoint_with_its_path() {
    for method in ["m3", "m_p", "s_p"] {
        let text = Method::every_seed(Path::new(&format!("configs/methods/{method}.toml"))).err().unwrap().to_string();
        let expected = format!("checkpoint checkpoints/{method}/navigate/seed0/checkpoint.safetensors: ");
        assert!(text.starts_with(&expected), "{text}");
    }
    // Chosen training seeds load those seeds' checkpoints; a method without any runs once.
    let text = Method::for_task(Path::new("configs/methods/m3.toml"), Task::TidyHouse, Some(&[7])).err().unwrap().to_string();
    assert!(text.starts_with("checkpoint checkpoints/m3/navigate/seed7/checkpoint.safetensors: "), "{text}");
    assert_eq!(Method::for_task(Path::new("configs/methods/oracle.toml"), Task::TidyHouse, Some(&[0, 1])).unwrap().len(), 1);
}

#[test]
fn a_method_loads_only_the_checkpoints_its_task_runs() {
    // The CPU-budget M3 names checkpoints for all ten kinds of plan step; TidyHouse runs three
    // (navigate_region, pick_mobile, place_mobile, trained and committed for seed 0).
    let path = Path::new("configs/methods/cpu/m3.toml");
    let methods = Method::for_task(path, Task::TidyHouse, Some(&[0])).unwrap();
    assert_eq!((methods.len(), methods[0].training_seed), (1, Some(0)));
    let text = Method::for_task(path, Task::SetTable, Some(&[0])).err().unwrap().to_string();
    assert!(text.starts_with("checkpoint checkpoints/cpu/") && text.contains("/seed0/checkpoint.safetensors"), "{text}");
    let episode = read_episodes(Path::new("episodes/set_table/cross_configuration.jsonl.gz")).unwrap().remove(0);
    let text = run_episode(&episode, &methods[0], 0).err().unwrap().to_string();
    assert!(text.contains("the method has no skill for Open_dr(s0^1)"), "{text}");
    let context = format!("episode {} (set_table), evaluation seed 0: ", episode.episode_id);
    assert!(text.starts_with(&context), "an episode's error names the episode: {text}");
}

/// Each subtask starts the same way in its environment and in a chain: the runner's set-up of a
/// skill, applied to the state the environment's reset made, leaves its navigation grid, goal
/// field and gripper exemption as they were (and names the same delivery).
#[test]
fn the_runner_sets_each_subtask_up_as_its_environment_starts_it() {
    use m3::chain::runner::set_up_skill;
    use m3::task::RearrangeEnv;
    let skills = [
        "pick_mobile",
        "place_mobile",
        "navigate_region",
        "navigate_point",
        "open_drawer_mobile",
        "close_drawer_mobile",
        "open_fridge_mobile",
        "close_fridge_mobile",
        "pick_fridge_mobile",
        "place_fridge_mobile",
        "mono_tidy_house",
    ];
    for skill in skills {
        let config = common::skill_config(skill);
        let episodes = read_episodes(&config.episodes).unwrap();
        let mut started = 0;
        for (seed, episode) in episodes.iter().take(6).enumerate() {
            let mut env = RearrangeEnv::with_episodes(config.clone(), vec![episode.clone()].into()).unwrap();
            // An episode may hold no target this skill works (a fridge skill's, say).
            if env.reset(Some(seed as u64)).is_err() {
                continue;
            }
            started += 1;
            let state = env.state_mut().unwrap();
            let navigable = |s: &m3::task::state::EnvState| s.grid.navigable_cells().collect::<Vec<_>>();
            let field = |s: &m3::task::state::EnvState| s.goal_field.as_ref().map(|f| f.metres.clone());
            let (grid, goal_field, exempt) = (navigable(state), field(state), state.gripper_contacts_exempt());
            let target = episode.targets.iter().find(|t| episode.object_index(&t.object) == Some(state.target)).unwrap();
            let (goal, receptacle) = (state.goal, state.work_receptacle.clone());
            let delivery = set_up_skill(state, &config, state.target, target, goal, &receptacle);
            assert_eq!(navigable(state), grid, "{skill}, episode {}: the grid", episode.episode_id);
            assert_eq!(field(state), goal_field, "{skill}, episode {}: the goal field", episode.episode_id);
            assert_eq!(state.gripper_contacts_exempt(), exempt, "{skill}: the gripper exemption");
            assert_eq!(delivery.map(|d| d.goal), (skill == "mono_tidy_house").then(|| target.goal.into()), "{skill}: the delivery");
        }
        assert!(started > 0, "{skill}: no start among the first episodes");
    }
}
