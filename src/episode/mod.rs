//! Home Assistant Benchmark episodes: what one holds (`Episode`), their file format (`format`),
//! the generator (`generator`) and the dataset splits (`split`).

pub mod format;
pub mod generator;
pub mod split;

use std::collections::BTreeMap;
use std::path::PathBuf;

use serde::{Deserialize, Serialize};

pub use format::{read_episodes, write_episodes};
pub use generator::{GenerationStats, generate_episode};
pub use split::{DEFAULT_SEED, Split, Task, load_or_generate, split_path};

/// The `format` field of every episode line, and the version this code writes and reads.
pub const FORMAT: &str = "m3-hab-episode";
pub const VERSION: u32 = 1;

#[derive(Debug, thiserror::Error)]
pub enum EpisodeError {
    #[error("episodes {path}: {message}")]
    File { path: PathBuf, message: String },
    #[error("episodes {path} line {line}: {message}")]
    Line { path: PathBuf, line: usize, message: String },
    #[error("episode generation: {0}")]
    Generation(String),
    #[error(transparent)]
    Scene(#[from] crate::scene::SceneError),
    #[error(transparent)]
    Robot(#[from] crate::robot::RobotError),
    #[error(transparent)]
    Mujoco(#[from] crate::mujoco::MujocoError),
    #[error(transparent)]
    Io(#[from] crate::io::IoError),
}

/// Which apartment an episode happens in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub struct SceneId {
    #[serde(rename = "macro")]
    pub macro_id: usize,
    #[serde(rename = "micro")]
    pub micro_id: usize,
}

/// An object in the scene at the episode's start, at rest.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlacedObject {
    /// Unique in the episode; also the name of its MuJoCo body and free joint.
    pub name: String,
    /// YCB id (a key of `scene::objects::CATALOG`).
    pub ycb_id: String,
    /// The receptacle it rests on.
    pub receptacle: String,
    /// World position of the body origin (m) and orientation (w, x, y, z).
    pub position: [f64; 3],
    pub quaternion: [f64; 4],
}

/// An object to move: from its start s0 (where it rests at the episode's start) to its goal s*.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Target {
    /// The name of a `PlacedObject`.
    pub object: String,
    pub start: [f64; 3],
    pub start_receptacle: String,
    /// Where it rests when put on its goal receptacle (world position of the body origin).
    pub goal: [f64; 3],
    pub goal_quaternion: [f64; 4],
    pub goal_receptacle: String,
}

/// One episode of a HAB task.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Episode {
    pub format: String,
    pub version: u32,
    pub task: Task,
    pub split: Split,
    pub episode_id: usize,
    /// The seed this episode was drawn from (its own; derived from the split's seed).
    pub seed: u64,
    pub scene: SceneId,
    pub objects: Vec<PlacedObject>,
    pub targets: Vec<Target>,
    /// Initial joint position of each drawer and of the fridge door (m or rad).
    pub articulations: BTreeMap<String, f64>,
}

impl Episode {
    pub fn object(&self, name: &str) -> Option<&PlacedObject> {
        self.objects.iter().find(|o| o.name == name)
    }

    /// Index of object `name` in `objects` (the order simulations bind them in).
    pub fn object_index(&self, name: &str) -> Option<usize> {
        self.objects.iter().position(|o| o.name == name)
    }
}
