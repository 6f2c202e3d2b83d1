//! The task plans of Section 3.3: the sequence of skills that a perfect task planner gives
//! each HAB task, each step naming its skill, its target and which end of it (s0 or s*), and the
//! container it works in (the paper's subscripts fr and dr), as data.

use crate::episode::Task;
/// The container a step works in, if any (the scene's vocabulary).
pub use crate::scene::Container;

/// The skills a plan chains.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Skill {
    Navigate,
    Pick,
    Place,
    Open,
    Close,
}

/// Which end of a target a step works at (the task's vocabulary).
pub use crate::task::subtask::End;

/// One step of a plan.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct PlanStep {
    pub skill: Skill,
    /// Index of the target in the episode.
    pub target: usize,
    pub end: End,
    pub container: Option<Container>,
}

impl PlanStep {
    const fn new(skill: Skill, target: usize, end: End, container: Option<Container>) -> PlanStep {
        PlanStep { skill, target, end, container }
    }

    /// The paper's notation, e.g. `Navigate_fr(s0^1)` (targets counted from 1).
    pub fn label(&self) -> String {
        let skill = match self.skill {
            Skill::Navigate => "Navigate",
            Skill::Pick => "Pick",
            Skill::Place => "Place",
            Skill::Open => "Open",
            Skill::Close => "Close",
        };
        let container = match self.container {
            Some(Container::Fridge) => "_fr",
            Some(Container::Drawer) => "_dr",
            None => "",
        };
        let end = if self.end == End::Start { "0" } else { "*" };
        format!("{skill}{container}(s{end}^{})", self.target + 1)
    }
}

/// The plan of `task` (Section 3.3).
pub fn plan(task: Task) -> Vec<PlanStep> {
    use Container::{Drawer, Fridge};
    use End::{Goal, Start};
    use Skill::*;
    let fetch = |target: usize, from: Option<Container>, to: Option<Container>| {
        [
            PlanStep::new(Navigate, target, Start, from),
            PlanStep::new(Pick, target, Start, from),
            PlanStep::new(Navigate, target, Goal, to),
            PlanStep::new(Place, target, Goal, to),
        ]
    };
    match task {
        Task::TidyHouse => (0..5).flat_map(|i| fetch(i, None, None)).collect(),
        Task::PrepareGroceries => [fetch(0, Some(Fridge), None), fetch(1, Some(Fridge), None), fetch(2, None, Some(Fridge))].concat(),
        Task::SetTable => vec![
            PlanStep::new(Navigate, 0, Start, Some(Drawer)),
            PlanStep::new(Open, 0, Start, Some(Drawer)),
            PlanStep::new(Pick, 0, Start, Some(Drawer)),
            PlanStep::new(Navigate, 0, Goal, None),
            PlanStep::new(Place, 0, Goal, None),
            PlanStep::new(Navigate, 0, Start, Some(Drawer)),
            PlanStep::new(Close, 0, Start, Some(Drawer)),
            PlanStep::new(Navigate, 1, Start, Some(Fridge)),
            PlanStep::new(Open, 1, Start, Some(Fridge)),
            PlanStep::new(Navigate, 1, Start, Some(Fridge)),
            PlanStep::new(Pick, 1, Start, Some(Fridge)),
            PlanStep::new(Navigate, 1, Goal, None),
            PlanStep::new(Place, 1, Goal, None),
            PlanStep::new(Navigate, 1, Start, Some(Fridge)),
            PlanStep::new(Close, 1, Start, Some(Fridge)),
        ],
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_plans_are_the_papers() {
        let labels = |task| plan(task).iter().map(PlanStep::label).collect::<Vec<_>>().join(" → ");
        assert_eq!(plan(Task::TidyHouse).len(), 20);
        assert!(labels(Task::TidyHouse).starts_with("Navigate(s0^1) → Pick(s0^1) → Navigate(s*^1) → Place(s*^1) → Navigate(s0^2)"));
        assert_eq!(
            labels(Task::PrepareGroceries),
            "Navigate_fr(s0^1) → Pick_fr(s0^1) → Navigate(s*^1) → Place(s*^1) → Navigate_fr(s0^2) → Pick_fr(s0^2) → Navigate(s*^2) → Place(s*^2) → Navigate(s0^3) → Pick(s0^3) → Navigate_fr(s*^3) → Place_fr(s*^3)"
        );
        assert_eq!(
            labels(Task::SetTable),
            "Navigate_dr(s0^1) → Open_dr(s0^1) → Pick_dr(s0^1) → Navigate(s*^1) → Place(s*^1) → Navigate_dr(s0^1) → Close_dr(s0^1) → Navigate_fr(s0^2) → Open_fr(s0^2) → Navigate_fr(s0^2) → Pick_fr(s0^2) → Navigate(s*^2) → Place(s*^2) → Navigate_fr(s0^2) → Close_fr(s0^2)"
        );
    }
}
