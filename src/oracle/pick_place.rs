//! The Pick and Place oracles: drive the base to a cell 0.55–0.8 m from the object (or goal),
//! in front of its furniture where the grid allows (straight to the cell reached soonest, else
//! along the grid's geodesic field), turn to face it, bring the end-effector 8 cm above the
//! object with damped least-squares inverse kinematics on MuJoCo's Jacobian (hovering 25 cm above
//! first; the abstract grasp reaches 15 cm), grasp (Pick) or release 3 cm above the goal (Place),
//! lift 20 cm, back the base away (mobile), move in a straight line to the rest position, then
//! match the rest pose joint by joint. Coming to an open drawer, the base plans its way with the
//! drawer in it (the environment's grid leaves drawers out: the base passes under one, but its
//! torso and shoulder meet it) and stands across from the drawer.
//!
//! A fridge shelf has a shelf above it, and the arm's rest pose holds the forearm at the top
//! shelf's height 0.56 m ahead of the base. The mobile variants reach in with the planar arm
//! (`reach_in`): from wherever the line to the object meets the fridge's front nearly square and
//! a clear posture reaches it, the arm poses (the rolls at zero, the hand pitched level or a
//! little down) while the base turns to face the object and backs up or drives to where the
//! posed arm is all outside, each step of the posing checked clear of the fridge; the base
//! drives the arm in level (a Pick's arm kept off the other objects on the shelf, its hand aiming
//! higher over the target where one stands in the way), the gripper grasps or releases, the hand lifts 3 cm and the base
//! backs it out, the arm folding toward the rest position wherever that stays clear. Until then the base heads
//! for a stance 0.8–1.0 m off the front, across from the object, the arm tucked. The stationary variants line
//! the hand up 10 cm outside the front, pointing in and 0.5 rad down, and go straight in by
//! inverse kinematics; they grasp within 10 cm (going on would push the object along the
//! shelf) and leave the same way.

use nalgebra::Vector3;

use super::reach_in::{self, PlanarArm, ReachPlan, ShelfObstacle, ShelfSpace};
use super::{TURN_PER_STEP, DRIVE_PER_STEP, EDGE_SPACING, KEEP_CLEAR, MAX_STALLS, REVERSE_BEYOND, ArmGuard, StancePlan, along_joint_line, carried_by_base, drive_straight, follow_field, in_front_of_work, line_meets_door, plan_straight_approach, reach, reach_pointing, stood_still, toward_pose_targets, toward_rest_pose};
use crate::task::action::ACTION_DIM;
use crate::task::state::EnvState;
use crate::robot::base::wrap_angle;
use crate::scene::{Articulation, Container, Cell, DistanceField, FRIDGE_FRONT, FurnitureKind, NavGrid};

/// Where the base should stand, from the object (m, in the plane): this close, or where the
/// grid lets it come closest and up to a quarter metre beyond.
const STANDOFF: std::ops::Range<f64> = 0.55..0.8;
const STANDOFF_WIDTH: f64 = 0.25;
/// Approach from above: first aim this high over the object, then descend.
const HOVER: f64 = 0.25;
/// At a fridge shelf: stand this far (m) off the fridge's front, within this much of the
/// target's side-to-side position (or, where no cell is, within the most); line the hand up
/// this far outside the front, pointing as [`SHELF_PITCH`] says within this much (rad); drive in
/// while the target lies farther than this from the base (in the plane), the base at this
/// normalized speed; aim this far above the object's centre, and grasp once the hand is this
/// close to it; lift this little, and take the hand out within so many steps.
const SHELF_STANCE: std::ops::Range<f64> = 0.8..1.0;
const SHELF_STANCE_SIDEWAYS: f64 = 0.15;
const SHELF_STANCE_SIDEWAYS_MOST: f64 = 0.4;
const SHELF_ENTRY: f64 = 0.1;
const LEVEL: f64 = 0.2;
const SHELF_REACH: f64 = 0.9;
const SHELF_DRIVE: f32 = 0.3;
const SHELF_ABOVE: f64 = 0.03;
/// Where another object on the shelf stands in the hand's way, it may aim higher over the
/// target, passing over the other (the grasp reaches 0.15 m from the target's centre).
const SHELF_ABOVE_HIGHER: [f64; 3] = [0.06, 0.09, 0.12];
const SHELF_GRASP: f64 = 0.1;
const SHELF_LIFT: f64 = 0.03;
const MAX_LEAVE_STEPS: usize = 60;
/// The object at the hand keeps this far (m) off the shelf's walls and what is above, beyond
/// its shape.
const HELD_MARGIN: f64 = 0.01;
/// An object stands on a shelf with its bottom within this (m) of the shelf's surface.
const ON_SHELF: f64 = 0.03;
/// A fridge shelf's receptacle stops this far (m) short of the side walls (`scene/furniture.rs`).
const WALL_GAP: f64 = 0.03;
/// Backing up to the planar arm's entry waits until the base faces the aim this closely (its
/// normalized turn command).
const FACING_TO_BACK: f64 = 0.2;
/// The planar arm reaches in only along a line within this (rad) of square to the fridge's front.
const MAX_OBLIQUE: f64 = 0.5;
/// The planar arm counts as posed once its PD targets are its posture and its joints within
/// this (rad) of it (an arm held out sags a few hundredths under the PD loop).
const POSED: f64 = 0.1;
/// The headings (rad apart) at which a turn's sweep of the arm is checked.
const SWEEP_STEP: f64 = 0.05;
/// How far (m) short of its planned stance the base may stop driving in.
const AT_STANCE: f64 = 0.005;
/// The tucked arm on the way to a fridge shelf: the end-effector here (base frame, m) and the
/// hand's pitch (rad, down).
const TUCK: [f64; 3] = [0.46, 0.0, 0.64];
const TUCK_PITCH: f64 = 1.9;
/// How far (m) outside the fridge's body the points on the arm's collision boxes' edges must be
/// for a start's first turn: a turn of a tenth of a radian moves the wrist 5 cm.
const FRONT_MARGIN: f64 = 0.1;
/// How far (m, in the plane) the torso and shoulder reach from the base's middle, at the height
/// of an open drawer's walls.
const SHOULDER_REACH: f64 = 0.2;
/// At a fridge shelf the gripper points in and this much down (rad): the wrist then stays below
/// the shelf above, and the arm turns less from its rest pose (the gripper pointing down and
/// back) than to level, which it begins to do while the base drives to the fridge.
const SHELF_PITCH: f64 = 0.5;
/// Lift a grasped object (or the emptied gripper) this much before going back to rest, trying
/// for at most so many steps.
const LIFT: f64 = 0.2;
const MAX_LIFT_STEPS: usize = 20;
/// Then back the base away until it stands this far (in the plane) from the lifted point, or
/// for at most so many steps (a wall may stand behind).
const BACK_OFF: f64 = 1.0;
const MAX_BACK_STEPS: usize = 15;
/// Steps to carry the object toward the rest position before matching the rest pose instead.
const MAX_CARRY_STEPS: usize = 40;
/// Aim the end-effector this far above the object's centre (m).
const ABOVE: f64 = 0.08;
/// Picking from a drawer, aim this far out of the counter from an object within `NEAR_TOP`
/// of the counter top's front edge, which lies `TOP_EDGE` along a drawer handle's frame (m; the
/// frame sits at the closed handle, 3 cm out of the top: `scene/furniture.rs`).
const DRAWER_OUT: f64 = 0.07;
const NEAR_TOP: f64 = 0.08;
const TOP_EDGE: f64 = -0.03;
/// Release a carried object with its centre this far above its goal (m): it drops onto it.
const PLACE_ABOVE: f64 = 0.03;
/// Where the planar arm has no reach at a fridge shelf's goal, the Place may release this far
/// (m) nearer the front and nearer the shelf's middle, nearest first: the object counts as
/// placed within 15 cm of its goal, and the release comes within [`CLOSE_ENOUGH`] of the aim.
const NEARER_RELEASES: [[f64; 2]; 6] = [[0.04, 0.0], [0.0, 0.04], [0.03, 0.03], [0.08, 0.0], [0.0, 0.08], [0.06, 0.06]];
/// A release nearer the front still lies this far (m) behind it.
const RELEASE_INSIDE: f64 = 0.12;
/// Finishing a reach at a fridge shelf, the hand makes headway while it comes this much (m)
/// nearer its aim within [`MAX_STALLS`] steps; where it makes none, the Place releases with the
/// object this near (m) its goal.
const FINISH_HEADWAY: f64 = 0.005;
const STALLED_RELEASE: f64 = 0.1;
/// The straight drive to a stance cell ends this near (m) its middle: a fridge shelf's planar
/// reach checked from there may be lost 3.5 cm off it (start 26 of the fridge Pick).
const AT_CELL_MIDDLE: f64 = 0.015;
/// Face the object this closely (rad) before reaching.
const FACING: f64 = 0.15;
/// Grasp once the end-effector is this close to its aim (m).
const CLOSE_ENOUGH: f64 = 0.04;

/// The fridge whose shelf the skill works at, in its frame (+x out of its front).
#[derive(Debug, Clone)]
struct Shelf {
    frame: nalgebra::Isometry3<f64>,
}

impl Shelf {
    fn of(s: &EnvState) -> Option<Shelf> {
        work_container(s, Container::Fridge).map(|door| Shelf { frame: door.furniture_frame })
    }

    /// The fridge's outward direction (level, world frame).
    fn out(&self) -> Vector3<f64> {
        self.frame.rotation * Vector3::x()
    }

    fn local(&self, p: Vector3<f64>) -> nalgebra::Point3<f64> {
        self.frame.inverse_transform_point(&nalgebra::Point3::from(p))
    }

    /// Where the gripper points at the shelf: in, and [`SHELF_PITCH`] down.
    fn pointing(&self) -> Vector3<f64> {
        pitched_down(-self.out())
    }

    /// Whether some of the arm's collision boxes lie inside the fridge's body or within
    /// [`FRONT_MARGIN`] of it (in the plane).
    fn has_arm_inside(&self, s: &EnvState) -> bool {
        let half_width = FurnitureKind::Fridge.footprint()[1];
        let inside = |p: &nalgebra::Point3<f64>| {
            let p = self.frame.inverse_transform_point(p);
            p.x < FRIDGE_FRONT + FRONT_MARGIN && p.y.abs() < half_width + FRONT_MARGIN
        };
        s.robot.arm_box_edges(s.data(), EDGE_SPACING).is_ok_and(|edges| edges.iter().any(inside))
    }

    /// How far (m) `p` lies outside the fridge's front (negative inside).
    fn outside(&self, p: Vector3<f64>) -> f64 {
        self.local(p).x - FRIDGE_FRONT
    }

    /// The point [`SHELF_ENTRY`] outside the front, level with `p` and across from it, where
    /// the hand lines up before going in.
    fn entry(&self, p: Vector3<f64>) -> Vector3<f64> {
        let local = self.local(p);
        (self.frame * nalgebra::Point3::new(FRIDGE_FRONT + SHELF_ENTRY, local.y, local.z)).coords
    }

    /// The space around the work receptacle's shelf that the planar arm must keep within: from
    /// the shelf up to whatever is above `aim` (the ray ignores the target itself), the side
    /// walls [`WALL_GAP`] beyond the receptacle's sides; the other objects on the shelf in it
    /// where `with_objects` (collected only then: the reach is planned at every step).
    fn space(&self, s: &EnvState, aim: Vector3<f64>, with_objects: bool) -> Option<ShelfSpace> {
        let receptacle = s.apartment.receptacle(&s.work_receptacle)?;
        let target = s.grasp.objects.get(s.target)?.body;
        let above = s.data().ray(&aim, &Vector3::z(), target).unwrap_or(f64::INFINITY);
        let floor = receptacle.surface_center().z;
        // The object keeps its orientation in the gripper, its origin at the end-effector.
        let sideways = self.frame.rotation * Vector3::y();
        let reach = |direction: Vector3<f64>| s.data().body_reach_along(target, &direction).ok().flatten().map(|r| r + HELD_MARGIN);
        let held_reach = [reach(Vector3::z())?, reach(-Vector3::z())?, reach(sideways)?, reach(-sideways)?];
        let half_width = receptacle.shape.half_extents.y + WALL_GAP;
        Some(ShelfSpace {
            frame: self.frame,
            front: FRIDGE_FRONT,
            half_width,
            floor,
            ceiling: aim.z + above,
            held_reach,
            obstacles: if with_objects { self.objects_on(s, floor, half_width, target) } else { Vec::new() },
        })
    }

    /// The objects other than `target` that stand on the shelf whose surface is at `floor` (their
    /// bottoms within [`ON_SHELF`] of it), between its side walls `half_width` off its middle.
    fn objects_on(&self, s: &EnvState, floor: f64, half_width: f64, target: usize) -> Vec<ShelfObstacle> {
        let data = s.data();
        let [out, sideways] = [Vector3::x(), Vector3::y()].map(|axis| self.frame.rotation * axis);
        s.grasp.objects.iter().filter(|o| o.body != target).filter_map(|o| {
            let centre = self.local(data.body_pose(o.body).ok()?.translation.vector);
            let reach = |direction: Vector3<f64>| data.body_reach_along(o.body, &direction).ok().flatten();
            let (down, up) = (reach(-Vector3::z())?, reach(Vector3::z())?);
            let standing = (centre.z - down - floor).abs() <= ON_SHELF && centre.x < FRIDGE_FRONT && centre.y.abs() < half_width;
            standing.then_some(())?;
            Some(ShelfObstacle {
                x: [centre.x - reach(-out)?, centre.x + reach(out)?],
                y: [centre.y - reach(-sideways)?, centre.y + reach(sideways)?],
                top: centre.z + up,
            })
        }).collect()
    }

    /// The release points [`NEARER_RELEASES`] says for `aim`, those that stay
    /// [`RELEASE_INSIDE`] behind the front; toward the middle no farther than the middle.
    fn nearer_releases(&self, aim: Vector3<f64>) -> impl Iterator<Item = Vector3<f64>> + '_ {
        let local = self.local(aim);
        NEARER_RELEASES.iter().filter_map(move |&[out, middle]| {
            let nearer = nalgebra::Point3::new(local.x + out, local.y - middle.min(local.y.abs()) * local.y.signum(), local.z);
            (nearer.x <= FRIDGE_FRONT - RELEASE_INSIDE).then(|| (self.frame * nearer).coords)
        })
    }

    /// Whether a base at (x, y) stands [`SHELF_STANCE`] off the front, within `sideways` (m) of
    /// straight across from `target`.
    fn is_stance(&self, x: f64, y: f64, target: Vector3<f64>, sideways: f64) -> bool {
        let (base, target) = (self.local(Vector3::new(x, y, 0.0)), self.local(target));
        SHELF_STANCE.contains(&(base.x - FRIDGE_FRONT)) && (base.y - target.y).abs() <= sideways
    }
}

/// The level unit vector `forward` turned [`SHELF_PITCH`] down.
fn pitched_down(forward: Vector3<f64>) -> Vector3<f64> {
    forward * SHELF_PITCH.cos() - Vector3::z() * SHELF_PITCH.sin()
}

/// Which subtask an oracle does.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum OracleTask {
    Pick,
    Place,
}

#[derive(Debug, Clone)]
pub struct PickPlaceOracle {
    task: OracleTask,
    /// The cells the base should stand on (a ring at the standoff distance, or the stance in
    /// front of a fridge) and their field, made at the first drive.
    field: Option<(DistanceField, Vec<Cell>)>,
    /// The straight drive to the ring (mobile), planned once the ring is known; `None` inside
    /// when no ring cell lies in a straight line.
    plan: Option<Option<StancePlan>>,
    /// The base pose at the last step, and the steps in a row it has not moved.
    last_base: Option<crate::robot::BasePose>,
    stalls: usize,
    /// The base stalled on its way to the ring: it works from where it stands.
    stranded: bool,
    /// The end-effector has been over the object (lined up outside the shelf, pointing in), so
    /// it may descend (go in).
    hovered: bool,
    /// Where to lift the held object to before going back to rest, and whether it got there.
    lift: Option<Vector3<f64>>,
    lifted: bool,
    lift_steps: usize,
    /// At a fridge shelf (mobile): the planar arm's reach in, planned at each step until the base
    /// stands at its entry; `Some(None)` once the base has come to the fridge without one (it
    /// reaches in by inverse kinematics then).
    reach_in: Option<Option<ReachPlan>>,
    /// The base carries the planar arm in from its entry, the arm posed or posing on the way.
    driving_in: bool,
    /// The base has carried the posed planar arm to its stance (or as near as the grid let
    /// it): the inverse kinematics finishes the reach from there on. The nearest the hand
    /// has come to the aim since, and the steps in a row it has come no nearer.
    finishing: bool,
    finish_nearest: f64,
    finish_stalls: usize,
    /// At a fridge shelf (Place): no stance has a reach at the goal itself, so the reach may
    /// release nearer the front or the middle. Found with the stances.
    release_nearer: bool,
    /// At a fridge shelf (mobile): whether the arm has stood [`FRONT_MARGIN`] clear of the
    /// fridge's body since the start (until then the base backs straight out).
    front_cleared: bool,
    /// The fridge shelf the work was at, as of the last step before the grasp or release.
    worked_shelf: Option<Shelf>,
    /// At a fridge shelf: the steps spent taking the hand out, and whether it is out.
    leave_steps: usize,
    left_shelf: bool,
    back_steps: usize,
    carry_steps: usize,
    /// The grid the base plans on where it differs from the environment's: with the open
    /// drawer the skill works at standing in the way. Made with the field.
    planning: Option<NavGrid>,
    /// The base's speed scale (0 for the stationary variant: the base must stay).
    base_scale: f64,
    /// At a fridge shelf (mobile): the base's commands keep the arm off the door and the walls.
    arm_guard: ArmGuard,
}

impl PickPlaceOracle {
    pub fn new(task: OracleTask, base_scale: f64) -> PickPlaceOracle {
        PickPlaceOracle {
            task,
            field: None,
            plan: None,
            last_base: None,
            stalls: 0,
            stranded: false,
            hovered: false,
            lift: None,
            lifted: false,
            lift_steps: 0,
            reach_in: None,
            driving_in: false,
            finishing: false,
            finish_nearest: f64::INFINITY,
            finish_stalls: 0,
            release_nearer: false,
            front_cleared: false,
            worked_shelf: None,
            leave_steps: 0,
            left_shelf: false,
            back_steps: 0,
            carry_steps: 0,
            planning: None,
            base_scale,
            arm_guard: ArmGuard::new(true),
        }
    }

    fn mobile(&self) -> bool {
        self.base_scale > 0.0
    }

    /// The action for the current state.
    pub fn act(&mut self, s: &EnvState) -> [f32; ACTION_DIM] {
        let done_with_object = match self.task {
            OracleTask::Pick => s.holding_target(),
            OracleTask::Place => s.grasp.held().is_none(),
        };
        let action = if done_with_object { self.return_to_rest(s) } else { self.work(s) };
        if self.mobile() && self.worked_shelf.is_some() { self.arm_guard.apply(s, self.base_scale, action) } else { action }
    }

    /// Lift (the held object, or the emptied gripper) clear of the furniture (out of the
    /// fridge), back away, then back to rest: in a straight line, then joint by joint.
    fn return_to_rest(&mut self, s: &EnvState) -> [f32; ACTION_DIM] {
        let action = [0.0f32; ACTION_DIM];
        let data = s.data();
        if !self.left_shelf {
            // The shelf the hand works at, even once the work has moved on: the monolithic
            // baseline's goal moves to the target's s* as soon as it is held.
            match self.worked_shelf.clone() {
                Some(shelf) => {
                    if let Some(action) = self.leave_shelf(s, &shelf) {
                        return action;
                    }
                    // Out of the fridge: no lift. The planar arm came out all clear: it backs
                    // away no farther.
                    (self.lift, self.lifted) = (Some(s.ee_position()), true);
                    if self.planar().is_some() {
                        self.back_steps = MAX_BACK_STEPS;
                    }
                }
                None => self.left_shelf = true,
            }
        }
        let lift = *self.lift.get_or_insert_with(|| s.ee_position() + Vector3::new(0.0, 0.0, LIFT));
        if !self.lifted {
            let error = lift - s.ee_position();
            self.lift_steps += 1;
            if error.norm() < CLOSE_ENOUGH || self.lift_steps > MAX_LIFT_STEPS {
                self.lifted = true;
            } else {
                return reach(s, error).unwrap_or(action);
            }
        }
        // Back away from the furniture (mobile), so that the object clears it at rest height.
        if self.mobile()
            && let Ok(base) = s.robot.base_pose(data)
            && (lift.x - base.x).hypot(lift.y - base.y) < BACK_OFF
            && self.back_steps < MAX_BACK_STEPS
        {
            self.back_steps += 1;
            let mut back = [0.0f32; ACTION_DIM];
            back[0] = -0.6;
            return back;
        }
        // The planar arm goes straight to the planar posture nearest it that has the
        // end-effector at rest.
        if self.planar().is_some() {
            let rest = PlanarArm::measure(s).and_then(|arm| arm.nearest_posture(s.rest_in_base, &s.robot.arm_targets(data)));
            if let Some(rest) = rest {
                return toward_pose_targets(s, &rest);
            }
        }
        // Carry it in a straight line to the rest position (unless that makes no headway),
        // then match the rest pose.
        self.carry_steps += 1;
        if let (Ok(base), true) = (data.body_pose(s.robot.base_body), self.carry_steps <= MAX_CARRY_STEPS) {
            let rest = base * nalgebra::Point3::from(s.rest_in_base);
            let error = rest.coords - s.ee_position();
            if error.norm() > CLOSE_ENOUGH {
                return reach(s, error).unwrap_or(action);
            }
        }
        toward_rest_pose(s)
    }

    /// Takes the hand out of the fridge the way it came: lifted [`SHELF_LIFT`] (at most a
    /// quarter of the steps), then straight out to the entry point, the base backing off (mobile)
    /// and the arm aiming from where the base takes the hand. `None` once out.
    fn leave_shelf(&mut self, s: &EnvState, shelf: &Shelf) -> Option<[f32; ACTION_DIM]> {
        let ee = s.ee_position();
        let raised = *self.lift.get_or_insert(ee + Vector3::new(0.0, 0.0, SHELF_LIFT));
        self.leave_steps += 1;
        if shelf.outside(ee) >= SHELF_ENTRY - CLOSE_ENOUGH || self.leave_steps > MAX_LEAVE_STEPS {
            self.left_shelf = true;
            return None;
        }
        if let Some(plan) = self.planar().cloned() {
            return Some(self.leave_planar(s, &plan, raised));
        }
        if !self.lifted && (raised - ee).norm() > 0.01 && self.leave_steps <= MAX_LEAVE_STEPS / 4 {
            return Some(reach_pointing(s, raised - ee, shelf.pointing()).unwrap_or([0.0; ACTION_DIM]));
        }
        self.lifted = true;
        let base = [if self.mobile() { -SHELF_DRIVE } else { 0.0 }, 0.0];
        let from = carried_by_base(s, self.base_scale, base);
        let mut action = reach_pointing(s, shelf.entry(raised) - from, shelf.pointing()).unwrap_or([0.0; ACTION_DIM]);
        action[0] = base[0];
        Some(action)
    }

    /// Takes the planar arm out: lifted to `raised` (the plan's posture solved again for the hand
    /// there, the base standing where the grasp stopped it; on until the hand is halfway up),
    /// then the base backing out at full speed, the arm meanwhile folding toward its rest position
    /// wherever, at the base's next pose, the joints as they stand and the next two steps' targets
    /// are checked clear (the joints lag the targets, and the wrist, checked at the next targets
    /// alone, met the top shelf's underside).
    fn leave_planar(&mut self, s: &EnvState, plan: &ReachPlan, raised: Vector3<f64>) -> [f32; ACTION_DIM] {
        let targets = s.robot.arm_targets(s.data());
        let mut action = [0.0f32; ACTION_DIM];
        let (Ok(base), Some(arm)) = (s.robot.base_pose(s.data()), PlanarArm::measure(s)) else { return action };
        if !self.lifted {
            let lifted = base.to_isometry().inverse_transform_point(&nalgebra::Point3::from(raised)).coords;
            let lifted = arm.posture_for(Vector3::new(lifted.x, lifted.y, raised.z), plan.pitch, plan.elbow_up).filter(|p| reach_in::is_clear(&arm, &plan.space, base, p));
            if let Some(lifted) = lifted.filter(|_| s.ee_position().z < raised.z - SHELF_LIFT / 2.0 && self.leave_steps <= MAX_LEAVE_STEPS / 4) {
                // The object just taken lifts with the hand on a straight line: with the joints
                // each at its fastest, a nearly stretched arm dipped the hand 5 cm first and
                // pressed the object into the shelf (Pick start 31). An emptied hand keeps the
                // quicker way up: on the line, Place lost starts 27 (time) and 75 (force).
                return if self.task == OracleTask::Pick { along_joint_line(s, &lifted) } else { toward_pose_targets(s, &lifted) };
            }
            self.lifted = true;
        }
        action[0] = -1.0;
        let next_base = crate::robot::move_base(base, -self.base_scale, 0.0, crate::task::state::CONTROL_DT, &s.grid).pose;
        if let Some(rest) = arm.nearest_posture(s.rest_in_base, &targets) {
            // The whole fold, else the wrist's alone: the wrist turns farthest (about 1.5 rad, 60
            // steps), and the hand may pitch down while the upper arm, rising, would still meet
            // the shelf above (with the whole fold held until the base had backed out, Pick
            // starts 26 and 47 ran out of time 2 and 1 steps short of rest). The wrist's turn is
            // checked with the wrist link's back end, which it raises: unchecked, an emptied
            // hand struck the shelf above with it (Place starts 23, 27, 30, 37, 94).
            let whole = toward_pose_targets(s, &rest);
            let mut wrist_alone = [0.0f32; ACTION_DIM];
            wrist_alone[2 + reach_in::WRIST] = whole[2 + reach_in::WRIST];
            let clear = |fold: &[f32; ACTION_DIM], wrist_back: bool| {
                let next = targets_after(&targets, fold);
                [next, targets_after(&next, fold), joints_now(s)].iter().all(|p| reach_in::is_clear_with(&arm, &plan.space, next_base, p, wrist_back))
            };
            let fold = if clear(&whole, false) { Some(whole) } else { Some(wrist_alone).filter(|f| clear(f, true)) };
            if let Some(fold) = fold {
                action[2..9].copy_from_slice(&fold[2..9]);
            }
        }
        action
    }

    /// Go to where the object is (Pick) or goes (Place), reach from above (from the front,
    /// at a fridge shelf), grasp or release.
    fn work(&mut self, s: &EnvState) -> [f32; ACTION_DIM] {
        let mut action = [0.0f32; ACTION_DIM];
        let data = s.data();
        let object = match self.task {
            OracleTask::Pick => s.target_position(),
            OracleTask::Place => s.goal,
        };
        let Ok(base) = s.robot.base_pose(data) else { return action };
        // A base the grid will not let through to the ring works from where it stands.
        let last = self.last_base.replace(base);
        if last.is_some_and(|l| stood_still(l, base, true)) {
            self.stalls += 1;
        } else {
            self.stalls = 0;
        }
        self.stranded |= self.stalls >= 2 * MAX_STALLS;
        self.worked_shelf = Shelf::of(s);
        // At a fridge shelf, the planar arm reaches in from wherever it finds a clear reach.
        if let Some(shelf) = self.worked_shelf.clone().filter(|_| self.mobile()) {
            // A start with the arm at or past the fridge's front backs it straight out: a turn
            // there sweeps the forearm into a shelf's edge or a side wall.
            if !self.front_cleared {
                if shelf.has_arm_inside(s) {
                    action[0] = -1.0;
                    return action;
                }
                self.front_cleared = true;
            }
            // Planned again at every step until the base stands at the entry (turning and
            // backing up moved it off the line it planned on); kept from there, or the arm
            // would chase a posture that its own motion moves (the cost counts its steps). A
            // plan that the next pose finds none for is kept too: dropped, the base stood with
            // the arm half posed and then reached in by inverse kinematics.
            let at_entry = self.planar().is_some_and(|p| (p.aim.x - base.x).hypot(p.aim.y - base.y) >= p.entry - AT_STANCE);
            if !self.driving_in && !at_entry && !matches!(self.reach_in, Some(None)) {
                self.ring(s, object);
                if let Some(plan) = self.plan_reach_in(s, &shelf, base, object, self.release_nearer) {
                    self.reach_in = Some(Some(plan));
                }
            }
            if let Some(plan) = self.planar().cloned() {
                return self.reach_planar(s, &plan, base);
            }
        }
        // Once the hand is on its way in, the base stays (or carries it in).
        let in_ring = self.mobile() && self.in_ring(s, base, object);
        if self.mobile() && !self.stranded && !self.hovered && (!in_ring || self.plan.is_some()) {
            // Straight to the ring cell reached soonest (turns included), to its middle: a
            // fridge shelf's reach checked from there may be lost at the cell's edge (start 26
            // of the fridge Pick stopped 3.5 cm short, on the ring, and found none). Else, off
            // the ring, along the ring's geodesic field.
            let (field, grid) = (&self.field, self.planning.as_ref().unwrap_or(&s.grid));
            let plan = self.plan.get_or_insert_with(|| {
                let cells = field.as_ref().map_or(&[][..], |f| &f.1[..]);
                let facing = |x: f64, y: f64| (object.y - y).atan2(object.x - x);
                plan_straight_approach(s, base, cells, facing, FACING, |x, y| crate::robot::Footprint::is_free(grid, x, y))
            });
            match plan.as_mut().and_then(|p| drive_straight(p, base, last, AT_CELL_MIDDLE)) {
                Some((linear, angular)) => {
                    action[0] = linear as f32;
                    action[1] = angular as f32;
                    return tucked_at_shelf(s, action);
                }
                // Done with (there, or stalled): the base is not sent back to it later.
                None => *plan = None,
            }
            if !in_ring {
                self.drive(s, base, object, &mut action);
                return tucked_at_shelf(s, action);
            }
        }
        let facing = wrap_angle((object.y - base.y).atan2(object.x - base.x) - base.yaw);
        if self.mobile() && !self.hovered && facing.abs() > FACING {
            action[1] = (facing * 2.0).clamp(-1.0, 1.0) as f32;
            return tucked_at_shelf(s, action);
        }
        if let Some(shelf) = Shelf::of(s) {
            return self.work_at_shelf(s, &shelf, base, object);
        }
        let object = object + self.out_of_drawer(s);
        let hover = object + Vector3::new(0.0, 0.0, HOVER);
        if (hover - s.ee_position()).norm() < CLOSE_ENOUGH {
            self.hovered = true;
        }
        let above = if self.task == OracleTask::Pick { ABOVE } else { PLACE_ABOVE };
        let aim = if self.hovered { object + Vector3::new(0.0, 0.0, above) } else { hover };
        let error = aim - s.ee_position();
        if self.hovered && self.hand_done(s, error.norm(), CLOSE_ENOUGH) {
            action[9] = if self.task == OracleTask::Pick { 1.0 } else { -1.0 };
            return action;
        }
        reach(s, error).unwrap_or(action)
    }

    /// Picking from a drawer an object close to the counter top that overhangs the drawer's
    /// back (within [`NEAR_TOP`] of its front edge, or under it), where the hand works beside
    /// the object: [`DRAWER_OUT`] out of the counter (the grasp reaches 0.15 m). Zero elsewhere
    /// (beside an object in the open, the hand could come closer to another one than to it).
    fn out_of_drawer(&self, s: &EnvState) -> Vector3<f64> {
        let Some(drawer) = work_container(s, Container::Drawer).filter(|_| self.task == OracleTask::Pick) else { return Vector3::zeros() };
        let out = drawer.handle_frame.rotation * Vector3::x();
        let beyond_top = (s.target_position() - drawer.handle_frame.translation.vector).dot(&out) - TOP_EDGE;
        if beyond_top < NEAR_TOP { out * DRAWER_OUT } else { Vector3::zeros() }
    }

    /// At a fridge shelf: line the hand up outside the front across from the object, pointing
    /// in and down, then go straight in (the base driving closer while the object is out of reach, the arm aiming
    /// from where the base takes the hand), grasp or release.
    fn work_at_shelf(&mut self, s: &EnvState, shelf: &Shelf, base: crate::robot::BasePose, object: Vector3<f64>) -> [f32; ACTION_DIM] {
        let mut action = [0.0f32; ACTION_DIM];
        let aim = self.shelf_aim(object);
        let inward = shelf.pointing();
        let ee = s.ee_position();
        if self.mobile() && self.reach_in.is_none() {
            // Come to the fridge without a planar reach: the last try, else reach as below.
            self.reach_in = Some(self.plan_reach_in(s, shelf, base, object, true));
            if let Some(plan) = self.planar().cloned() {
                return self.reach_planar(s, &plan, base);
            }
        }
        if !self.hovered {
            let entry = shelf.entry(aim);
            let level = s.robot.end_effector(s.data()).map_or(f64::INFINITY, |e| (e.rotation * Vector3::x()).angle(&inward));
            if (entry - ee).norm() >= CLOSE_ENOUGH || level > LEVEL {
                return reach_pointing(s, entry - ee, inward).unwrap_or(action);
            }
            self.hovered = true;
        }
        // Pick as soon as the object is well within the grasp's reach: going on, the hand would
        // push it along the shelf.
        let grasp_at = if self.task == OracleTask::Pick { SHELF_GRASP } else { CLOSE_ENOUGH };
        if self.hand_done(s, (aim - ee).norm(), grasp_at) {
            action[9] = if self.task == OracleTask::Pick { 1.0 } else { -1.0 };
            return action;
        }
        // Drive closer only facing the aim: a base the guard turned away would drive off.
        let far = (aim.x - base.x).hypot(aim.y - base.y) > SHELF_REACH;
        let facing = wrap_angle((aim.y - base.y).atan2(aim.x - base.x) - base.yaw);
        let drive = match (self.mobile() && far, facing.abs() < FACING) {
            (true, true) => [SHELF_DRIVE, 0.0],
            (true, false) => [0.0, (facing * 2.0).clamp(-1.0, 1.0) as f32],
            (false, _) => [0.0, 0.0],
        };
        let from = carried_by_base(s, self.base_scale, drive);
        action = reach_pointing(s, aim - from, inward).unwrap_or(action);
        [action[0], action[1]] = drive;
        action
    }

    /// Whether the hand, `off` its aim, may grasp (Pick) or release (Place): within `within`,
    /// and for a grasp only where the target is what it would take. A neighbour nearer the hand
    /// (one beside it on a fridge shelf, the hand 10 cm short of the target) would be taken
    /// instead; the hand goes on to its aim.
    fn hand_done(&self, s: &EnvState, off: f64, within: f64) -> bool {
        off < within && (self.task == OracleTask::Place || s.grasp_takes_target())
    }

    /// The planar arm's reach, where the skill reaches in with it.
    fn planar(&self) -> Option<&ReachPlan> {
        self.reach_in.as_ref().and_then(Option::as_ref)
    }

    /// Where the end-effector goes at a shelf: above the object's (or goal's) centre.
    fn shelf_aim(&self, object: Vector3<f64>) -> Vector3<f64> {
        let above = if self.task == OracleTask::Pick { SHELF_ABOVE } else { PLACE_ABOVE };
        object + Vector3::new(0.0, 0.0, above)
    }

    /// The planar arm's reach at `object` for the base on the line from where it stands: at the
    /// plan's aim where one is being followed; else over the object's centre, for a Pick kept
    /// off the other objects on the shelf where it can be, or else, where another object is
    /// what stands in the way, higher over the target ([`SHELF_ABOVE_HIGHER`]); else minding
    /// only the fridge. Higher aims, where nothing stands in the way, are not tried: an aim found
    /// from one base pose and lost from the next makes the plan change back and forth. Keeping
    /// the arm off the objects (or off nothing) would lose the starts where the hand brushes past
    /// one, Place's more than Pick's: a Place's goal stands among them. A Place with no reach at its goal
    /// releases nearer the front or the middle where `nearer` ([`Shelf::nearer_releases`]).
    fn plan_reach_in(&self, s: &EnvState, shelf: &Shelf, base: crate::robot::BasePose, object: Vector3<f64>, nearer: bool) -> Option<ReachPlan> {
        if let Some(plan) = self.planar() {
            return self.plan_reach_in_at(s, shelf, base, plan.aim, !plan.space.obstacles.is_empty());
        }
        let aim = self.shelf_aim(object);
        if self.task == OracleTask::Place {
            let exact = self.plan_reach_in_at(s, shelf, base, aim, false);
            return exact.or_else(|| shelf.nearer_releases(aim).filter(|_| nearer).find_map(|aim| self.plan_reach_in_at(s, shelf, base, aim, true)));
        }
        let minding_only_the_fridge = self.plan_reach_in_at(s, shelf, base, aim, false)?;
        let higher = SHELF_ABOVE_HIGHER.iter().map(|&above| object + Vector3::new(0.0, 0.0, above));
        let clear_of_objects = std::iter::once(aim).chain(higher).find_map(|aim| self.plan_reach_in_at(s, shelf, base, aim, true));
        Some(clear_of_objects.unwrap_or(minding_only_the_fridge))
    }

    /// The planar arm's reach at `aim` (kept off the other objects on the shelf where
    /// `mind_objects`), unless the line from the base to it meets the fridge's front more than
    /// [`MAX_OBLIQUE`] off square.
    fn plan_reach_in_at(&self, s: &EnvState, shelf: &Shelf, base: crate::robot::BasePose, aim: Vector3<f64>, mind_objects: bool) -> Option<ReachPlan> {
        let line = Vector3::new(aim.x - base.x, aim.y - base.y, 0.0);
        // Square enough to the front, and not through the door's leaf.
        if line.angle(&-shelf.out()) > MAX_OBLIQUE || line_meets_door(s, Vector3::new(base.x, base.y, aim.z), aim) {
            return None;
        }
        let arm = PlanarArm::measure(s)?;
        let keep = self.planar().map(|p| (p.pitch, p.elbow_up));
        let space = shelf.space(s, aim, mind_objects)?;
        reach_in::plan(&arm, &space, aim, SHELF_LIFT, base, &s.robot.arm_positions(s.data()), s.robot.rest_pose(), &s.grid, keep)
    }

    /// At a fridge shelf, the planar arm's reach: pose the arm (the base facing the aim and
    /// backing up to the entry if it stands closer, or driving to it from farther out; the
    /// posing on the way wherever each step is checked clear), drive it in level to the stance
    /// (the arm finishing the reach should the grid stop the base short), grasp or release.
    fn reach_planar(&mut self, s: &EnvState, plan: &ReachPlan, base: crate::robot::BasePose) -> [f32; ACTION_DIM] {
        self.hovered = true;
        let aim = plan.aim;
        let ee = s.ee_position();
        let grasp_at = if self.task == OracleTask::Pick { SHELF_GRASP } else { CLOSE_ENOUGH };
        let mut action = [0.0f32; ACTION_DIM];
        if self.hand_done(s, (aim - ee).norm(), grasp_at) {
            action[9] = if self.task == OracleTask::Pick { 1.0 } else { -1.0 };
            return action;
        }
        let now = joints_now(s);
        let distance = (aim.x - base.x).hypot(aim.y - base.y);
        // Turn to face the aim in as few steps as the base's turn rate allows.
        let turn = wrap_angle((aim.y - base.y).atan2(aim.x - base.x) - base.yaw);
        let facing = (turn / (TURN_PER_STEP * self.base_scale / 1.5)).clamp(-1.0, 1.0);
        // The base's travel (m) per control step at full command.
        let per_step = DRIVE_PER_STEP * self.base_scale / 1.5;
        let outside = distance >= plan.entry - AT_STANCE;
        let targets = s.robot.arm_targets(s.data());
        let near = |now: &[f64], within: f64| now.iter().zip(&plan.posture).all(|(a, b)| (a - b).abs() < within);
        let posed = near(&targets, 1e-3) && near(&now, POSED);
        let pose = toward_pose_targets(s, &plan.posture);
        let next = targets_after(&targets, &pose);
        let arm = PlanarArm::measure(s);
        // A Pick's hand comes to the object empty: the object's shape at the hand counts from
        // the grasp on (counted while posing, it held back a tucked hand that reaches out below
        // the shelf's front).
        let space = if self.task == OracleTask::Pick { plan.space.empty_handed() } else { plan.space.clone() };
        // Whether the arm posing on (its next targets, and its joints as they lag behind) is
        // checked clear with the base at `pose`.
        let clear_at = |pose: crate::robot::BasePose| arm.as_ref().is_some_and(|arm| [&next, &now].iter().all(|p| reach_in::is_clear(arm, &space, pose, p)));
        let after = |linear: f64| crate::robot::move_base(base, linear * self.base_scale, facing * self.base_scale, crate::task::state::CONTROL_DT, &s.grid).pose;
        // The base command `linear` (else `otherwise`, the arm held) and the turn to face the
        // aim, the arm posing on where `linear` is given.
        let command = |linear: Option<f64>, otherwise: f64| {
            let mut action = if linear.is_some() { pose } else { [0.0f32; ACTION_DIM] };
            action[0] = linear.unwrap_or(otherwise) as f32;
            action[1] = facing as f32;
            action
        };
        let turned = facing.abs() < FACING_TO_BACK;
        let drive_in = ((distance - plan.stance) / per_step).clamp(0.0, 1.0);
        // From the entry or farther out, facing the aim, the base drives in once the arm is
        // posed, or while it poses wherever that is checked clear.
        self.driving_in |= outside && turned && (posed || clear_at(after(drive_in)));
        if !self.driving_in {
            // Back up to the entry (once facing the aim), posing the arm: posed closer in, it
            // would meet the fridge's front. Each step of the posing is checked (the joints do
            // not all arrive together: a posture on the way may reach farther than the planned
            // one): backing up, at the base's next pose, backing on where it is not clear;
            // turning in place, at every heading left of the turn (checked at the next one
            // alone, a turn with the arm half posed and then held swept the gripper into the
            // fridge's front).
            if !turned {
                let headings = (turn.abs() / SWEEP_STEP).ceil().max(1.0);
                let swept_clear = (0..=headings as usize).all(|k| clear_at(crate::robot::BasePose::new(base.x, base.y, base.yaw + turn * k as f64 / headings)));
                return command(Some(0.0).filter(|_| swept_clear), 0.0);
            }
            let to_entry = ((distance - plan.entry).min(0.0) / per_step).max(-1.0);
            return command([to_entry, -1.0].into_iter().find(|&linear| clear_at(after(linear))), to_entry);
        }
        let blocked = crate::robot::move_base(base, drive_in * self.base_scale, 0.0, crate::task::state::CONTROL_DT, &s.grid).blocked;
        // At the stance (or stopped short by the grid), the inverse kinematics finishes the
        // reach from the posed arm.
        let at_stance = distance <= plan.stance + AT_STANCE || blocked;
        self.finishing |= at_stance && posed;
        if self.finishing {
            // An arm at the end of its reach, short of a goal that the grid kept the base from:
            // the Place releases where the object still lands well within the tolerance.
            let off = (aim - ee).norm();
            (self.finish_nearest, self.finish_stalls) = if off < self.finish_nearest - FINISH_HEADWAY { (off, 0) } else { (self.finish_nearest, self.finish_stalls + 1) };
            if self.task == OracleTask::Place && self.finish_stalls >= MAX_STALLS && s.target_to_goal() <= STALLED_RELEASE {
                action[9] = -1.0;
                return action;
            }
            return reach(s, aim - ee).unwrap_or(action);
        }
        // The arm still posing: on to the entry where that is checked clear (past it, an arm
        // not yet posed would have to wait inside, or back out again), else posing where the
        // base stands, else the arm held and the base backing up.
        let to_entry = ((distance - plan.entry) / per_step).clamp(0.0, 1.0);
        let linear = match (posed, at_stance) {
            (true, _) => Some(drive_in),
            (false, true) => Some(0.0).filter(|_| clear_at(base)),
            (false, false) => [to_entry, 0.0].into_iter().find(|&linear| clear_at(after(linear))),
        };
        command(linear, -1.0)
    }

    /// The cells the base should stand on and their field: in front of the fridge across from
    /// the object (at a shelf), else the ring at the standoff distance from it.
    fn ring(&mut self, s: &EnvState, object: Vector3<f64>) -> &(DistanceField, Vec<Cell>) {
        let mut at_shelf = Vec::new();
        if self.field.is_none() {
            self.planning = planning_grid(s);
            (at_shelf, self.release_nearer) = self.shelf_stances(s, self.planning.as_ref().unwrap_or(&s.grid), object);
        }
        let grid = self.planning.as_ref().unwrap_or(&s.grid);
        self.field.get_or_insert_with(|| {
            let planar = |c: &Cell| {
                let [x, y] = grid.center(*c);
                (x - object.x).hypot(y - object.y)
            };
            let near: Vec<Cell> = grid.cells_within(object.x, object.y, 2.5);
            if !at_shelf.is_empty() {
                return (grid.distances_keeping_clear(&at_shelf, KEEP_CLEAR), at_shelf);
            }
            // In front of the furniture; at an open drawer, across from it too (beside it, the
            // arm would reach in over its side wall).
            let preferred: Vec<Cell> = near.iter().copied().filter(in_front_of_work(s)).collect();
            let across: Vec<Cell> = match (&self.planning, work_container(s, Container::Drawer)) {
                (Some(_), Some(drawer)) => preferred.iter().copied().filter(|c| across_from(drawer, grid.center(*c))).collect(),
                _ => Vec::new(),
            };
            let candidates = [across, preferred, near].into_iter().find(|c| !c.is_empty()).unwrap_or_default();
            let closest = candidates.iter().map(planar).fold(f64::INFINITY, f64::min);
            let radii = STANDOFF.start.max(closest)..STANDOFF.end.max(closest + STANDOFF_WIDTH);
            let ring: Vec<Cell> = candidates.into_iter().filter(|c| (radii.start..radii.end - 0.03).contains(&planar(c))).collect();
            (grid.distances_keeping_clear(&ring, KEEP_CLEAR), ring)
        })
    }

    /// The cells of `grid` (the one the ring's field is made on) in front of the fridge (the
    /// work at a shelf) that the base should stand on: straight across from the object, else (a
    /// door open at a right angle takes the cells across from the hinge side) as nearly across
    /// as the grid allows; of those, the ones the planar arm has a clear reach in from, where
    /// any has (else it would reach in by inverse kinematics, or stand and pose the arm on a
    /// line it cannot reach along), at the goal itself where any does, else nearer the front or
    /// the middle (and then whether it is nearer).
    fn shelf_stances(&self, s: &EnvState, grid: &NavGrid, object: Vector3<f64>) -> (Vec<Cell>, bool) {
        let Some(shelf) = Shelf::of(s) else { return (Vec::new(), false) };
        let aim = self.shelf_aim(object);
        let cells: Vec<(Cell, [f64; 2])> = grid.cells_within(object.x, object.y, 2.5).into_iter().map(|c| (c, grid.center(c))).collect();
        let reaches = |[x, y]: [f64; 2], nearer: bool| {
            let facing = crate::robot::BasePose::new(x, y, (aim.y - y).atan2(aim.x - x));
            self.mobile() && self.plan_reach_in(s, &shelf, facing, object, nearer).is_some()
        };
        let bands = [SHELF_STANCE_SIDEWAYS, SHELF_STANCE_SIDEWAYS_MOST].map(|sideways| cells.iter().copied().filter(|(_, [x, y])| shelf.is_stance(*x, *y, object, sideways)).collect::<Vec<_>>());
        let reaching = [false, true]
            .into_iter()
            .flat_map(|nearer| bands.iter().map(move |band| (band, nearer)))
            .map(|(band, nearer)| (band.iter().copied().filter(|&(_, centre)| reaches(centre, nearer)).collect::<Vec<_>>(), nearer))
            .find(|(band, _)| !band.is_empty());
        let (chosen, nearer) = reaching.unwrap_or_else(|| (bands.into_iter().find(|band| !band.is_empty()).unwrap_or_default(), true));
        (chosen.into_iter().map(|(c, _)| c).collect(), nearer)
    }

    /// The base stands on a ring cell (where the ring's geodesic field is zero).
    fn in_ring(&mut self, s: &EnvState, base: crate::robot::BasePose, object: Vector3<f64>) -> bool {
        let here = s.grid.cell_at(base.x, base.y);
        let field = &self.ring(s, object).0;
        here.is_some_and(|c| field.at(c) == 0.0)
    }

    /// Follows the geodesic field toward the ring of cells at the standoff distance.
    fn drive(&mut self, s: &EnvState, base: crate::robot::BasePose, object: Vector3<f64>, action: &mut [f32; ACTION_DIM]) {
        self.ring(s, object);
        let (Some((field, _)), grid) = (&self.field, self.planning.as_ref().unwrap_or(&s.grid)) else { return };
        if let Some((linear, angular)) = follow_field(grid, field, base, REVERSE_BEYOND) {
            action[0] = linear as f32;
            action[1] = angular as f32;
        }
    }
}

/// `base_action` (its base part) with, on the way to a fridge shelf, the arm tucked: the planar
/// posture with the end-effector [`TUCK`] in the base frame, the hand pointing [`TUCK_PITCH`]
/// down. The rest pose holds the forearm level at the top shelf's height (1.27 m), where a turn
/// beside the fridge sweeps it into the shelf's front edge; tucked, the arm's highest point is
/// the elbow at 1.2 m, it reaches no farther ahead, and its wrist has turned half the way to a
/// reach in.
fn tucked_at_shelf(s: &EnvState, mut base_action: [f32; ACTION_DIM]) -> [f32; ACTION_DIM] {
    let tuck = Shelf::of(s).and_then(|_| PlanarArm::measure(s)).and_then(|arm| arm.posture_for(Vector3::from(TUCK), TUCK_PITCH, true));
    if let Some(tuck) = tuck {
        base_action[2..9].copy_from_slice(&toward_pose_targets(s, &tuck)[2..9]);
    }
    base_action
}

/// The arm's PD targets once `action`'s arm part is added to `targets`.
fn targets_after(targets: &[f64], action: &[f32; ACTION_DIM]) -> [f64; 7] {
    std::array::from_fn(|j| targets[j] + f64::from(action[2 + j]) * crate::task::action::ARM_SCALE)
}

/// The arm's seven joint positions as they stand, as a posture to check.
fn joints_now(s: &EnvState) -> [f64; 7] {
    let q = s.robot.arm_positions(s.data());
    std::array::from_fn(|j| q[j])
}

/// The grid to plan the base's way on at an open drawer: the environment's, with the drawer in
/// the way of the torso and shoulder, which stand out [`SHOULDER_REACH`] from the base's middle.
/// `None` elsewhere (plan on the environment's, which holds open doors).
fn planning_grid(s: &EnvState) -> Option<NavGrid> {
    let drawer = work_container(s, Container::Drawer)?;
    let mut footprint = drawer.footprint(s.work_joint()?);
    // The grid keeps the base's middle its radius off an obstacle.
    footprint.half = footprint.half.map(|h| (h - (crate::scene::navgrid::ROBOT_RADIUS - SHOULDER_REACH)).max(0.0));
    Some(s.apartment.grid_with(&[footprint]))
}

/// The container (of kind `kind`) of the receptacle the skill works at.
fn work_container(s: &EnvState, kind: Container) -> Option<&Articulation> {
    s.apartment.container_of(&s.work_receptacle).filter(|c| c.shape.kind == kind)
}

/// Whether the point (x, y) lies across from `drawer`, within its half width of its middle line.
fn across_from(drawer: &Articulation, [x, y]: [f64; 2]) -> bool {
    let local = drawer.handle_frame.inverse_transform_point(&nalgebra::Point3::new(x, y, drawer.handle_frame.translation.z));
    local.y.abs() <= drawer.footprint(0.0).half[1]
}

