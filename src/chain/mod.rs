//! Skill chaining (the paper's Section 3.3 and its "Evaluation" appendix): the task plans as
//! data, and the stage goals that progressive evaluation counts.
//!
//! Built so far: the plans and the stages with their predicates. The runner that executes a
//! plan skill by skill with the appendix's termination rules, the method configs and
//! `evaluate-task` are still to come.

pub mod plan;
pub mod stages;

pub use plan::{Container, End, PlanStep, Skill, plan};
pub use stages::{Predicate, Progress, Stage, StageError, stages};
