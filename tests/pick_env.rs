//! The environment with the Pick subtask: Gymnasium's contract, the reward's terms, masks.

mod common;

use std::path::Path;

use m3::task::observation::Sensor;
use m3::task::{EnvConfig, RearrangeEnv};

fn config(sensors: &str, max_steps: usize) -> EnvConfig {
    let text = std::fs::read_to_string("configs/skills/pick_mobile.toml").unwrap();
    let text = text
        .replace("max_steps = 200", &format!("max_steps = {max_steps}"))
        .lines()
        .map(|l| if l.starts_with("sensors") { format!("sensors = {sensors}") } else { l.to_string() })
        .collect::<Vec<_>>()
        .join("\n");
    toml::from_str(&text).unwrap()
}

fn state_env(max_steps: usize) -> RearrangeEnv {
    RearrangeEnv::new(config(r#"["arm_joints", "end_effector_in_base", "holding", "goal_in_base", "goal_in_end_effector"]"#, max_steps)).unwrap()
}

const STILL: [f32; 10] = [0.0; 10];

/// Moves object `index` (of the grasp's list) to the end-effector, as if it had been there.
fn put_at_gripper(env: &mut RearrangeEnv, index: usize) {
    let state = env.state_mut().unwrap();
    let ee = state.ee_position();
    let body = state.grasp.objects[index].body;
    let model = state.scene.model.clone();
    let joint = model.joint_id(model.name(m3::mujoco::ObjKind::Body, body).unwrap()).unwrap();
    let address = model.joint_qpos_address(joint).unwrap();
    state.scene.data.qpos_mut()[address..address + 3].copy_from_slice(&[ee.x, ee.y, ee.z]);
    state.scene.data.forward().unwrap();
}

#[test]
fn the_config_files_load_and_describe_their_spaces() {
    for name in ["pick_mobile", "pick_stationary"] {
        let config = EnvConfig::from_file(Path::new(&format!("configs/skills/{name}.toml"))).unwrap();
        let space = config.observation.space();
        assert_eq!(space.depth, vec![("head_depth", 128), ("arm_depth", 128)]);
        assert_eq!(space.state.iter().map(|(_, n)| n).sum::<usize>(), 7 + 3 + 1 + 3 + 3);
    }
    let text = EnvConfig::from_file(Path::new("configs/skills/missing.toml")).unwrap_err().to_string();
    assert!(text.starts_with("env config configs/skills/missing.toml: "), "{text}");
    // An unknown skill is a one-line error naming the file and the known kinds.
    let bad = std::env::temp_dir().join(format!("m3-unknown-skill-{}.toml", std::process::id()));
    std::fs::write(&bad, std::fs::read_to_string("configs/skills/pick_mobile.toml").unwrap().replace("kind = \"pick\"", "kind = \"juggle\"")).unwrap();
    let text = EnvConfig::from_file(&bad).unwrap_err().to_string();
    assert!(text.starts_with(&format!("env config {}: unknown variant `juggle`, expected one of `pick`, `place`, `open_drawer`", bad.display())), "{text}");
    assert!(!text.contains('\n'), "{text}");
    std::fs::remove_file(&bad).unwrap();
}

#[test]
fn reset_observes_what_the_space_says_including_depth() {
    let mut env = RearrangeEnv::new(config(r#"["head_depth", "arm_joints", "holding"]"#, 200)).unwrap();
    let obs = env.reset(Some(1)).unwrap();
    let space = env.observation_space();
    assert_eq!(obs.state.len(), space.state.iter().map(|(_, n)| n).sum::<usize>());
    assert_eq!(obs.depth.len(), 1);
    let (name, side, image) = &obs.depth[0];
    assert_eq!((*name, *side, image.len()), ("head_depth", 128, 128 * 128));
    assert!(image.iter().all(|d| (0.0..=1.0).contains(d)));
    assert!(image.iter().any(|&d| d > 0.05 && d < 0.5), "the head camera sees the room within 0.5–5 m");
    assert_eq!(obs.state[7], 0.0, "holding nothing");
}

#[test]
fn moving_the_end_effector_toward_the_object_pays_four_times_the_distance_gained() {
    let mut env = state_env(200);
    env.reset(Some(3)).unwrap();
    let mut checked = 0;
    for step in 0..12 {
        let before = env.state().unwrap().ee_to_target();
        // Sweep the shoulder and elbow; some steps approach the object, some leave it.
        let mut action = STILL;
        action[2] = if step < 6 { 1.0 } else { -1.0 };
        action[5] = 0.5;
        let result = env.step(&action).unwrap();
        let after = env.state().unwrap().ee_to_target();
        let force_penalty = (0.001 * result.info.force).min(0.2);
        let expected = 4.0 * (before - after) - force_penalty - 0.002;
        assert!((result.reward - expected).abs() < 1e-9, "step {step}: reward {} vs {expected}", result.reward);
        if (before - after).abs() > 1e-3 {
            checked += 1;
        }
    }
    assert!(checked >= 6, "the arm moved the end-effector on most steps");
}

#[test]
fn picking_the_target_pays_the_bonus_and_at_rest_succeeds_and_pick_cannot_release() {
    let mut env = state_env(200);
    env.reset(Some(4)).unwrap();
    let target = env.state().unwrap().target;
    put_at_gripper(&mut env, target);
    let mut grasp = STILL;
    grasp[9] = 1.0;
    let result = env.step(&grasp).unwrap();
    assert!(env.state().unwrap().holding_target());
    assert_eq!(result.observation.state[10], 1.0, "the holding flag");
    assert!(result.info.success, "held at the rest position");
    assert!(result.terminated && !result.truncated);
    // 1 for the pick, 2.5 for success, the distance to rest barely changed.
    assert!((result.reward - (1.0 + 2.5 - 0.002 - (0.001 * result.info.force).min(0.2))).abs() < 0.05, "{}", result.reward);
    let text = env.step(&STILL).unwrap_err().to_string();
    assert_eq!(text, "environment: no episode is running (it ended, or reset was never called): call reset");

    // The mask: away from rest (so that the pick does not succeed at once), a release
    // command does not release in Pick.
    let mut env = state_env(200);
    env.reset(Some(4)).unwrap();
    let mut lift = STILL;
    lift[3] = -1.0;
    lift[5] = 1.0;
    for _ in 0..6 {
        env.step(&lift).unwrap();
    }
    assert!(env.state().unwrap().ee_to_rest() > 0.05);
    put_at_gripper(&mut env, target);
    let result = env.step(&grasp).unwrap();
    assert!(env.state().unwrap().holding_target() && !result.terminated);
    let mut release = STILL;
    release[9] = -1.0;
    let result = env.step(&release).unwrap();
    assert!(env.state().unwrap().holding_target(), "Pick cannot release");
    assert!(!result.terminated);
    assert_eq!(result.observation.state[10], 1.0);
}

#[test]
fn picking_a_wrong_object_fails_the_episode() {
    let mut env = state_env(200);
    env.reset(Some(5)).unwrap();
    let state = env.state().unwrap();
    let wrong = (0..state.grasp.objects.len()).find(|&i| i != state.target).unwrap();
    put_at_gripper(&mut env, wrong);
    let mut grasp = STILL;
    grasp[9] = 1.0;
    let result = env.step(&grasp).unwrap();
    assert_eq!(result.info.failure, Some("picked a wrong object"));
    assert!(result.terminated && !result.info.success);
    assert!(result.reward < -0.9, "the wrong-pick penalty: {}", result.reward);
}

#[test]
fn the_state_tells_whether_a_grasp_would_take_the_target() {
    let mut env = state_env(200);
    let mut grasp = STILL;
    grasp[9] = 1.0;
    env.reset(Some(5)).unwrap();
    let wrong = (0..env.state().unwrap().grasp.objects.len()).find(|&i| i != env.state().unwrap().target).unwrap();
    put_at_gripper(&mut env, wrong);
    assert!(!env.state().unwrap().grasp_takes_target());
    env.step(&grasp).unwrap();
    assert_eq!(env.state().unwrap().grasp.held_object(), Some(wrong));
    env.reset(Some(5)).unwrap();
    let target = env.state().unwrap().target;
    put_at_gripper(&mut env, target);
    assert!(env.state().unwrap().grasp_takes_target());
    env.step(&grasp).unwrap();
    assert!(env.state().unwrap().holding_target());
}

#[test]
fn the_time_limit_truncates_without_terminating() {
    let mut env = state_env(3);
    env.reset(Some(6)).unwrap();
    for step in 1..=3 {
        let result = env.step(&STILL).unwrap();
        assert!(!result.terminated);
        assert_eq!(result.truncated, step == 3, "step {step}");
    }
}

#[test]
fn bad_actions_are_errors_and_the_environment_stays_usable() {
    let mut env = state_env(200);
    env.reset(Some(7)).unwrap();
    let before = env.state().unwrap().data().qpos().to_vec();
    let mut nan = STILL;
    nan[4] = f32::NAN;
    assert_eq!(env.step(&nan).unwrap_err().to_string(), "invalid action: action value 4 is NaN");
    assert_eq!(env.step(&STILL[..9]).unwrap_err().to_string(), "invalid action: the action has 9 values, the action space has 10");
    assert_eq!(env.state().unwrap().data().qpos(), before.as_slice(), "nothing moved");
    assert!(env.step(&STILL).is_ok());
}

#[test]
fn the_same_seed_gives_the_same_trajectory() {
    let run = || {
        let mut env = state_env(200);
        let mut trace = vec![env.reset(Some(11)).unwrap().state];
        for step in 0..10 {
            let mut action = STILL;
            action[0] = 0.5;
            action[1] = if step % 2 == 0 { 0.3 } else { -0.3 };
            action[2 + step % 7] = 0.8;
            let result = env.step(&action).unwrap();
            trace.push(result.observation.state);
            trace.push(vec![result.reward as f32]);
        }
        trace
    };
    assert_eq!(run(), run());
}

#[test]
fn the_pick_oracle_succeeds_and_the_success_check_fires() {
    use m3::oracle::Oracle;
    // Ten fixed starts of the mobile variant; the oracle is deterministic, so is the count
    // (9 of 10 when this test was written; 90 of 100 over seeds 0–99, see BENCHMARKS.md).
    let config = EnvConfig::from_file(Path::new("configs/skills/pick_mobile.toml")).unwrap();
    let mut env = RearrangeEnv::new(config.clone()).unwrap();
    let mut successes = 0;
    for seed in 0..10 {
        env.reset(Some(seed)).unwrap();
        let mut oracle = Oracle::for_config(&config);
        loop {
            let action = oracle.act(env.state().unwrap());
            let result = env.step(&action).unwrap();
            if result.terminated || result.truncated {
                if result.info.success {
                    assert!(env.state().unwrap().holding_target() && env.state().unwrap().ee_to_rest() <= 0.05);
                    assert!(result.terminated && !result.truncated);
                    successes += 1;
                }
                break;
            }
        }
    }
    assert!(successes >= 8, "the oracle picked in {successes} of 10 starts");
}

#[test]
fn the_fridge_pick_oracle_reaches_objects_deep_in_the_shelf() {
    use m3::oracle::Oracle;
    use nalgebra::Point3;
    // Of the first 11 starts, those whose object stands more than 8 cm behind the shelf's middle
    // (8 of them). Reaching in with the damped least squares, the oracle picked none of these
    // (2026-12-15); with the planar arm, 7 (BENCHMARKS.md, "Skill oracles").
    let config = EnvConfig::from_file(Path::new("configs/skills/pick_fridge_mobile.toml")).unwrap();
    let mut env = RearrangeEnv::new(config.clone()).unwrap();
    let (mut deep, mut picked) = (0, 0);
    for seed in 0..11 {
        env.reset(Some(seed)).unwrap();
        let s = env.state().unwrap();
        let fridge = s.apartment.container_of(&s.work_receptacle).expect("the target stands in the fridge").furniture_frame;
        if fridge.inverse_transform_point(&Point3::from(s.target_position())).x >= -0.075 {
            continue;
        }
        deep += 1;
        let mut oracle = Oracle::for_config(&config);
        loop {
            let result = env.step(&oracle.act(env.state().unwrap())).unwrap();
            if result.terminated || result.truncated {
                picked += usize::from(result.info.success);
                break;
            }
        }
    }
    assert_eq!(deep, 8, "the episodes' deep starts");
    assert!(picked >= 5, "the oracle picked {picked} of the {deep} deep objects");
}

#[test]
fn the_fridge_pick_oracle_turns_without_knocking_the_arm_into_the_door() {
    use m3::oracle::Oracle;
    // Starts where the base stands beside the open door's leaf, the arm at rest alongside it:
    // the oracle's first turn carried the arm into the leaf (10-12 kN within 3-8 steps) until
    // base commands were checked against the arm (BENCHMARKS.md, "Skill oracles").
    let config = EnvConfig::from_file(Path::new("configs/skills/pick_fridge_mobile.toml")).unwrap();
    let mut env = RearrangeEnv::new(config.clone()).unwrap();
    for seed in [11, 16, 37] {
        env.reset(Some(seed)).unwrap();
        let door = env.state().unwrap().work_joint().expect("the fridge door");
        let mut oracle = Oracle::for_config(&config);
        for _ in 0..40 {
            let result = env.step(&oracle.act(env.state().unwrap())).unwrap();
            assert_ne!(result.info.failure, Some("accumulated collision force"), "start {seed}");
            if result.terminated || result.truncated {
                break;
            }
        }
        let moved = (env.state().unwrap().work_joint().unwrap() - door).abs();
        assert!(moved < 0.05, "start {seed}: the door turned {moved:.3} rad");
    }
}

#[test]
fn the_fridge_pick_oracle_keeps_the_arms_collision_boxes_off_walls() {
    use m3::oracle::Oracle;
    // Start 82: backing and turning by the apartment's outer wall, the forearm's box corner met
    // it (6 kN) while the line through the arm's joints stood 10 cm off; start 16: driving the
    // posed arm in, the forearm's box, 0.087 m to the right of the arm's plane, met the fridge's
    // side wall. Both ended on the collision force until the guard checked the arm's boxes and
    // the planar reach each link's own width to each side (BENCHMARKS.md, "Skill oracles").
    let mut config = EnvConfig::from_file(Path::new("configs/skills/pick_fridge_mobile.toml")).unwrap();
    config.observation.sensors = vec![Sensor::ArmJoints, Sensor::Holding];
    let mut env = RearrangeEnv::new(config.clone()).unwrap();
    for seed in [82, 16] {
        env.reset(Some(seed)).unwrap();
        let mut oracle = Oracle::for_config(&config);
        loop {
            let result = env.step(&oracle.act(env.state().unwrap())).unwrap();
            assert_ne!(result.info.failure, Some("accumulated collision force"), "start {seed} at step {}", env.state().unwrap().steps);
            if result.terminated || result.truncated {
                break;
            }
        }
    }
}

#[test]
fn the_fridge_pick_oracle_drives_to_a_stance_it_can_reach_in_from() {
    // Starts whose nearest stance cells in front of the fridge had no clear planar reach (the
    // forearm's line to the object met a side wall): the oracle stood there and ran out of time
    // until it drove only to cells with a reach (BENCHMARKS.md, "Skill oracles").
    common::oracle_succeeds_from("pick_fridge_mobile", &[22, 62]);
}

#[test]
fn the_fridge_pick_oracle_drives_on_to_the_middle_of_its_stance_cell() {
    // Start 26: the base stopped on entering the stance ring, 3.5 cm short of the middle of the
    // cell its reach was checked from, found no reach there and stood until the time ran out.
    // It now drives on to the middle (BENCHMARKS.md, "Skill oracles").
    common::oracle_succeeds_from("pick_fridge_mobile", &[26]);
}

#[test]
fn the_fridge_pick_oracle_backs_up_for_a_quicker_reach_and_drives_in_only_facing_the_object() {
    // Start 88: standing close in, only the other elbow had a clear reach (90 steps of posing
    // from the tuck) until stances behind the base were planned over too. Start 55: the arm
    // guard turned the base away, and the inverse-kinematics reach drove it off, away from the
    // fridge, until it drove only facing the object; later, the guard's backing up and the
    // straight drive's coming back made a loop until a step that comes no nearer counted as a
    // stall (BENCHMARKS.md, "Skill oracles").
    common::oracle_succeeds_from("pick_fridge_mobile", &[88, 55]);
}

#[test]
fn the_fridge_pick_oracle_grasps_only_where_the_grasp_takes_the_target() {
    // Starts 43 and 91: 10 cm short of the target, where the oracle closes the gripper (going
    // on pushes the object along the shelf), a neighbour lay nearer the hand, and the grasp
    // took it, until the oracle drove on to where the grasp takes the target (BENCHMARKS.md).
    common::oracle_succeeds_from("pick_fridge_mobile", &[43, 91]);
}

#[test]
fn the_fridge_pick_oracle_reaches_over_another_object_standing_in_the_hands_way() {
    // Starts 75 and 85: another object stood between the fridge's front and the target, taller
    // than the hand's underside at its aim, and the gripper driven in pressed it into the shelf
    // (5.9 and 6.1 kN accumulated). The planar reach now keeps the arm off the other objects on
    // the shelf, aiming higher over the target where one is in the way (BENCHMARKS.md).
    common::oracle_succeeds_from("pick_fridge_mobile", &[75, 85]);
}

#[test]
fn the_fridge_pick_oracle_lifts_the_object_it_took_without_first_dipping_it() {
    // Start 31: the arm nearly stretched at the grasp, its joints each moving at their fastest
    // toward the lifted posture swung the hand 5 cm down first, and the object, 3 cm over the
    // shelf, was pressed into it. The lift now moves the joints along a straight line.
    common::oracle_succeeds_from("pick_fridge_mobile", &[31]);
}

#[test]
fn the_fridge_pick_oracle_turns_the_wrist_toward_rest_while_the_base_backs_the_object_out() {
    // Start 47: with the upper arm held under the shelf above until the base had backed out, the
    // wrist's 1.5 rad to rest (60 steps) began only then, and the episode ran out of time a step
    // short of rest. The wrist now turns alone wherever the whole fold is not clear and its own
    // turn is.
    let mut env = RearrangeEnv::new(common::skill_config("pick_fridge_mobile")).unwrap();
    env.reset(Some(47)).unwrap();
    let mut oracle = m3::oracle::Oracle::for_config(env.config());
    // The wrist flex, the arm's sixth joint: its PD target.
    let wrist = |env: &RearrangeEnv| env.state().unwrap().robot.arm_targets(env.state().unwrap().data())[5];
    let mut turned_backing_out = 0.0;
    let result = loop {
        let action = oracle.act(env.state().unwrap());
        let (holding, before) = (env.state().unwrap().holding_target(), wrist(&env));
        let result = env.step(&action).unwrap();
        if holding && action[0] < 0.0 {
            turned_backing_out += wrist(&env) - before;
        }
        if result.terminated || result.truncated {
            break result;
        }
    };
    assert!(turned_backing_out > 0.1, "the wrist turned {turned_backing_out:.3} rad toward rest while the base backed out");
    assert!(result.info.success, "{:?} after {} steps", result.info.failure, env.state().unwrap().steps);
}

#[test]
fn the_end_effector_starts_near_rest_with_clipped_noise() {
    let mut env = state_env(200);
    let mut offsets = Vec::new();
    for seed in 0..6 {
        env.reset(Some(seed)).unwrap();
        offsets.push(env.state().unwrap().ee_to_rest());
    }
    let bound = 0.05 * 3f64.sqrt() + 0.002;
    assert!(offsets.iter().all(|&d| d <= bound), "{offsets:?}");
    assert!(offsets.iter().any(|&d| d > 0.005), "the start is perturbed: {offsets:?}");
}

#[test]
fn the_laser_measures_the_distance_to_a_wall() {
    let mut config = config(r#"["laser"]"#, 200);
    config.observation.laser_beams = 3;
    let mut env = RearrangeEnv::new(config).unwrap();
    env.reset(Some(2)).unwrap();
    let state = env.state_mut().unwrap();
    // Find a spot 1.5 m from the west wall (its inner face is x = 0) with nothing in between.
    let clear = |y: f64| {
        m3::robot::Footprint::is_free(&state.grid, 1.5, y)
            && state.apartment.furniture.iter().all(|f| (0..=30).all(|k| f.footprint().distance(k as f64 * 0.05, y) > 0.05))
    };
    let y = (10..130).map(|k| k as f64 * 0.05).find(|&y| clear(y)).expect("a clear line to the west wall");
    let robot = state.robot.clone();
    robot.set_base_pose(&mut state.scene.data, m3::robot::BasePose::new(1.5, y, std::f64::consts::PI)).unwrap();
    state.scene.data.forward().unwrap();
    let obs = env.step(&STILL).unwrap().observation;
    assert_eq!(obs.state.len(), 3);
    let ahead = obs.state[1] * 10.0;
    assert!((ahead - (1.5 - 0.235)).abs() < 0.01, "the beam ahead reads {ahead} m");
    assert!(obs.state.iter().all(|r| (0.0..=1.0).contains(r)));
}

#[test]
fn run_oracle_into_a_closed_pipe_ends_with_a_one_line_error() {
    use std::process::{Command, Stdio};
    let mut child = Command::new(env!("CARGO_BIN_EXE_run-oracle"))
        .args(["configs/skills/pick_mobile.toml", "--runs", "1", "--list"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // As `run-oracle --list | head -0` would: the reader gone before the first line.
    drop(child.stdout.take());
    let output = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(!output.status.success());
    assert!(!stderr.contains("panicked"), "{stderr}");
    assert!(stderr.trim_end().lines().last().is_some_and(|l| l.starts_with("error: ") && l.contains("Broken pipe")), "{stderr}");
}

/// A start whose scene MuJoCo cannot build names the episode and its file, not only MuJoCo's
/// words: the episode files are where such an error is mended.
#[test]
fn a_scene_that_cannot_be_built_names_its_episode_and_file() {
    let config = common::skill_config("pick_mobile");
    let mut episode = m3::episode::read_episodes(&config.episodes).unwrap().remove(0);
    for object in &mut episode.objects {
        object.position[2] = f64::NAN;
    }
    let mut env = RearrangeEnv::with_episodes(config.clone(), vec![episode.clone()].into()).unwrap();
    let error = env.reset(Some(0)).unwrap_err().to_string();
    let expected = format!("episode {} of {}: ", episode.episode_id, config.episodes.display());
    assert!(error.starts_with(&expected), "{error}");
    assert!(error.len() > expected.len() + 10, "and what went wrong: {error}");
}
