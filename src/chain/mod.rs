//! Skill chaining (the paper's Section 3.3 and its "Evaluation" appendix): the task plans as
//! data, and the stage goals that progressive evaluation counts.
//!
//! Built so far: the plans, the stages with their predicates, method configs (each skill its
//! trained checkpoint or its oracle) and the runner that executes a plan skill by skill.
//! Evaluation seeds, videos and `evaluate-task`'s full interface are still to come.

pub mod plan;
pub mod report;
pub mod runner;
pub mod stages;
pub mod video;

pub use plan::{Container, End, PlanStep, Skill, plan};
pub use runner::{ChainError, EpisodeResult, Method, run_episode};
pub use stages::{Predicate, Progress, Stage, StageError, stages};
