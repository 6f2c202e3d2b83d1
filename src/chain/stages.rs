//! The stage goals of progressive evaluation (the paper's "Progressive Completion Rate"
//! appendix and its three listings): each HAB task is a sequence of stages, each stage a set of
//! predicates on the world; a stage counts once all of its predicates hold, and the stages count
//! in order, so an episode's completion can only grow.

use nalgebra::Vector3;

use crate::episode::{Episode, Task};
use crate::scene::{Apartment, Container};
use crate::task::grasp::Grip;
use crate::task::state::EnvState;

/// An object is `at` its goal within this distance (m).
pub const AT_DISTANCE: f64 = 0.15;
/// Drawer predicates (m): open at or beyond, closed at or below.
pub const DRAWER_OPEN: f64 = 0.4;
pub const DRAWER_CLOSED: f64 = 0.1;
/// Fridge predicates (rad): open at or beyond π/2 − 0.15 (as the reference implementation does),
/// closed at or below 0.15.
pub const FRIDGE_OPEN: f64 = std::f64::consts::FRAC_PI_2 - 0.15;
pub const FRIDGE_CLOSED: f64 = 0.15;

/// One predicate of the listings, naming targets by their index in the episode.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Predicate {
    /// `holding(target_obj|i)`
    Holding(usize),
    /// `not_holding()`
    NotHolding,
    /// `at(target_obj_pos|i,target_goal_pos|i)`
    At(usize),
    /// `opened_drawer(target_marker|i)`: the drawer target i starts in.
    OpenedDrawer(usize),
    ClosedDrawer(usize),
    /// `opened_fridge(target_marker|i)`: the fridge target i starts in.
    OpenedFridge(usize),
    ClosedFridge(usize),
}

/// A stage: its name (`pick_0`, …) and the predicates that make its goal.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Stage {
    pub name: String,
    pub predicates: Vec<Predicate>,
}

fn stage(name: String, predicates: Vec<Predicate>) -> Stage {
    Stage { name, predicates }
}

/// TidyHouse and PrepareGroceries: pick_i holds object i with the earlier ones at their goals;
/// place_i holds nothing with objects 0..=i at their goals.
fn pick_and_place(objects: usize) -> Vec<Stage> {
    let placed = |n: usize| (0..n).map(Predicate::At);
    (0..objects)
        .flat_map(|i| {
            [
                stage(format!("pick_{i}"), std::iter::once(Predicate::Holding(i)).chain(placed(i)).collect()),
                stage(format!("place_{i}"), std::iter::once(Predicate::NotHolding).chain(placed(i + 1)).collect()),
            ]
        })
        .collect()
}

/// The stages of `task`, in the order they count (the appendix's listings).
pub fn stages(task: Task) -> Vec<Stage> {
    use Predicate::*;
    match task {
        Task::TidyHouse => pick_and_place(5),
        Task::PrepareGroceries => pick_and_place(3),
        Task::SetTable => vec![
            stage("open_0".into(), vec![OpenedDrawer(0)]),
            stage("pick_0".into(), vec![Holding(0)]),
            stage("place_0".into(), vec![NotHolding, At(0)]),
            stage("close_0".into(), vec![ClosedDrawer(0), At(0)]),
            stage("open_1".into(), vec![ClosedDrawer(0), At(0), OpenedFridge(1)]),
            stage("pick_1".into(), vec![ClosedDrawer(0), At(0), OpenedFridge(1), Holding(1)]),
            stage("place_1".into(), vec![ClosedDrawer(0), At(0), NotHolding, At(1)]),
            stage("close_1".into(), vec![ClosedDrawer(0), At(0), ClosedFridge(1), At(1)]),
        ],
    }
}

/// A predicate bound to one episode's simulation: indices into the grasp's objects and
/// handles, and the goal positions.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Check {
    Holding(usize),
    NotHolding,
    At(usize, Vector3<f64>),
    JointAtLeast(usize, f64),
    JointAtMost(usize, f64),
}

/// Why a stage could not be bound to an episode.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum StageError {
    #[error("episode {episode}: stage {stage} names target {target}, and the episode has {targets}")]
    NoTarget { episode: usize, stage: String, target: usize, targets: usize },
    #[error("episode {episode}: stage {stage} needs target {target} to start in a {wanted}, and it starts on {receptacle}")]
    NoContainer { episode: usize, stage: String, target: usize, wanted: &'static str, receptacle: String },
    #[error("episode {episode}: no object {object}")]
    NoObject { episode: usize, object: String },
}

/// The stages of one episode, bound to its objects and articulations, and how far the episode
/// has come: the number of stages completed, in order.
#[derive(Debug, Clone)]
pub struct Progress {
    stages: Vec<(String, Vec<Check>)>,
    completed: usize,
}

impl Progress {
    /// Binds `task`'s stages to `episode` in `apartment` (its scene). Object indices follow the
    /// episode's objects, as [`EnvState`]'s grasp does; handle indices follow the apartment's
    /// articulations.
    pub fn new(episode: &Episode, apartment: &Apartment) -> Result<Progress, StageError> {
        let object = |target: usize, stage: &str| -> Result<(usize, Vector3<f64>, &str), StageError> {
            let t = episode.targets.get(target).ok_or_else(|| StageError::NoTarget {
                episode: episode.episode_id,
                stage: stage.to_string(),
                target,
                targets: episode.targets.len(),
            })?;
            let index = episode
                .object_index(&t.object)
                .ok_or_else(|| StageError::NoObject { episode: episode.episode_id, object: t.object.clone() })?;
            Ok((index, Vector3::from(t.goal), &t.start_receptacle))
        };
        let container = |target: usize, stage: &str, kind: Container| -> Result<usize, StageError> {
            let (_, _, receptacle) = object(target, stage)?;
            apartment
                .container_index(receptacle)
                .filter(|&i| apartment.articulations[i].shape.kind == kind)
                .ok_or_else(|| StageError::NoContainer {
                    episode: episode.episode_id,
                    stage: stage.to_string(),
                    target,
                    wanted: if kind == Container::Drawer { "drawer" } else { "fridge" },
                    receptacle: receptacle.to_string(),
                })
        };
        let stages = stages(episode.task)
            .into_iter()
            .map(|s| {
                let checks = s
                    .predicates
                    .iter()
                    .map(|p| {
                        Ok(match *p {
                            Predicate::Holding(i) => Check::Holding(object(i, &s.name)?.0),
                            Predicate::NotHolding => Check::NotHolding,
                            Predicate::At(i) => {
                                let (index, goal, _) = object(i, &s.name)?;
                                Check::At(index, goal)
                            }
                            Predicate::OpenedDrawer(i) => Check::JointAtLeast(container(i, &s.name, Container::Drawer)?, DRAWER_OPEN),
                            Predicate::ClosedDrawer(i) => Check::JointAtMost(container(i, &s.name, Container::Drawer)?, DRAWER_CLOSED),
                            Predicate::OpenedFridge(i) => Check::JointAtLeast(container(i, &s.name, Container::Fridge)?, FRIDGE_OPEN),
                            Predicate::ClosedFridge(i) => Check::JointAtMost(container(i, &s.name, Container::Fridge)?, FRIDGE_CLOSED),
                        })
                    })
                    .collect::<Result<Vec<_>, StageError>>()?;
                Ok((s.name, checks))
            })
            .collect::<Result<Vec<_>, StageError>>()?;
        Ok(Progress { stages, completed: 0 })
    }

    /// The stages' names, in order.
    pub fn names(&self) -> impl Iterator<Item = &str> {
        self.stages.iter().map(|(name, _)| name.as_str())
    }

    /// Stages completed so far.
    pub fn completed(&self) -> usize {
        self.completed
    }

    pub fn all_completed(&self) -> bool {
        self.completed == self.stages.len()
    }

    /// Checks the current stage's goal on `s` and, when it holds, counts it (one stage per call:
    /// call once per control step).
    pub fn update(&mut self, s: &EnvState) -> usize {
        if let Some((_, checks)) = self.stages.get(self.completed)
            && checks.iter().all(|c| holds(c, s))
        {
            self.completed += 1;
        }
        self.completed
    }
}

fn holds(check: &Check, s: &EnvState) -> bool {
    let data = s.data();
    match *check {
        Check::Holding(object) => s.grasp.held() == Some(Grip::Object(object)),
        Check::NotHolding => s.grasp.held().is_none(),
        Check::At(object, goal) => {
            data.body_pose(s.grasp.objects[object].body).is_ok_and(|p| (p.translation.vector - goal).norm() <= AT_DISTANCE)
        }
        Check::JointAtLeast(handle, q) => s.grasp.handles[handle].position(data) >= q,
        Check::JointAtMost(handle, q) => s.grasp.handles[handle].position(data) <= q,
    }
}
