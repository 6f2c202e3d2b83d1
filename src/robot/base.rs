//! The mobile base, moved kinematically in the plane as in Habitat 2.0: a velocity command
//! proposes a new pose, which is taken only where the robot's footprint is free.

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};

/// Where the base stands: position on the floor (m) and heading (rad, about +z; 0 faces +x).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct BasePose {
    pub x: f64,
    pub y: f64,
    pub yaw: f64,
}

impl BasePose {
    pub fn new(x: f64, y: f64, yaw: f64) -> BasePose {
        BasePose { x, y, yaw }
    }

    pub fn to_isometry(self) -> Isometry3<f64> {
        Isometry3::from_parts(
            Translation3::new(self.x, self.y, 0.0),
            UnitQuaternion::from_axis_angle(&Vector3::z_axis(), self.yaw),
        )
    }

    pub fn from_isometry(pose: &Isometry3<f64>) -> BasePose {
        let t = pose.translation.vector;
        let heading = pose.rotation * Vector3::x();
        BasePose {
            x: t.x,
            y: t.y,
            yaw: heading.y.atan2(heading.x),
        }
    }
}

/// Answers whether the robot's footprint, centred at (x, y), is free (the navigation grid does).
pub trait Footprint {
    fn is_free(&self, x: f64, y: f64) -> bool;
}

/// The outcome of one base command.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BaseMotion {
    pub pose: BasePose,
    /// The translation was refused because the footprint would have collided; the turn was kept.
    pub blocked: bool,
}

/// Integrates `linear` (m/s, forward) and `angular` (rad/s) for `dt` seconds from `pose`,
/// moving along the mean heading of the step. A round base can always turn in place, so a
/// refused move keeps the turn.
pub fn move_base(
    pose: BasePose,
    linear: f64,
    angular: f64,
    dt: f64,
    footprint: &dyn Footprint,
) -> BaseMotion {
    let yaw = wrap_angle(pose.yaw + angular * dt);
    let heading = pose.yaw + 0.5 * angular * dt;
    let x = pose.x + linear * dt * heading.cos();
    let y = pose.y + linear * dt * heading.sin();
    if (x, y) == (pose.x, pose.y) || footprint.is_free(x, y) {
        BaseMotion {
            pose: BasePose { x, y, yaw },
            blocked: false,
        }
    } else {
        BaseMotion {
            pose: BasePose { yaw, ..pose },
            blocked: true,
        }
    }
}

/// The angle in (−π, π].
pub fn wrap_angle(angle: f64) -> f64 {
    let wrapped =
        (angle + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU) - std::f64::consts::PI;
    if wrapped == -std::f64::consts::PI {
        std::f64::consts::PI
    } else {
        wrapped
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Free everywhere left of x = 1.
    struct Wall;
    impl Footprint for Wall {
        fn is_free(&self, x: f64, _y: f64) -> bool {
            x < 1.0
        }
    }

    #[test]
    fn moves_forward_and_turns() {
        let m = move_base(BasePose::new(0.0, 0.0, 0.0), 1.5, 0.0, 1.0 / 30.0, &Wall);
        assert!(!m.blocked);
        assert!((m.pose.x - 0.05).abs() < 1e-12 && m.pose.y == 0.0);
        let m = move_base(
            BasePose::new(0.0, 0.0, std::f64::consts::FRAC_PI_2),
            1.5,
            0.0,
            1.0 / 30.0,
            &Wall,
        );
        assert!((m.pose.y - 0.05).abs() < 1e-12 && m.pose.x.abs() < 1e-12);
        let m = move_base(BasePose::new(0.0, 0.0, 3.1), 0.0, 3.0, 0.1, &Wall);
        assert!((m.pose.yaw - wrap_angle(3.4)).abs() < 1e-12 && m.pose.yaw < 0.0);
    }

    #[test]
    fn a_blocked_move_keeps_the_position_and_the_turn() {
        let m = move_base(BasePose::new(0.98, 0.0, 0.0), 1.5, 1.0, 1.0 / 30.0, &Wall);
        assert!(m.blocked);
        assert_eq!((m.pose.x, m.pose.y), (0.98, 0.0));
        assert!((m.pose.yaw - 1.0 / 30.0).abs() < 1e-12);
    }

    #[test]
    fn isometry_round_trip() {
        let pose = BasePose::new(1.0, -2.0, 2.5);
        let back = BasePose::from_isometry(&pose.to_isometry());
        assert!(
            (back.x - 1.0).abs() < 1e-12
                && (back.y + 2.0).abs() < 1e-12
                && (back.yaw - 2.5).abs() < 1e-12
        );
    }
}
