//! Reaching into a fridge shelf with the arm in one vertical plane.
//!
//! Between a shelf and the shelf above it, an arm bent freely by the damped least squares met
//! the upper shelf's front edge with its forearm, missing every object more than about 8 cm
//! behind the shelf's middle. Here the three rolls are held at zero, which puts
//! the Fetch's shoulder lift, elbow flex and wrist flex in the vertical plane that the shoulder
//! pan turns to: a planar three-link arm. Its posture is solved in closed form for the
//! end-effector at the aim with the hand pitched a chosen angle, and checked clear of the shelf
//! below, of what is above (the next shelf, the fridge's top) and of the side walls wherever
//! the arm is inside the fridge. The base then carries the posed arm in, level, to the aim.

use nalgebra::{Isometry3, Point3, Vector3};

use crate::robot::{BasePose, Footprint};
use crate::scene::NavGrid;
use crate::task::action::ARM_SCALE;
use crate::task::state::EnvState;

/// The arm joints (in the robot spec's order) the plane's geometry rests on: the pan, the
/// shoulder lift, elbow and wrist flex, with the three rolls between them.
const PAN: usize = 0;
const LIFT: usize = 1;
const ELBOW: usize = 3;
pub(super) const WRIST: usize = 5;

/// How far (m) each part of the arm keeps off the shelves and walls, about 1.3 cm to spare
/// beyond its collision boxes (`robots/fetch/fetch.urdf`): in the arm's plane, above and below
/// (the upper arm, forearm and wrist are 0.104 m thick, the gripper 0.08 m), and to each side of
/// the plane, left and right, where the boxes stand off it unevenly (the forearm's reaches
/// 0.087 m to the right; the gripper is 0.126 m wide).
const LINK_CLEARANCE: f64 = 0.065;
const HAND_CLEARANCE: f64 = 0.045;
const UPPER_ARM_SIDES: [f64; 2] = [0.084, 0.084];
const FOREARM_SIDES: [f64; 2] = [0.084, 0.1];
const WRIST_SIDES: [f64; 2] = [0.08, 0.067];
const HAND_SIDES: [f64; 2] = [0.076, 0.076];
/// The wrist's links (wrist flex to roll, m), as thick as the forearm; the gripper beyond. The
/// wrist flex link's box reaches this far (m) back of its joint: pitching the hand down raises
/// that end, up to 7.4 cm above the joint, past the 6.5 cm clearance.
const WRIST_LENGTH: f64 = 0.14;
const WRIST_BEHIND: f64 = 0.052;
/// The end-effector lies this far (m) beyond the fingertips: the hand's check stops short by it.
const PAST_FINGERTIPS: f64 = 0.05;
/// The arm counts as inside the fridge this far (m) in front of its front.
const FRONT_MARGIN: f64 = 0.03;
/// The hand pitches (rad, down positive) tried, and the stance distances' spacing (m).
const PITCHES: [f64; 10] = [-0.3, -0.2, -0.1, 0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6];
const STANCE_STEP: f64 = 0.025;
/// The farthest (m) the base backs up along its line for a reach.
const MAX_BACK_UP: f64 = 0.5;
/// The base's speed (m per control step) at full command, with which it carries the posed arm
/// in and out.
const DRIVE_PER_STEP: f64 = 0.05;

/// The arm as a planar chain, measured in the live model.
#[derive(Debug, Clone)]
pub struct PlanarArm {
    /// The pan axis in the base frame (x forward, y left; m).
    pan_axis: [f64; 2],
    /// The shoulder lift's anchor: how far out from the pan axis and how high (m).
    shoulder: [f64; 2],
    /// Shoulder lift to elbow, elbow to wrist flex, wrist flex to the end-effector (m).
    links: [f64; 3],
    /// The pan's, shoulder lift's, elbow's and wrist's limits (rad).
    limits: [(f64, f64); 4],
}

impl PlanarArm {
    /// Measures the arm's chain from its joints' anchors: their distances do not change with
    /// the posture, since each anchor lies on the roll axes of the links around it.
    pub fn measure(s: &EnvState) -> Option<PlanarArm> {
        let data = s.data();
        let anchors = s.robot.arm_joint_anchors(data).ok()?;
        let limits = s.robot.arm_limits();
        if anchors.len() != 7 || limits.len() != 7 {
            return None;
        }
        let base = s.robot.base_pose(data).ok()?.to_isometry();
        let pan = base.inverse_transform_point(&Point3::from(anchors[PAN]));
        let lift = anchors[LIFT];
        let ee = s.ee_position();
        Some(PlanarArm {
            pan_axis: [pan.x, pan.y],
            shoulder: [(lift.xy() - anchors[PAN].xy()).norm(), lift.z],
            links: [(anchors[ELBOW] - lift).norm(), (anchors[WRIST] - anchors[ELBOW]).norm(), (ee - anchors[WRIST]).norm()],
            limits: [limits[PAN]?, limits[LIFT]?, limits[ELBOW]?, limits[WRIST]?],
        })
    }

    /// The shoulder lift's, elbow's, wrist's and end-effector's positions in the plane (out from
    /// the pan axis, height) for the shoulder lift, elbow and wrist angles `q` (rad; each
    /// positive bends down).
    fn points(&self, q: [f64; 3]) -> [[f64; 2]; 4] {
        let up = [-q[0], -q[0] - q[1], -q[0] - q[1] - q[2]];
        let mut points = [self.shoulder; 4];
        for i in 0..3 {
            points[i + 1] = [points[i][0] + self.links[i] * up[i].cos(), points[i][1] + self.links[i] * up[i].sin()];
        }
        points
    }

    /// The shoulder lift, elbow and wrist angles that put the end-effector at `ee` (in the
    /// plane) with the hand pitched `pitch` down, the elbow above the line from shoulder to
    /// wrist or below it; `None` out of reach or past a limit.
    fn solve(&self, ee: [f64; 2], pitch: f64, elbow_up: bool) -> Option<[f64; 3]> {
        let [l1, l2, l3] = self.links;
        let wrist = [ee[0] - l3 * pitch.cos(), ee[1] + l3 * pitch.sin()];
        let (dr, dz) = (wrist[0] - self.shoulder[0], wrist[1] - self.shoulder[1]);
        let cos_bend = (dr * dr + dz * dz - l1 * l1 - l2 * l2) / (2.0 * l1 * l2);
        if cos_bend.abs() > 1.0 {
            return None;
        }
        // The forearm's elevation relative to the upper arm's.
        let bend = cos_bend.acos() * if elbow_up { -1.0 } else { 1.0 };
        let upper = dz.atan2(dr) - (l2 * bend.sin()).atan2(l1 + l2 * bend.cos());
        let q = [-upper, -bend, upper + bend + pitch];
        let within = q.iter().zip(&self.limits[1..]).all(|(&a, &(lo, hi))| (lo..=hi).contains(&a));
        within.then_some(q)
    }

    /// Of the planar postures that put the end-effector at `ee` (in the base frame), the one
    /// nearest `from` (the fewest steps, each joint moving at most a step's worth): after a
    /// reach in, rest is a position of the end-effector, and the rest pose's wrist lies a
    /// second's turn away.
    pub fn nearest_posture(&self, ee: Vector3<f64>, from: &[f64]) -> Option<[f64; 7]> {
        (0..=44)
            .map(|i| -0.2 + 0.05 * f64::from(i))
            .flat_map(|pitch| [true, false].map(|up| self.posture_for(ee, pitch, up)))
            .flatten()
            .min_by(|a, b| largest_turn(a, from).total_cmp(&largest_turn(b, from)))
    }

    /// The planar posture that puts the end-effector at `ee` (in the base frame, heights from
    /// the floor) with the hand pitched `pitch` down and the elbow as `elbow_up` says; `None` out
    /// of reach or past a limit.
    pub fn posture_for(&self, ee: Vector3<f64>, pitch: f64, elbow_up: bool) -> Option<[f64; 7]> {
        let (u, v) = (ee.x - self.pan_axis[0], ee.y - self.pan_axis[1]);
        let pan = v.atan2(u);
        let (lo, hi) = self.limits[0];
        if !(lo..=hi).contains(&pan) {
            return None;
        }
        self.solve([u.hypot(v), ee.z], pitch, elbow_up).map(|q| PlanarArm::posture(pan, q))
    }

    /// The full arm posture (pan, lift, roll, elbow, roll, wrist, roll) with the rolls at zero.
    fn posture(pan: f64, q: [f64; 3]) -> [f64; 7] {
        [pan, q[0], 0.0, q[1], 0.0, q[2], 0.0]
    }
}

/// The space inside a fridge around a shelf: its frame (+x out of the front), the front's and
/// the side walls' positions in it, the shelf's height and the height of what is above.
#[derive(Debug, Clone, PartialEq)]
pub struct ShelfSpace {
    pub frame: Isometry3<f64>,
    pub front: f64,
    pub half_width: f64,
    pub floor: f64,
    pub ceiling: f64,
    /// How far (m) the object at the end-effector (to be grasped, or held: it keeps its
    /// orientation) reaches out from it: up, down, and to the frame's +y and -y.
    pub held_reach: [f64; 4],
    /// The other objects standing on the shelf, which the arm and what it holds pass clear of.
    pub obstacles: Vec<ShelfObstacle>,
}

/// An object standing on a shelf, as the box that bounds it in the shelf's frame.
#[derive(Debug, Clone, PartialEq)]
pub struct ShelfObstacle {
    pub x: [f64; 2],
    pub y: [f64; 2],
    pub top: f64,
}

impl ShelfObstacle {
    /// Whether a part of the arm at `p` (the shelf's frame), reaching `to_left` and `to_right`
    /// (m) to the sides of the arm's plane (`left`, level) and its underside at `bottom`, meets
    /// it: its clearances spare the arm about a centimetre, which against an object that yields
    /// is enough (the whole clearance kept off the objects again, and to the farther side all
    /// round, the Pick oracle found no reach past objects that its arm had passed clear of
    /// before, as at start 9).
    fn meets(&self, p: &Point3<f64>, left: &Vector3<f64>, [to_left, to_right]: [f64; 2], bottom: f64) -> bool {
        if bottom >= self.top {
            return false;
        }
        let samples = ((to_left + to_right) / 0.01).ceil().max(1.0) as usize;
        let within = |v: f64, [lo, hi]: [f64; 2]| (lo..=hi).contains(&v);
        (0..=samples).any(|k| {
            let q = p + left * (-to_right + (to_left + to_right) * k as f64 / samples as f64);
            within(q.x, self.x) && within(q.y, self.y)
        })
    }
}

impl ShelfSpace {
    /// The space with nothing at the end-effector.
    pub fn empty_handed(&self) -> ShelfSpace {
        ShelfSpace { held_reach: [0.0; 4], ..self.clone() }
    }
}

/// How to reach the aim: the arm's posture, and the base's distance from the aim (in the plane,
/// along its heading) where the posed arm reaches it and where the whole arm is still outside.
#[derive(Debug, Clone, PartialEq)]
pub struct ReachPlan {
    /// Where the end-effector goes.
    pub aim: Vector3<f64>,
    pub posture: [f64; 7],
    pub stance: f64,
    pub entry: f64,
    /// The hand's pitch (rad, down) and whether the elbow is above the shoulder-wrist line.
    pub pitch: f64,
    pub elbow_up: bool,
    /// The space it was checked in.
    pub space: ShelfSpace,
}

/// The quickest clear reach at `aim` for a base on the line from `base` to the aim, facing it:
/// over the stances from where it stands in and out (as far as the grid lets it drive in, up
/// to [`MAX_BACK_UP`] out, every [`STANCE_STEP`]), the hand's pitches and both elbows, the one
/// with the fewest steps to pose the arm (from `q_now`) and drive to the entry, in, out and the
/// arm back to its rest pose;
/// clear with the hand at the aim and `lift` above it. `keep`: only this pitch and elbow (a plan
/// made again as the base moves keeps its shape, rather than drifting with the arm's posture
/// in the cost).
#[allow(clippy::too_many_arguments)]
pub fn plan(arm: &PlanarArm, shelf: &ShelfSpace, aim: Vector3<f64>, lift: f64, base: BasePose, q_now: &[f64], rest: &[f64], grid: &NavGrid, keep: Option<(f64, bool)>) -> Option<ReachPlan> {
    let (dx, dy) = (aim.x - base.x, aim.y - base.y);
    let now = dx.hypot(dy);
    let heading = dy.atan2(dx);
    let (cos, sin) = (heading.cos(), heading.sin());
    let mut stances = vec![now];
    let free = |d: f64| grid.is_free(aim.x - d * cos, aim.y - d * sin);
    let mut d = now - STANCE_STEP;
    while d > 0.0 && free(d) {
        stances.push(d);
        d -= STANCE_STEP;
    }
    // Backing up first may make for a quicker reach: a base standing close in has room only for
    // postures far from the tucked arm.
    let mut d = now + STANCE_STEP;
    while d <= now + MAX_BACK_UP && free(d) {
        stances.push(d);
        d += STANCE_STEP;
    }
    let mut best: Option<(ReachPlan, f64)> = None;
    for &stance in &stances {
        let pose = BasePose::new(aim.x - stance * cos, aim.y - stance * sin, heading);
        // The aim straight ahead of the base, in its frame.
        let ahead = |height: f64| Vector3::new(stance, 0.0, height);
        for &pitch in &PITCHES {
            for elbow_up in [true, false] {
                if keep.is_some_and(|k| k != (pitch, elbow_up)) {
                    continue;
                }
                let Some(posture) = arm.posture_for(ahead(aim.z), pitch, elbow_up) else { continue };
                let Some(raised) = arm.posture_for(ahead(aim.z + lift), pitch, elbow_up) else { continue };
                let (Some(inside), Some(_)) = (depth_inside(arm, shelf, pose, &posture, false), depth_inside(arm, shelf, pose, &raised, false)) else { continue };
                let entry = stance + inside + FRONT_MARGIN;
                let steps_from = |q: &[f64]| largest_turn(&posture, q) / ARM_SCALE;
                let drive_steps = (entry - now).abs() / DRIVE_PER_STEP;
                let cost = steps_from(q_now).max(drive_steps) + 2.0 * (entry - stance) / DRIVE_PER_STEP + steps_from(rest);
                if best.as_ref().is_none_or(|(_, c)| cost < *c) {
                    best = Some((ReachPlan { aim, posture, stance, entry, pitch, elbow_up, space: shelf.clone() }, cost));
                }
            }
        }
    }
    best.map(|(plan, _)| plan)
}

/// Whether the planar `posture` (its rolls at zero) keeps every part of the arm inside the
/// fridge clear, the base at `pose`.
pub fn is_clear(arm: &PlanarArm, shelf: &ShelfSpace, pose: BasePose, posture: &[f64; 7]) -> bool {
    is_clear_with(arm, shelf, pose, posture, false)
}

/// [`is_clear`], with the wrist flex link's back end checked too where `wrist_back`: for a turn
/// of the wrist alone, which raises it. (Checked in every posture, it would cost the planner
/// reaches that the arm makes clear.)
pub fn is_clear_with(arm: &PlanarArm, shelf: &ShelfSpace, pose: BasePose, posture: &[f64; 7], wrist_back: bool) -> bool {
    depth_inside(arm, shelf, pose, posture, wrist_back).is_some()
}

/// The most any joint turns (rad) between two postures.
fn largest_turn(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).fold(0.0f64, |m, (x, y)| m.max((x - y).abs()))
}

/// How far (m) the posed arm reaches in past the fridge's front for a base at `pose`, `None`
/// when some part of it inside would come within its clearance of the shelf, of what is above,
/// of a side wall or of another object on the shelf (the wrist flex link's back end counted
/// where `wrist_back`).
fn depth_inside(arm: &PlanarArm, shelf: &ShelfSpace, pose: BasePose, posture: &[f64; 7], wrist_back: bool) -> Option<f64> {
    let pan = posture[PAN];
    let points = arm.points([posture[LIFT], posture[ELBOW], posture[WRIST]]);
    let base = pose.to_isometry();
    let mut deepest = 0.0f64;
    // The links and the hand to its fingertips (sampled every 2 cm), each kept its clearance
    // off the shelves and, to each side of the arm's plane, off the side walls; the object at
    // the end-effector, which stands on the shelf at the aim, kept its reach (its own shape, in
    // the orientation it keeps) off what is above and off the side walls; each part, across the
    // arm's plane and from its underside (the object's bottom) up, off the other objects
    // (pressed against one, the gripper pushes it into the shelf with kilonewtons).
    let wrist = WRIST_LENGTH / arm.links[2];
    let parts = [
        (0, LINK_CLEARANCE, UPPER_ARM_SIDES, 0.0, 1.0),
        (1, LINK_CLEARANCE, FOREARM_SIDES, 0.0, 1.0),
        (2, LINK_CLEARANCE, WRIST_SIDES, if wrist_back { -WRIST_BEHIND / arm.links[2] } else { 0.0 }, wrist),
        (2, HAND_CLEARANCE, HAND_SIDES, wrist, 1.0 - PAST_FINGERTIPS / arm.links[2]),
    ];
    // The arm's left (the flex joints' axes, the rolls at zero), in the shelf's frame.
    let left = shelf.frame.inverse_transform_vector(&(base * Vector3::new(-pan.sin(), pan.cos(), 0.0)));
    let samples_of = |&(i, clearance, sides, from, to): &(usize, f64, [f64; 2], f64, f64)| {
        let samples = (arm.links[i] * (to - from) / 0.02).ceil().max(1.0) as usize;
        (0..=samples).map(move |k| (i, [clearance; 3], sides, left, from + k as f64 / samples as f64 * (to - from)))
    };
    let [up, down, to_plus_y, to_minus_y] = shelf.held_reach;
    let held = std::iter::once((2, [up, 0.0, down], [to_plus_y, to_minus_y], Vector3::y(), 1.0));
    for (i, [above, below, underside], [to_left, to_right], left, t) in parts.iter().flat_map(samples_of).chain(held) {
        let (from, to) = (points[i], points[i + 1]);
        let (r, z) = (from[0] + (to[0] - from[0]) * t, from[1] + (to[1] - from[1]) * t);
        let in_base = Point3::new(arm.pan_axis[0] + r * pan.cos(), arm.pan_axis[1] + r * pan.sin(), z);
        let local = shelf.frame.inverse_transform_point(&(base * in_base));
        let inside = shelf.front - local.x;
        if inside + above.max(to_left).max(to_right) <= 0.0 {
            continue;
        }
        let between = local.z - below >= shelf.floor && local.z + above <= shelf.ceiling;
        let beside_walls = [local + left * to_left, local - left * to_right].iter().all(|side| side.y.abs() <= shelf.half_width);
        let meets_object = shelf.obstacles.iter().any(|o| o.meets(&local, &left, [to_left, to_right], local.z - underside));
        if !between || !beside_walls || meets_object {
            return None;
        }
        deepest = deepest.max(inside);
    }
    Some(deepest)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fetch_like() -> PlanarArm {
        PlanarArm {
            pan_axis: [0.03, 0.0],
            shoulder: [0.117, 0.936],
            links: [0.352, 0.3215, 0.385],
            limits: [(-1.6, 1.6), (-1.221, 1.518), (-2.251, 2.251), (-2.16, 2.16)],
        }
    }

    #[test]
    fn a_solved_posture_puts_the_end_effector_at_the_aim_with_the_hand_pitched() {
        let arm = fetch_like();
        for elbow_up in [true, false] {
            for (aim, pitch) in [([1.0, 1.0], 0.0), ([0.95, 1.1], 0.3), ([1.05, 0.95], -0.1)] {
                let q = arm.solve(aim, pitch, elbow_up).expect("within reach");
                let points = arm.points(q);
                assert!((points[3][0] - aim[0]).abs() < 1e-9 && (points[3][1] - aim[1]).abs() < 1e-9, "{points:?}");
                let hand = (points[3][1] - points[2][1]).atan2(points[3][0] - points[2][0]);
                assert!((hand + pitch).abs() < 1e-9, "hand elevation {hand}");
                let ([sr, sz], [er, ez], [wr, wz]) = (points[0], points[1], points[2]);
                let above = (wr - sr) * (ez - sz) - (wz - sz) * (er - sr) > 0.0;
                assert_eq!(above, elbow_up, "the elbow's side of the line from shoulder to wrist");
            }
        }
        assert!(arm.solve([2.0, 1.0], 0.0, true).is_none(), "beyond the arm's length");
    }

    #[test]
    fn another_object_blocks_a_reach_only_where_it_stands_in_the_hands_way() {
        let arm = fetch_like();
        // A fridge facing +x, its front at 0.375; the aim 27.5 cm inside, the base 0.95 m out
        // from it, facing in.
        let space = |obstacles: Vec<ShelfObstacle>| ShelfSpace {
            frame: Isometry3::identity(),
            front: 0.375,
            half_width: 0.37,
            floor: 0.91,
            ceiling: 1.29,
            held_reach: [0.0; 4],
            obstacles,
        };
        let base = BasePose::new(1.05, 0.0, std::f64::consts::PI);
        let posture = arm.posture_for(Vector3::new(0.95, 0.0, 0.98), 0.2, true).expect("within reach");
        let standing = |x: [f64; 2], y: [f64; 2], top: f64| vec![ShelfObstacle { x, y, top }];
        assert!(is_clear(&arm, &space(Vec::new()), base, &posture), "clear on an empty shelf");
        assert!(!is_clear(&arm, &space(standing([0.17, 0.25], [-0.04, 0.04], 1.0)), base, &posture), "one between the front and the aim, taller than the hand's underside");
        assert!(is_clear(&arm, &space(standing([0.17, 0.25], [0.2, 0.28], 1.0)), base, &posture), "one to the side of the hand");
        assert!(is_clear(&arm, &space(standing([0.17, 0.25], [-0.04, 0.04], 0.92)), base, &posture), "one below the hand");
    }

    #[test]
    fn the_wrist_links_back_end_counts_where_the_hand_pitched_down_raises_it() {
        let arm = fetch_like();
        // The lowest ceiling (bisected to 0.1 mm) above a shelf at the floor that the posture,
        // its end-effector 0.95 m out and 1.0 m up with the hand pitched `pitch` down, clears.
        let lowest_ceiling = |pitch: f64, wrist_back: bool| {
            let posture = arm.posture_for(Vector3::new(0.95, 0.0, 1.0), pitch, false).expect("within reach");
            let base = BasePose::new(1.05, 0.0, std::f64::consts::PI);
            let space = |ceiling: f64| ShelfSpace { frame: Isometry3::identity(), front: 0.375, half_width: 1.0, floor: 0.0, ceiling, held_reach: [0.0; 4], obstacles: Vec::new() };
            let (mut low, mut high) = (1.0, 2.0);
            assert!(is_clear_with(&arm, &space(high), base, &posture, wrist_back));
            while high - low > 1e-4 {
                let middle = 0.5 * (low + high);
                if is_clear_with(&arm, &space(middle), base, &posture, wrist_back) { high = middle } else { low = middle }
            }
            high
        };
        // Pitched 0.8 rad down, the back end stands 0.052 sin 0.8 = 3.7 cm above the joint, the
        // highest point of the arm inside.
        let raised = lowest_ceiling(0.8, true) - lowest_ceiling(0.8, false);
        assert!(raised > 0.03, "the back end raises the ceiling the arm needs by {raised:.4} m");
        // Pitched up, it hangs below the joint and changes nothing.
        let lowered = lowest_ceiling(-0.2, true) - lowest_ceiling(-0.2, false);
        assert!(lowered.abs() < 1e-3, "{lowered:.4} m");
    }

    #[test]
    fn the_measured_planar_arm_predicts_where_mujoco_puts_the_end_effector() {
        let config = crate::task::EnvConfig::from_file(std::path::Path::new("configs/skills/pick_fridge_mobile.toml")).unwrap();
        let mut env = crate::task::RearrangeEnv::new(config).unwrap();
        env.reset(Some(0)).unwrap();
        let arm = PlanarArm::measure(env.state().unwrap()).expect("the Fetch's arm is planar with its rolls at zero");
        for (pan, ee, pitch) in [(0.0, [0.95, 1.0], 0.4), (0.3, [1.0, 1.1], 0.2), (-0.2, [0.85, 0.9], 0.6)] {
            let q = arm.solve(ee, pitch, true).expect("within reach");
            let s = env.state_mut().unwrap();
            s.robot.set_arm(&mut s.scene.data, &PlanarArm::posture(pan, q));
            s.scene.data.forward().unwrap();
            let measured = s.robot.end_effector_in_base(s.data()).unwrap();
            let r = ee[0];
            let predicted = Vector3::new(arm.pan_axis[0] + r * f64::cos(pan), arm.pan_axis[1] + r * f64::sin(pan), ee[1]);
            // Heights: the base's frame sits on the floor.
            let base_height = s.data().body_pose(s.robot.base_body).unwrap().translation.z;
            let error = (measured + Vector3::new(0.0, 0.0, base_height) - predicted).norm();
            assert!(error < 1e-3, "planar model {predicted:?}, MuJoCo {measured:?}");
        }
    }
}
