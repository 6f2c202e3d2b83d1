//! The Open/Close oracles.
//!
//! Drawer: stand 0.55 m in front of the handle facing the counter (mobile), bring the
//! end-effector 10 cm in front of the handle with inverse kinematics, the gripper level and
//! pointing at the drawer, grasp, pull (push) it along the drawer's axis 2 cm per step by backing
//! (driving) the base, or with the arm alone when the base may not move, release at the goal,
//! draw the hand back out and return to the rest pose.
//!
//! Fridge: the hand grasps the handle from just past the door's free edge (4 cm beyond it, the
//! handle within the grasp's reach), so that it never has to go through the door, then sweeps
//! the door around the hinge 0.04 rad per step. Opening works from one stance, 1.3 m in front of
//! the fridge and to the handle's side; closing a door that stands open up to 135° sweeps too
//! wide an arc for one stance, so the base follows the hand around the hinge on a 1.3 m circle,
//! between the angles where it stays in front of the fridge.

use nalgebra::{Isometry3, Point3, Vector3};

use super::{follow_field, reach_pointing, toward_rest_pose, turn_toward};
use crate::robot::BasePose;
use crate::robot::base::wrap_angle;
use crate::scene::DistanceField;
use crate::task::action::ACTION_DIM;
use crate::task::articulated::{Articulated, ArticulatedConfig, ArticulatedParams};
use crate::task::state::EnvState;

/// Where the base stands for a drawer: this far in front of the handle (m), or anywhere in this
/// box (the handle's frame, x counted from where the handle is now).
const DRAWER_STANCE: f64 = 0.55;
const DRAWER_STANCE_BOX: [[f64; 2]; 2] = [[0.4, -0.35], [0.85, 0.35]];
/// The hand grasps a drawer's handle from this far out of it (m).
const DRAWER_GRIP_OUT: f64 = 0.10;
/// The hand pulls or pushes a drawer this much per step (m).
const DRAWER_STEP: f64 = 0.02;
/// Mobile: the base carries a held drawer at this normalized speed (0.02 m per step at the
/// manipulation skills' 1.5 m/s).
const DRAWER_BASE_SPEED: f64 = 0.4;
/// The fridge's grasp point in the door's frame (hinge at the origin, the door along −y,
/// its outer face at +x): just past the free edge, at the handle's height.
const FRIDGE_GRIP: [f64; 3] = [0.06, -0.84, 1.0];
/// Opening stance in the fridge's frame (m), and the circle the base follows when closing.
const FRIDGE_OPEN_STANCE: [f64; 2] = [1.3, -0.6];
const FRIDGE_CIRCLE: f64 = 1.3;
/// The base's angles around the hinge (fridge frame, rad) that keep it in front of the fridge.
const FRIDGE_CIRCLE_ANGLES: std::ops::RangeInclusive<f64> = -0.7..=0.9;
/// The hand sweeps the door this much per step (rad).
const FRIDGE_STEP: f64 = 0.04;
/// Grasp once the hand is this close to its aim (m); the base is at its stance this close.
const CLOSE_ENOUGH: f64 = 0.03;
const AT_STANCE: f64 = 0.08;
/// Draw the hand back this far after releasing, for at most so many steps.
const RETRACT: f64 = 0.12;
const MAX_RETRACT_STEPS: usize = 12;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Phase {
    Approach,
    Reach,
    Move,
    Retract,
    Rest,
}

#[derive(Debug, Clone)]
pub struct ArticulatedOracle {
    skill: Articulated,
    params: ArticulatedParams,
    mobile: bool,
    phase: Phase,
    /// The stance cells' geodesic field (mobile), made at the first step.
    stance: Option<DistanceField>,
    /// Where to draw the hand back to after the release, and the steps spent on it.
    retract_to: Option<Vector3<f64>>,
    retract_steps: usize,
}

impl ArticulatedOracle {
    pub fn new(skill: Articulated, overrides: &ArticulatedConfig, mobile: bool) -> ArticulatedOracle {
        ArticulatedOracle {
            skill,
            params: ArticulatedParams::of(skill, overrides),
            mobile,
            phase: if mobile { Phase::Approach } else { Phase::Reach },
            stance: None,
            retract_to: None,
            retract_steps: 0,
        }
    }

    pub fn act(&mut self, s: &EnvState) -> [f32; ACTION_DIM] {
        let still = [0.0f32; ACTION_DIM];
        let (Some(index), Some(joint), Ok(base)) = (s.work_handle, s.work_joint(), s.robot.base_pose(s.data())) else { return still };
        let articulation = &s.apartment.articulations[index];
        if self.phase == Phase::Move && !s.holding_work_handle() {
            // The grasp was lost (it cannot be, short of a failure that ends the episode).
            self.phase = Phase::Reach;
        }
        let grip = self.grip_point(s);
        match self.phase {
            Phase::Approach => {
                let (stand, face) = self.stance(s, joint);
                let field = self.stance.get_or_insert_with(|| {
                    // A drawer: anywhere in a box in front of the handle, so that a start
                    // already there only turns. The fridge: near the stance point.
                    let mut cells = if self.skill.is_fridge() {
                        s.grid.cells_within(stand[0], stand[1], AT_STANCE)
                    } else {
                        let [lo, hi] = DRAWER_STANCE_BOX;
                        s.grid.cells_in_box(&articulation.handle_frame, [joint + lo[0], lo[1]], [joint + hi[0], hi[1]])
                    };
                    if cells.is_empty() {
                        cells = s.grid.cells_within(stand[0], stand[1], 0.3);
                    }
                    s.grid.distances_from(&cells)
                });
                // At a stance cell, or where no path leads to one (then work from here).
                let distance = s.grid.cell_at(base.x, base.y).map_or(f64::INFINITY, |c| field.at(c));
                let arrived = distance == 0.0 || distance.is_infinite();
                let mut action = still;
                if !arrived {
                    if let Some((linear, angular)) = follow_field(&s.grid, field, base) {
                        action[0] = linear as f32;
                        action[1] = angular as f32;
                    }
                    return action;
                }
                if wrap_angle(face - base.yaw).abs() > 0.05 {
                    action[1] = turn_toward(base, face) as f32;
                    return action;
                }
                self.phase = Phase::Reach;
                self.act(s)
            }
            Phase::Reach => {
                let error = grip - s.ee_position();
                if error.norm() < CLOSE_ENOUGH {
                    let mut action = still;
                    action[9] = 1.0;
                    self.phase = Phase::Move;
                    return action;
                }
                reach_pointing(s, error, self.pointing(s, base)).unwrap_or(still)
            }
            Phase::Move => {
                if self.params.done(joint) && (joint - self.params.goal).abs() <= self.params.tolerance * 0.6 {
                    let mut action = still;
                    action[9] = -1.0;
                    self.phase = Phase::Retract;
                    return action;
                }
                if self.skill.is_fridge() {
                    self.move_door(s, base, articulation.furniture_frame)
                } else {
                    self.move_drawer(s, articulation.handle_frame, joint)
                }
            }
            Phase::Retract => {
                let out = self.retreat_direction(s);
                let to = *self.retract_to.get_or_insert(s.ee_position() + out * RETRACT);
                self.retract_steps += 1;
                let error = to - s.ee_position();
                if error.norm() < CLOSE_ENOUGH || self.retract_steps > MAX_RETRACT_STEPS {
                    self.phase = Phase::Rest;
                    return toward_rest_pose(s);
                }
                let mut action = reach_pointing(s, error, self.pointing(s, base)).unwrap_or(still);
                if self.mobile && !self.skill.is_fridge() {
                    // Step back from the drawer too, so that the arm folds to rest clear of it.
                    action[0] = -DRAWER_BASE_SPEED as f32;
                }
                action
            }
            Phase::Rest => toward_rest_pose(s),
        }
    }

    /// Where the hand grasps: 10 cm out from a drawer's handle (within the grasp's reach, and
    /// clear of the counter top above it, whatever the wrist's pitch); past the fridge door's edge.
    fn grip_point(&self, s: &EnvState) -> Vector3<f64> {
        let handle = s.handle_position().unwrap_or_default();
        if self.skill.is_fridge() {
            let door = s.handle().and_then(|h| s.data().body_pose(h.body).ok()).unwrap_or_else(Isometry3::identity);
            return (door * Point3::from(FRIDGE_GRIP)).coords;
        }
        let out = s.work_handle.map_or(Vector3::x(), |i| s.apartment.articulations[i].handle_frame.rotation * Vector3::x());
        handle + out * DRAWER_GRIP_OUT
    }

    /// Which way the gripper should point: level, into a drawer's front; level, from the base
    /// toward the grasp point at the fridge.
    fn pointing(&self, s: &EnvState, base: BasePose) -> Vector3<f64> {
        if !self.skill.is_fridge() {
            let out = s.work_handle.map_or(Vector3::x(), |i| s.apartment.articulations[i].handle_frame.rotation * Vector3::x());
            return -out;
        }
        let grip = self.grip_point(s);
        Vector3::new(grip.x - base.x, grip.y - base.y, 0.0).try_normalize(1e-9).unwrap_or_else(Vector3::x)
    }

    /// Where the base should stand (world x, y) and which way it should face.
    fn stance(&self, s: &EnvState, joint: f64) -> ([f64; 2], f64) {
        let Some(index) = s.work_handle else { return ([0.0; 2], 0.0) };
        let articulation = &s.apartment.articulations[index];
        if !self.skill.is_fridge() {
            let frame = articulation.handle_frame;
            let stand = frame * Point3::new(joint + DRAWER_STANCE, 0.0, 0.0);
            let (_, _, yaw) = frame.rotation.euler_angles();
            return ([stand.x, stand.y], wrap_angle(yaw + std::f64::consts::PI));
        }
        let frame = articulation.furniture_frame;
        let grip = self.grip_point(s);
        let local = if self.skill.opens() {
            Point3::new(FRIDGE_OPEN_STANCE[0], FRIDGE_OPEN_STANCE[1], 0.0)
        } else {
            let hinge = self.hinge_local(s);
            let g = frame.inverse_transform_point(&grip.into());
            let angle = (g.y - hinge.y).atan2(g.x - hinge.x).clamp(*FRIDGE_CIRCLE_ANGLES.start(), *FRIDGE_CIRCLE_ANGLES.end());
            Point3::new(hinge.x + FRIDGE_CIRCLE * angle.cos(), hinge.y + FRIDGE_CIRCLE * angle.sin(), 0.0)
        };
        let stand = frame * local;
        (([stand.x, stand.y]), (grip.y - stand.y).atan2(grip.x - stand.x))
    }

    /// The door's hinge in the fridge's frame.
    fn hinge_local(&self, s: &EnvState) -> Point3<f64> {
        let Some(index) = s.work_handle else { return Point3::origin() };
        let frame = s.apartment.articulations[index].furniture_frame;
        let anchor = s.data().joint_anchor_axis(s.grasp.handles[index].joint).map(|(a, _)| a).unwrap_or_default();
        frame.inverse_transform_point(&anchor.into())
    }

    /// Pull or push the held drawer along its axis, keeping the hand on the axis: the base
    /// carries the hand (mobile; the base faces the drawer), or the arm does (stationary).
    fn move_drawer(&self, s: &EnvState, frame: Isometry3<f64>, joint: f64) -> [f32; ACTION_DIM] {
        let out = frame.rotation * Vector3::x();
        let ee = s.ee_position();
        let remaining = self.params.goal - joint;
        let line = self.grip_point(s);
        let off_line = (line - ee) - out * (line - ee).dot(&out);
        if self.mobile {
            let mut action = reach_pointing(s, off_line, -out).unwrap_or([0.0; ACTION_DIM]);
            // Backing up pulls, driving forward pushes; slow down over the last centimetres.
            action[0] = (-(remaining / DRAWER_STEP) * DRAWER_BASE_SPEED).clamp(-DRAWER_BASE_SPEED, DRAWER_BASE_SPEED) as f32;
            return action;
        }
        let along = out * remaining.clamp(-DRAWER_STEP, DRAWER_STEP);
        reach_pointing(s, along + off_line, -out).unwrap_or([0.0; ACTION_DIM])
    }

    /// Sweep the held door around its hinge; when closing (mobile), the base follows the hand
    /// around the hinge.
    fn move_door(&self, s: &EnvState, base: BasePose, frame: Isometry3<f64>) -> [f32; ACTION_DIM] {
        let hinge = frame * self.hinge_local(s);
        let ee = s.ee_position();
        let radial = Vector3::new(ee.x - hinge.x, ee.y - hinge.y, 0.0);
        let angle = radial.y.atan2(radial.x);
        let direction = if self.skill.opens() { 1.0 } else { -1.0 };
        let next = angle + direction * FRIDGE_STEP;
        let radius = (FRIDGE_GRIP[0].powi(2) + FRIDGE_GRIP[1].powi(2)).sqrt();
        let target = Vector3::new(hinge.x + radius * next.cos(), hinge.y + radius * next.sin(), hinge.z + FRIDGE_GRIP[2]);
        let mut action = reach_pointing(s, target - ee, self.pointing(s, base)).unwrap_or([0.0; ACTION_DIM]);
        if self.mobile && !self.skill.opens() {
            let (stand, face) = self.stance(s, 0.0);
            let (dx, dy) = (stand[0] - base.x, stand[1] - base.y);
            let distance = dx.hypot(dy);
            if distance > AT_STANCE {
                // Drive forward or backward, whichever needs less turning.
                let heading = wrap_angle(dy.atan2(dx) - base.yaw);
                let (sign, turn) = if heading.abs() <= std::f64::consts::FRAC_PI_2 { (1.0, heading) } else { (-1.0, wrap_angle(heading + std::f64::consts::PI)) };
                action[1] = (turn * 2.0).clamp(-1.0, 1.0) as f32;
                if turn.abs() < 0.5 {
                    action[0] = (sign * (distance * 4.0).min(0.5)) as f32;
                }
            } else {
                action[1] = turn_toward(base, face) as f32;
            }
        }
        action
    }

    /// Which way the hand leaves the handle after releasing it: out of the counter for a
    /// drawer; past the door's free edge, away from the hinge, for the fridge.
    fn retreat_direction(&self, s: &EnvState) -> Vector3<f64> {
        let Some(index) = s.work_handle else { return Vector3::z() };
        let articulation = &s.apartment.articulations[index];
        if !self.skill.is_fridge() {
            return articulation.handle_frame.rotation * Vector3::x();
        }
        let hinge = articulation.furniture_frame * self.hinge_local(s);
        let away = s.ee_position() - hinge.coords;
        Vector3::new(away.x, away.y, 0.0).try_normalize(1e-9).unwrap_or_else(Vector3::x)
    }
}
