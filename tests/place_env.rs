//! The Place subtask: it starts holding, pays for carrying the object toward its goal, fails on a
//! release away from the goal, and cannot grasp again.

mod common;

use m3::task::{EnvConfig, RearrangeEnv};

fn env() -> RearrangeEnv {
    let text = std::fs::read_to_string("configs/skills/place_mobile.toml").unwrap();
    let text: String = text
        .lines()
        .map(|l| if l.starts_with("sensors") { r#"sensors = ["end_effector_in_base", "holding", "goal_in_base"]"#.to_string() } else { l.to_string() })
        .collect::<Vec<_>>()
        .join("\n");
    let config: EnvConfig = toml::from_str(&text).unwrap();
    RearrangeEnv::new(config).unwrap()
}

const STILL: [f32; 10] = [0.0; 10];

#[test]
fn place_starts_holding_and_pays_four_times_the_distance_the_object_gains() {
    let mut env = env();
    let obs = env.reset(Some(2)).unwrap();
    assert_eq!(obs.state[3], 1.0, "holding at the start");
    assert!(env.state().unwrap().holding_target());
    for step in 0..8 {
        let before = env.state().unwrap().target_to_goal();
        let mut action = STILL;
        action[0] = 0.6;
        action[1] = if step < 4 { 0.5 } else { -0.5 };
        action[3] = 0.5;
        let result = env.step(&action).unwrap();
        let after = env.state().unwrap().target_to_goal();
        let expected = 4.0 * (before - after) - (0.001 * result.info.force).min(0.2) - 0.002;
        assert!((result.reward - expected).abs() < 1e-9, "step {step}: {} vs {expected}", result.reward);
    }
}

#[test]
fn releasing_away_from_the_goal_fails() {
    let mut env = env();
    env.reset(Some(3)).unwrap();
    assert!(env.state().unwrap().target_to_goal() > 0.15, "the goal is away from the start");
    let mut release = STILL;
    release[9] = -1.0;
    let result = env.step(&release).unwrap();
    assert_eq!(result.info.failure, Some("released away from the goal"));
    assert!(result.terminated && !result.info.success);
    assert!(result.reward < -0.9, "{}", result.reward);
}

#[test]
fn a_release_at_the_goal_places_and_place_cannot_grasp_again() {
    let mut env = env();
    env.reset(Some(4)).unwrap();
    // Raise the arm off its rest position, so that placing does not complete the skill at once.
    let mut lift = STILL;
    lift[3] = -1.0;
    lift[5] = 1.0;
    for _ in 0..10 {
        env.step(&lift).unwrap();
    }
    assert!(env.state().unwrap().ee_to_rest() > 0.05);
    // Privileged: make the goal where the object is now, so that releasing places it.
    let state = env.state_mut().unwrap();
    state.goal = state.target_position();
    let mut release = STILL;
    release[9] = -1.0;
    let result = env.step(&release).unwrap();
    assert_eq!(result.info.failure, None, "a release within 15 cm of the goal is a placement");
    assert!(!result.terminated, "the end-effector is away from rest");
    assert!(result.reward > 0.9, "the place bonus: {}", result.reward);
    // The object has barely fallen and is in reach, but Place may not grasp again.
    assert!(env.state().unwrap().ee_to_target() < 0.15);
    let mut grasp = STILL;
    grasp[9] = 1.0;
    env.step(&grasp).unwrap();
    assert!(env.state().unwrap().grasp.held().is_none(), "Place cannot grasp again");
}

#[test]
fn the_fridge_place_oracle_poses_the_arm_on_its_way_in_wherever_that_is_checked_clear() {
    // Starts 24 and 81 ran out of time: the base stood still while the arm posed for the planar
    // reach (20-30 steps in the starts traced), then drove in. Start 51: an unchecked posture on
    // the way to the planned one (the joints do not all arrive together) met the fridge. The arm
    // now poses while the base turns, backs up or drives to the entry, each step checked clear
    // of the fridge (BENCHMARKS.md, "Skill oracles").
    common::oracle_succeeds_from("place_fridge_mobile", &[24, 81, 51]);
}

#[test]
fn a_fridge_place_that_starts_with_the_arm_at_the_fridges_front_backs_it_straight_out_first() {
    // Start 54: the rest-pose forearm reached past the fridge's front, and the oracle's first
    // turn swept it into the top shelf's edge at step 3 (24832 N). Start 27 ran out of time and
    // 47 and 59 met the fridge before the back-up (BENCHMARKS.md, "Skill oracles").
    let (actions, force) = common::oracle_first_steps("place_fridge_mobile", 54, 10);
    assert!(actions[0][0] < 0.0 && actions[0][1] == 0.0, "backs straight: {:?}", &actions[0][..2]);
    assert_eq!(force, 0.0);
    common::oracle_succeeds_from("place_fridge_mobile", &[27, 47, 59]);
}

#[test]
fn a_fridge_place_that_starts_with_the_forearm_in_the_doors_leaf_does_not_turn_it_deeper() {
    // Start 40: the rest-pose forearm stood within the open door's leaf (in the plane). The arm
    // guard measured a clearance of 0 there before and after the oracle's first turn, so let it
    // through, and the forearm and wrist met the door (32826 N in the first step). The guard now
    // counts how deep the arm has gone in (BENCHMARKS.md, "Skill oracles").
    let (_, force) = common::oracle_first_steps("place_fridge_mobile", 40, 10);
    assert_eq!(force, 0.0);
}

#[test]
fn the_fridge_place_oracle_keeps_its_planned_reach_where_a_step_finds_none() {
    // Starts 41 and 53: planned again as the base turned and backed up to the entry, the reach
    // found none from one pose; the plan was dropped, and the inverse-kinematics reach that
    // followed met the shelf's front edge (5.7 and 16 kN). The last plan is now kept.
    common::oracle_succeeds_from("place_fridge_mobile", &[41, 53]);
}

#[test]
fn the_fridge_place_oracle_folds_the_arm_while_backing_out_only_where_the_joints_stay_clear() {
    // Starts 9, 26 and 93: backing out after the release, the arm folding toward rest where its
    // next PD targets were checked clear, the joints (lagging behind them, or a step further on)
    // swung the wrist into the top shelf's underside (21-31 kN). The fold is now checked for the
    // joints as they stand and two steps of targets ahead (BENCHMARKS.md, "Skill oracles").
    common::oracle_succeeds_from("place_fridge_mobile", &[9, 26, 93]);
}

#[test]
fn the_fridge_place_oracle_releases_nearer_the_front_where_no_stance_reaches_the_goal_itself() {
    // Start 18: no stance had a planar reach to the goal itself, and the posing and the inverse-
    // kinematics fallback undid each other until the time ran out. The oracle now also plans
    // releases 4-8 cm nearer the front or the shelf's middle (within the goal's 15 cm), latches
    // the reach once posed at the stance, and releases where the hand stalls with the object
    // within 10 cm of its goal (BENCHMARKS.md, "Skill oracles").
    common::oracle_succeeds_from("place_fridge_mobile", &[18]);
}

#[test]
fn the_fridge_place_oracle_drives_to_its_stance_along_the_line_it_checked() {
    // Start 88: turning in proportion, the base drove off still 0.2 rad off its straight line to
    // the stance and came 7 cm off it, where the grid refused the move; the way round along the
    // geodesic field then cost the time. It now turns at the full rate until a step finishes it.
    common::oracle_succeeds_from("place_fridge_mobile", &[88]);
}
