//! Scripted controllers with privileged state, speaking the policies' action interface. They
//! prove that a subtask can be done and that its success check fires, and they are the first
//! "method" the chaining runner evaluates. One per kind of subtask, sharing the motions here:
//! following a geodesic field with the base, damped least-squares inverse kinematics on
//! MuJoCo's Jacobian for the arm, and matching the rest pose joint by joint.

mod articulated;
mod monolithic;
mod navigate;
mod pick_place;
mod reach_in;

pub use articulated::ArticulatedOracle;
pub use monolithic::MonolithicOracle;
pub use navigate::NavigateOracle;
pub use pick_place::{OracleTask, PickPlaceOracle};

use nalgebra::Vector3;

use crate::task::action::{ACTION_DIM, ARM_SCALE};
use crate::task::env::EnvConfig;
use crate::task::state::EnvState;
use crate::task::subtask::SubtaskConfig;
use crate::robot::BasePose;
use crate::robot::base::wrap_angle;
use crate::scene::{DistanceField, NavGrid, Rect};

/// Damping of the least-squares inverse kinematics.
const LAMBDA: f64 = 0.05;
/// Metres of position error worth one radian of pointing error.
const POINTING_WEIGHT: f64 = 0.1;
/// The most the gripper is asked to turn in one step (rad).
const MAX_TURN_STEP: f64 = 0.1;
/// The most the end-effector is asked to move in one step (m).
const MAX_REACH_STEP: f64 = 0.05;

/// The oracle of a skill config.
#[derive(Debug, Clone)]
pub enum Oracle {
    PickPlace(Box<PickPlaceOracle>),
    Articulated(ArticulatedOracle),
    Navigate(NavigateOracle),
    Monolithic(Box<MonolithicOracle>),
}

impl Oracle {
    /// The oracle for `config`'s subtask; it moves the base when the config lets the base move.
    pub fn for_config(config: &EnvConfig) -> Oracle {
        match &config.subtask {
            // Reach is Pick's approach: the Pick oracle succeeds at it on the way to its grasp.
            SubtaskConfig::Pick(_) | SubtaskConfig::Reach(_) => Oracle::PickPlace(Box::new(PickPlaceOracle::new(OracleTask::Pick, config.base_scale))),
            SubtaskConfig::Place(_) => Oracle::PickPlace(Box::new(PickPlaceOracle::new(OracleTask::Place, config.base_scale))),
            SubtaskConfig::Navigate(nav) => Oracle::Navigate(NavigateOracle::new(nav.clone(), config.base_scale)),
            SubtaskConfig::Monolithic(mono) => Oracle::Monolithic(Box::new(MonolithicOracle::new(mono, config.base_scale))),
            other => {
                let (skill, overrides) = other.articulated().expect("the other subtasks are Open/Close");
                Oracle::Articulated(ArticulatedOracle::new(skill, overrides, config.base_scale))
            }
        }
    }

    /// The action for the current state, in the environment's action space (one value, the
    /// discrete action, for navigation).
    pub fn act(&mut self, s: &EnvState) -> Vec<f32> {
        match self {
            Oracle::PickPlace(o) => o.act(s).to_vec(),
            Oracle::Articulated(o) => o.act(s).to_vec(),
            Oracle::Navigate(o) => vec![o.act(s) as f32],
            Oracle::Monolithic(o) => o.act(s).to_vec(),
        }
    }
}

/// An arm action that moves the end-effector along `error` (world frame; at most 5 cm per
/// step) by damped least squares on the Jacobian.
fn reach(s: &EnvState, error: Vector3<f64>) -> Option<[f32; ACTION_DIM]> {
    let dq = s.robot.inverse_kinematics_step(s.data(), error.cap_magnitude(MAX_REACH_STEP), LAMBDA).ok()?;
    Some(arm_action(&dq))
}

/// The arm action that adds `dq` (rad) to the joint targets, scaled down as a whole (so that
/// it keeps its direction) to what one step can add.
fn arm_action(dq: &[f64; 7]) -> [f32; ACTION_DIM] {
    let largest = dq.iter().fold(0.0f64, |m, d| m.max(d.abs()));
    let scale = if largest > ARM_SCALE { ARM_SCALE / largest } else { 1.0 };
    let mut action = [0.0f32; ACTION_DIM];
    for j in 0..7 {
        action[2 + j] = (dq[j] * scale / ARM_SCALE) as f32;
    }
    action
}

/// Like [`reach`], also turning the gripper's forward axis toward `pointing` (a unit vector).
fn reach_pointing(s: &EnvState, error: Vector3<f64>, pointing: Vector3<f64>) -> Option<[f32; ACTION_DIM]> {
    let forward = s.robot.end_effector(s.data()).ok()?.rotation * Vector3::x();
    // Turn at most MAX_TURN_STEP toward `pointing` per step.
    let angle = forward.angle(&pointing);
    let axis = nalgebra::Unit::try_new(forward.cross(&pointing), 1e-9);
    let aim = match axis {
        Some(axis) if angle > MAX_TURN_STEP => nalgebra::UnitQuaternion::from_axis_angle(&axis, MAX_TURN_STEP) * forward,
        _ => pointing,
    };
    let dq = s.robot.inverse_kinematics_step_pointing(s.data(), error.cap_magnitude(MAX_REACH_STEP), aim, POINTING_WEIGHT, LAMBDA).ok()?;
    Some(arm_action(&dq))
}

/// Where the end-effector will be once the base has moved by the normalized command
/// `base_command` (× `base_scale`) for one control step, the arm still: the base's motion
/// carries it. Aiming the arm at a target from there moves base and arm together.
fn carried_by_base(s: &EnvState, base_scale: f64, base_command: [f32; 2]) -> Vector3<f64> {
    let ee = s.ee_position();
    let Ok(now) = s.robot.base_pose(s.data()) else { return ee };
    let (linear, angular) = (f64::from(base_command[0]) * base_scale, f64::from(base_command[1]) * base_scale);
    let next = crate::robot::move_base(now, linear, angular, crate::task::state::CONTROL_DT, &s.grid).pose;
    (next.to_isometry() * now.to_isometry().inverse() * nalgebra::Point3::from(ee)).coords
}

/// An arm action toward the rest pose, joint by joint (from where the joints are).
fn toward_rest_pose(s: &EnvState) -> [f32; ACTION_DIM] {
    toward_pose(s.robot.rest_pose(), &s.robot.arm_positions(s.data()))
}

/// An arm action that moves the PD targets toward `pose` (rad, one per arm joint), each joint as
/// fast as a step allows: it gets there in its distance over the step's, the joints trailing
/// their targets by the PD loop's lag.
fn toward_pose_targets(s: &EnvState, pose: &[f64]) -> [f32; ACTION_DIM] {
    toward_pose(pose, &s.robot.arm_targets(s.data()))
}

/// An arm action that moves the PD targets toward `pose` along the straight line in joint space,
/// every joint arriving together: for a short move (a lift of a few centimetres) the hand keeps
/// to a nearly straight line, where joints moving each at its fastest can swing it well off
/// (lifting a nearly stretched arm at a fridge shelf, so the hand first dipped 5 cm).
fn along_joint_line(s: &EnvState, pose: &[f64; 7]) -> [f32; ACTION_DIM] {
    let targets = s.robot.arm_targets(s.data());
    arm_action(&std::array::from_fn(|j| pose[j] - targets[j]))
}

/// An arm action from `from` (the joints' positions or PD targets) toward `pose`.
fn toward_pose(pose: &[f64], from: &[f64]) -> [f32; ACTION_DIM] {
    let mut action = [0.0f32; ACTION_DIM];
    for (j, (&now, &goal)) in from.iter().zip(pose).enumerate() {
        action[2 + j] = ((goal - now) / ARM_SCALE).clamp(-1.0, 1.0) as f32;
    }
    action
}

/// The normalized (linear, angular) command that follows `field` downhill from `base`: head
/// for the farthest of the next [`LOOKAHEAD_CELLS`] cells of the way down that is in a straight
/// free line (the cell underneath once at the bottom), turning first when it lies far off the
/// heading, backing up (at half speed) when it lies more than `reverse_beyond` (rad) off the
/// heading. `None` off the grid.
fn follow_field(grid: &NavGrid, field: &DistanceField, base: BasePose, reverse_beyond: f64) -> Option<(f64, f64)> {
    let here = grid.cell_at(base.x, base.y)?;
    let mut way = vec![here];
    while way.len() <= LOOKAHEAD_CELLS {
        let last = *way.last().expect("the way starts here");
        match lowest_neighbour(grid, field, last) {
            Some(next) if field.at(next) < field.at(last) => way.push(next),
            _ => break,
        }
    }
    let in_sight = |cell: &&crate::scene::Cell| line_is_free(grid, [base.x, base.y], grid.center(**cell));
    let aim = way.iter().skip(1).rev().find(in_sight).unwrap_or(&way[way.len().min(2) - 1]);
    let [tx, ty] = grid.center(*aim);
    let heading = wrap_angle((ty - base.y).atan2(tx - base.x) - base.yaw);
    // A target well behind: back up to it rather than turn around.
    if heading.abs() > reverse_beyond {
        let behind = wrap_angle(heading + std::f64::consts::PI);
        return Some((-0.5 * (behind.cos() * 2.0 - 1.0).clamp(0.0, 1.0), (behind * 2.0).clamp(-1.0, 1.0)));
    }
    let linear = if heading.abs() < 0.6 { (heading.cos() * 2.0 - 1.0).clamp(0.0, 1.0) } else { 0.0 };
    Some((linear, (heading * 2.0).clamp(-1.0, 1.0)))
}

/// How many cells of the way downhill [`follow_field`] looks ahead (0.4 m).
const LOOKAHEAD_CELLS: usize = 8;

/// The navigable 8-neighbour of `cell` lowest on `field`.
fn lowest_neighbour(grid: &NavGrid, field: &DistanceField, cell: crate::scene::Cell) -> Option<crate::scene::Cell> {
    let (c, r) = (cell.0 as isize, cell.1 as isize);
    (-1isize..=1)
        .flat_map(|dr| (-1isize..=1).map(move |dc| (c + dc, r + dr)))
        .filter(|&(nc, nr)| (nc, nr) != (c, r) && nc >= 0 && nr >= 0)
        .map(|(nc, nr)| (nc as usize, nr as usize))
        .filter(|&n| grid.is_navigable(n))
        .min_by(|&a, &b| field.at(a).total_cmp(&field.at(b)))
}

/// Whether the straight line from `from` to `to` (world x, y) stays on navigable cells,
/// checked every 2.5 cm.
fn line_is_free(grid: &NavGrid, from: [f64; 2], to: [f64; 2]) -> bool {
    let (dx, dy) = (to[0] - from[0], to[1] - from[1]);
    let samples = ((dx.hypot(dy) / 0.025).ceil() as usize).max(1);
    (1..=samples).all(|i| {
        let t = i as f64 / samples as f64;
        crate::robot::Footprint::is_free(grid, from[0] + dx * t, from[1] + dy * t)
    })
}

/// Whether a base on a cell stands in front of the work receptacle's furniture (its +x side),
/// where the arm does not reach over a chair's back or past a TV; any cell at a table, whose
/// top is open on all sides. The oracles stand there where the grid allows.
fn in_front_of_work(s: &EnvState) -> impl Fn(&crate::scene::Cell) -> bool + '_ {
    let front = s.apartment.receptacle(&s.work_receptacle).filter(|r| !r.shape.open_on_all_sides).map(|r| r.body_frame);
    move |cell| {
        let [x, y] = s.grid.center(*cell);
        front.is_none_or(|f| f.inverse_transform_point(&nalgebra::Point3::new(x, y, 0.0)).x > 0.0)
    }
}

/// The clearance (m) under which the fields the base follows make a cell dearer.
const KEEP_CLEAR: f64 = 0.25;

/// Beyond this angle off the heading (rad), a target is best reached backwards.
const REVERSE_BEYOND: f64 = 2.4;

/// The base's speeds at full command for the manipulation skills (1.5 m/s, 1.5 rad/s, 30 Hz).
const DRIVE_PER_STEP: f64 = 0.05;
const TURN_PER_STEP: f64 = 0.05;

/// The fridge door's leaf in its body's frame, in the plane (m): its slab and its handle
/// (`scene/furniture.rs`; the fridge's is the only hinged door an apartment has).
const DOOR_LEAF: Rect = Rect { x: 0.035, y: -0.4, yaw: 0.0, half: [0.035, 0.4] };
/// An arm reaching along a line counts this thick (m) around it.
const LINK_RADIUS: f64 = 0.06;
/// A base command may not bring the arm closer than this (m) to the door's leaf or a wall.
const ARM_MARGIN: f64 = 0.04;
/// Turning the other way round to keep the arm off the door, the base keeps at it this many
/// steps (else the next step's command turns it straight back).
const DETOUR_STEPS: usize = 20;

/// The poses of the apartment's doors (their leaves' frames).
fn doors(s: &EnvState) -> Vec<nalgebra::Isometry3<f64>> {
    s.grasp.handles.iter().filter(|h| h.is_hinge()).filter_map(|h| s.data().body_pose(h.body).ok()).collect()
}

/// How far (m, in the plane) `p` (world frame) lies from the door leaf, the door at `door`;
/// negative inside it, as deep as it has gone.
fn to_leaf(door: &nalgebra::Isometry3<f64>, p: nalgebra::Point3<f64>) -> f64 {
    let p = door.inverse_transform_point(&p);
    DOOR_LEAF.signed_distance(p.x, p.y)
}

/// The arm's surroundings for [`ArmGuard`]: the arm as it stands (points on its collision
/// boxes' edges, world frame, the base at `base`), the doors' leaves and the walls within its
/// reach that count. Read once per step; each candidate base pose only moves the points.
struct ArmSurroundings {
    edges: Vec<nalgebra::Point3<f64>>,
    base: BasePose,
    doors: Vec<nalgebra::Isometry3<f64>>,
    walls: Vec<Rect>,
}

/// The spacing (m) of the points on the arm's boxes' edges, and how far (m, in the plane) from
/// the base a wall may stand and still count: the arm reaches 1.3 m from the base's middle.
const EDGE_SPACING: f64 = 0.02;
const WITHIN_REACH: f64 = 1.5;

impl ArmSurroundings {
    /// The arm, the doors and (where `walls`) the walls as they are now.
    fn of(s: &EnvState, walls: bool) -> Option<ArmSurroundings> {
        let base = s.robot.base_pose(s.data()).ok()?;
        let near = |w: &&Rect| w.distance(base.x, base.y) < WITHIN_REACH;
        Some(ArmSurroundings {
            edges: s.robot.arm_box_edges(s.data(), EDGE_SPACING).ok()?,
            base,
            doors: doors(s),
            walls: if walls { s.apartment.walls.iter().filter(near).cloned().collect() } else { Vec::new() },
        })
    }

    /// How close (m, in the plane) the arm comes to a door's leaf or a wall with the base at
    /// `pose`, the arm as it is in the base's frame now; negative where it is in one, as deep
    /// as it has gone (an arm already in, turned deeper, must count as coming closer).
    fn clearance(&self, pose: BasePose) -> f64 {
        let moved = pose.to_isometry() * self.base.to_isometry().inverse();
        let nearest = |p: nalgebra::Point3<f64>| {
            let to_walls = self.walls.iter().map(|w| w.signed_distance(p.x, p.y));
            let to_doors = self.doors.iter().map(|door| to_leaf(door, p));
            to_walls.chain(to_doors).fold(f64::INFINITY, f64::min)
        };
        self.edges.iter().map(|p| nearest(moved * p)).fold(f64::INFINITY, f64::min)
    }
}

/// Whether an arm reaching straight from `from` to `to` (world frame) would pass within a
/// link's thickness of a door's leaf.
fn line_meets_door(s: &EnvState, from: Vector3<f64>, to: Vector3<f64>) -> bool {
    let samples = ((to - from).norm() / 0.02).ceil().max(1.0) as usize;
    let along = |i: usize| nalgebra::Point3::from(from + (to - from) * (i as f64 / samples as f64));
    doors(s).iter().any(|door| (0..=samples).any(|i| to_leaf(door, along(i)) < LINK_RADIUS))
}

/// Keeps the arm off the doors' leaves and off the walls while the base moves. A base command
/// is a teleport: an arm link it moves into a leaf meets it with thousands of newtons at once,
/// where the arm's own motion, driven through its PD loop, only presses. A command that would
/// bring the arm within [`ARM_MARGIN`] of either, and closer than it is, becomes its turn alone,
/// its drive alone, a backing up, or else a turn the other way round, kept for
/// [`DETOUR_STEPS`]; failing all, the base stands.
#[derive(Debug, Clone)]
struct ArmGuard {
    /// Whether the walls count (the arm at a fridge shelf), or the doors alone (navigating: the
    /// walls' margin would cost the way round every corner).
    walls: bool,
    /// The turn the other way round and the steps left of it.
    detour: Option<(f32, usize)>,
}

impl ArmGuard {
    fn new(walls: bool) -> ArmGuard {
        ArmGuard { walls, detour: None }
    }

    /// `action` with its base command steered.
    fn apply(&mut self, s: &EnvState, base_scale: f64, mut action: [f32; ACTION_DIM]) -> [f32; ACTION_DIM] {
        [action[0], action[1]] = self.steer(s, base_scale, action[0], action[1]);
        action
    }

    /// The normalized base command (linear, angular) to give instead of the one asked for.
    fn steer(&mut self, s: &EnvState, base_scale: f64, linear: f32, angular: f32) -> [f32; 2] {
        let Some(around) = ArmSurroundings::of(s, self.walls) else { return [linear, angular] };
        let now = around.clearance(around.base);
        // A command is safe if it keeps the arm clear and the grid lets the base move.
        let safe = |linear: f32, angular: f32| {
            let scale = |c: f32| f64::from(c) * base_scale;
            let next = crate::robot::move_base(around.base, scale(linear), scale(angular), crate::task::state::CONTROL_DT, &s.grid);
            let d = around.clearance(next.pose);
            !next.blocked && (d >= ARM_MARGIN || d >= now)
        };
        if let Some((turn, left)) = self.detour.take()
            && left > 0
            && safe(0.0, turn)
        {
            self.detour = Some((turn, left - 1));
            return [0.0, turn];
        }
        if (linear, angular) == (0.0, 0.0) || safe(linear, angular) {
            return [linear, angular];
        }
        for (l, a) in [(0.0, angular), (linear, 0.0), (-0.5, 0.0)] {
            if (l, a) != (0.0, 0.0) && safe(l, a) {
                return [l, a];
            }
        }
        let other_way = if angular >= 0.0 { -1.0 } else { 1.0 };
        if safe(0.0, other_way) {
            self.detour = Some((other_way, DETOUR_STEPS));
            return [0.0, other_way];
        }
        [0.0, 0.0]
    }
}

/// Where the base goes before the arm works, and how.
#[derive(Debug, Clone, Copy, PartialEq)]
struct StancePlan {
    target: [f64; 2],
    backwards: bool,
    /// The heading to face there (world, rad).
    face: f64,
    /// Steps in a row that brought the base no nearer than it had come: the grid refused the
    /// move, or the arm guard turned the drive into a backing up (then a drive, in a loop).
    stalls: usize,
    /// The nearest (m) the base has come to `target`.
    nearest: f64,
}

impl StancePlan {
    fn new(target: [f64; 2], backwards: bool, face: f64) -> StancePlan {
        StancePlan { target, backwards, face, stalls: 0, nearest: f64::INFINITY }
    }
}

/// Give up a straight drive after this many steps in a row without progress.
const MAX_STALLS: usize = 5;
/// A step of a straight drive that moves the base makes progress where it comes this much (m)
/// nearer than it had come.
const HEADWAY: f64 = 0.001;

/// Of `cells`, the one the base reaches soonest: a turn, a straight drive (forward, or backing
/// up at half speed) with its footprint free on the grid and `clear` all the way, and a turn to
/// within `tolerance` of `facing(x, y)`, at the manipulation skills' speeds. The cell the base
/// stands on costs only the turn. `None` when no cell can be reached in a straight line.
fn plan_straight_approach(
    s: &EnvState,
    base: BasePose,
    cells: &[crate::scene::Cell],
    facing: impl Fn(f64, f64) -> f64,
    tolerance: f64,
    clear: impl Fn(f64, f64) -> bool,
) -> Option<StancePlan> {
    let turning = |from: f64, to: f64| (wrap_angle(to - from).abs() - tolerance).max(0.0) / TURN_PER_STEP;
    let here = s.grid.cell_at(base.x, base.y);
    let mut best: Option<(StancePlan, f64)> = None;
    let mut consider = |plan: StancePlan, cost: f64| {
        if best.is_none_or(|(_, c)| cost < c) {
            best = Some((plan, cost));
        }
    };
    for &cell in cells {
        let [x, y] = s.grid.center(cell);
        let face = facing(x, y);
        if Some(cell) == here {
            consider(StancePlan::new([base.x, base.y], false, face), turning(base.yaw, face));
            continue;
        }
        let (dx, dy) = (x - base.x, y - base.y);
        let distance = dx.hypot(dy);
        let free = (1..=(distance / 0.05).ceil() as usize).all(|i| {
            let t = (i as f64 * 0.05 / distance.max(1e-9)).min(1.0);
            let (px, py) = (base.x + dx * t, base.y + dy * t);
            crate::robot::Footprint::is_free(&s.grid, px, py) && clear(px, py)
        });
        if !free {
            continue;
        }
        let travel = dy.atan2(dx);
        for backwards in [false, true] {
            let heading = if backwards { travel + std::f64::consts::PI } else { travel };
            let speed = if backwards { 0.5 * DRIVE_PER_STEP } else { DRIVE_PER_STEP };
            let cost = wrap_angle(heading - base.yaw).abs() / TURN_PER_STEP + distance / speed + turning(heading, face);
            consider(StancePlan::new([x, y], backwards, face), cost);
        }
    }
    best.map(|(plan, _)| plan)
}

/// The normalized (linear, angular) command that drives straight to the plan's target (turning
/// first, then forward or backing up as planned); `None` once there (within `within`, m), or
/// once the base has stalled [`MAX_STALLS`] steps in a row. It turns at the full rate until a
/// step's turn finishes it: turning in proportion, it drove off while still 0.2 rad off the
/// line and came off it sideways (7 cm over 1.4 m at start 88 of the fridge Place), where the
/// grid, checked only along the line, refused the move.
fn drive_straight(plan: &mut StancePlan, base: BasePose, last: Option<BasePose>, within: f64) -> Option<(f64, f64)> {
    let (dx, dy) = (plan.target[0] - base.x, plan.target[1] - base.y);
    let distance = dx.hypot(dy);
    if distance <= within || plan.stalls >= MAX_STALLS {
        return None;
    }
    let travel = dy.atan2(dx) + if plan.backwards { std::f64::consts::PI } else { 0.0 };
    let turn = wrap_angle(travel - base.yaw);
    let linear = if turn.abs() < 0.2 { (distance * 10.0).min(1.0) * if plan.backwards { -0.5 } else { 1.0 } } else { 0.0 };
    let moved = last.is_some_and(|l| !stood_still(l, base, false));
    let nearer = distance < plan.nearest - HEADWAY;
    plan.nearest = plan.nearest.min(distance);
    let stalled = last.is_some_and(|l| stood_still(l, base, true)) || (moved && !nearer);
    plan.stalls = if stalled { plan.stalls + 1 } else { 0 };
    Some((linear, (turn / TURN_PER_STEP).clamp(-1.0, 1.0)))
}

/// Whether the base stayed where it was from `last` to `now` (less than 0.1 mm), and, when
/// `turns_count`, kept its heading too (within 0.02 rad): the grid refused the move.
fn stood_still(last: BasePose, now: BasePose, turns_count: bool) -> bool {
    (last.x - now.x).hypot(last.y - now.y) <= 1e-4 && (!turns_count || wrap_angle(last.yaw - now.yaw).abs() <= 0.02)
}

/// The normalized angular command that turns the base toward world heading `yaw`.
fn turn_toward(base: BasePose, yaw: f64) -> f64 {
    (wrap_angle(yaw - base.yaw) * 2.0).clamp(-1.0, 1.0)
}
