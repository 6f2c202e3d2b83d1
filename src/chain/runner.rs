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

use std::path::{Path, PathBuf};

use nalgebra::Vector3;
use serde::Deserialize;

use super::plan::{Container, End, PlanStep, Skill, plan};
use super::stages::{Progress, StageError};
use crate::episode::{Episode, Target, Task};
use crate::mujoco::Renderer;
use crate::rl::RlError;
use crate::rl::act::Acting;
use crate::rl::checkpoint::{Checkpoint, Spaces};
use crate::rl::network::ActorCritic;
use crate::scene::Apartment;
use crate::task::action::Action;
use crate::oracle::Oracle;
use crate::task::monolithic::Delivery;
use crate::task::state::EnvState;
use crate::task::observation::ObservationConfig;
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

#[derive(Debug, thiserror::Error)]
pub enum ChainError {
    #[error("method config {path}: {message}")]
    Config { path: PathBuf, message: String },
    #[error(transparent)]
    Stage(#[from] StageError),
    #[error(transparent)]
    Task(#[from] TaskError),
    #[error(transparent)]
    Scene(#[from] crate::scene::SceneError),
    #[error(transparent)]
    Learning(#[from] RlError),
    #[error(transparent)]
    Render(#[from] crate::mujoco::MujocoError),
    #[error(transparent)]
    Distributed(#[from] crate::distributed::DistributedError),
    #[error(transparent)]
    Episode(#[from] crate::episode::EpisodeError),
    #[error(transparent)]
    Io(#[from] crate::io::IoError),
    #[error("evaluation journal {path}: {message}")]
    Journal { path: PathBuf, message: String },
    #[error("evaluation report {path}: {message}")]
    Report { path: PathBuf, message: String },
    /// What stopped an episode's run, with the episode and the evaluation seed.
    #[error("episode {episode} ({task}), evaluation seed {seed}: {source}")]
    InEpisode { episode: usize, task: &'static str, seed: u64, source: Box<ChainError> },
}

/// The skill config each kind of plan step runs.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SkillPaths {
    pub navigate: PathBuf,
    pub pick: PathBuf,
    pub place: PathBuf,
    pub pick_drawer: PathBuf,
    pub pick_fridge: PathBuf,
    pub place_fridge: PathBuf,
    pub open_drawer: PathBuf,
    pub close_drawer: PathBuf,
    pub open_fridge: PathBuf,
    pub close_fridge: PathBuf,
}

/// The trained policy each kind of plan step runs (`train-skill`'s checkpoints); a kind without
/// one runs its oracle.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CheckpointPaths {
    pub navigate: Option<PathBuf>,
    pub pick: Option<PathBuf>,
    pub place: Option<PathBuf>,
    pub pick_drawer: Option<PathBuf>,
    pub pick_fridge: Option<PathBuf>,
    pub place_fridge: Option<PathBuf>,
    pub open_drawer: Option<PathBuf>,
    pub close_drawer: Option<PathBuf>,
    pub open_fridge: Option<PathBuf>,
    pub close_fridge: Option<PathBuf>,
}

/// The monolithic baseline's policy for one task: its skill config (`kind = "monolithic"`) and
/// its checkpoint (the oracle without one).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MonolithicSkill {
    pub skill: PathBuf,
    pub checkpoint: Option<PathBuf>,
}

/// One policy per task (the monolithic baseline), for the tasks it has one for.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MonolithicPaths {
    pub tidy_house: Option<MonolithicSkill>,
    pub prepare_groceries: Option<MonolithicSkill>,
    pub set_table: Option<MonolithicSkill>,
}

impl MonolithicPaths {
    fn of(&self, task: Task) -> Option<&MonolithicSkill> {
        match task {
            Task::TidyHouse => self.tidy_house.as_ref(),
            Task::PrepareGroceries => self.prepare_groceries.as_ref(),
            Task::SetTable => self.set_table.as_ref(),
        }
    }
}

/// A method config file (`configs/methods/`): a skill per kind of plan step (the modular
/// methods), or a policy per task (`[monolithic]`, the monolithic baseline).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MethodConfig {
    pub name: String,
    pub skills: Option<SkillPaths>,
    #[serde(default)]
    pub checkpoints: CheckpointPaths,
    pub monolithic: Option<MonolithicPaths>,
    /// The skills' training seeds: each checkpoint path's `{seed}` is replaced by each in turn,
    /// and the method is evaluated once per seed (the paper: 3).
    #[serde(default)]
    pub training_seeds: Vec<u64>,
    /// Chain checkpoints trained for another skill config than their slot's (refused
    /// otherwise: a checkpoint in the wrong slot is most often a typo).
    #[serde(default)]
    pub allow_other_skills: bool,
}

impl MethodConfig {
    pub fn from_file(path: &Path) -> Result<MethodConfig, ChainError> {
        let fail = |message: String| ChainError::Config { path: path.to_path_buf(), message };
        let text = std::fs::read_to_string(path).map_err(|e| fail(e.to_string()))?;
        let config: MethodConfig = toml::from_str(&text).map_err(|e| fail(e.message().to_string()))?;
        match (&config.skills, &config.monolithic) {
            (Some(_), None) | (None, Some(_)) => Ok(config),
            (Some(_), Some(_)) => Err(fail("a method has [skills] or [monolithic], not both".into())),
            (None, None) => Err(fail("a method needs [skills] (a skill per kind of plan step) or [monolithic] (a policy per task)".into())),
        }
    }

    /// Whether the method runs `task`: a modular method runs every task, the monolithic
    /// baseline those it has a policy for (none for SetTable, whose plan opens containers).
    pub fn runs(&self, task: Task) -> bool {
        self.monolithic.as_ref().is_none_or(|m| m.of(task).is_some())
    }

    /// Every kind of plan step (or task, for the monolithic baseline) with its skill config,
    /// its checkpoint (if learned) and the subtask its skill config must have.
    fn named(&self) -> Vec<(SkillKey, &PathBuf, &Option<PathBuf>, &'static str)> {
        let c = &self.checkpoints;
        let Some(s) = &self.skills else {
            let monolithic = self.monolithic.as_ref().expect("from_file checks a method has one");
            return Task::ALL
                .into_iter()
                .filter_map(|task| monolithic.of(task).map(|m| (SkillKey::Monolithic(task), &m.skill, &m.checkpoint, "monolithic")))
                .collect();
        };
        vec![
            (SkillKey::Navigate, &s.navigate, &c.navigate, "navigate"),
            (SkillKey::Pick, &s.pick, &c.pick, "pick"),
            (SkillKey::Place, &s.place, &c.place, "place"),
            (SkillKey::PickDrawer, &s.pick_drawer, &c.pick_drawer, "pick"),
            (SkillKey::PickFridge, &s.pick_fridge, &c.pick_fridge, "pick"),
            (SkillKey::PlaceFridge, &s.place_fridge, &c.place_fridge, "place"),
            (SkillKey::OpenDrawer, &s.open_drawer, &c.open_drawer, "open_drawer"),
            (SkillKey::CloseDrawer, &s.close_drawer, &c.close_drawer, "close_drawer"),
            (SkillKey::OpenFridge, &s.open_fridge, &c.open_fridge, "open_fridge"),
            (SkillKey::CloseFridge, &s.close_fridge, &c.close_fridge, "close_fridge"),
        ]
    }

    /// The learned skills that `task`'s plan runs with this method, once each: (skill config,
    /// checkpoint path with its `{seed}`), in plan order.
    pub fn learned_skills(&self, task: Task) -> Vec<(PathBuf, PathBuf)> {
        let mut learned = Vec::new();
        let keys: Vec<SkillKey> =
            if self.monolithic.is_some() { vec![SkillKey::Monolithic(task)] } else { plan(task).iter().filter_map(SkillKey::of).collect() };
        for key in keys {
            if let Some((_, skill, Some(checkpoint), _)) = self.named().into_iter().find(|n| n.0 == key) {
                let pair = (skill.clone(), checkpoint.clone());
                if !learned.contains(&pair) {
                    learned.push(pair);
                }
            }
        }
        learned
    }
}

/// A trained skill: its policy and the observations it was trained with.
struct LearnedSkill {
    policy: ActorCritic,
    observation: ObservationConfig,
}

/// One kind of plan step's skill: its config, and its policy when it is a learned one.
struct MethodSkill {
    key: SkillKey,
    config: EnvConfig,
    learned: Option<LearnedSkill>,
}

/// A method, its skill configs and checkpoints (of one training seed) loaded.
pub struct Method {
    pub name: String,
    /// The training seed of its checkpoints, if it has any.
    pub training_seed: Option<u64>,
    skills: Vec<MethodSkill>,
    fingerprint: u32,
}

/// The kinds of plan step a method names a skill for, or the task a monolithic policy does.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum SkillKey {
    Monolithic(Task),
    Navigate,
    Pick,
    Place,
    PickDrawer,
    PickFridge,
    PlaceFridge,
    OpenDrawer,
    CloseDrawer,
    OpenFridge,
    CloseFridge,
}

impl SkillKey {
    /// Whether `task` runs this kind of skill: its plan has such a step, or it is the task's
    /// monolithic policy.
    fn used_by(self, task: Task) -> bool {
        match self {
            SkillKey::Monolithic(of) => of == task,
            key => plan(task).iter().any(|step| SkillKey::of(step) == Some(key)),
        }
    }

    fn of(step: &PlanStep) -> Option<SkillKey> {
        Some(match (step.skill, step.container) {
            (Skill::Navigate, _) => SkillKey::Navigate,
            (Skill::Pick, None) => SkillKey::Pick,
            (Skill::Pick, Some(Container::Drawer)) => SkillKey::PickDrawer,
            (Skill::Pick, Some(Container::Fridge)) => SkillKey::PickFridge,
            (Skill::Place, None) => SkillKey::Place,
            (Skill::Place, Some(Container::Fridge)) => SkillKey::PlaceFridge,
            (Skill::Open, Some(Container::Drawer)) => SkillKey::OpenDrawer,
            (Skill::Open, Some(Container::Fridge)) => SkillKey::OpenFridge,
            (Skill::Close, Some(Container::Drawer)) => SkillKey::CloseDrawer,
            (Skill::Close, Some(Container::Fridge)) => SkillKey::CloseFridge,
            _ => return None,
        })
    }
}

impl Method {
    /// Reads a method config and every skill config it names; a missing or malformed file, or a
    /// skill config of the wrong kind, is an error naming the file.
    pub fn from_file(path: &Path) -> Result<Method, ChainError> {
        Ok(Method::every_seed(path)?.remove(0))
    }

    /// The method once per training seed of its config (once if it names none).
    pub fn every_seed(path: &Path) -> Result<Vec<Method>, ChainError> {
        Method::load_seeds(path, None, None)
    }

    /// The method once per training seed of `seeds` (of its config's, when `None`; once if its
    /// config names none: it has no checkpoints to choose between), with only the skills that
    /// `task`'s plan runs: a method config names a checkpoint for every kind of plan step of
    /// every task, and a study that has trained what one task needs evaluates that task.
    pub fn for_task(path: &Path, task: Task, seeds: Option<&[u64]>) -> Result<Vec<Method>, ChainError> {
        Method::load_seeds(path, seeds, Some(task))
    }

    fn load_seeds(path: &Path, seeds: Option<&[u64]>, task: Option<Task>) -> Result<Vec<Method>, ChainError> {
        let config = MethodConfig::from_file(path)?;
        if config.training_seeds.is_empty() {
            return Ok(vec![Method::load(path, &config, None, task)?]);
        }
        seeds.unwrap_or(&config.training_seeds).iter().map(|&seed| Method::load(path, &config, Some(seed), task)).collect()
    }

    /// The method with its skills (all of them, or those `task`'s plan runs), their configs
    /// checked and their checkpoints of `training_seed` loaded.
    fn load(path: &Path, config: &MethodConfig, training_seed: Option<u64>, task: Option<Task>) -> Result<Method, ChainError> {
        let fail = |message: String| ChainError::Config { path: path.to_path_buf(), message };
        let seeded = |checkpoint: &Path| match training_seed {
            Some(seed) => PathBuf::from(checkpoint.to_string_lossy().replace("{seed}", &seed.to_string())),
            None => checkpoint.to_path_buf(),
        };
        let mut skills = Vec::new();
        let mut fingerprint = crc32c::crc32c(&training_seed.unwrap_or(u64::MAX).to_le_bytes());
        let mut fold_in = |file: &Path| -> Result<(), ChainError> {
            let bytes = std::fs::read(file).map_err(|e| fail(format!("cannot read {} ({e})", file.display())))?;
            fingerprint = crc32c::crc32c_append(fingerprint, &bytes);
            Ok(())
        };
        fold_in(path)?;
        for (key, skill_path, checkpoint, kind) in config.named() {
            if let SkillKey::Monolithic(task) = key
                && plan(task).iter().any(|step| matches!(step.skill, Skill::Open | Skill::Close))
            {
                return Err(fail(format!(
                    "the monolithic baseline fetches objects (Navigate, Pick, Place); {}'s plan opens and closes containers, which it does not do",
                    task.name()
                )));
            }
            let skill = EnvConfig::from_file(skill_path)?;
            if skill.subtask.name() != kind {
                return Err(fail(format!("{} is a {} skill, where a {kind} skill belongs", skill_path.display(), skill.subtask.name())));
            }
            if task.is_some_and(|task| !key.used_by(task)) {
                continue;
            }
            let learned = checkpoint.as_deref().map(|path| load_skill(&seeded(path), skill_path, &skill, config.allow_other_skills)).transpose()?;
            fold_in(skill_path)?;
            if let Some(checkpoint) = checkpoint {
                fold_in(&seeded(checkpoint))?;
            }
            skills.push(MethodSkill { key, config: skill, learned });
        }
        Ok(Method { name: config.name.clone(), training_seed, skills, fingerprint })
    }

    /// A checksum of what decides this method's results: its training seed and the bytes of its
    /// config, and of the skill configs and checkpoints it runs (an evaluation's journal reuses
    /// a result only for the same fingerprint).
    pub fn fingerprint(&self) -> u32 {
        self.fingerprint
    }

    fn skill(&self, step: &PlanStep) -> Option<&MethodSkill> {
        let key = SkillKey::of(step)?;
        self.skills.iter().find(|s| s.key == key)
    }

    /// The monolithic baseline's policy for `task`; `None` for a modular method.
    fn monolithic(&self, task: Task) -> Option<&MethodSkill> {
        self.skills.iter().find(|s| s.key == SkillKey::Monolithic(task))
    }

    fn is_monolithic(&self) -> bool {
        self.skills.iter().any(|s| matches!(s.key, SkillKey::Monolithic(_)))
    }

    fn needs_renderer(&self) -> bool {
        self.skills.iter().any(|s| s.learned.as_ref().is_some_and(|l| l.observation.needs_renderer()))
    }
}

/// Loads the policy of `path` for `skill` (the config at `skill_path`), refusing one trained
/// for another skill config (unless `other_skills`) or for other observations or actions than
/// the skill's (as its training config turned them) before anything runs.
fn load_skill(path: &Path, skill_path: &Path, skill: &EnvConfig, other_skills: bool) -> Result<LearnedSkill, RlError> {
    let checkpoint = Checkpoint::load(path)?;
    if !other_skills {
        checkpoint.check_skill(skill_path, "allow_other_skills = true in the method config chains it anyway")?;
    }
    let observation = checkpoint.metadata.train.observation_for(&skill.observation);
    let space = observation.space();
    checkpoint.check_spaces(&Spaces::of(&space, skill.action_space()))?;
    let mut policy = ActorCritic::new(&checkpoint.metadata.policy, &space, skill.action_space(), 0)?;
    checkpoint.restore_policy(&mut policy)?;
    Ok(LearnedSkill { policy, observation })
}

/// What drives one skill's run.
enum Driver<'a> {
    Oracle(Box<Oracle>),
    Learned { skill: &'a LearnedSkill, acting: Acting },
}

impl Driver<'_> {
    fn act(&mut self, state: &mut EnvState, renderer: Option<&mut Renderer>) -> Result<Vec<f32>, ChainError> {
        match self {
            Driver::Oracle(oracle) => Ok(oracle.act(state)),
            Driver::Learned { skill, acting } => {
                let observation = skill.observation.observe(state, renderer)?;
                let inputs = acting.inputs(std::slice::from_ref(&observation));
                let decision = acting.decide(&skill.policy, &inputs, None).map_err(RlError::from)?;
                Ok(decision.actions.into_iter().next().expect("one action per environment"))
            }
        }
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
        renderer: if method.needs_renderer() { Some(Renderer::new(&state.scene.model)?) } else { None },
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

/// What drives `skill`: its policy, or its oracle.
fn driver_for<'a>(skill: &'a MethodSkill) -> Driver<'a> {
    match &skill.learned {
        Some(learned) => Driver::Learned { skill: learned, acting: Acting::new(&learned.policy, 1) },
        None => Driver::Oracle(Box::new(Oracle::for_config(&skill.config))),
    }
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
        let (goal, receptacle) = match step.end {
            End::Start => (Vector3::from(target.start), target.start_receptacle.as_str()),
            End::Goal => (Vector3::from(target.goal), target.goal_receptacle.as_str()),
        };
        set_up_skill(&mut run.state, config, object, target, goal, receptacle);
        if !run.run(label, driver_for(skill), config, Rule::Step(step.skill), step.skill == Skill::Place, watch)? {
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
        if !run.run(label, driver_for(skill), config, Rule::Monolithic(&delivery), true, watch)? {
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
