//! Open drawer, Close drawer, Open fridge, Close fridge (the paper's "Skill Learning" appendix):
//! one formula with per-skill coefficients, so one module.
//!
//! r_t = 2 Δ_ee^h·I[!done] + I_grasp + 2 Δ_a^g·I[holding] + I_release + c_r Δ_ee^r·I[done]
//!       + 2.5 I_succ − I[C_1:t > 5000] (fridge) − I_wrong − I[d_ee^h > 0.2]·I[holding]
//!       − I_out − 0.004 ‖a_base‖₁
//!
//! The fridge's force term follows the skill config's force rule (`src/task/force.rs`). Under
//! the reference rule it is the reference implementation's `CollisionPenalty`: a step whose
//! largest contact force on a link other than the gripper's reaches 5000 N costs 1 and ends the
//! episode. Under the summed rule it is the paper's text: every step once the accumulated force
//! has passed 5000 N costs 1, and the episode goes on.
//!
//! "done" is open (Open skills) or closed (Close skills): the joint within the skill's
//! tolerance of its goal, or past it; c_r is 2 for the drawers and 1 for the fridge.

use serde::Deserialize;

use crate::scene::Container;

use super::force::ForceRule;
use super::grasp::Grip;
use super::subtask::{Failure, FailureKind, Verdict};
use super::state::{Distances, EnvState, StepEvents};

/// Which articulation a skill works and which way.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Articulated {
    OpenDrawer,
    CloseDrawer,
    OpenFridge,
    CloseFridge,
}

impl Articulated {
    pub fn name(self) -> &'static str {
        match self {
            Articulated::OpenDrawer => "open_drawer",
            Articulated::CloseDrawer => "close_drawer",
            Articulated::OpenFridge => "open_fridge",
            Articulated::CloseFridge => "close_fridge",
        }
    }

    /// The container the skill opens or closes.
    pub fn container(self) -> Container {
        match self {
            Articulated::OpenDrawer | Articulated::CloseDrawer => Container::Drawer,
            Articulated::OpenFridge | Articulated::CloseFridge => Container::Fridge,
        }
    }

    pub fn is_fridge(self) -> bool {
        self.container() == Container::Fridge
    }

    pub fn opens(self) -> bool {
        matches!(self, Articulated::OpenDrawer | Articulated::OpenFridge)
    }
}

/// The coefficients and thresholds of an Open/Close skill; every field left out takes the
/// paper's value for that skill (see [`ArticulatedParams::of`]).
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ArticulatedConfig {
    pub goal: Option<f64>,
    pub tolerance: Option<f64>,
    pub distance_to_handle: Option<f64>,
    pub grasp_bonus: Option<f64>,
    pub joint_progress: Option<f64>,
    pub release_bonus: Option<f64>,
    pub distance_to_rest: Option<f64>,
    pub success_bonus: Option<f64>,
    pub max_accumulated_force: Option<f64>,
    pub accumulated_force_penalty: Option<f64>,
    pub max_collision_force: Option<f64>,
    pub collision_penalty: Option<f64>,
    pub wrong_grasp_penalty: Option<f64>,
    pub slip_distance: Option<f64>,
    pub slip_penalty: Option<f64>,
    pub out_of_region_penalty: Option<f64>,
    pub base_action_penalty: Option<f64>,
    pub max_joint_speed: Option<f64>,
    pub rest_tolerance: Option<f64>,
    /// The region the base must stay in, in the handle's frame (drawers: the closed handle,
    /// +x out of the counter) or the fridge's frame: [[x_min, y_min], [x_max, y_max]] (m).
    pub allowed_region: Option<[[f64; 2]; 2]>,
}

/// The resolved parameters of one skill.
#[derive(Debug, Clone, PartialEq)]
pub struct ArticulatedParams {
    /// Open skills are done at `goal − tolerance` or beyond, Close skills at `goal + tolerance`
    /// or below (the predicates of the evaluation appendix).
    pub opens: bool,
    pub goal: f64,
    pub tolerance: f64,
    pub distance_to_handle: f64,
    pub grasp_bonus: f64,
    pub joint_progress: f64,
    pub release_bonus: f64,
    pub distance_to_rest: f64,
    pub success_bonus: f64,
    /// Accumulated collision force above which every step is charged (the summed rule; fridge
    /// only).
    pub max_accumulated_force: Option<f64>,
    pub accumulated_force_penalty: f64,
    /// A contact force on a link other than the gripper's at or above which the episode ends
    /// with `collision_penalty` (the reference rule; fridge only).
    pub max_collision_force: Option<f64>,
    pub collision_penalty: f64,
    pub wrong_grasp_penalty: f64,
    pub slip_distance: f64,
    pub slip_penalty: f64,
    pub out_of_region_penalty: f64,
    pub base_action_penalty: f64,
    /// Moving the joint this much toward the goal in one step fails (Open drawer only).
    pub max_joint_speed: Option<f64>,
    pub rest_tolerance: f64,
    pub allowed_region: [[f64; 2]; 2],
}

impl ArticulatedParams {
    /// The paper's values for `skill`, overridden by `config`.
    pub fn of(skill: Articulated, config: &ArticulatedConfig) -> ArticulatedParams {
        let fridge = skill.is_fridge();
        let (goal, tolerance) = match skill {
            Articulated::OpenDrawer => (0.45, 0.05),
            Articulated::CloseDrawer => (0.0, 0.1),
            Articulated::OpenFridge => (std::f64::consts::FRAC_PI_2, 0.15),
            Articulated::CloseFridge => (0.0, 0.15),
        };
        // Drawers: 2 m × 3 m in front of the handle. Fridge: 2 m × 3.2 m in front of its front
        // face (0.375 m from its centre).
        let region = if fridge { [[0.375, -1.6], [2.375, 1.6]] } else { [[0.0, -1.5], [2.0, 1.5]] };
        ArticulatedParams {
            opens: skill.opens(),
            goal: config.goal.unwrap_or(goal),
            tolerance: config.tolerance.unwrap_or(tolerance),
            distance_to_handle: config.distance_to_handle.unwrap_or(2.0),
            grasp_bonus: config.grasp_bonus.unwrap_or(1.0),
            joint_progress: config.joint_progress.unwrap_or(2.0),
            release_bonus: config.release_bonus.unwrap_or(1.0),
            distance_to_rest: config.distance_to_rest.unwrap_or(if fridge { 1.0 } else { 2.0 }),
            success_bonus: config.success_bonus.unwrap_or(2.5),
            max_accumulated_force: config.max_accumulated_force.or(fridge.then_some(5000.0)),
            accumulated_force_penalty: config.accumulated_force_penalty.unwrap_or(1.0),
            max_collision_force: config.max_collision_force.or(fridge.then_some(5000.0)),
            collision_penalty: config.collision_penalty.unwrap_or(1.0),
            wrong_grasp_penalty: config.wrong_grasp_penalty.unwrap_or(1.0),
            slip_distance: config.slip_distance.unwrap_or(0.2),
            slip_penalty: config.slip_penalty.unwrap_or(1.0),
            out_of_region_penalty: config.out_of_region_penalty.unwrap_or(1.0),
            base_action_penalty: config.base_action_penalty.unwrap_or(0.004),
            max_joint_speed: config.max_joint_speed.or((skill == Articulated::OpenDrawer).then_some(0.1)),
            rest_tolerance: config.rest_tolerance.unwrap_or(0.15),
            allowed_region: config.allowed_region.unwrap_or(region),
        }
    }

    /// The joint within tolerance of the goal or past it (open, or closed).
    pub fn done(&self, joint: f64) -> bool {
        if self.opens { joint >= self.goal - self.tolerance } else { joint <= self.goal + self.tolerance }
    }
}

/// Why an Open/Close episode failed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ArticulatedFailure {
    TooMuchForce,
    WrongGrasp,
    Slipped,
    OutOfRegion,
    Undone,
    ReleasedEarly,
    TooFast,
}

impl ArticulatedFailure {
    pub fn name(self) -> &'static str {
        match self {
            ArticulatedFailure::TooMuchForce => "collision force",
            ArticulatedFailure::WrongGrasp => "grasped a wrong object or handle",
            ArticulatedFailure::Slipped => "the handle slipped off the gripper",
            ArticulatedFailure::OutOfRegion => "the base left the region in front of the articulation",
            ArticulatedFailure::Undone => "the articulation moved back after reaching its goal",
            ArticulatedFailure::ReleasedEarly => "released the handle before the goal",
            ArticulatedFailure::TooFast => "moved the articulation too fast",
        }
    }

}

impl From<ArticulatedFailure> for Failure {
    fn from(failure: ArticulatedFailure) -> Failure {
        let kind = match failure {
            ArticulatedFailure::TooMuchForce => FailureKind::Force,
            ArticulatedFailure::WrongGrasp => FailureKind::WrongObject,
            ArticulatedFailure::Slipped | ArticulatedFailure::ReleasedEarly => FailureKind::Dropped,
            ArticulatedFailure::OutOfRegion => FailureKind::RegionLeft,
            ArticulatedFailure::Undone | ArticulatedFailure::TooFast => FailureKind::Other,
        };
        Failure { reason: failure.name(), kind }
    }
}

/// Success (the articulation at its goal, nothing held, the end-effector back near rest) and
/// failure after the step from `before` to `s`.
pub fn evaluate(p: &ArticulatedParams, before: &Distances, s: &EnvState, events: &StepEvents) -> Verdict<ArticulatedFailure> {
    let success = s.work_joint().is_some_and(|q| p.done(q)) && s.grasp.held().is_none() && s.ee_to_rest() <= p.rest_tolerance;
    Verdict { success, failure: failure(p, before, s, events) }
}

/// Whether the base stands in the allowed region.
pub fn in_region(p: &ArticulatedParams, s: &EnvState) -> bool {
    let Some(index) = s.work_handle else { return false };
    let frame = s.apartment.articulations[index].region_frame();
    let Ok(base) = s.robot.base_pose(s.data()) else { return false };
    let local = frame.inverse_transform_point(&nalgebra::Point3::new(base.x, base.y, frame.translation.z));
    let [[x0, y0], [x1, y1]] = p.allowed_region;
    (x0..=x1).contains(&local.x) && (y0..=y1).contains(&local.y)
}

fn failure(p: &ArticulatedParams, before: &Distances, s: &EnvState, events: &StepEvents) -> Option<ArticulatedFailure> {
    let joint = s.work_joint()?;
    let work = s.work_handle.map(Grip::Handle);
    let reference_rule = s.force.rule() == ForceRule::Reference;
    if reference_rule && p.max_collision_force.is_some_and(|limit| s.force.off_gripper >= limit) {
        Some(ArticulatedFailure::TooMuchForce)
    } else if events.picked.is_some() && events.picked != work {
        Some(ArticulatedFailure::WrongGrasp)
    } else if s.holding_work_handle() && s.ee_to_handle() > p.slip_distance {
        Some(ArticulatedFailure::Slipped)
    } else if !in_region(p, s) {
        Some(ArticulatedFailure::OutOfRegion)
    } else if p.done(before.joint) && !p.done(joint) {
        Some(ArticulatedFailure::Undone)
    } else if events.released.is_some() && events.released == work && !p.done(joint) {
        Some(ArticulatedFailure::ReleasedEarly)
    } else if p.max_joint_speed.is_some_and(|v| (before.joint - p.goal).abs() - (joint - p.goal).abs() >= v) {
        Some(ArticulatedFailure::TooFast)
    } else {
        None
    }
}

/// The reward of the step from `before` to `s`, whose `verdict` [`evaluate`] gave.
pub fn reward(p: &ArticulatedParams, before: &Distances, s: &EnvState, events: &StepEvents, verdict: &Verdict<ArticulatedFailure>) -> f64 {
    let now = Distances::of(s);
    let done = p.done(now.joint);
    let work = s.work_handle.map(Grip::Handle);
    let mut r = 0.0;
    if !done {
        r += p.distance_to_handle * (before.ee_to_handle - now.ee_to_handle);
    }
    if events.picked.is_some() && events.picked == work {
        r += p.grasp_bonus;
    }
    if s.holding_work_handle() {
        r += p.joint_progress * ((before.joint - p.goal).abs() - (now.joint - p.goal).abs());
    }
    if events.released.is_some() && events.released == work && done {
        r += p.release_bonus;
    }
    if done {
        r += p.distance_to_rest * (before.ee_to_rest - now.ee_to_rest);
    }
    if verdict.success {
        r += p.success_bonus;
    }
    let summed_rule = s.force.rule() == ForceRule::Summed;
    if summed_rule && p.max_accumulated_force.is_some_and(|limit| s.force.passed(limit)) {
        r -= p.accumulated_force_penalty;
    }
    match verdict.failure {
        Some(ArticulatedFailure::TooMuchForce) => r -= p.collision_penalty,
        Some(ArticulatedFailure::WrongGrasp) => r -= p.wrong_grasp_penalty,
        Some(ArticulatedFailure::Slipped) => r -= p.slip_penalty,
        Some(ArticulatedFailure::OutOfRegion) => r -= p.out_of_region_penalty,
        _ => {}
    }
    r - p.base_action_penalty * (events.base_action[0].abs() + events.base_action[1].abs())
}
