//! The Navigate oracle: follow the goal's geodesic field (its region, or its one point) until
//! the base stands inside it, turn to face the target, and stop, in the 20 discrete actions.
//! A base the grid stops (against a corner it cannot cut) backs up turning for a few steps,
//! then follows the field again. Every turn in place is checked against the arm (`ArmGuard`):
//! beside the open fridge door a turn would carry the arm at rest into its leaf.

use super::{ArmGuard, KEEP_CLEAR, REVERSE_BEYOND, follow_field, in_front_of_work, stood_still, turn_toward};
use crate::task::action::{NAV_ACTIONS, NAV_ANGULAR, NAV_LINEAR, NAV_STOP};
use crate::task::navigate::NavigateConfig;
use crate::scene::DistanceField;
use crate::task::state::EnvState;

/// After this many driving steps without moving, back up turning for so many steps.
const STALLS: usize = 3;
const ESCAPE_STEPS: usize = 6;

#[derive(Debug, Clone)]
pub struct NavigateOracle {
    config: NavigateConfig,
    /// The base pose and the action at the last step, the driving steps in a row that moved
    /// nothing, and the backing-up steps left.
    last: Option<(crate::robot::BasePose, usize)>,
    stalls: usize,
    escape: usize,
    /// The field the base follows, made at the first step: to the goal's cells in front of the
    /// furniture where there are any (the skill that follows works from there; `true`), else
    /// to all of them, kept clear of walls (see
    /// [`crate::scene::NavGrid::distances_keeping_clear`]).
    steering: Option<(DistanceField, bool)>,
    /// The base's speed per unit of action (m/s, rad/s), and the check of its moves.
    base_scale: f64,
    arm_guard: ArmGuard,
}

impl NavigateOracle {
    pub fn new(config: NavigateConfig, base_scale: f64) -> NavigateOracle {
        NavigateOracle { config, last: None, stalls: 0, escape: 0, steering: None, base_scale, arm_guard: ArmGuard::new(false) }
    }

    /// The discrete action for the current state.
    pub fn act(&mut self, s: &EnvState) -> usize {
        let Ok(base) = s.robot.base_pose(s.data()) else { return NAV_STOP };
        if let Some((pose, action)) = self.last {
            let drove = NAV_LINEAR[action / NAV_ANGULAR.len()] != 0.0;
            self.stalls = if drove && stood_still(pose, base, false) { self.stalls + 1 } else { 0 };
        }
        if self.stalls >= STALLS {
            (self.stalls, self.escape) = (0, ESCAPE_STEPS);
        }
        let action = if self.escape > 0 {
            self.escape -= 1;
            closest_action(-0.5, 1.0)
        } else {
            self.navigate(s, base)
        };
        let action = self.guarded(s, action);
        self.last = Some((base, action));
        action
    }

    fn navigate(&mut self, s: &EnvState, base: crate::robot::BasePose) -> usize {
        let Some(field) = &s.goal_field else { return NAV_STOP };
        let (steering, front_only) = self.steering.get_or_insert_with(|| {
            let goal: Vec<_> = s.grid.navigable_cells().filter(|&c| field.at(c) == 0.0).collect();
            let front: Vec<_> = goal.iter().copied().filter(in_front_of_work(s)).collect();
            let front_only = !front.is_empty();
            (s.grid.distances_keeping_clear(if front_only { &front } else { &goal }, KEEP_CLEAR), front_only)
        });
        // Drive until well inside the goal: a cell of the region, or half the point goal's radius
        // (in front, where that was the aim).
        let in_front = !*front_only || s.grid.cell_at(base.x, base.y).is_some_and(|c| in_front_of_work(s)(&c));
        let arrived = in_front && s.geodesic_to_goal() <= (self.config.success_distance / 2.0).min(0.05);
        if !arrived {
            return follow_field(&s.grid, steering, base, REVERSE_BEYOND).map_or(NAV_STOP, |(linear, angular)| closest_action(linear, angular));
        }
        if s.angle_to_goal() > self.config.success_angle / 2.0 {
            let facing = (s.goal.y - base.y).atan2(s.goal.x - base.x);
            let angular = turn_toward(base, facing);
            // Turn in place, at least at the slow rate.
            return closest_action(0.0, if angular > 0.0 { angular.max(0.5) } else { angular.min(-0.5) });
        }
        NAV_STOP
    }

    /// `action` steered clear by the arm guard where it turns in place (driving toward the
    /// goal, a guard that backs away from the door loops with the field that leads past it);
    /// a move the guard would turn into standing still stays as it is (the discrete action that
    /// stands still is stop, which ends the skill).
    fn guarded(&mut self, s: &EnvState, action: usize) -> usize {
        let (linear, angular) = (NAV_LINEAR[action / NAV_ANGULAR.len()], NAV_ANGULAR[action % NAV_ANGULAR.len()]);
        if linear != 0.0 || action == NAV_STOP {
            return action;
        }
        match self.arm_guard.steer(s, self.base_scale, 0.0, angular as f32) {
            [0.0, 0.0] => action,
            [l, a] => closest_action(f64::from(l), f64::from(a)),
        }
    }
}

/// The discrete action (other than stop) nearest the normalized command (linear, angular).
fn closest_action(linear: f64, angular: f64) -> usize {
    (0..NAV_ACTIONS)
        .filter(|&i| i != NAV_STOP)
        .min_by(|&a, &b| {
            let cost = |i: usize| {
                let (l, w) = (NAV_LINEAR[i / NAV_ANGULAR.len()], NAV_ANGULAR[i % NAV_ANGULAR.len()]);
                (l - linear).powi(2) + (w - angular).powi(2)
            };
            cost(a).total_cmp(&cost(b))
        })
        .expect("there are actions besides stop")
}
