//! The rearrangement environment (Gymnasium's contract) and the skills' subtasks.
//!
//! Built so far: the continuous action space with per-skill gripper masks, the abstract grasp,
//! collision forces, config-chosen observations (state sensors and depth), the Pick and Place
//! subtasks with stationary and mobile initial states, and the Pick oracle. The drawer, fridge
//! and navigation subtasks, navigation's discrete actions, the laser scan, the vector
//! environment and the other oracles are still to come.

pub mod action;
pub mod env;
pub mod grasp;
pub mod observation;
pub mod oracle;
pub mod pick;
pub mod place;
pub mod state;
pub mod subtask;
pub mod vector;

pub use action::{Action, GripperMask};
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
    #[error(transparent)]
    Episode(#[from] crate::episode::EpisodeError),
    #[error(transparent)]
    Mujoco(#[from] crate::mujoco::MujocoError),
}
