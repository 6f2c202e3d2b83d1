//! Place(s*), as the paper's appendix lays it out: the robot starts holding the object, and must
//! release it within 15 cm of the goal and bring the end-effector back to rest.
//!
//! r_t = 4 Δ_o^s*·I[holding] + I_place + 4 Δ_ee^r·I[!holding] + 2.5 I_succ
//!       − min(0.001 C_t, 0.2) − I[C_1:t > 7500] − I_drop − I[d_ee^o > 0.09]·I[holding] − 0.002

use serde::Deserialize;

use super::grasp::Grip;
use super::subtask::{Failure, FailureKind, Verdict};
use super::state::{Distances, EnvState, StepEvents};

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PlaceConfig {
    pub distance_to_goal: f64,
    pub place_bonus: f64,
    pub distance_to_rest: f64,
    pub success_bonus: f64,
    pub force_penalty: f64,
    pub max_force_penalty: f64,
    pub max_accumulated_force: f64,
    pub accumulated_force_penalty: f64,
    pub drop_penalty: f64,
    pub slip_distance: f64,
    pub slip_penalty: f64,
    pub slack: f64,
    /// A release counts as a placement within this distance of the goal (m).
    pub place_tolerance: f64,
    pub rest_tolerance: f64,
}

impl Default for PlaceConfig {
    fn default() -> PlaceConfig {
        PlaceConfig {
            distance_to_goal: 4.0,
            place_bonus: 1.0,
            distance_to_rest: 4.0,
            success_bonus: 2.5,
            force_penalty: 0.001,
            max_force_penalty: 0.2,
            max_accumulated_force: 7500.0,
            accumulated_force_penalty: 1.0,
            drop_penalty: 1.0,
            slip_distance: 0.09,
            slip_penalty: 1.0,
            slack: 0.002,
            place_tolerance: 0.15,
            rest_tolerance: 0.05,
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PlaceFailure {
    TooMuchForce,
    Dropped,
    Slipped,
}

impl PlaceFailure {
    pub fn name(self) -> &'static str {
        match self {
            PlaceFailure::TooMuchForce => "accumulated collision force",
            PlaceFailure::Dropped => "released away from the goal",
            PlaceFailure::Slipped => "the held object slipped",
        }
    }

}

impl From<PlaceFailure> for Failure {
    fn from(failure: PlaceFailure) -> Failure {
        let kind = match failure {
            PlaceFailure::TooMuchForce => FailureKind::Force,
            PlaceFailure::Dropped | PlaceFailure::Slipped => FailureKind::Dropped,
        };
        Failure { reason: failure.name(), kind }
    }
}

/// Success (the object within 15 cm of the goal, not held, and the end-effector back at rest)
/// and failure after the step from `_before` to `s`.
pub fn evaluate(config: &PlaceConfig, _before: &Distances, s: &EnvState, events: &StepEvents) -> Verdict<PlaceFailure> {
    let success = s.grasp.held().is_none() && s.target_to_goal() <= config.place_tolerance && s.ee_to_rest() <= config.rest_tolerance;
    Verdict { success, failure: failure(config, s, events) }
}

fn failure(config: &PlaceConfig, s: &EnvState, events: &StepEvents) -> Option<PlaceFailure> {
    if s.force.passed(config.max_accumulated_force) {
        Some(PlaceFailure::TooMuchForce)
    } else if events.released == Some(Grip::Object(s.target)) && s.target_to_goal() > config.place_tolerance {
        Some(PlaceFailure::Dropped)
    } else if s.holding_target() && s.ee_to_target() > config.slip_distance {
        Some(PlaceFailure::Slipped)
    } else {
        None
    }
}

/// The reward of the step from `before` to `s`, whose `verdict` [`evaluate`] gave.
pub fn reward(config: &PlaceConfig, before: &Distances, s: &EnvState, events: &StepEvents, verdict: &Verdict<PlaceFailure>) -> f64 {
    let now = Distances::of(s);
    let mut r = 0.0;
    if s.holding_target() {
        r += config.distance_to_goal * (before.target_to_goal - now.target_to_goal);
    } else {
        r += config.distance_to_rest * (before.ee_to_rest - now.ee_to_rest);
    }
    if events.released == Some(Grip::Object(s.target)) && s.target_to_goal() <= config.place_tolerance {
        r += config.place_bonus;
    }
    if verdict.success {
        r += config.success_bonus;
    }
    r -= s.force.penalty(config.force_penalty, config.max_force_penalty);
    match verdict.failure {
        Some(PlaceFailure::TooMuchForce) => r -= config.accumulated_force_penalty,
        Some(PlaceFailure::Dropped) => r -= config.drop_penalty,
        Some(PlaceFailure::Slipped) => r -= config.slip_penalty,
        None => {}
    }
    r - config.slack
}
