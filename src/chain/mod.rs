//! Skill chaining (the paper's Section 3.3 and its "Evaluation" appendix): the task plans as
//! data, the stage goals that progressive evaluation counts, methods (`method`: each skill its
//! trained checkpoint or its oracle), the runner that executes a plan skill by skill, and the
//! reports (table, JSON, plot, video) of an evaluation over training and evaluation seeds, the
//! journal that lets a long evaluation resume, and the study that trains and evaluates every
//! method.

pub mod evaluate;
pub mod journal;
pub mod method;
pub mod plan;
pub mod report;
pub mod runner;
pub mod stages;
pub mod study;
pub mod video;

pub use plan::{Container, End, PlanStep, Skill, plan};
pub use method::{Method, MethodConfig};
pub use runner::{EpisodeResult, run_episode};
pub use stages::{Predicate, Progress, Stage, StageError, stages};

use std::path::PathBuf;

use crate::rl::RlError;
use crate::task::TaskError;

/// What can stop a chained evaluation, a study or a method's loading.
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

