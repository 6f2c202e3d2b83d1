//! Reach(s0): bring the end-effector within grasping range of the target object, nothing more.
//! Not one of the paper's skills: Pick's first phase on its own, a small control problem that
//! PPO learns in minutes on a CPU (the learning test in `tests/rl_train.rs`), with Pick's
//! terms and coefficients where it has them.
//!
//! r_t = 4 Δ_ee^o + 2.5 I_succ − min(0.001 C_t, 0.2) − I[C_1:t > 5000] − 0.002

use serde::Deserialize;

use super::state::{Distances, EnvState, StepEvents};
use super::subtask::{Failure, FailureKind, Verdict};

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ReachConfig {
    pub distance_to_object: f64,
    pub success_bonus: f64,
    /// Success: the end-effector this close to the object (m); the grasp's reach by default.
    pub success_distance: f64,
    pub force_penalty: f64,
    pub max_force_penalty: f64,
    pub max_accumulated_force: f64,
    pub accumulated_force_penalty: f64,
    pub slack: f64,
}

impl Default for ReachConfig {
    fn default() -> ReachConfig {
        ReachConfig {
            distance_to_object: 4.0,
            success_bonus: 2.5,
            success_distance: 0.15,
            force_penalty: 0.001,
            max_force_penalty: 0.2,
            max_accumulated_force: 5000.0,
            accumulated_force_penalty: 1.0,
            slack: 0.002,
        }
    }
}

/// Why a Reach episode failed: only the accumulated collision force.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TooMuchForce;

impl From<TooMuchForce> for Failure {
    fn from(_: TooMuchForce) -> Failure {
        Failure { reason: "accumulated collision force", kind: FailureKind::Force }
    }
}

/// Success (the end-effector within `success_distance` of the target) and failure after the
/// step from `_before` to `s`.
pub fn evaluate(config: &ReachConfig, _before: &Distances, s: &EnvState, _events: &StepEvents) -> Verdict<TooMuchForce> {
    Verdict { success: s.ee_to_target() <= config.success_distance, failure: s.force.passed(config.max_accumulated_force).then_some(TooMuchForce) }
}

/// The reward of the step from `before` to `s`, whose `verdict` [`evaluate`] gave.
pub fn reward(config: &ReachConfig, before: &Distances, s: &EnvState, _events: &StepEvents, verdict: &Verdict<TooMuchForce>) -> f64 {
    let now = Distances::of(s);
    let mut r = config.distance_to_object * (before.ee_to_target - now.ee_to_target);
    if verdict.success {
        r += config.success_bonus;
    }
    r -= s.force.penalty(config.force_penalty, config.max_force_penalty);
    if verdict.failure.is_some() {
        r -= config.accumulated_force_penalty;
    }
    r - config.slack
}
