//! The action space: what a policy's output means, checked before it touches the simulation.
//!
//! Continuous (manipulation skills), 10 values in [−1, 1]: base linear and angular velocity
//! (× `base_scale`, m/s and rad/s), 7 arm joint deltas (× 0.025 rad, added to the PD targets),
//! and the gripper (> 0 grasps, < 0 releases).
//!
//! Discrete (navigation), 20 actions: linear ∈ {−0.5, 0, 0.5, 1} × angular ∈ {−1, −0.5, 0, 0.5, 1}
//! (× `base_scale`, 3.0 for navigation), arm and gripper still; action 7, (0, 0), is stop.

use super::TaskError;

pub const ACTION_DIM: usize = 10;
pub const ARM_DIM: usize = 7;
/// Radians per unit of arm action.
pub const ARM_SCALE: f64 = 0.025;

/// The linear and angular velocities of the discrete actions: action `i` is
/// `(NAV_LINEAR[i / 5], NAV_ANGULAR[i % 5])`.
pub const NAV_LINEAR: [f64; 4] = [-0.5, 0.0, 0.5, 1.0];
pub const NAV_ANGULAR: [f64; 5] = [-1.0, -0.5, 0.0, 0.5, 1.0];
pub const NAV_ACTIONS: usize = NAV_LINEAR.len() * NAV_ANGULAR.len();
/// The discrete action with zero velocities: it ends the skill.
pub const NAV_STOP: usize = 7;

/// The action space of an environment, so that a policy can be built for it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ActionSpace {
    /// `dim` values in [−1, 1].
    Continuous { dim: usize },
    /// One value, an integer in 0..n.
    Discrete { n: usize },
}

/// What the gripper may do in a skill.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Deserialize, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum GripperMask {
    /// Grasp and release as the policy says.
    Free,
    /// Pick: once something is held, it stays held.
    NoRelease,
    /// Place: once released, nothing can be grasped again.
    NoRegrasp,
}

/// A checked continuous action.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Action {
    /// m/s forward and rad/s, already scaled.
    pub base_linear: f64,
    pub base_angular: f64,
    /// Radians to add to each arm joint's PD target.
    pub arm_deltas: [f64; ARM_DIM],
    /// Positive: grasp; negative: release; zero: keep.
    pub gripper: f64,
    /// The (linear, angular) base command before scaling, in [−1, 1].
    pub normalized_base: [f64; 2],
    /// Navigation's stop action.
    pub stop: bool,
}

impl Action {
    /// Checks and scales a raw policy output. Values outside [−1, 1] are clipped (a Gaussian
    /// policy's samples are unbounded); a wrong length or a value that is not finite is an error.
    pub fn from_normalized(values: &[f32], base_scale: f64) -> Result<Action, TaskError> {
        if values.len() != ACTION_DIM {
            return Err(TaskError::InvalidAction(format!("the action has {} values, the action space has {ACTION_DIM}", values.len())));
        }
        if let Some(i) = values.iter().position(|v| !v.is_finite()) {
            return Err(TaskError::InvalidAction(format!("action value {i} is {}", values[i])));
        }
        let v: Vec<f64> = values.iter().map(|&x| f64::from(x).clamp(-1.0, 1.0)).collect();
        let mut arm_deltas = [0.0; ARM_DIM];
        for (d, &x) in arm_deltas.iter_mut().zip(&v[2..2 + ARM_DIM]) {
            *d = x * ARM_SCALE;
        }
        Ok(Action {
            base_linear: v[0] * base_scale,
            base_angular: v[1] * base_scale,
            arm_deltas,
            gripper: v[ACTION_DIM - 1],
            normalized_base: [v[0], v[1]],
            stop: false,
        })
    }

    /// Checks and converts a discrete navigation action: one value, an integer in 0..20.
    pub fn from_discrete(values: &[f32], base_scale: f64) -> Result<Action, TaskError> {
        let &[value] = values else {
            return Err(TaskError::InvalidAction(format!("the action has {} values, a discrete action has 1", values.len())));
        };
        if !(value.is_finite() && value.fract() == 0.0 && (0.0..NAV_ACTIONS as f32).contains(&value)) {
            return Err(TaskError::InvalidAction(format!("discrete action {value} is not an integer in 0..{NAV_ACTIONS}")));
        }
        let index = value as usize;
        let (linear, angular) = (NAV_LINEAR[index / NAV_ANGULAR.len()], NAV_ANGULAR[index % NAV_ANGULAR.len()]);
        Ok(Action {
            base_linear: linear * base_scale,
            base_angular: angular * base_scale,
            arm_deltas: [0.0; ARM_DIM],
            gripper: 0.0,
            normalized_base: [linear, angular],
            stop: index == NAV_STOP,
        })
    }

    /// The action that changes nothing.
    pub fn still() -> Action {
        Action { base_linear: 0.0, base_angular: 0.0, arm_deltas: [0.0; ARM_DIM], gripper: 0.0, normalized_base: [0.0; 2], stop: false }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scales_clips_and_rejects() {
        let mut raw = [0.0f32; ACTION_DIM];
        raw[0] = 0.5;
        raw[3] = 2.0;
        raw[9] = -1.0;
        let a = Action::from_normalized(&raw, 1.5).unwrap();
        assert_eq!(a.base_linear, 0.75);
        assert_eq!(a.arm_deltas[1], ARM_SCALE, "clipped to 1 before scaling");
        assert_eq!(a.gripper, -1.0);
        let text = Action::from_normalized(&raw[..7], 1.5).unwrap_err().to_string();
        assert_eq!(text, "invalid action: the action has 7 values, the action space has 10");
        raw[4] = f32::NAN;
        let text = Action::from_normalized(&raw, 1.5).unwrap_err().to_string();
        assert_eq!(text, "invalid action: action value 4 is NaN");
    }

    #[test]
    fn discrete_actions_cover_the_grid_and_stop_is_zero_velocity() {
        let stop = Action::from_discrete(&[NAV_STOP as f32], 3.0).unwrap();
        assert!(stop.stop && stop.base_linear == 0.0 && stop.base_angular == 0.0);
        let forward_left = Action::from_discrete(&[19.0], 3.0).unwrap();
        assert_eq!((forward_left.base_linear, forward_left.base_angular, forward_left.stop), (3.0, 3.0, false));
        let back_right = Action::from_discrete(&[0.0], 3.0).unwrap();
        assert_eq!((back_right.base_linear, back_right.base_angular), (-1.5, -3.0));
        for bad in [[20.0f32], [-1.0], [2.5], [f32::NAN]] {
            assert!(Action::from_discrete(&bad, 3.0).unwrap_err().to_string().contains("is not an integer in 0..20"));
        }
        assert!(Action::from_discrete(&[1.0, 2.0], 3.0).is_err());
    }
}
