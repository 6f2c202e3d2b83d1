//! M3: multi-skill mobile manipulation for object rearrangement, rebuilt headless on MuJoCo.
//!
//! Layers, each importing only those below it (see DESIGN.md): `mujoco` (bindings, model and
//! data, offscreen rendering), then the robot, scenes, episodes, tasks, RL and chaining.

pub mod io;
pub mod mujoco;
