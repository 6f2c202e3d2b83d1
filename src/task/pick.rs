//! Pick(s0), as the paper's "Skill Learning" appendix lays it out: its initial state, reward,
//! success and failure, side by side with the paragraph.
//!
//! r_t = 4 Δ_ee^o·I[!holding] + I_pick + 4 Δ_ee^r·I[holding] + 2.5 I_succ
//!       − min(0.001 C_t, 0.2) − I[C_1:t > 5000] − I_wrong − I[d_ee^o > 0.09]·I[holding] − 0.002
//!
//! (The paper prints max(0.001 C_t, 0.2), which would charge at least 0.2 every step; its Place
//! paragraph and the reference code use min, as here.)

use serde::Deserialize;

use super::grasp::Grip;
use super::subtask::{Failure, FailureKind, Verdict};
use super::state::{Distances, EnvState, StepEvents};

/// The coefficients and thresholds of Pick, all config.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PickConfig {
    pub distance_to_object: f64,
    pub pick_bonus: f64,
    pub distance_to_rest: f64,
    pub success_bonus: f64,
    pub force_penalty: f64,
    pub max_force_penalty: f64,
    pub max_accumulated_force: f64,
    pub accumulated_force_penalty: f64,
    pub wrong_pick_penalty: f64,
    pub slip_distance: f64,
    pub slip_penalty: f64,
    pub slack: f64,
    /// Success needs the end-effector this close to its rest position (m).
    pub rest_tolerance: f64,
}

impl Default for PickConfig {
    fn default() -> PickConfig {
        PickConfig {
            distance_to_object: 4.0,
            pick_bonus: 1.0,
            distance_to_rest: 4.0,
            success_bonus: 2.5,
            force_penalty: 0.001,
            max_force_penalty: 0.2,
            max_accumulated_force: 5000.0,
            accumulated_force_penalty: 1.0,
            wrong_pick_penalty: 1.0,
            slip_distance: 0.09,
            slip_penalty: 1.0,
            slack: 0.002,
            rest_tolerance: 0.05,
        }
    }
}

/// Why a Pick episode failed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PickFailure {
    TooMuchForce,
    WrongObject,
    Slipped,
}

impl PickFailure {
    pub fn name(self) -> &'static str {
        match self {
            PickFailure::TooMuchForce => "accumulated collision force",
            PickFailure::WrongObject => "picked a wrong object",
            PickFailure::Slipped => "the held object slipped",
        }
    }

}

impl From<PickFailure> for Failure {
    fn from(failure: PickFailure) -> Failure {
        let kind = match failure {
            PickFailure::TooMuchForce => FailureKind::Force,
            PickFailure::WrongObject => FailureKind::WrongObject,
            PickFailure::Slipped => FailureKind::Dropped,
        };
        Failure { reason: failure.name(), kind }
    }
}

/// Success (holding the target with the end-effector back at rest) and failure after the step
/// from `_before` to `s`.
pub fn evaluate(config: &PickConfig, _before: &Distances, s: &EnvState, events: &StepEvents) -> Verdict<PickFailure> {
    Verdict { success: s.holding_target() && s.ee_to_rest() <= config.rest_tolerance, failure: failure(config, s, events) }
}

fn failure(config: &PickConfig, s: &EnvState, events: &StepEvents) -> Option<PickFailure> {
    if s.force.passed(config.max_accumulated_force) {
        Some(PickFailure::TooMuchForce)
    } else if events.picked.is_some_and(|g| g != Grip::Object(s.target)) {
        Some(PickFailure::WrongObject)
    } else if s.holding_target() && s.ee_to_target() > config.slip_distance {
        Some(PickFailure::Slipped)
    } else {
        None
    }
}

/// The reward of the step that led from `before` (distances at the previous step) to `s`, whose
/// `verdict` [`evaluate`] gave.
pub fn reward(config: &PickConfig, before: &Distances, s: &EnvState, events: &StepEvents, verdict: &Verdict<PickFailure>) -> f64 {
    let now = Distances::of(s);
    let holding = s.holding_target();
    let mut r = 0.0;
    if holding {
        r += config.distance_to_rest * (before.ee_to_rest - now.ee_to_rest);
    } else {
        r += config.distance_to_object * (before.ee_to_target - now.ee_to_target);
    }
    if events.picked == Some(Grip::Object(s.target)) {
        r += config.pick_bonus;
    }
    if verdict.success {
        r += config.success_bonus;
    }
    r -= s.force.penalty(config.force_penalty, config.max_force_penalty);
    match verdict.failure {
        Some(PickFailure::TooMuchForce) => r -= config.accumulated_force_penalty,
        Some(PickFailure::WrongObject) => r -= config.wrong_pick_penalty,
        Some(PickFailure::Slipped) => r -= config.slip_penalty,
        None => {}
    }
    r - config.slack
}
