//! The action space: what a policy's output means, checked before it touches the simulation.
//!
//! Continuous (manipulation skills), 10 values in [−1, 1]: base linear and angular velocity
//! (× `base_scale`, m/s and rad/s), 7 arm joint deltas (× 0.025 rad, added to the PD targets),
//! and the gripper (> 0 grasps, < 0 releases).

use super::TaskError;

pub const ACTION_DIM: usize = 10;
pub const ARM_DIM: usize = 7;
/// Radians per unit of arm action.
pub const ARM_SCALE: f64 = 0.025;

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
        Ok(Action { base_linear: v[0] * base_scale, base_angular: v[1] * base_scale, arm_deltas, gripper: v[ACTION_DIM - 1] })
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
}
