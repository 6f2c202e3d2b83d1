//! The monolithic baseline's oracle: the Navigate, Pick and Place oracles in turn, switched by
//! the same privileged phase that picks the baseline's reward (`task::monolithic::phase`).
//! It proves that one target can be fetched the whole way in the baseline's action space (the
//! base at the manipulation skills' 1.5 m/s, no discrete actions) and that its success fires.
//!
//! Each oracle, once engaged, keeps the robot until its own part is done, as a chained skill
//! would: Pick (which drives the base to its stance, possibly out of the region) until the
//! target is held and the end-effector back at rest, Place until the end.

use super::{NavigateOracle, OracleTask, PickPlaceOracle};
use crate::task::action::{ACTION_DIM, Action};
use crate::task::monolithic::{MonolithicConfig, Phase, phase};
use crate::task::state::{Distances, EnvState};

#[derive(Debug, Clone)]
pub struct MonolithicOracle {
    config: MonolithicConfig,
    to_object: NavigateOracle,
    pick: PickPlaceOracle,
    to_goal: NavigateOracle,
    place: PickPlaceOracle,
    picking: bool,
    placing: bool,
}

impl MonolithicOracle {
    pub fn new(config: &MonolithicConfig, base_scale: f64) -> MonolithicOracle {
        MonolithicOracle {
            config: config.clone(),
            to_object: NavigateOracle::new(config.navigate.clone(), base_scale),
            pick: PickPlaceOracle::new(OracleTask::Pick, base_scale),
            to_goal: NavigateOracle::new(config.navigate.clone(), base_scale),
            place: PickPlaceOracle::new(OracleTask::Place, base_scale),
            picking: false,
            placing: false,
        }
    }

    pub fn act(&mut self, s: &EnvState) -> [f32; ACTION_DIM] {
        let now = phase(&self.config, s.delivering, &Distances::of(s));
        self.picking |= now == Phase::Pick;
        self.placing |= now == Phase::Place;
        let pick_done = s.delivering && s.ee_to_rest() <= self.config.pick.rest_tolerance;
        if self.placing {
            self.place.act(s)
        } else if self.picking && !pick_done {
            self.pick.act(s)
        } else if s.delivering {
            drive(self.to_goal.act(s))
        } else {
            drive(self.to_object.act(s))
        }
    }
}

/// The continuous action that drives the base as the discrete navigation action `index` does
/// (normalized: at the continuous action space's scale; stop stands still), the arm and gripper
/// left alone.
fn drive(index: usize) -> [f32; ACTION_DIM] {
    let mut action = [0.0f32; ACTION_DIM];
    if let Ok(navigation) = Action::from_discrete(&[index as f32], 1.0) {
        action[0] = navigation.normalized_base[0] as f32;
        action[1] = navigation.normalized_base[1] as f32;
    }
    action
}
