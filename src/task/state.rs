//! The simulated state an environment steps: the compiled episode scene, the robot, the grasp,
//! the target, and the collision forces the rewards charge.

use nalgebra::Vector3;

use super::TaskError;
use super::action::{Action, GripperMask};
use super::grasp::{Grasp, Graspable};
use crate::episode::Episode;
use crate::episode::generator::EpisodeScene;
use crate::mujoco::Data;
use crate::robot::{BasePose, Robot, move_base};
use crate::scene::{Apartment, NavGrid};

/// Physics steps per control step: 120 Hz physics, 30 Hz control (the paper's).
pub const SUBSTEPS: usize = 4;
pub const CONTROL_DT: f64 = SUBSTEPS as f64 * crate::PHYSICS_TIMESTEP;

/// What happened during one control step.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct StepEvents {
    /// Index (into the grasp's objects) of what was grasped this step.
    pub picked: Option<usize>,
    /// What was released this step.
    pub released: Option<usize>,
    /// The base's translation was refused by the navigation grid.
    pub base_blocked: bool,
}

/// The distances the rewards difference from one step to the next.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Distances {
    pub ee_to_target: f64,
    pub ee_to_rest: f64,
    pub target_to_goal: f64,
}

impl Distances {
    pub fn of(s: &EnvState) -> Distances {
        Distances { ee_to_target: s.ee_to_target(), ee_to_rest: s.ee_to_rest(), target_to_goal: s.target_to_goal() }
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
    /// The end-effector's rest position in the base frame.
    pub rest_in_base: Vector3<f64>,
    /// Collision force of the last control step (N) and its sum since reset.
    pub force: f64,
    pub accumulated_force: f64,
    /// Control steps since reset.
    pub steps: usize,
    /// Body ids belonging to the robot.
    robot_bodies: Vec<bool>,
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
        let robot_bodies = (0..model.nbody()).map(|b| model.body_root(b).is_ok_and(|root| root == robot.base_body)).collect();
        let rest_in_base = robot.end_effector_in_base(&scene.data)?;
        Ok(EnvState {
            scene,
            robot,
            grid: apartment.grid.clone(),
            work_receptacle: work_receptacle.to_string(),
            apartment,
            grasp: Grasp::new(objects),
            target,
            goal,
            rest_in_base,
            force: 0.0,
            accumulated_force: 0.0,
            steps: 0,
            robot_bodies,
            released_once: false,
        })
    }

    pub fn data(&self) -> &Data {
        &self.scene.data
    }

    pub fn holding_target(&self) -> bool {
        self.grasp.held() == Some(self.target)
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

    /// Sum of the normal forces between the robot (or what it holds) and everything else.
    fn collision_force(&self) -> f64 {
        let held = self.grasp.held().map(|i| self.grasp.objects[i].body);
        let ours = |b: usize| self.robot_bodies[b] || Some(b) == held;
        self.scene
            .data
            .contacts()
            .filter(|c| ours(c.body1) != ours(c.body2))
            .map(|c| c.force.dot(&c.normal).abs())
            .sum()
    }

    /// One control step: move the base, add the arm deltas to the PD targets, grasp or
    /// release as the gripper command and `mask` allow, then simulate four physics steps with
    /// the held object following the gripper. The collision force is the largest of the four.
    pub fn control_step(&mut self, action: &Action, mask: GripperMask) -> Result<StepEvents, TaskError> {
        let mut events = StepEvents::default();
        let data = &mut self.scene.data;
        let pose = self.robot.base_pose(data)?;
        let motion = move_base(pose, action.base_linear, action.base_angular, CONTROL_DT, &self.grid);
        events.base_blocked = motion.blocked;
        self.robot.set_base_pose(data, motion.pose)?;
        self.robot.add_to_arm_targets(data, &action.arm_deltas);
        data.forward()?;
        let ee = self.robot.end_effector(data)?;
        match self.grasp.held() {
            None if action.gripper > 0.0 && !(mask == GripperMask::NoRegrasp && self.released_once) => {
                events.picked = self.grasp.grasp(data, &ee)?;
            }
            Some(index) if action.gripper < 0.0 && mask != GripperMask::NoRelease => {
                self.grasp.release(data);
                events.released = Some(index);
            }
            _ => {}
        }
        if events.released.is_some() {
            self.released_once = true;
        }
        let mut force = 0.0f64;
        for _ in 0..SUBSTEPS {
            let data = &mut self.scene.data;
            let ee = self.robot.end_effector(data)?;
            self.grasp.follow(data, &ee);
            let warnings = data.step()?;
            if warnings.reset_the_state() {
                return Err(TaskError::Diverged(warnings.to_string()));
            }
            force = force.max(self.collision_force());
        }
        // Leave the held object where the gripper is now, so observations see it there.
        let data = &mut self.scene.data;
        let ee = self.robot.end_effector(data)?;
        self.grasp.follow(data, &ee);
        data.forward()?;
        self.force = force;
        self.accumulated_force += force;
        self.steps += 1;
        Ok(events)
    }
}
