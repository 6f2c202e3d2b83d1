//! The monolithic baseline's subtask (the paper's "Monolithic Baseline" appendix): one policy
//! fetches one target the whole way, Navigate(s0) → Pick(s0) → Navigate(s*) → Place(s*), paid at
//! every step by the reward of the subtask that the true state says is under way (Habitat 2.0's
//! composite reward):
//!
//! - the region-goal navigation reward until the base stands in the region of the end it works
//!   at (the mobile skills' start region: cells within 0.8 m of an object on an open receptacle,
//!   the box in front of the fridge), then Pick's reward (before the target was first held) or
//!   Place's (after);
//! - success is Place's (the target within 15 cm of s*, released, the end-effector at rest);
//!   failure is Pick's (a wrong object, a slip) before the target was held and Place's (a drop
//!   away from s*, a slip) after.
//!
//! The goal sensors show s0 until the target is first held and s* from then on: a policy can
//! tell which from its holding sensor, so the evaluation switches them without privileged state.
//! The paper removes the collision penalty and the collision termination; here they are the
//! config's coefficients (`configs/skills/mono_*.toml` set them to zero and infinity), so the
//! composition itself holds no special case.

use nalgebra::Vector3;
use serde::Deserialize;

use super::navigate::{self, NavigateConfig};
use super::pick::{self, PickConfig};
use super::place::{self, PlaceConfig};
use super::state::{Distances, EnvState, StepEvents};
use super::subtask::{Judgement, Verdict};
use crate::episode::Target;
use crate::scene::{Apartment, DistanceField};

/// The rewards the baseline composes, each with its own coefficients.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MonolithicConfig {
    pub pick: PickConfig,
    pub place: PlaceConfig,
    /// The region-goal navigation reward (`goal` should stay "region", as the paper's).
    pub navigate: NavigateConfig,
}

/// The subtask under way.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Phase {
    /// Navigate(s0): the base is not yet in the region around the target's start.
    ToObject,
    Pick,
    /// Navigate(s*): holding, the base not yet in the region around the goal.
    ToGoal,
    Place,
}

impl Phase {
    pub fn name(self) -> &'static str {
        match self {
            Phase::ToObject => "navigate to the object",
            Phase::Pick => "pick",
            Phase::ToGoal => "navigate to the goal",
            Phase::Place => "place",
        }
    }
}

/// The subtask under way at the distances `d`: `delivering` says whether the target has been
/// held (the goal is s*), the geodesic distance to the goal's region whether the base is in it.
pub fn phase(config: &MonolithicConfig, delivering: bool, d: &Distances) -> Phase {
    let arrived = d.geodesic <= config.navigate.success_distance;
    match (delivering, arrived) {
        (false, false) => Phase::ToObject,
        (false, true) => Phase::Pick,
        (true, false) => Phase::ToGoal,
        (true, true) => Phase::Place,
    }
}

/// The step from `before` to `s`, paid by the subtask that was under way at `before`; judged by
/// Place once the target has been held, by Pick's failures (and no success) before.
pub fn judge(config: &MonolithicConfig, before: &Distances, s: &EnvState, events: &StepEvents) -> Judgement {
    let navigation_reward = || {
        let verdict = navigate::evaluate(&config.navigate, before, s, events);
        navigate::reward(&config.navigate, before, s, events, &verdict)
    };
    if s.delivering {
        let verdict = place::evaluate(&config.place, before, s, events);
        let reward = match phase(config, true, before) {
            Phase::Place => place::reward(&config.place, before, s, events, &verdict),
            _ => navigation_reward(),
        };
        Judgement::of(reward, verdict)
    } else {
        let verdict = pick::evaluate(&config.pick, before, s, events);
        let reward = match phase(config, false, before) {
            Phase::Pick => pick::reward(&config.pick, before, s, events, &verdict),
            _ => navigation_reward(),
        };
        Judgement::of(reward, Verdict { success: false, failure: verdict.failure })
    }
}

/// Where the goal moves once the target is held: its s* on its goal receptacle, with
/// navigation's field to the region around it.
#[derive(Debug, Clone)]
pub struct Delivery {
    pub goal: Vector3<f64>,
    pub receptacle: String,
    pub field: Option<DistanceField>,
}

impl Delivery {
    /// `target`'s goal in `apartment`, with `navigate`'s field to the region around it (`None`
    /// where no navigable cell qualifies).
    pub fn of(navigate: &NavigateConfig, apartment: &Apartment, target: &Target) -> Delivery {
        let goal = Vector3::from(target.goal);
        let field = navigate::goal_field(navigate, apartment, &target.goal_receptacle, goal);
        Delivery { goal, receptacle: target.goal_receptacle.clone(), field }
    }

    /// Moves `s`'s goal on to the delivery, once (`s.delivering` stays set until the state is
    /// retargeted): the environment calls it once the target is held, the chaining runner once
    /// anything is (its holding sensor is all a policy knows).
    pub fn deliver(&self, s: &mut EnvState) {
        if !s.delivering {
            s.deliver(self.goal, &self.receptacle, self.field.clone());
        }
    }
}
