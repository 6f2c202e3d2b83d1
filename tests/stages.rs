//! Progressive evaluation's stage goals: each predicate on hand-set states, completion that only
//! grows, and stages that count in order.

use std::path::Path;

use m3::chain::{Progress, StageError, stages};
use m3::episode::{Episode, Task, read_episodes};
use m3::scene::Apartment;
use m3::task::state::EnvState;
use nalgebra::Vector3;

fn first_episode(task: &str) -> Episode {
    read_episodes(Path::new(&format!("episodes/{task}/cross_configuration.jsonl.gz"))).unwrap().remove(0)
}

/// The episode's scene with the robot at its default start and target 0 as the state's target.
fn state_of(episode: &Episode) -> EnvState {
    let apartment = Apartment::new(episode.scene.macro_id, episode.scene.micro_id).unwrap();
    let base = apartment.default_robot_start();
    let target = &episode.targets[0];
    let index = episode.object_index(&target.object).unwrap();
    EnvState::new(episode, apartment, base, index, Vector3::from(target.start), &target.start_receptacle.clone()).unwrap()
}

fn object_index(episode: &Episode, target: usize) -> usize {
    episode.object_index(&episode.targets[target].object).unwrap()
}

/// Teleports object `index` to `at`, at rest.
fn put(state: &mut EnvState, index: usize, at: Vector3<f64>) {
    let object = state.grasp.objects[index];
    let pose = nalgebra::Isometry3::from_parts(nalgebra::Translation3::from(at), nalgebra::UnitQuaternion::identity());
    object.set_pose(&mut state.scene.data, &pose);
    state.scene.data.forward().unwrap();
}

fn container_handle(state: &EnvState, episode: &Episode, target: usize) -> usize {
    state.apartment.container_index(&episode.targets[target].start_receptacle).unwrap()
}

fn set_joint(state: &mut EnvState, handle: usize, q: f64) {
    let h = state.grasp.handles[handle];
    h.set_position(&mut state.scene.data, q);
    state.scene.data.forward().unwrap();
}

#[test]
fn the_listings_have_the_papers_stages() {
    let names = |task| stages(task).into_iter().map(|s| s.name).collect::<Vec<_>>().join(" ");
    assert_eq!(names(Task::TidyHouse), "pick_0 place_0 pick_1 place_1 pick_2 place_2 pick_3 place_3 pick_4 place_4");
    assert_eq!(names(Task::PrepareGroceries), "pick_0 place_0 pick_1 place_1 pick_2 place_2");
    assert_eq!(names(Task::SetTable), "open_0 pick_0 place_0 close_0 open_1 pick_1 place_1 close_1");
    // place_4 of TidyHouse: nothing held, all five objects at their goals.
    assert_eq!(stages(Task::TidyHouse)[9].predicates.len(), 6);
}

#[test]
fn set_table_stages_count_in_order_and_never_go_back() {
    let episode = first_episode("set_table");
    let mut state = state_of(&episode);
    let mut progress = Progress::new(&episode, &state.apartment).unwrap();
    let drawer = container_handle(&state, &episode, 0);
    // The drawer is closed: not even open_0 counts, though close_0's drawer predicate holds.
    assert_eq!(progress.update(&state), 0);
    // Just short of open, then open (≥ 0.4 m).
    set_joint(&mut state, drawer, 0.39);
    assert_eq!(progress.update(&state), 0);
    set_joint(&mut state, drawer, 0.41);
    assert_eq!(progress.update(&state), 1);
    // pick_0 needs the bowl held; closing the drawer again does not undo open_0.
    set_joint(&mut state, drawer, 0.0);
    assert_eq!(progress.update(&state), 1);
    let bowl = object_index(&episode, 0);
    let ee = state.robot.end_effector(state.data()).unwrap();
    state.grasp.attach(bowl, &mut state.scene.data, &ee).unwrap();
    assert_eq!(progress.update(&state), 2);
    // place_0: released and within 15 cm of its goal.
    state.grasp.release(&mut state.scene.data);
    let goal = Vector3::from(episode.targets[0].goal);
    put(&mut state, bowl, goal + Vector3::new(0.16, 0.0, 0.0));
    assert_eq!(progress.update(&state), 2, "16 cm from the goal is not at it");
    put(&mut state, bowl, goal + Vector3::new(0.14, 0.0, 0.0));
    assert_eq!(progress.update(&state), 3);
    // close_0 holds now (drawer closed, bowl placed); one stage per step.
    assert_eq!(progress.update(&state), 4);
    // open_1: the fridge open at π/2 − 0.15 or more.
    let fridge = container_handle(&state, &episode, 1);
    set_joint(&mut state, fridge, std::f64::consts::FRAC_PI_2 - 0.16);
    assert_eq!(progress.update(&state), 4);
    set_joint(&mut state, fridge, std::f64::consts::FRAC_PI_2 - 0.14);
    assert_eq!(progress.update(&state), 5);
    // Moving the bowl off its goal breaks pick_1's goal: no progress, none lost.
    put(&mut state, bowl, goal + Vector3::new(0.5, 0.0, 0.0));
    let apple = object_index(&episode, 1);
    let ee = state.robot.end_effector(state.data()).unwrap();
    state.grasp.attach(apple, &mut state.scene.data, &ee).unwrap();
    assert_eq!(progress.update(&state), 5);
    put(&mut state, bowl, goal);
    assert_eq!(progress.update(&state), 6);
    // place_1 then close_1 (the fridge closed at 0.15 rad or less).
    state.grasp.release(&mut state.scene.data);
    put(&mut state, apple, Vector3::from(episode.targets[1].goal));
    assert_eq!(progress.update(&state), 7);
    set_joint(&mut state, fridge, 0.16);
    assert_eq!(progress.update(&state), 7);
    set_joint(&mut state, fridge, 0.14);
    assert_eq!(progress.update(&state), 8);
    assert!(progress.all_completed());
}

#[test]
fn tidy_house_place_needs_the_gripper_empty() {
    let episode = first_episode("tidy_house");
    let mut state = state_of(&episode);
    let mut progress = Progress::new(&episode, &state.apartment).unwrap();
    let first = object_index(&episode, 0);
    // At its goal but never picked: pick_0 is not done, so place_0 cannot count.
    put(&mut state, first, Vector3::from(episode.targets[0].goal));
    assert_eq!(progress.update(&state), 0);
    let ee = state.robot.end_effector(state.data()).unwrap();
    state.grasp.attach(first, &mut state.scene.data, &ee).unwrap();
    assert_eq!(progress.update(&state), 1);
    // Held at the goal is not placed.
    put(&mut state, first, Vector3::from(episode.targets[0].goal));
    assert_eq!(progress.update(&state), 1);
    state.grasp.release(&mut state.scene.data);
    assert_eq!(progress.update(&state), 2);
}

#[test]
fn an_episode_without_the_targets_the_stages_name_is_a_clear_error() {
    let mut episode = first_episode("prepare_groceries");
    episode.targets.truncate(2);
    let apartment = Apartment::new(episode.scene.macro_id, episode.scene.micro_id).unwrap();
    let error = Progress::new(&episode, &apartment).unwrap_err();
    assert!(matches!(error, StageError::NoTarget { target: 2, targets: 2, .. }), "{error}");
    assert_eq!(error.to_string(), format!("episode {}: stage pick_2 names target 2, and the episode has 2", episode.episode_id));
}
