//! The simulated state an environment steps: the compiled episode scene, the robot, the grasp,
//! the target, and the collision forces the rewards charge.

use nalgebra::Vector3;

use super::TaskError;
use super::action::{Action, GripperMask};
use super::force::{ContactForces, ForceMeter, ForceRule};
use super::grasp::{Grasp, Graspable, Grip, Handle};
use crate::episode::Episode;
use crate::episode::generator::EpisodeScene;
use crate::mujoco::Data;
use crate::robot::base::wrap_angle;
use crate::robot::{BasePose, Robot, move_base};
use crate::scene::{Apartment, DistanceField, NavGrid};

/// Physics steps per control step: 120 Hz physics, 30 Hz control (the paper's).
pub const SUBSTEPS: usize = 4;
pub const CONTROL_DT: f64 = SUBSTEPS as f64 * crate::PHYSICS_TIMESTEP;

/// What happened during one control step.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct StepEvents {
    /// What was grasped this step.
    pub picked: Option<Grip>,
    /// What was released this step.
    pub released: Option<Grip>,
    /// The base's translation was refused by the navigation grid.
    pub base_blocked: bool,
    /// Navigation's stop action was taken.
    pub stopped: bool,
    /// The policy's (linear, angular) base command, normalized to [−1, 1].
    pub base_action: [f64; 2],
}

/// The distances the rewards difference from one step to the next.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Distances {
    pub ee_to_target: f64,
    pub ee_to_rest: f64,
    pub target_to_goal: f64,
    /// End-effector to the work handle, and the work handle's joint position.
    pub ee_to_handle: f64,
    pub joint: f64,
    /// Geodesic distance from the base to the navigation goal, and the base's angle from
    /// facing the goal point (rad, absolute).
    pub geodesic: f64,
    pub angle: f64,
}

impl Distances {
    pub fn of(s: &EnvState) -> Distances {
        Distances {
            ee_to_target: s.ee_to_target(),
            ee_to_rest: s.ee_to_rest(),
            target_to_goal: s.target_to_goal(),
            ee_to_handle: s.ee_to_handle(),
            joint: s.work_joint().unwrap_or(0.0),
            geodesic: s.geodesic_to_goal(),
            angle: s.angle_to_goal(),
        }
    }
}

pub struct EnvState {
    pub scene: EpisodeScene,
    pub robot: Robot,
    pub grid: NavGrid,
    /// The apartment (furniture, receptacles), for privileged controllers.
    pub apartment: Apartment,
    /// The receptacle the skill works at (the target's start for Pick, its goal for Place).
    pub work_receptacle: String,
    pub grasp: Grasp,
    /// Index (into the grasp's objects, which follow the episode's objects) of the target.
    pub target: usize,
    /// The target's start s0 (Pick) or goal s* (Place), world frame.
    pub goal: Vector3<f64>,
    /// The drawer or door the skill works (index into the grasp's handles): the container of
    /// the work receptacle.
    pub work_handle: Option<usize>,
    /// Navigation's goal cells as a geodesic field (one cell for a point goal).
    pub goal_field: Option<DistanceField>,
    /// The target has been held since the goal moved on to its s* (the monolithic baseline,
    /// whose goal is the target's s0 until then; see [`EnvState::deliver`]).
    pub delivering: bool,
    /// The end-effector's rest position in the base frame.
    pub rest_in_base: Vector3<f64>,
    /// The collision force: the last control step's, what it was charged, and the episode's
    /// accumulated force, by the skill's rule.
    pub force: ForceMeter,
    /// Control steps since reset.
    pub steps: usize,
    /// Body ids belonging to the robot.
    robot_bodies: Vec<bool>,
    /// Of those, the gripper's (its palm and fingers).
    gripper_bodies: Vec<bool>,
    /// Contacts between the gripper and the work handle's furniture do not count as
    /// collisions (Open/Close fridge).
    exempt_gripper: bool,
    /// Something was released since reset (Place may not grasp again).
    released_once: bool,
}

impl EnvState {
    /// The episode's scene (in `apartment`, its scene's apartment) with the robot at `base`, its
    /// arm at rest, and object `target` as the target with goal `goal` on `work_receptacle`.
    pub fn new(
        episode: &Episode,
        apartment: Apartment,
        base: BasePose,
        target: usize,
        goal: Vector3<f64>,
        work_receptacle: &str,
    ) -> Result<EnvState, TaskError> {
        let mut scene = episode.load_scene_in(&apartment, Some(base))?;
        let robot = scene.robot.clone().expect("the scene was built with the robot");
        super::grasp::set_holding_robot(&mut scene.data, robot.base_body);
        let model = &scene.model;
        let objects = episode.objects.iter().map(|o| Graspable::bind(model, &o.name)).collect::<Result<_, _>>()?;
        let handles = apartment
            .articulations
            .iter()
            .map(|a| Handle::bind(model, &a.shape.joint, &a.shape.handle_site, a.shape.range))
            .collect::<Result<_, _>>()?;
        let robot_bodies: Vec<bool> = (0..model.nbody()).map(|b| model.body_root(b).is_ok_and(|root| root == robot.base_body)).collect();
        let gripper_bodies =
            (0..model.nbody()).map(|b| robot_bodies[b] && model.name(crate::mujoco::ObjKind::Body, b).is_some_and(|n| n.contains("gripper"))).collect();
        let rest_in_base = robot.end_effector_in_base(&scene.data)?;
        let mut state = EnvState {
            scene,
            robot,
            grid: apartment.grid.clone(),
            work_receptacle: work_receptacle.to_string(),
            apartment,
            grasp: Grasp::new(objects, handles),
            target,
            goal,
            work_handle: None,
            goal_field: None,
            delivering: false,
            rest_in_base,
            force: ForceMeter::new(ForceRule::default()),
            steps: 0,
            robot_bodies,
            gripper_bodies,
            exempt_gripper: false,
            released_once: false,
        };
        state.retarget(target, goal, work_receptacle);
        Ok(state)
    }

    /// Points the state at another target (the chaining runner, between skills): object
    /// `target` (index into the grasp's objects) at `goal` on `work_receptacle`, its container
    /// the work handle; no navigation goal, not delivering, every contact counted, nothing
    /// released yet.
    pub fn retarget(&mut self, target: usize, goal: Vector3<f64>, work_receptacle: &str) {
        self.target = target;
        self.goal = goal;
        self.work_receptacle = work_receptacle.to_string();
        self.work_handle = self.apartment.container_index(work_receptacle);
        self.goal_field = None;
        self.delivering = false;
        self.exempt_gripper = false;
        self.released_once = false;
    }

    /// Moves the goal on to the held target's `goal` on `receptacle` (the monolithic baseline,
    /// once it has picked the target up), with `goal_field` as navigation's field to it.
    pub fn deliver(&mut self, goal: Vector3<f64>, receptacle: &str, goal_field: Option<DistanceField>) {
        self.goal = goal;
        self.work_receptacle = receptacle.to_string();
        self.work_handle = self.apartment.container_index(receptacle);
        self.goal_field = goal_field;
        self.delivering = true;
    }

    /// Stops counting contacts between the gripper and the work handle's furniture as
    /// collisions (the fridge skills: the gripper works at the door).
    pub fn exempt_gripper_contacts(&mut self) {
        self.exempt_gripper = true;
    }

    /// Whether contacts between the gripper and the work handle's furniture are exempt.
    pub fn gripper_contacts_exempt(&self) -> bool {
        self.exempt_gripper
    }

    /// The work handle, if the skill has one.
    pub fn handle(&self) -> Option<&Handle> {
        self.grasp.handles.get(self.work_handle?)
    }

    /// The work handle's joint position (m or rad).
    pub fn work_joint(&self) -> Option<f64> {
        self.handle().map(|h| h.position(&self.scene.data))
    }

    /// Whether the gripper holds the work handle.
    pub fn holding_work_handle(&self) -> bool {
        self.work_handle.is_some_and(|h| self.grasp.held() == Some(Grip::Handle(h)))
    }

    pub fn handle_position(&self) -> Option<Vector3<f64>> {
        self.handle().map(|h| h.handle_position(&self.scene.data))
    }

    pub fn ee_to_handle(&self) -> f64 {
        self.handle_position().map_or(f64::INFINITY, |p| (self.ee_position() - p).norm())
    }

    /// Opens or closes articulation `index` (a teleport), carrying the objects that rest in
    /// a drawer along with it.
    pub fn set_articulation(&mut self, index: usize, q: f64, episode: &Episode) -> Result<(), TaskError> {
        let handle = self.grasp.handles[index];
        let data = &mut self.scene.data;
        let before = handle.handle_position(data);
        handle.set_position(data, q);
        data.forward()?;
        let shift = handle.handle_position(data) - before;
        let name = &self.apartment.articulations[index].shape.name;
        let inside = |o: &crate::episode::PlacedObject| self.apartment.container_of(&o.receptacle).is_some_and(|c| &c.shape.name == name);
        if !handle.is_hinge() {
            for (object, placed) in self.grasp.objects.iter().zip(&episode.objects) {
                if inside(placed) {
                    let mut pose = data.body_pose(object.body)?;
                    pose.translation.vector += shift;
                    object.set_pose(data, &pose);
                }
            }
            data.forward()?;
        }
        Ok(())
    }

    /// Geodesic distance (m) from the base to navigation's goal cells.
    pub fn geodesic_to_goal(&self) -> f64 {
        let (Some(field), Ok(base)) = (&self.goal_field, self.robot.base_pose(&self.scene.data)) else { return f64::INFINITY };
        self.grid.cell_at(base.x, base.y).map_or(f64::INFINITY, |c| field.at(c))
    }

    /// How far (rad) the base's heading is from facing the goal point.
    pub fn angle_to_goal(&self) -> f64 {
        let Ok(base) = self.robot.base_pose(&self.scene.data) else { return f64::INFINITY };
        wrap_angle((self.goal.y - base.y).atan2(self.goal.x - base.x) - base.yaw).abs()
    }

    pub fn data(&self) -> &Data {
        &self.scene.data
    }

    pub fn holding_target(&self) -> bool {
        self.grasp.held() == Some(Grip::Object(self.target))
    }

    /// Whether closing the gripper now would take the target (and not a neighbour nearer the
    /// hand, or nothing).
    pub fn grasp_takes_target(&self) -> bool {
        self.grasp.closest_in_range(&self.scene.data, self.ee_position()).is_ok_and(|g| g == Some(Grip::Object(self.target)))
    }

    pub fn ee_position(&self) -> Vector3<f64> {
        self.robot.end_effector(&self.scene.data).map(|p| p.translation.vector).unwrap_or_default()
    }

    pub fn target_position(&self) -> Vector3<f64> {
        let body = self.grasp.objects[self.target].body;
        self.scene.data.body_pose(body).map(|p| p.translation.vector).unwrap_or_default()
    }

    pub fn ee_to_target(&self) -> f64 {
        (self.ee_position() - self.target_position()).norm()
    }

    /// Distance from the target object to the goal.
    pub fn target_to_goal(&self) -> f64 {
        (self.target_position() - self.goal).norm()
    }

    /// Distance from the end-effector to its rest position (both in the base frame).
    pub fn ee_to_rest(&self) -> f64 {
        self.robot.end_effector_in_base(&self.scene.data).map_or(f64::INFINITY, |ee| (ee - self.rest_in_base).norm())
    }

    /// Moves the arm (a teleport: positions and PD targets) so that the end-effector sits
    /// `offset` (world frame, m) from where it is, by a few inverse-kinematics iterations.
    pub fn perturb_end_effector(&mut self, offset: Vector3<f64>) -> Result<(), TaskError> {
        let target = self.ee_position() + offset;
        for _ in 0..20 {
            let error = target - self.ee_position();
            if error.norm() < 1e-4 {
                break;
            }
            let dq = self.robot.inverse_kinematics_step(&self.scene.data, error, 0.01)?;
            let q: Vec<f64> = self.robot.arm_positions(&self.scene.data).iter().zip(dq).map(|(q, d)| q + d).collect();
            self.robot.set_arm(&mut self.scene.data, &q);
            self.scene.data.forward()?;
        }
        Ok(())
    }

    /// The normal forces between the robot (or the object it holds) and everything else, less
    /// the exempt gripper contacts, as the force rules read them.
    fn contact_forces(&self) -> ContactForces {
        let held = self.grasp.held_object().map(|i| self.grasp.objects[i].body);
        let ours = |b: usize| self.robot_bodies[b] || Some(b) == held;
        let model = &self.scene.model;
        let container = self.handle().and_then(|h| model.body_root(h.body).ok());
        let exempt = |gripper: usize, other: usize| {
            self.exempt_gripper && self.gripper_bodies[gripper] && container.is_some() && model.body_root(other).ok() == container
        };
        let off_gripper = |b: usize| self.robot_bodies[b] && !self.gripper_bodies[b];
        let mut forces = ContactForces::default();
        for c in self.scene.data.contacts().filter(|c| ours(c.body1) != ours(c.body2)) {
            let normal = c.force.dot(&c.normal).abs();
            if off_gripper(c.body1) || off_gripper(c.body2) {
                forces.largest_off_gripper = forces.largest_off_gripper.max(normal);
            }
            if !exempt(c.body1, c.body2) && !exempt(c.body2, c.body1) {
                forces.summed += normal;
                forces.largest = forces.largest.max(normal);
            }
        }
        forces
    }

    /// One control step: move the base, add the arm deltas to the PD targets, grasp or
    /// release as the gripper command and `mask` allow, then simulate four physics steps with
    /// the held object following the gripper, no object flying faster than
    /// [`super::grasp::MAX_OBJECT_SPEED`] or spinning faster than
    /// [`super::grasp::MAX_OBJECT_SPIN`], and no arm joint turning faster than
    /// [`crate::robot::MAX_ARM_SPEED`]. The collision force is the largest of the four.
    pub fn control_step(&mut self, action: &Action, mask: GripperMask) -> Result<StepEvents, TaskError> {
        let mut events = StepEvents::default();
        let data = &mut self.scene.data;
        let pose = self.robot.base_pose(data)?;
        let motion = move_base(pose, action.base_linear, action.base_angular, CONTROL_DT, &self.grid);
        events.base_blocked = motion.blocked;
        self.robot.set_base_pose(data, motion.pose)?;
        self.robot.add_to_arm_targets(data, &action.arm_deltas);
        data.kinematics()?;
        let ee = self.robot.end_effector(data)?;
        match self.grasp.held() {
            None if action.gripper > 0.0 && !(mask == GripperMask::NoRegrasp && self.released_once) => {
                events.picked = self.grasp.grasp(data, &ee)?;
            }
            Some(grip) if action.gripper < 0.0 && mask != GripperMask::NoRelease => {
                self.grasp.release(data);
                events.released = Some(grip);
            }
            _ => {}
        }
        if events.released.is_some() {
            self.released_once = true;
        } else {
            self.grasp.tick(&mut self.scene.data);
        }
        let mut forces = [ContactForces::default(); SUBSTEPS];
        for substep in &mut forces {
            let data = &mut self.scene.data;
            let ee = self.robot.end_effector(data)?;
            self.grasp.follow(data, &ee);
            let warnings = data.step()?;
            if warnings.reset_the_state() {
                return Err(TaskError::Diverged(warnings.naming_bodies(&self.scene.model)));
            }
            for object in &self.grasp.objects {
                object.limit_motion(data);
            }
            self.robot.limit_arm_speed(data);
            *substep = self.contact_forces();
        }
        // Leave the held object where the gripper is now, so observations see it there (the
        // kinematics is all they and the next grasp read; mj_step recomputes the rest).
        let data = &mut self.scene.data;
        data.kinematics()?;
        let ee = self.robot.end_effector(data)?;
        self.grasp.follow(data, &ee);
        data.kinematics()?;
        self.force.charge(&forces);
        self.steps += 1;
        Ok(events)
    }
}
