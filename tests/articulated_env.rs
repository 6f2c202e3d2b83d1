//! Open/Close drawer and fridge: the handle grasp, the reward's terms, the failures, the
//! initial joint states, and the oracles.

mod common;

use common::{run_oracle, skill_config};
use m3::task::RearrangeEnv;
use m3::robot::BasePose;
use m3::task::grasp::Grip;
use nalgebra::Vector3;

const STILL: [f32; 10] = [0.0; 10];

fn with_gripper(value: f32) -> [f32; 10] {
    let mut action = STILL;
    action[9] = value;
    action
}

/// Teleports the base `distance` m out of handle `index` (along its frame's +x, out of the
/// furniture), facing it.
fn stand_before(env: &mut RearrangeEnv, index: usize, distance: f64) {
    let state = env.state_mut().unwrap();
    let frame = state.apartment.articulations[index].handle_frame;
    let at = frame * nalgebra::Point3::new(distance, 0.0, 0.0);
    let (_, _, yaw) = frame.rotation.euler_angles();
    let robot = state.robot.clone();
    robot.set_base_pose(&mut state.scene.data, BasePose::new(at.x, at.y, yaw + std::f64::consts::PI)).unwrap();
    state.scene.data.forward().unwrap();
    env.remeasure();
}

/// Teleports the arm so that the end-effector sits `out` metres out of handle `index`.
fn hand_at_handle(env: &mut RearrangeEnv, index: usize, out: f64) {
    let state = env.state_mut().unwrap();
    let articulation = &state.apartment.articulations[index];
    let aim = state.grasp.handles[index].handle_position(state.data()) + articulation.handle_frame.rotation * Vector3::x() * out;
    let offset = aim - state.ee_position();
    state.perturb_end_effector(offset).unwrap();
    assert!((state.ee_position() - aim).norm() < 0.01, "the arm reaches the handle");
    env.remeasure();
}

fn drawer_env() -> (RearrangeEnv, usize) {
    let mut env = RearrangeEnv::new(skill_config("open_drawer_mobile")).unwrap();
    env.reset(Some(0)).unwrap();
    let work = env.state().unwrap().work_handle.expect("a drawer skill has a work handle");
    stand_before(&mut env, work, 0.6);
    (env, work)
}

#[test]
fn grasping_the_drawer_pays_the_bonus_and_pulling_it_pays_twice_its_progress() {
    let (mut env, work) = drawer_env();
    hand_at_handle(&mut env, work, 0.1);
    let (d0, q0) = (env.state().unwrap().ee_to_handle(), env.state().unwrap().work_joint().unwrap());
    let grasped = env.step(&with_gripper(1.0)).unwrap();
    let s = env.state().unwrap();
    assert!(s.holding_work_handle());
    // The grasp bonus, the hand's progress toward the handle and (held from now on) the
    // drawer's progress toward its goal, which the hand's settling moves a little.
    let progress = (q0 - 0.45f64).abs() - (s.work_joint().unwrap() - 0.45f64).abs();
    let expected = 1.0 + 2.0 * (d0 - s.ee_to_handle()) + 2.0 * progress;
    assert!((grasped.reward - expected).abs() < 1e-9, "reward {} expected {expected}", grasped.reward);

    // Backing the base pulls the held drawer along with the hand.
    let (q0, h0) = (s.work_joint().unwrap(), s.ee_to_handle());
    let mut back = STILL;
    back[0] = -0.4;
    let pulled = env.step(&back).unwrap();
    let s = env.state().unwrap();
    let q1 = s.work_joint().unwrap();
    assert!(q1 - q0 > 0.015, "the drawer opened {} m", q1 - q0);
    let expected = 2.0 * (h0 - s.ee_to_handle()) + 2.0 * ((q0 - 0.45f64).abs() - (q1 - 0.45f64).abs()) - 0.004 * 0.4;
    assert!((pulled.reward - expected).abs() < 1e-6, "reward {} expected {expected}", pulled.reward);
    assert!(!pulled.terminated && !pulled.truncated);
}

#[test]
fn a_pulled_drawer_carries_what_stands_in_it() {
    let (mut env, work) = drawer_env();
    hand_at_handle(&mut env, work, 0.1);
    env.step(&with_gripper(1.0)).unwrap();
    let s = env.state().unwrap();
    let out = s.apartment.articulations[work].handle_frame.rotation * Vector3::x();
    assert_eq!(s.work_receptacle, s.apartment.articulations[work].shape.name, "the target stands in the drawer");
    let (q0, object0) = (s.work_joint().unwrap(), s.target_position());
    let mut back = STILL;
    back[0] = -0.4;
    for _ in 0..20 {
        env.step(&back).unwrap();
    }
    let s = env.state().unwrap();
    let (opened, carried) = (s.work_joint().unwrap() - q0, (s.target_position() - object0).dot(&out));
    assert!(opened > 0.3, "the drawer opened {opened} m");
    // Friction carries it (the drawer moves at the speed it is pulled at, not by teleports),
    // slipping a few centimetres as it starts.
    assert!(carried > 0.8 * opened && carried < opened + 0.03, "the object came {carried} m out with a drawer opened {opened} m");
    assert!((s.target_position().z - object0.z).abs() < 0.01, "and stayed on the drawer's floor");
}

#[test]
fn letting_go_before_the_drawer_is_open_fails() {
    let (mut env, work) = drawer_env();
    hand_at_handle(&mut env, work, 0.05);
    env.step(&with_gripper(1.0)).unwrap();
    let released = env.step(&with_gripper(-1.0)).unwrap();
    assert!(released.terminated && !released.info.success);
    assert_eq!(released.info.failure, Some("released the handle before the goal"));
}

#[test]
fn grasping_another_drawer_fails() {
    let (mut env, work) = drawer_env();
    let other = (0..3).find(|&i| i != work).unwrap();
    stand_before(&mut env, other, 0.6);
    hand_at_handle(&mut env, other, 0.05);
    let result = env.step(&with_gripper(1.0)).unwrap();
    assert_eq!(env.state().unwrap().grasp.held(), Some(Grip::Handle(other)));
    assert!(result.terminated);
    assert_eq!(result.info.failure, Some("grasped a wrong object or handle"));
}

#[test]
fn leaving_the_region_in_front_of_the_drawer_fails() {
    let (mut env, work) = drawer_env();
    let state = env.state_mut().unwrap();
    // 2.5 m out of the counter: beyond the 2 m × 3 m region, and still on the floor.
    let far = state.apartment.articulations[work].handle_frame * nalgebra::Point3::new(2.5, 0.0, 0.0);
    let robot = state.robot.clone();
    let yaw = robot.base_pose(state.data()).unwrap().yaw;
    robot.set_base_pose(&mut state.scene.data, BasePose::new(far.x, far.y, yaw)).unwrap();
    state.scene.data.forward().unwrap();
    let result = env.step(&STILL).unwrap();
    assert_eq!(result.info.failure, Some("the base left the region in front of the articulation"));
}

#[test]
fn close_drawer_starts_with_its_drawer_open_and_what_is_inside_moved_along() {
    let mut env = RearrangeEnv::new(skill_config("close_drawer_mobile")).unwrap();
    for seed in 0..3 {
        env.reset(Some(seed)).unwrap();
        let s = env.state().unwrap();
        let work = s.work_handle.unwrap();
        let q = s.work_joint().unwrap();
        assert!((0.4..=0.5).contains(&q), "the drawer starts open: {q}");
        for (i, handle) in s.grasp.handles.iter().enumerate() {
            if i != work && !handle.is_hinge() {
                assert!((0.0..=0.1).contains(&handle.position(s.data())), "other drawers at most slightly open");
            }
        }
        // The target rests in that drawer: it moved out with it, by the joint's travel.
        let out = s.apartment.articulations[work].handle_frame.rotation * Vector3::x();
        let moved = (s.target_position() - s.goal).dot(&out);
        assert!((moved - q).abs() < 0.02, "the target moved {moved} m with a drawer opened {q} m");
    }
}

#[test]
fn a_held_door_turns_by_the_angle_the_hand_turns_around_its_hinge() {
    let mut env = RearrangeEnv::new(skill_config("open_fridge_mobile")).unwrap();
    env.reset(Some(0)).unwrap();
    let work = env.state().unwrap().work_handle.unwrap();
    assert!(env.state().unwrap().grasp.handles[work].is_hinge());
    stand_before(&mut env, work, 0.7);
    hand_at_handle(&mut env, work, 0.05);
    let handle = *env.state().unwrap().handle().unwrap();
    env.step(&with_gripper(1.0)).unwrap();
    let state = env.state_mut().unwrap();
    assert!(state.holding_work_handle());
    let (anchor, axis) = state.data().joint_anchor_axis(handle.joint).unwrap();
    let q0 = handle.position(state.data());
    // Turn the hand 0.1 rad around the hinge (a teleport of the arm), then let one step pass.
    let ee = state.ee_position();
    let turned = anchor + nalgebra::UnitQuaternion::from_axis_angle(&nalgebra::Unit::new_normalize(axis), 0.1) * (ee - anchor);
    state.perturb_end_effector(turned - ee).unwrap();
    env.step(&STILL).unwrap();
    let state = env.state().unwrap();
    let q1 = handle.position(state.data());
    let actual = {
        let flat = |p: Vector3<f64>| {
            let r = p - anchor;
            r - axis * r.dot(&axis)
        };
        let (a, b) = (flat(ee), flat(state.ee_position()));
        a.cross(&b).dot(&axis).atan2(a.dot(&b))
    };
    assert!((q1 - q0 - actual).abs() < 1e-6, "door turned {} for a hand turned {actual}", q1 - q0);
    assert!(actual > 0.05, "the hand turned {actual}");
}

#[test]
fn the_oracles_open_and_close_drawers_and_the_fridge() {
    // Fixed starts per mobile variant, until two successes (each success checked): the oracles
    // prove the subtasks can be done; their rates over 100 starts are in BENCHMARKS.md (the
    // Close-fridge oracle's is the lowest, 89%).
    for name in ["open_drawer_mobile", "close_drawer_mobile", "open_fridge_mobile", "close_fridge_mobile"] {
        let mut env = RearrangeEnv::new(skill_config(name)).unwrap();
        let mut successes = 0;
        for seed in 0..6 {
            let last = run_oracle(&mut env, seed);
            if last.info.success {
                let s = env.state().unwrap();
                assert!(last.terminated && !last.truncated);
                assert!(s.grasp.held().is_none() && s.ee_to_rest() <= 0.15);
                successes += 1;
                if successes == 2 {
                    break;
                }
            }
        }
        assert_eq!(successes, 2, "{name}: the oracle succeeded in {successes} of 6 starts");
    }
}

#[test]
fn every_skill_config_loads_and_builds_its_environment() {
    let mut paths = Vec::new();
    for dir in ["configs/skills", "configs/skills/ablations"] {
        for entry in std::fs::read_dir(dir).unwrap() {
            let path = entry.unwrap().path();
            if path.extension().is_some_and(|e| e == "toml") {
                paths.push(path);
            }
        }
    }
    assert!(paths.len() >= 30, "{} configs", paths.len());
    for path in paths {
        let config = m3::task::EnvConfig::from_file(&path).unwrap_or_else(|e| panic!("{e}"));
        RearrangeEnv::new(config).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    }
}

#[test]
fn a_region_start_without_its_box_or_container_is_a_clear_error() {
    let mut config = skill_config("open_drawer_mobile");
    config.start_region = None;
    let text = RearrangeEnv::new(config).err().unwrap().to_string();
    assert_eq!(text, "environment: initial_state = \"region\" needs start_region");
    // Pick on open receptacles with a region start: there is no container to put the box in.
    let mut config = skill_config("pick_mobile");
    config.initial_state = m3::task::InitialState::Region;
    config.start_region = Some([[0.3, -0.6], [1.5, 0.6]]);
    let text = RearrangeEnv::new(config).unwrap().reset(Some(0)).unwrap_err().to_string();
    // The episode drawn names the receptacle, and the error names the episode.
    assert!(text.starts_with("episode ") && text.contains(" of episodes/tidy_house/cross_configuration.jsonl.gz: "), "{text}");
    assert!(text.contains(": environment: a region start needs a container, and receptacle "), "{text}");
    assert!(text.ends_with(" has none"), "{text}");
}
