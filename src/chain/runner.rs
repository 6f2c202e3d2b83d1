//! The chaining runner: executes a task's plan on one episode, one skill after another, with the
//! evaluation appendix's termination rules (the runner's own, not the skills' privileged success
//! checks), resetting the arm to rest after each skill, counting the stages as it goes.
//!
//! - Pick ends when something is held and the end-effector is within 15 cm of rest;
//! - Place when nothing is held and the end-effector is within 15 cm of rest (what is still
//!   held at its end is released);
//! - Open and Close when nothing is held and the end-effector is within 15 cm of rest after
//!   having been 30 cm away (the appendix leaves "nothing held" out; the reference
//!   implementation's `ArtObjSkillPolicy` checks it, so that a hand that sweeps a held door past
//!   its rest position does not end the skill);
//! - Navigate when it calls stop;
//! - every skill also at its maximum steps, and the whole task at its own limit.
//!
//! A skill is driven by its trained policy where the method names a checkpoint for it (acting
//! on the observations it was trained with, its most likely action), else by its oracle.
//!
//! The monolithic baseline has no plan to follow: its one policy runs once per target, its goal
//! sensors on the target's s0 and, once anything is held, on its s*; each run ends by Place's
//! rule once something has been held (or at the skill's maximum steps), and what is still held
//! then is released, as the paper forces.

use nalgebra::Vector3;

use super::ChainError;
use super::method::{Driver, Method};
use super::plan::{Skill, plan};
use super::stages::Progress;
use crate::episode::{Episode, Target, Task};
use crate::mujoco::Renderer;
use crate::scene::Apartment;
use crate::task::action::Action;
use crate::task::monolithic::Delivery;
use crate::task::state::EnvState;
use crate::task::{EnvConfig, GripperMask, TaskError};

/// Within this distance of rest (m) the manipulation skills may end.
pub const REST_DISTANCE: f64 = 0.15;
/// Open and Close must first take the end-effector this far from rest (m).
pub const AWAY_DISTANCE: f64 = 0.3;
/// Control steps of the arm's reset to rest after each skill, and of those the first so many
/// move the arm's targets to rest in even steps (the rest let it settle).
pub const ARM_RESET_STEPS: usize = 50;
const ARM_RESET_RAMP: usize = 30;

/// The whole task's step limit.
pub fn task_step_limit(task: Task) -> usize {
    match task {
        Task::TidyHouse => 5000,
        Task::PrepareGroceries => 4000,
        Task::SetTable => 4500,
    }
}

/// How a plan step ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum Ending {
    /// Its termination rule.
    #[serde(rename = "done")]
    Done,
    /// The skill's maximum steps.
    #[serde(rename = "time limit")]
    TimeLimit,
    /// The task's step limit (the step may not have started).
    #[serde(rename = "task limit")]
    TaskLimit,
    /// The physics diverged: the episode ends there.
    #[serde(rename = "diverged")]
    Diverged,
}

impl std::fmt::Display for Ending {
    fn fmt(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        f.write_str(match self {
            Ending::Done => "done",
            Ending::TimeLimit => "time limit",
            Ending::TaskLimit => "task limit",
            Ending::Diverged => "diverged",
        })
    }
}

/// How one plan step ended.
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct StepOutcome {
    pub step: String,
    pub ending: Ending,
    pub steps: usize,
    /// What diverged (MuJoCo's warning, naming the body), where the physics did.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub divergence: Option<String>,
}

/// One episode's evaluation.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct EpisodeResult {
    pub episode_id: usize,
    /// Stages completed, in order (progressive completion).
    pub stages_completed: usize,
    pub stages: usize,
    pub steps: usize,
    pub outcomes: Vec<StepOutcome>,
}

impl EpisodeResult {
    /// Whether the episode completed its task: every stage, in order.
    pub fn completed_the_task(&self) -> bool {
        self.stages_completed == self.stages
    }
}

/// Runs `method` on `episode`: the task's plan, skill after skill, from a start drawn from the
/// evaluation seed `seed` (a uniform navigable cell and heading, the arm at rest).
pub fn run_episode(episode: &Episode, method: &Method, seed: u64) -> Result<EpisodeResult, ChainError> {
    run_episode_watched(episode, method, seed, &mut |_| Ok(()))
}

/// What watches an episode: called after every control step (e.g. to film it).
pub type Watcher<'a> = dyn FnMut(&mut EnvState) -> Result<(), ChainError> + 'a;

/// `run_episode`, calling `watch` after every control step.
pub fn run_episode_watched(episode: &Episode, method: &Method, seed: u64, watch: &mut Watcher) -> Result<EpisodeResult, ChainError> {
    run_in_episode(episode, method, seed, watch)
        .map_err(|e| ChainError::InEpisode { episode: episode.episode_id, task: episode.task.name(), seed, source: Box::new(e) })
}

fn run_in_episode(episode: &Episode, method: &Method, seed: u64, watch: &mut Watcher) -> Result<EpisodeResult, ChainError> {
    let mut apartment = Apartment::new(episode.scene.macro_id, episode.scene.micro_id)?;
    apartment.open_doors(&episode.articulations);
    let base = apartment.random_robot_start(seed ^ (episode.episode_id as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15));
    let first = &episode.targets[0];
    let target0 = object_index(episode, &first.object)?;
    let state = EnvState::new(episode, apartment, base, target0, Vector3::from(first.start), &first.start_receptacle)?;
    let mut run = EpisodeRun {
        progress: Progress::new(episode, &state.apartment)?,
        renderer: if method.needs_renderer() { Some(Renderer::for_depth(&state.scene.model)?) } else { None },
        state,
        limit: task_step_limit(episode.task),
        steps: 0,
        outcomes: Vec::new(),
    };
    if method.is_monolithic() {
        run_monolithic(episode, method, &mut run, watch)?;
    } else {
        run_plan(episode, method, &mut run, watch)?;
    }
    let EpisodeRun { progress, steps, outcomes, .. } = run;
    Ok(EpisodeResult { episode_id: episode.episode_id, stages_completed: progress.completed(), stages: progress.names().count(), steps, outcomes })
}

/// One episode as it runs: the simulation, the stages counted, the steps taken of the task's
/// limit, how each skill ended.
struct EpisodeRun {
    state: EnvState,
    progress: Progress,
    renderer: Option<Renderer>,
    limit: usize,
    steps: usize,
    outcomes: Vec<StepOutcome>,
}

impl EpisodeRun {
    /// The task's steps not yet taken.
    fn budget(&self) -> usize {
        self.limit - self.steps
    }

    /// Runs one skill (see [`run_skill`]), records how it ended, and then (unless the physics
    /// diverged) releases what `release` says to and resets the arm; false once diverged, in
    /// the skill or in the arm's reset after it (recorded as a step of its own: MuJoCo puts a
    /// diverged simulation back to the model's first state, which no skill should go on in).
    fn run(&mut self, label: String, driver: Driver, config: &EnvConfig, rule: Rule, release: bool, watch: &mut Watcher) -> Result<bool, ChainError> {
        let budget = self.budget();
        let (ending, taken, divergence) = run_skill(&mut self.state, driver, self.renderer.as_mut(), config, rule, &mut self.progress, budget, watch)?;
        self.steps += taken;
        let reset_label = format!("arm reset after {label}");
        self.outcomes.push(StepOutcome { step: label, ending, steps: taken, divergence });
        if ending == Ending::Diverged {
            return Ok(false);
        }
        if release && self.state.grasp.held().is_some() {
            self.state.grasp.release(&mut self.state.scene.data);
        }
        let budget = self.budget();
        let (taken, divergence) = reset_arm(&mut self.state, &mut self.progress, budget, watch)?;
        self.steps += taken;
        let diverged = divergence.is_some();
        if diverged {
            self.outcomes.push(StepOutcome { step: reset_label, ending: Ending::Diverged, steps: taken, divergence });
        }
        Ok(!diverged)
    }

    /// Notes a skill the task's step limit left no time for.
    fn out_of_time(&mut self, label: String) -> bool {
        let out = self.steps >= self.limit;
        if out {
            self.outcomes.push(StepOutcome { step: label, ending: Ending::TaskLimit, steps: 0, divergence: None });
        }
        out
    }
}

/// The index of `object` among the episode's objects.
fn object_index(episode: &Episode, object: &str) -> Result<usize, TaskError> {
    episode.object_index(object).ok_or_else(|| TaskError::State(format!("episode {} has no object {object}", episode.episode_id)))
}

/// The task's plan, skill after skill (what Place leaves held is released).
fn run_plan(episode: &Episode, method: &Method, run: &mut EpisodeRun, watch: &mut Watcher) -> Result<(), ChainError> {
    for step in plan(episode.task) {
        let label = step.label();
        if run.out_of_time(label.clone()) {
            continue;
        }
        let skill = method.skill(&step).ok_or_else(|| TaskError::State(format!("the method has no skill for {label}")))?;
        let config = &skill.config;
        let target = &episode.targets[step.target];
        let object = object_index(episode, &target.object)?;
        let (goal, receptacle) = step.end.of(target);
        set_up_skill(&mut run.state, config, object, target, goal, receptacle);
        if !run.run(label, skill.driver(), config, Rule::Step(step.skill), step.skill == Skill::Place, watch)? {
            break;
        }
    }
    Ok(())
}

/// The monolithic baseline: its policy on each target in turn, its goal sensors on the
/// target's s0 and, once anything is held, on its s*; each run ends by Place's rule once
/// something has been held, or at the skill's maximum steps, and whatever is still held then
/// is released (the paper's forced release at the end of execution).
fn run_monolithic(episode: &Episode, method: &Method, run: &mut EpisodeRun, watch: &mut Watcher) -> Result<(), ChainError> {
    let skill = method
        .monolithic(episode.task)
        .ok_or_else(|| TaskError::State(format!("the method has no monolithic policy for {}", episode.task.name())))?;
    let config = &skill.config;
    for (i, target) in episode.targets.iter().enumerate() {
        let label = format!("Monolithic(s0^{0} → s*^{0})", i + 1);
        if run.out_of_time(label.clone()) {
            continue;
        }
        let object = object_index(episode, &target.object)?;
        let delivery = set_up_skill(&mut run.state, config, object, target, Vector3::from(target.start), &target.start_receptacle)
            .ok_or_else(|| TaskError::State("a monolithic skill config delivers its target: its subtask must be \"monolithic\"".into()))?;
        if !run.run(label, skill.driver(), config, Rule::Monolithic(&delivery), true, watch)? {
            break;
        }
    }
    Ok(())
}

/// Points the chain's state at `target` (object `object`) for the skill of `config`, working at
/// `goal` on `receptacle`: the grid rebuilt with the doors as they stand, and the subtask's own
/// set-up, as a skill's environment starts it. Returns the monolithic baseline's delivery.
pub fn set_up_skill(state: &mut EnvState, config: &EnvConfig, object: usize, target: &Target, goal: Vector3<f64>, receptacle: &str) -> Option<Delivery> {
    state.retarget(object, goal, receptacle);
    refresh_grid(state, config);
    config.subtask.setup(&state.apartment, target, goal, receptacle).apply(state)
}

/// Rebuilds the navigation grid with the doors as they stand now (skills open and close them),
/// leaving out a door the coming skill itself moves, as the skill environments do.
fn refresh_grid(state: &mut EnvState, config: &EnvConfig) {
    let data = state.data();
    let joints = state.apartment.articulations.iter().zip(&state.grasp.handles).map(|(a, h)| (a.shape.joint.clone(), h.position(data))).collect();
    let container = state.work_handle.map(|index| state.apartment.articulations[index].shape.joint.clone());
    let doors = config.subtask.grid_doors(joints, container.as_deref());
    state.apartment.open_doors(&doors);
    state.grid = state.apartment.grid.clone();
}

/// One skill, driven by `driver`, until its termination rule, its maximum steps or the task's
/// remaining `budget`; returns how it ended, the steps it took and what diverged (if it did).
#[allow(clippy::too_many_arguments)]
fn run_skill(
    state: &mut EnvState,
    mut driver: Driver,
    mut renderer: Option<&mut Renderer>,
    config: &EnvConfig,
    rule: Rule,
    progress: &mut Progress,
    budget: usize,
    watch: &mut Watcher,
) -> Result<(Ending, usize, Option<String>), ChainError> {
    let mask = config.subtask.gripper_mask();
    let mut been_away = false;
    for taken in 1..=config.max_steps.min(budget) {
        let raw = driver.act(state, renderer.as_deref_mut())?;
        let action = config.parse_action(&raw)?;
        match state.control_step(&action, mask) {
            Ok(_) => {}
            Err(TaskError::Diverged(what)) => return Ok((Ending::Diverged, taken, Some(what))),
            Err(e) => return Err(e.into()),
        }
        if let (Rule::Monolithic(delivery), Some(_)) = (rule, state.grasp.held()) {
            delivery.deliver(state);
        }
        progress.update(state);
        watch(state)?;
        been_away |= state.ee_to_rest() >= AWAY_DISTANCE;
        let seen = Seen {
            stopped: action.stop,
            holding: state.grasp.held().is_some(),
            at_rest: state.ee_to_rest() <= REST_DISTANCE,
            been_away,
            delivering: state.delivering,
        };
        if rule.ended(seen) {
            return Ok((Ending::Done, taken, None));
        }
    }
    Ok((if budget < config.max_steps { Ending::TaskLimit } else { Ending::TimeLimit }, config.max_steps.min(budget), None))
}

/// What ends a skill's run: a plan step's termination rule, or the monolithic baseline's
/// (Place's, once something has been held; the run also moves its goal on to the delivery then).
#[derive(Clone, Copy)]
enum Rule<'a> {
    Step(Skill),
    Monolithic(&'a Delivery),
}

impl Rule<'_> {
    fn ended(self, seen: Seen) -> bool {
        match self {
            Rule::Step(skill) => ended_by_rule(skill, seen),
            Rule::Monolithic(_) => seen.delivering && ended_by_rule(Skill::Place, seen),
        }
    }
}

/// What a termination rule looks at after a control step.
#[derive(Debug, Clone, Copy)]
struct Seen {
    /// Navigation called stop.
    stopped: bool,
    /// Anything is held: an object or a handle.
    holding: bool,
    /// The end-effector is within [`REST_DISTANCE`] of rest.
    at_rest: bool,
    /// The end-effector has been [`AWAY_DISTANCE`] from rest since the step began.
    been_away: bool,
    /// The monolithic baseline's goal has moved on to the target's s*.
    delivering: bool,
}

/// Whether `skill` has ended by its termination rule (see the module's header).
fn ended_by_rule(skill: Skill, seen: Seen) -> bool {
    match skill {
        Skill::Navigate => seen.stopped,
        Skill::Pick => seen.holding && seen.at_rest,
        Skill::Place => !seen.holding && seen.at_rest,
        Skill::Open | Skill::Close => seen.been_away && seen.at_rest && !seen.holding,
    }
}

/// Moves the arm's PD targets to the rest pose over [`ARM_RESET_RAMP`] steps and lets it settle,
/// [`ARM_RESET_STEPS`] in all (or what is left of the task's budget); returns the steps taken
/// and what diverged, if the physics did (which ends the reset). The stiff arm sent to rest in
/// one step swings through whatever a skill left it reaching into, and the contact forces of
/// that swing can make the physics diverge.
fn reset_arm(state: &mut EnvState, progress: &mut Progress, budget: usize, watch: &mut Watcher) -> Result<(usize, Option<String>), ChainError> {
    let data = &state.scene.data;
    let step: Vec<f64> = state.robot.rest_pose().iter().zip(state.robot.arm_targets(data)).map(|(rest, now)| (rest - now) / ARM_RESET_RAMP as f64).collect();
    let still = Action::still();
    for taken in 0..ARM_RESET_STEPS.min(budget) {
        if taken < ARM_RESET_RAMP {
            state.robot.add_to_arm_targets(&mut state.scene.data, &step);
        }
        match state.control_step(&still, GripperMask::NoRelease) {
            Ok(_) => {}
            Err(TaskError::Diverged(what)) => return Ok((taken + 1, Some(what))),
            Err(e) => return Err(e.into()),
        }
        progress.update(state);
        watch(state)?;
    }
    Ok((ARM_RESET_STEPS.min(budget), None))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn seen(holding: bool, at_rest: bool, been_away: bool) -> Seen {
        Seen { stopped: false, holding, at_rest, been_away, delivering: false }
    }

    #[test]
    fn open_and_close_end_back_at_rest_after_leaving_it_with_nothing_held() {
        for skill in [Skill::Open, Skill::Close] {
            assert!(ended_by_rule(skill, seen(false, true, true)));
            assert!(!ended_by_rule(skill, seen(false, true, false)), "never left rest");
            assert!(!ended_by_rule(skill, seen(true, true, true)), "a hand that sweeps a held door past rest goes on");
            assert!(!ended_by_rule(skill, seen(false, false, true)));
        }
    }

    #[test]
    fn pick_place_and_navigate_end_by_their_own_rules() {
        assert!(ended_by_rule(Skill::Pick, seen(true, true, false)));
        assert!(!ended_by_rule(Skill::Pick, seen(false, true, false)));
        assert!(ended_by_rule(Skill::Place, seen(false, true, false)));
        assert!(!ended_by_rule(Skill::Place, seen(true, true, false)));
        assert!(!ended_by_rule(Skill::Navigate, seen(false, true, true)));
        assert!(ended_by_rule(Skill::Navigate, Seen { stopped: true, ..seen(false, false, false) }));
    }
}
