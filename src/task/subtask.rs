//! The subtasks an environment can pose, each a config with its four parts (initial state,
//! reward, success, failure) in its own module; this enum only routes to them.

use nalgebra::Vector3;
use serde::Deserialize;

use super::action::GripperMask;
use super::pick::{self, PickConfig};
use super::place::{self, PlaceConfig};
use super::state::{Distances, EnvState, StepEvents};
use crate::episode::Target;

#[derive(Debug, Clone, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum SubtaskConfig {
    Pick(PickConfig),
    Place(PlaceConfig),
}

/// What one step earned and whether it ended the subtask.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Judgement {
    pub reward: f64,
    pub success: bool,
    pub failure: Option<&'static str>,
}

impl SubtaskConfig {
    pub fn name(&self) -> &'static str {
        match self {
            SubtaskConfig::Pick(_) => "pick",
            SubtaskConfig::Place(_) => "place",
        }
    }

    /// Where the skill works: the target's start s0 (Pick) or its goal s* (Place).
    pub fn goal(&self, target: &Target) -> Vector3<f64> {
        match self {
            SubtaskConfig::Pick(_) => Vector3::from(target.start),
            SubtaskConfig::Place(_) => Vector3::from(target.goal),
        }
    }

    /// The receptacle the skill works at.
    pub fn receptacle<'a>(&self, target: &'a Target) -> &'a str {
        match self {
            SubtaskConfig::Pick(_) => &target.start_receptacle,
            SubtaskConfig::Place(_) => &target.goal_receptacle,
        }
    }

    /// Place starts with the target in the gripper.
    pub fn starts_holding(&self) -> bool {
        matches!(self, SubtaskConfig::Place(_))
    }

    /// The gripper mask of the skill: Pick cannot release, Place cannot grasp again.
    pub fn gripper_mask(&self) -> GripperMask {
        match self {
            SubtaskConfig::Pick(_) => GripperMask::NoRelease,
            SubtaskConfig::Place(_) => GripperMask::NoRegrasp,
        }
    }

    pub fn judge(&self, before: &Distances, s: &EnvState, events: &StepEvents) -> Judgement {
        match self {
            SubtaskConfig::Pick(c) => Judgement {
                reward: pick::reward(c, before, s, events),
                success: pick::success(c, s),
                failure: pick::failure(c, s, events).map(|f| f.name()),
            },
            SubtaskConfig::Place(c) => Judgement {
                reward: place::reward(c, before, s, events),
                success: place::success(c, s),
                failure: place::failure(c, s, events).map(|f| f.name()),
            },
        }
    }
}
