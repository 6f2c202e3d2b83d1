//! Methods: which skill config and which trained checkpoint (or its oracle) each kind of plan
//! step runs, read from a method config (`configs/methods/`) and loaded, checkpoints checked
//! against the skills they fill before anything runs; and what drives a skill's run.

use std::path::{Path, PathBuf};

use serde::Deserialize;

use super::ChainError;
use super::plan::{Container, PlanStep, Skill, plan};
use crate::episode::Task;
use crate::mujoco::Renderer;
use crate::oracle::Oracle;
use crate::rl::RlError;
use crate::rl::act::Acting;
use crate::rl::checkpoint::load_policy;
use crate::rl::network::ActorCritic;
use crate::task::EnvConfig;
use crate::task::observation::ObservationConfig;
use crate::task::state::EnvState;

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
pub(super) struct LearnedSkill {
    policy: ActorCritic,
    observation: ObservationConfig,
}

/// One kind of plan step's skill: its config, and its policy when it is a learned one.
pub(super) struct MethodSkill {
    key: SkillKey,
    pub(super) config: EnvConfig,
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

    pub(super) fn skill(&self, step: &PlanStep) -> Option<&MethodSkill> {
        let key = SkillKey::of(step)?;
        self.skills.iter().find(|s| s.key == key)
    }

    /// The monolithic baseline's policy for `task`; `None` for a modular method.
    pub(super) fn monolithic(&self, task: Task) -> Option<&MethodSkill> {
        self.skills.iter().find(|s| s.key == SkillKey::Monolithic(task))
    }

    pub(super) fn is_monolithic(&self) -> bool {
        self.skills.iter().any(|s| matches!(s.key, SkillKey::Monolithic(_)))
    }

    pub(super) fn needs_renderer(&self) -> bool {
        self.skills.iter().any(|s| s.learned.as_ref().is_some_and(|l| l.observation.needs_renderer()))
    }
}

/// Loads the policy of `path` for `skill` (the config at `skill_path`), refusing one trained
/// for another skill config (unless `other_skills`) or for other observations or actions than
/// the skill's before anything runs.
fn load_skill(path: &Path, skill_path: &Path, skill: &EnvConfig, other_skills: bool) -> Result<LearnedSkill, RlError> {
    let (policy, observation) = load_policy(path, skill_path, skill, other_skills, "allow_other_skills = true in the method config chains it anyway")?;
    Ok(LearnedSkill { policy, observation })
}

/// What drives one skill's run.
pub(super) enum Driver<'a> {
    Oracle(Box<Oracle>),
    Learned { skill: &'a LearnedSkill, acting: Acting },
}

impl Driver<'_> {
    pub(super) fn act(&mut self, state: &mut EnvState, renderer: Option<&mut Renderer>) -> Result<Vec<f32>, ChainError> {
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

impl MethodSkill {
    /// What drives the skill: its policy, or its oracle.
    pub(super) fn driver(&self) -> Driver<'_> {
        match &self.learned {
            Some(learned) => Driver::Learned { skill: learned, acting: Acting::new(&learned.policy, 1) },
            None => Driver::Oracle(Box::new(Oracle::for_config(&self.config))),
        }
    }
}

