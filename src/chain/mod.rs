//! Skill chaining (the paper's Section 3.3 and its "Evaluation" appendix): the task plans as
//! data, the stage goals that progressive evaluation counts, method configs (each skill its
//! trained checkpoint or its oracle), the runner that executes a plan skill by skill, and the
//! reports (table, JSON, plot, video) of an evaluation over training and evaluation seeds, the
//! journal that lets a long evaluation resume, and the study that trains and evaluates every
//! method.

pub mod journal;
pub mod plan;
pub mod report;
pub mod runner;
pub mod stages;
pub mod study;
pub mod video;

pub use plan::{Container, End, PlanStep, Skill, plan};
pub use runner::{ChainError, EpisodeResult, Method, run_episode};
pub use stages::{Predicate, Progress, Stage, StageError, stages};
