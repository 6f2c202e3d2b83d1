//! The Open/Close oracles.
//!
//! Drawer: stand 0.55 m in front of the handle facing the counter (mobile), bring the
//! end-effector 10 cm in front of the handle with inverse kinematics, the gripper level and
//! pointing at the drawer, grasp, pull (push) it along the drawer's axis 2 cm per step by backing
//! (driving) the base, or with the arm alone when the base may not move, release at the goal,
//! draw the hand back out and return to the rest pose (the joints' PD targets straight to it, the
//! quickest way there for joints that each move at most 0.025 rad a step).
//!
//! Fridge: stand where the arm can sweep the door's first 0.3 rad (planned for the shortest
//! drive and turn there), bring the hand past the door's free edge (coming at it from farther
//! out, so that it never reaches through the door) and take the handle, then sweep the door
//! around the hinge 0.04 rad per step at the distance from the hinge where the hand took it
//! (the grasp holds the handle where it was), the base carrying the hand's motion along its heading
//! and turning to face it while the arm aims from where the base takes it; draw the hand off
//! the edge, let go, and return to rest. Where no cell has that much in reach, the stance lies
//! on a circle around the hinge.

use nalgebra::{Isometry3, Point3, Vector3};

use super::{StancePlan, carried_by_base, drive_straight, plan_straight_approach, reach, reach_pointing, toward_pose_targets, turn_toward};
use crate::robot::BasePose;
use crate::robot::base::wrap_angle;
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
/// The fridge's grasp point in the door's frame (hinge at the origin, the door along −y, its
/// outer face at +x): just past the free edge at the handle's height, within the grasp's reach
/// of the handle, so that the hand never reaches through the door.
const FRIDGE_GRIP: [f64; 3] = [0.06, -0.84, 1.0];
/// Fallback stance in the fridge's frame (m) for opening.
const FRIDGE_OPEN_STANCE: [f64; 2] = [1.3, -0.6];
/// Closing a door where no cell has the sweep's start in reach, the base starts on a circle
/// this far from the hinge (m), this much (rad) behind the hand's angle around it in the closing
/// direction, within these angles (fridge frame, rad) that keep it in front of the fridge and in
/// the allowed region.
const FRIDGE_CLOSE_CIRCLE: f64 = 1.6;
const FRIDGE_CLOSE_LAG: f64 = 0.15;
const FRIDGE_CLOSE_ANGLES: (f64, f64) = (-1.17, 0.8);
/// The stance at the fridge has the door's first this much of its way (rad) in reach, the base
/// following the hand after. (Asking for the whole way, from the few cells that have it, made
/// Close fridge mobile 59%, against 89% with 0.3, 85% with 0.15 and 81% with 0.5.)
const STANCE_SWEEP: f64 = 0.3;
/// Sweeping the door (mobile), the base keeps the hand this far ahead of it (m), closing
/// this fraction of the difference per step, at most this much (m) per step: faster, and the
/// arm, which must take the base's motion back, falls behind the handle until it slips.
const DOOR_HAND_AHEAD: f64 = 0.7;
const DOOR_HAND_GAIN: f64 = 0.2;
const DOOR_HAND_CATCH_UP: f64 = 0.015;
/// The hand sweeps the door this much per step (rad).
const FRIDGE_STEP: f64 = 0.04;
/// Grasp once the hand is this close to its aim (m).
const CLOSE_ENOUGH: f64 = 0.03;
/// How far (rad) the base may face off the way it should at the start: a drawer is pulled along
/// the base's heading; at the fridge, the arm reaches sideways.
const DRAWER_FACING: f64 = 0.05;
const FRIDGE_FACING: f64 = 0.6;
/// The fridge door's width (m): its leaf's extent along its frame's −y.
const DOOR_WIDTH: f64 = 2.0 * super::DOOR_LEAF.half[1];
/// Within this distance of the stance (m), the arm starts for the fridge's approach point.
const EARLY_REACH: f64 = 1.0;
/// Give up driving to the stance after this many steps (something is in the way).
const MAX_APPROACH_STEPS: usize = 80;
/// The straight drive to the stance ends this near (m) its target: driving on to 1.5 cm, as the
/// fridge-shelf Pick and Place do, lost Open drawer starts 39 and 54 (at 54 the arm met the
/// counter as the base turned to face the drawer).
const STANCE_REACHED_WITHIN: f64 = 0.04;
/// The base may stand this close to the hinge (the door's 0.8 m and the base's radius, and some).
const FRIDGE_CLEARANCE: f64 = 1.15;
/// The grasp point must stay this far from the base centre, in the plane (m).
const FRIDGE_REACH: std::ops::Range<f64> = 0.35..0.9;
/// Stances at the fridge keep this much room around the base's footprint (m).
const FRIDGE_MARGIN: f64 = 0.15;
/// Approaching the fridge, any cell this close to the stance will do (m).
const FRIDGE_AT_STANCE: f64 = 0.2;
/// The hand takes the fridge's handle from this close (m).
const FRIDGE_GRASP_FROM: f64 = 0.12;
/// The hand comes at the door's grasp point from this much farther out (m).
const FRIDGE_APPROACH_OUT: f64 = 0.12;
/// Before letting go of the door, move the hand this far from the hinge per step, so many steps
/// (the handle may be 0.2 m away before it slips; the grasp holds it 0.1 m away).
const FRIDGE_CLEAR_STEP: f64 = 0.02;
const FRIDGE_CLEAR_STEPS: usize = 3;
/// Draw the hand back this far after releasing, for at most so many steps (twice that,
/// Close fridge mobile made 93% against 96%: the fold to rest starts later and from farther out).
const RETRACT: f64 = 0.06;
const MAX_RETRACT_STEPS: usize = 6;
/// Mobile: the base backs away from the work this many steps after the release (the drawer's
/// speed), so that the arm folds to rest clear of it: at the fridge the elbow rises past the
/// door's face on the way to rest and, from where the sweep ends, knocks a closed door open.
const BACK_OFF_STEPS: usize = 15;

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
    /// Base velocity per unit of action (m/s, rad/s).
    base_scale: f64,
    phase: Phase,
    /// Where to stand (mobile), planned at the first step; whether the base got there, and
    /// the steps spent on the way.
    plan: Option<StancePlan>,
    /// The base pose at the last approach step (to see a stalled drive).
    last_base: Option<BasePose>,
    arrived: bool,
    approach_steps: usize,
    /// The fridge: the stance cells are ones the sweep's start is in reach from.
    sweep_in_reach: bool,
    /// Where to draw the hand back to after the release, and the steps spent on it.
    retract_to: Option<Vector3<f64>>,
    retract_steps: usize,
    /// Steps since the release (see [`Self::back_off`]).
    back_off_steps: usize,
    /// Steps spent drawing the hand off the door's edge before letting go.
    clear_steps: usize,
    /// The hand has been at the approach point beyond the door's edge.
    at_approach_point: bool,
    /// The hand's distance from the hinge (in the plane) when it took the door: the sweep keeps
    /// it, the grasp holding the handle where it took it.
    sweep_radius: Option<f64>,
}

impl ArticulatedOracle {
    pub fn new(skill: Articulated, overrides: &ArticulatedConfig, base_scale: f64) -> ArticulatedOracle {
        let mobile = base_scale > 0.0;
        ArticulatedOracle {
            skill,
            params: ArticulatedParams::of(skill, overrides),
            mobile,
            base_scale,
            phase: if mobile { Phase::Approach } else { Phase::Reach },
            plan: None,
            last_base: None,
            arrived: false,
            approach_steps: 0,
            sweep_in_reach: false,
            retract_to: None,
            retract_steps: 0,
            back_off_steps: 0,
            clear_steps: 0,
            at_approach_point: false,
            sweep_radius: None,
        }
    }

    pub fn act(&mut self, s: &EnvState) -> [f32; ACTION_DIM] {
        let still = [0.0f32; ACTION_DIM];
        let (Some(index), Some(joint), Ok(base)) = (s.work_handle, s.work_joint(), s.robot.base_pose(s.data())) else { return still };
        let articulation = &s.apartment.articulations[index];
        if self.phase == Phase::Move && !s.holding_work_handle() {
            // The grasp was lost (it cannot be, short of a failure that ends the episode).
            self.phase = Phase::Reach;
            self.sweep_radius = None;
        }
        let grip = self.grip_point(s);
        match self.phase {
            Phase::Approach => {
                let plan = match self.plan {
                    Some(plan) => plan,
                    None => {
                        let plan = self.plan_stance(s, base, joint);
                        *self.plan.insert(plan)
                    }
                };
                let last = self.last_base.replace(base);
                let drive = match self.plan.as_mut() {
                    Some(plan) if !self.arrived && self.approach_steps < MAX_APPROACH_STEPS => drive_straight(plan, base, last, STANCE_REACHED_WITHIN),
                    _ => None,
                };
                if let Some((linear, angular)) = drive {
                    self.approach_steps += 1;
                    let mut action = still;
                    action[0] = linear as f32;
                    action[1] = angular as f32;
                    // At the fridge, the arm heads for the approach point on the way, aiming
                    // from where the base takes it.
                    let near = (plan.target[0] - base.x).hypot(plan.target[1] - base.y) < EARLY_REACH;
                    if let Some(point) = self.approach_point(s).filter(|_| near) {
                        let carried = carried_by_base(s, self.base_scale, [action[0], action[1]]);
                        let arm = reach(s, point - carried).unwrap_or(still);
                        action[2..9].copy_from_slice(&arm[2..9]);
                    }
                    return action;
                }
                self.arrived = true;
                self.phase = Phase::Reach;
                self.act(s)
            }
            Phase::Reach => {
                // Turn to face the work (mobile) while the arm reaches, aiming from where the
                // turn carries the hand. A drawer is pulled along the base's heading, so it
                // waits for the base to face it.
                let face = self.plan.map_or(base.yaw, |p| p.face);
                let tolerance = if self.skill.is_fridge() { FRIDGE_FACING } else { DRAWER_FACING };
                let turn = if self.mobile && wrap_angle(face - base.yaw).abs() > tolerance / 2.0 { turn_toward(base, face) as f32 } else { 0.0 };
                // At the fridge, come at the grasp point from beyond the door's edge.
                let aim = match self.approach_point(s) {
                    Some(point) if !self.at_approach_point => {
                        if (point - s.ee_position()).norm() < 2.0 * CLOSE_ENOUGH {
                            self.at_approach_point = true;
                        }
                        point
                    }
                    _ => grip,
                };
                let error = aim - carried_by_base(s, self.base_scale, [0.0, turn]);
                let facing = !self.mobile || wrap_angle(face - base.yaw).abs() <= tolerance;
                // The grasp reaches the handle from 0.15 m; past the door's edge, take it from
                // 0.12 m (the handle slips at 0.2 m) rather than crawl to the grasp point.
                let in_reach = (grip - s.ee_position()).norm() < CLOSE_ENOUGH
                    || (self.skill.is_fridge() && self.at_approach_point && s.ee_to_handle() <= FRIDGE_GRASP_FROM);
                if in_reach && facing {
                    let mut action = still;
                    action[9] = 1.0;
                    self.phase = Phase::Move;
                    return action;
                }
                // Past the door's edge, the gripper's pitch does not matter (and holding it costs
                // the sweep its speed); at a drawer it does.
                let mut action = if self.skill.is_fridge() { reach(s, error) } else { reach_pointing(s, error, self.pointing(s)) }.unwrap_or(still);
                action[1] = turn;
                action
            }
            Phase::Move => {
                if self.params.done(joint) && (joint - self.params.goal).abs() <= self.params.tolerance * 0.6 {
                    // Draw the hand away from the door's edge first (moving away from the hinge
                    // does not turn the door), so that the gripper lets go clear of it.
                    if self.skill.is_fridge() && self.clear_steps < FRIDGE_CLEAR_STEPS {
                        self.clear_steps += 1;
                        return reach(s, self.retreat_direction(s) * FRIDGE_CLEAR_STEP).unwrap_or(still);
                    }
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
                    return self.act(s);
                }
                // Past the door's edge, the gripper's pitch does not matter (and holding it costs
                // the sweep its speed); at a drawer it does.
                let mut action = if self.skill.is_fridge() { reach(s, error) } else { reach_pointing(s, error, self.pointing(s)) }.unwrap_or(still);
                action[0] = self.back_off();
                action
            }
            Phase::Rest => {
                let mut action = toward_pose_targets(s, s.robot.rest_pose());
                action[0] = self.back_off();
                action
            }
        }
    }

    /// The base's linear command after the release: backing away (mobile) for the first
    /// [`BACK_OFF_STEPS`] steps, still after.
    fn back_off(&mut self) -> f32 {
        self.back_off_steps += 1;
        if self.mobile && self.back_off_steps <= BACK_OFF_STEPS { -DRAWER_BASE_SPEED as f32 } else { 0.0 }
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

    /// Where the hand goes before the grasp point at the fridge: farther from the hinge, clear
    /// of the door's edge.
    fn approach_point(&self, s: &EnvState) -> Option<Vector3<f64>> {
        if !self.skill.is_fridge() {
            return None;
        }
        Some(self.grip_point(s) + self.retreat_direction(s) * FRIDGE_APPROACH_OUT)
    }

    /// Which way the gripper should point at a drawer: level, into its front.
    fn pointing(&self, s: &EnvState) -> Vector3<f64> {
        -s.work_handle.map_or(Vector3::x(), |i| s.apartment.articulations[i].handle_frame.rotation * Vector3::x())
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
        let grip = self.grip_point(s);
        let frame = articulation.furniture_frame;
        let stand = if self.skill.opens() {
            frame * Point3::new(FRIDGE_OPEN_STANCE[0], FRIDGE_OPEN_STANCE[1], 0.0)
        } else {
            // On a circle around the hinge, a little behind the hand in the closing direction,
            // within the angles that keep the base in front of the fridge.
            let hinge = frame * self.hinge_local(s);
            let local = frame.inverse_transform_vector(&(grip - hinge.coords));
            let angle = (local.y.atan2(local.x) + FRIDGE_CLOSE_LAG).clamp(FRIDGE_CLOSE_ANGLES.0, FRIDGE_CLOSE_ANGLES.1);
            hinge + frame.rotation * Vector3::new(FRIDGE_CLOSE_CIRCLE * angle.cos(), FRIDGE_CLOSE_CIRCLE * angle.sin(), 0.0)
        };
        ([stand.x, stand.y], (grip.y - stand.y).atan2(grip.x - stand.x))
    }

    /// Where to stand and how to get there: of the cells the skill can be done from, the one
    /// reached soonest (see [`plan_straight_approach`]).
    fn plan_stance(&mut self, s: &EnvState, base: BasePose, joint: f64) -> StancePlan {
        let Some(index) = s.work_handle else { return StancePlan::new([base.x, base.y], false, base.yaw) };
        let articulation = &s.apartment.articulations[index];
        let (stand, face) = self.stance(s, joint);
        let mut cells = if self.skill.is_fridge() {
            // The arm swings wide at the fridge: keep a margin from walls and furniture.
            let roomy = |c: &crate::scene::Cell| {
                let [x, y] = s.grid.center(*c);
                [(1.0, 0.0), (-1.0, 0.0), (0.0, 1.0), (0.0, -1.0)]
                    .iter()
                    .all(|(dx, dy)| crate::robot::Footprint::is_free(&s.grid, x + dx * FRIDGE_MARGIN, y + dy * FRIDGE_MARGIN))
            };
            let sweep: Vec<_> = self.sweep_stances(s, joint).into_iter().filter(roomy).collect();
            self.sweep_in_reach = !sweep.is_empty();
            if sweep.is_empty() { s.grid.cells_within(stand[0], stand[1], FRIDGE_AT_STANCE) } else { sweep }
        } else {
            let [lo, hi] = DRAWER_STANCE_BOX;
            s.grid.cells_in_box(&articulation.handle_frame, [joint + lo[0], lo[1]], [joint + hi[0], hi[1]])
        };
        if cells.is_empty() {
            cells = s.grid.cells_within(stand[0], stand[1], 0.3);
        }
        let facing_at = |x: f64, y: f64| {
            if !self.skill.is_fridge() {
                return face;
            }
            let aim = if self.sweep_in_reach { self.sweep_middle(s, joint) } else { self.grip_point(s) };
            (aim.y - y).atan2(aim.x - x)
        };
        let tolerance = if self.skill.is_fridge() { FRIDGE_FACING } else { DRAWER_FACING };
        let clear = |x: f64, y: f64| self.clear_of_door(s, x, y);
        plan_straight_approach(s, base, &cells, facing_at, tolerance, clear).unwrap_or(StancePlan::new(stand, false, face))
    }

    /// Whether a base at (x, y) keeps clear of the fridge door as it stands now (the grid is
    /// made with the doors closed).
    fn clear_of_door(&self, s: &EnvState, x: f64, y: f64) -> bool {
        let Some(door) = s.handle().filter(|h| h.is_hinge()).and_then(|h| s.data().body_pose(h.body).ok()) else { return true };
        // The door runs from the hinge along its frame's −y; its slab's midline lies at x = 0.02.
        let local = door.inverse_transform_point(&Point3::new(x, y, door.translation.z));
        let along = local.y.clamp(-DOOR_WIDTH, 0.0);
        (local.x - 0.02).hypot(local.y - along) >= crate::scene::navgrid::ROBOT_RADIUS + 0.05
    }

    /// The grasp point halfway through the sweep (world frame).
    fn sweep_middle(&self, s: &EnvState, joint: f64) -> Vector3<f64> {
        let Some(index) = s.work_handle else { return Vector3::zeros() };
        let frame = s.apartment.articulations[index].furniture_frame;
        let hinge = self.hinge_local(s);
        let arc = self.sweep(joint);
        let [x, y] = self.grip_at(hinge, arc[arc.len() / 2]);
        (frame * Point3::new(x, y, 0.0)).coords
    }

    /// The door angles the hand sweeps through from the stance, from `joint` toward where it
    /// lets go, [`STANCE_SWEEP`] at most.
    fn sweep(&self, joint: f64) -> Vec<f64> {
        let release = if self.skill.opens() { self.params.goal - 0.4 * self.params.tolerance } else { self.params.goal + 0.4 * self.params.tolerance };
        let end = joint + (release - joint).clamp(-STANCE_SWEEP, STANCE_SWEEP);
        let n = ((end - joint).abs() / 0.1).ceil().max(1.0) as usize;
        (0..=n).map(|i| joint + (end - joint) * i as f64 / n as f64).collect()
    }

    /// The grasp point's position in the plane (fridge frame) at door angle `q`.
    fn grip_at(&self, hinge: Point3<f64>, q: f64) -> [f64; 2] {
        let (r, phase) = (FRIDGE_GRIP[0].hypot(FRIDGE_GRIP[1]), FRIDGE_GRIP[1].atan2(FRIDGE_GRIP[0]));
        [hinge.x + r * (q + phase).cos(), hinge.y + r * (q + phase).sin()]
    }

    /// The cells from which the arm can sweep the door through [`Self::sweep`] without the base
    /// moving: every grasp point along the way within reach, the base clear of the door.
    fn sweep_stances(&self, s: &EnvState, joint: f64) -> Vec<crate::scene::Cell> {
        let Some(index) = s.work_handle else { return Vec::new() };
        let frame = s.apartment.articulations[index].furniture_frame;
        let hinge = self.hinge_local(s);
        let arc: Vec<[f64; 2]> = self.sweep(joint).into_iter().map(|q| self.grip_at(hinge, q)).collect();
        let world_hinge = frame * hinge;
        s.grid
            .cells_within(world_hinge.x, world_hinge.y, FRIDGE_CLEARANCE + FRIDGE_REACH.end)
            .into_iter()
            .filter(|&c| {
                let [x, y] = s.grid.center(c);
                let b = frame.inverse_transform_point(&Point3::new(x, y, frame.translation.z));
                let clear = (b.x - hinge.x).hypot(b.y - hinge.y) >= FRIDGE_CLEARANCE;
                clear && arc.iter().all(|e| FRIDGE_REACH.contains(&(e[0] - b.x).hypot(e[1] - b.y)))
            })
            .collect()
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

    /// Sweep the held door around its hinge (mobile: the base helping).
    fn move_door(&mut self, s: &EnvState, base: BasePose, frame: Isometry3<f64>) -> [f32; ACTION_DIM] {
        let hinge = frame * self.hinge_local(s);
        let ee = s.ee_position();
        let radial = Vector3::new(ee.x - hinge.x, ee.y - hinge.y, 0.0);
        let angle = radial.y.atan2(radial.x);
        let direction = if self.skill.opens() { 1.0 } else { -1.0 };
        let next = angle + direction * FRIDGE_STEP;
        let radius = *self.sweep_radius.get_or_insert(radial.norm());
        let target = Vector3::new(hinge.x + radius * next.cos(), hinge.y + radius * next.sin(), hinge.z + FRIDGE_GRIP[2]);
        if !self.mobile {
            return reach(s, target - ee).unwrap_or([0.0; ACTION_DIM]);
        }
        // The base carries the hand's motion along the base's heading, keeping the hand a
        // comfortable distance ahead, and turns to face where the hand goes; the arm does the
        // rest, aiming from where the base carries it.
        let heading = Vector3::new(base.yaw.cos(), base.yaw.sin(), 0.0);
        let ahead = (ee - Vector3::new(base.x, base.y, ee.z)).dot(&heading);
        let forward = (target - ee).dot(&heading) + (DOOR_HAND_GAIN * (ahead - DOOR_HAND_AHEAD)).clamp(-DOOR_HAND_CATCH_UP, DOOR_HAND_CATCH_UP);
        let linear = (forward / super::DRIVE_PER_STEP).clamp(-1.0, 1.0) as f32;
        let facing = (target.y - base.y).atan2(target.x - base.x);
        let turn = (0.5 * turn_toward(base, facing)) as f32;
        let mut action = reach(s, target - carried_by_base(s, self.base_scale, [linear, turn])).unwrap_or([0.0; ACTION_DIM]);
        action[0] = linear;
        action[1] = turn;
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
