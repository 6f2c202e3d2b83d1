//! The rearrangement environment (Gymnasium's contract) and the skills' subtasks.
//!
//! The seven skills' subtasks (Pick, Place, Open/Close drawer, Open/Close fridge, Navigate with
//! a point or a region goal), each with stationary and mobile initial states; the continuous
//! and discrete action spaces with per-skill gripper masks; the abstract grasp of objects and
//! handles; collision forces; config-chosen observations (state, depth, laser); and a vector
//! environment. The scripted oracles that drive it are `crate::oracle`.

pub mod action;
pub mod articulated;
pub mod env;
pub mod force;
pub mod grasp;
pub mod monolithic;
pub mod navigate;
pub mod observation;
pub mod pick;
pub mod place;
pub mod reach;
pub mod state;
pub mod subtask;
pub mod vector;

pub use action::{Action, ActionSpace, GripperMask};
pub use env::{EnvConfig, InitialState, RearrangeEnv, StepResult};
pub use subtask::SubtaskConfig;
pub use vector::{VectorEnv, VectorStep};
pub use observation::{Observation, ObservationSpace, Sensor};

#[derive(Debug, thiserror::Error)]
pub enum TaskError {
    #[error("invalid action: {0}")]
    InvalidAction(String),
    #[error("env config {path}: {message}")]
    Config { path: std::path::PathBuf, message: String },
    #[error("environment: {0}")]
    State(String),
    #[error("the simulation diverged ({0}); reset the environment")]
    Diverged(String),
    /// What went wrong starting an episode, with the episode it was drawn from.
    #[error("episode {episode} of {}: {source}", file.display())]
    InEpisode { episode: usize, file: std::path::PathBuf, source: Box<TaskError> },
    #[error(transparent)]
    Episode(#[from] crate::episode::EpisodeError),
    #[error(transparent)]
    Mujoco(#[from] crate::mujoco::MujocoError),
}
