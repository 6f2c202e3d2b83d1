//! The Pick and Place oracles: drive the base to a cell 0.55–0.8 m from the object (or goal),
//! in front of its furniture where the grid allows (straight to the cell reached soonest, else
//! along the grid's geodesic field), turn to face it, bring the end-effector 8 cm above the
//! object with damped least-squares inverse kinematics on MuJoCo's Jacobian (hovering 25 cm above
//! first; the abstract grasp reaches 15 cm), grasp (Pick) or release 3 cm above the goal (Place),
//! lift 20 cm, back the base away (mobile), move in a straight line to the rest position, then
//! match the rest pose joint by joint.
//!
//! A fridge shelf has a shelf above it: there the base stands 0.85–1.1 m off, and the hand comes
//! in level from the front (from 25 cm out), the gripper turning to point in, and leaves the
//! same way, lifting only 3 cm. (This works poorly yet: the wrist meets the shelf above.)

use nalgebra::Vector3;

use super::{KEEP_CLEAR, MAX_STALLS, in_front_of_work, REVERSE_BEYOND, StancePlan, drive_straight, follow_field, plan_straight_approach, reach, reach_pointing, stood_still, toward_rest_pose};
use crate::task::action::ACTION_DIM;
use crate::task::state::EnvState;
use crate::robot::base::wrap_angle;
use crate::scene::{Cell, DistanceField};

/// Where the base should stand, from the object (m, in the plane): this close, or where the
/// grid lets it come closest and up to a quarter metre beyond.
const STANDOFF: std::ops::Range<f64> = 0.55..0.8;
const STANDOFF_WIDTH: f64 = 0.25;
/// Approach from above: first aim this high over the object, then descend.
const HOVER: f64 = 0.25;
/// In a fridge: stand this far off, come in level from this far out, lift this little.
const SHELF_STANDOFF: std::ops::Range<f64> = 0.85..1.1;
const SHELF_HOVER: f64 = 0.25;
const SHELF_LIFT: f64 = 0.03;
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
/// Release a carried object with its centre this far above its goal (m): it drops onto it.
const PLACE_ABOVE: f64 = 0.03;
/// Face the object this closely (rad) before reaching.
const FACING: f64 = 0.15;
/// Grasp once the end-effector is this close to its aim (m).
const CLOSE_ENOUGH: f64 = 0.04;

/// When the skill works at a fridge shelf, the fridge's outward direction (level, world frame).
fn shelf_front(s: &EnvState) -> Option<Vector3<f64>> {
    let container = s.apartment.container_of(&s.work_receptacle)?;
    (container.shape.kind == crate::scene::ArticulationKind::Door).then(|| container.furniture_frame.rotation * Vector3::x())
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
    /// The standoff ring's geodesic field and its radii, made at the first drive.
    field: Option<(DistanceField, std::ops::Range<f64>, Vec<Cell>)>,
    /// The straight drive to the ring (mobile), planned once the ring is known; `None` inside
    /// when no ring cell lies in a straight line.
    plan: Option<Option<StancePlan>>,
    /// The base pose at the last step, and the steps in a row it has not moved.
    last_base: Option<crate::robot::BasePose>,
    stalls: usize,
    /// The base stalled on its way to the ring: it works from where it stands.
    stranded: bool,
    /// The end-effector has been over the object, so it may descend.
    hovered: bool,
    /// Where to lift the held object to before going back to rest, and whether it got there.
    lift: Option<Vector3<f64>>,
    lifted: bool,
    lift_steps: usize,
    back_steps: usize,
    carry_steps: usize,
    /// Whether the base may move (the mobile variant) or must stay (stationary).
    mobile: bool,
}

impl PickPlaceOracle {
    pub fn new(task: OracleTask, mobile: bool) -> PickPlaceOracle {
        PickPlaceOracle { task, field: None, plan: None, last_base: None, stalls: 0, stranded: false, hovered: false, lift: None, lifted: false, lift_steps: 0, back_steps: 0, carry_steps: 0, mobile }
    }

    /// The action for the current state.
    pub fn act(&mut self, s: &EnvState) -> [f32; ACTION_DIM] {
        let done_with_object = match self.task {
            OracleTask::Pick => s.holding_target(),
            OracleTask::Place => s.grasp.held().is_none(),
        };
        if done_with_object { self.return_to_rest(s) } else { self.work(s) }
    }

    /// Lift (the held object, or the emptied gripper) clear of the furniture, back away, then
    /// back to rest: in a straight line, then joint by joint.
    fn return_to_rest(&mut self, s: &EnvState) -> [f32; ACTION_DIM] {
        let action = [0.0f32; ACTION_DIM];
        let data = s.data();
        let lift = *self.lift.get_or_insert_with(|| {
            let up = match shelf_front(s) {
                Some(out) => out * SHELF_HOVER + Vector3::new(0.0, 0.0, SHELF_LIFT),
                None => Vector3::new(0.0, 0.0, LIFT),
            };
            s.ee_position() + up
        });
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
        if self.mobile {
            if let Ok(base) = s.robot.base_pose(data) {
                if (lift.x - base.x).hypot(lift.y - base.y) < BACK_OFF && self.back_steps < MAX_BACK_STEPS {
                    self.back_steps += 1;
                    let mut back = [0.0f32; ACTION_DIM];
                    back[0] = -0.6;
                    return back;
                }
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

    /// Go to where the object is (Pick) or goes (Place), reach from above, grasp or release.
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
        if self.mobile && !self.stranded && !self.in_ring(s, base, object) {
            // Straight to the ring cell reached soonest (turns included), else along the
            // ring's geodesic field.
            let field = &self.field;
            let plan = self.plan.get_or_insert_with(|| {
                let cells = field.as_ref().map_or(&[][..], |f| &f.2[..]);
                let facing = |x: f64, y: f64| (object.y - y).atan2(object.x - x);
                plan_straight_approach(s, base, cells, facing, FACING, |_, _| true)
            });
            match plan.as_mut().and_then(|p| drive_straight(p, base, last)) {
                Some((linear, angular)) => {
                    action[0] = linear as f32;
                    action[1] = angular as f32;
                }
                None => self.drive(s, base, object, &mut action),
            }
            return action;
        }
        let facing = wrap_angle((object.y - base.y).atan2(object.x - base.x) - base.yaw);
        if self.mobile && facing.abs() > FACING {
            action[1] = (facing * 2.0).clamp(-1.0, 1.0) as f32;
            return action;
        }
        let shelf = shelf_front(s);
        let hover = object + shelf.map_or(Vector3::new(0.0, 0.0, HOVER), |out| out * SHELF_HOVER + Vector3::new(0.0, 0.0, 0.03));
        if (hover - s.ee_position()).norm() < CLOSE_ENOUGH {
            self.hovered = true;
        }
        let above = match (self.task, shelf) {
            (OracleTask::Pick, None) => ABOVE,
            (OracleTask::Pick, Some(_)) => 0.02,
            (OracleTask::Place, _) => PLACE_ABOVE,
        };
        let aim = if self.hovered { object + Vector3::new(0.0, 0.0, above) } else { hover };
        let error = aim - s.ee_position();
        if self.hovered && error.norm() < CLOSE_ENOUGH {
            action[9] = if self.task == OracleTask::Pick { 1.0 } else { -1.0 };
            return action;
        }
        // Into a fridge shelf, the gripper level and pointing in, so that the wrist stays below the
        // shelf above.
        match shelf {
            Some(out) => reach_pointing(s, error, -out).unwrap_or(action),
            None => reach(s, error).unwrap_or(action),
        }
    }

    /// The radii of the ring the base should stand in, its cells and its distance field.
    fn ring(&mut self, s: &EnvState, object: Vector3<f64>) -> &(DistanceField, std::ops::Range<f64>, Vec<Cell>) {
        self.field.get_or_insert_with(|| {
            let grid = &s.grid;
            let planar = |c: &Cell| {
                let [x, y] = grid.center(*c);
                (x - object.x).hypot(y - object.y)
            };
            let near: Vec<Cell> = grid.cells_within(object.x, object.y, 2.5);
            let preferred: Vec<Cell> = near.iter().copied().filter(in_front_of_work(s)).collect();
            let candidates = if preferred.is_empty() { near } else { preferred };
            let closest = candidates.iter().map(planar).fold(f64::INFINITY, f64::min);
            let standoff = if shelf_front(s).is_some() { SHELF_STANDOFF } else { STANDOFF };
            let radii = standoff.start.max(closest)..standoff.end.max(closest + STANDOFF_WIDTH);
            let ring: Vec<Cell> = candidates.into_iter().filter(|c| (radii.start..radii.end - 0.03).contains(&planar(c))).collect();
            (grid.distances_keeping_clear(&ring, KEEP_CLEAR), radii, ring)
        })
    }

    /// The base stands on a ring cell (where the ring's geodesic field is zero).
    fn in_ring(&mut self, s: &EnvState, base: crate::robot::BasePose, object: Vector3<f64>) -> bool {
        let here = s.grid.cell_at(base.x, base.y);
        let field = &self.ring(s, object).0;
        here.is_some_and(|c| field.at(c) == 0.0)
    }

    /// Follows the geodesic field toward the ring of cells at the standoff distance.
    fn drive(&mut self, s: &EnvState, base: crate::robot::BasePose, object: Vector3<f64>, action: &mut [f32; ACTION_DIM]) {
        let field = &self.ring(s, object).0;
        if let Some((linear, angular)) = follow_field(&s.grid, field, base, REVERSE_BEYOND) {
            action[0] = linear as f32;
            action[1] = angular as f32;
        }
    }
}
