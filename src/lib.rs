//! M3: multi-skill mobile manipulation for object rearrangement, rebuilt headless on MuJoCo.
//!
//! Layers, each importing only those below it (see DESIGN.md): `mujoco` (bindings, model and
//! data, offscreen rendering), then the robot, scenes, episodes, tasks, the two drivers of a
//! task's environment (the scripted oracles and RL), and chaining.

pub mod cli;
pub mod distributed;
pub mod io;
pub mod plot;
pub mod rundir;
pub mod mujoco;
pub mod robot;

/// MuJoCo's timestep: physics at 120 Hz, four substeps per 30 Hz control step (the paper's).
pub const PHYSICS_TIMESTEP: f64 = 1.0 / 120.0;
pub mod scene;
pub mod episode;
pub mod task;
pub mod oracle;
pub mod rl;
pub mod chain;
