//! The abstract ("magic") grasp of Habitat 2.0: a grasp command snaps the closest graspable
//! object or articulated handle within reach to the end-effector, and it then follows the
//! end-effector until released. A held object keeps its orientation in the world; a held handle
//! moves its drawer or door along its one degree of freedom by as much as the end-effector has
//! moved along it (slide) or around it (hinge) since the grasp, so it does not jump to the
//! gripper, and a pull across the joint makes the handle slip away from the gripper.
//!
//! What is held is moved kinematically before every physics step (its joint set), so it still
//! pushes what it meets, but it does not touch the robot holding it: the contact filter in
//! `mujoco/guard.c` reads the held body from the simulation's user numbers. A held object's
//! velocity is zeroed, and a held door's; a held drawer's joint is given the velocity it moves
//! at over the control step, so that friction carries what stands in the drawer (with its
//! velocity zeroed, a pulled drawer slides out from under it). A door carries nothing, and
//! let go with its swing's speed it would swing on.
//! The shared MuJoCo model is not changed (welds would need a model per environment in MuJoCo 2.2).

use nalgebra::{Isometry3, UnitQuaternion, Vector3};

use crate::mujoco::{Data, Model, MujocoError};

/// Objects farther than this from the end-effector cannot be grasped (m).
pub const GRASP_RANGE: f64 = 0.15;

/// The fastest an object may spin (rad/s), as game engines cap their rigid bodies' spin (Unity's
/// default: 50 rad/s). An object squeezed out between the gripper's fingers, or between the
/// gripper and the counter, leaves spinning at 200–250 rad/s (traced in TidyHouse episodes of
/// the oracle's and M3's chains), and at 120 Hz a box or can spinning that fast that meets the
/// floor or a wall spins faster each step until the physics diverges. A can rolling at 1 m/s
/// turns at 30 rad/s.
pub const MAX_OBJECT_SPIN: f64 = 50.0;

/// The fastest an object may fly (m/s), as Unity caps the speed at which its physics pushes a
/// body out of another (`Physics.defaultMaxDepenetrationVelocity`, 10 m/s). An object squeezed
/// out of the gripper can leave at 20 m/s or more (one traced in a Pick episode flew 0.7 m a
/// control step), far across the apartment, and Pick's distance term charges for every metre of
/// its flight. Nothing the robot does legitimately comes near it: the base moves at 3 m/s at
/// most, a held object's velocity is zeroed, and an object dropped from 2 m lands at 6.3 m/s.
pub const MAX_OBJECT_SPEED: f64 = 10.0;

/// A free-jointed body that can be grasped.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Graspable {
    pub body: usize,
    qpos: usize,
    dof: usize,
}

impl Graspable {
    /// The body `name`, whose free joint has the same name (as episodes make them).
    pub fn bind(model: &Model, name: &str) -> Result<Graspable, MujocoError> {
        let joint = model.joint_id(name)?;
        Ok(Graspable { body: model.body_id(name)?, qpos: model.joint_qpos_address(joint)?, dof: model.joint_dof_address(joint)? })
    }

    /// Slows the object's flight to [`MAX_OBJECT_SPEED`] and its spin to [`MAX_OBJECT_SPIN`]
    /// where they are faster, keeping their directions.
    pub fn limit_motion(&self, data: &mut Data) {
        let velocity = &mut data.qvel_mut()[self.dof..self.dof + 6];
        let linear = Vector3::from_column_slice(&velocity[..3]).cap_magnitude(MAX_OBJECT_SPEED);
        let angular = Vector3::from_column_slice(&velocity[3..]).cap_magnitude(MAX_OBJECT_SPIN);
        velocity[..3].copy_from_slice(linear.as_slice());
        velocity[3..].copy_from_slice(angular.as_slice());
    }

    /// Teleports the object to `pose`, at rest.
    pub fn set_pose(&self, data: &mut Data, pose: &Isometry3<f64>) {
        let t = pose.translation.vector;
        let q = pose.rotation.quaternion();
        data.qpos_mut()[self.qpos..self.qpos + 7].copy_from_slice(&[t.x, t.y, t.z, q.w, q.i, q.j, q.k]);
        data.qvel_mut()[self.dof..self.dof + 6].fill(0.0);
    }
}

/// The handle of a drawer (slide joint) or door (hinge joint).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Handle {
    /// The moving body (drawer or door).
    pub body: usize,
    pub joint: usize,
    pub site: usize,
    qpos: usize,
    dof: usize,
    hinge: bool,
    range: [f64; 2],
}

impl Handle {
    /// The articulation whose joint is `joint` and whose handle is the site `site`.
    pub fn bind(model: &Model, joint: &str, site: &str, range: [f64; 2]) -> Result<Handle, MujocoError> {
        let id = model.joint_id(joint)?;
        Ok(Handle {
            body: model.body_id(joint)?,
            joint: id,
            site: model.site_id(site)?,
            qpos: model.joint_qpos_address(id)?,
            dof: model.joint_dof_address(id)?,
            hinge: model.joint_is_hinge(id)?,
            range,
        })
    }

    pub fn is_hinge(&self) -> bool {
        self.hinge
    }

    /// The joint position (m or rad).
    pub fn position(&self, data: &Data) -> f64 {
        data.qpos()[self.qpos]
    }

    /// Sets the joint (clamped to its range) and stops it.
    pub fn set_position(&self, data: &mut Data, q: f64) {
        self.set_moving(data, q, 0.0);
    }

    /// Sets the joint (clamped to its range) moving at `velocity`, stopped at its range's ends.
    fn set_moving(&self, data: &mut Data, q: f64, velocity: f64) {
        let clamped = q.clamp(self.range[0], self.range[1]);
        data.qpos_mut()[self.qpos] = clamped;
        data.qvel_mut()[self.dof] = if clamped == q { velocity } else { 0.0 };
    }

    /// World position of the handle.
    pub fn handle_position(&self, data: &Data) -> Vector3<f64> {
        data.site_pose(self.site).map(|p| p.translation.vector).unwrap_or_default()
    }

    /// How far the joint moves when a point goes from `from` to `to` (world frame): the
    /// displacement along a slide's axis, or the signed angle around a hinge's axis.
    fn motion(&self, data: &Data, from: &Vector3<f64>, to: &Vector3<f64>) -> f64 {
        let Ok((anchor, axis)) = data.joint_anchor_axis(self.joint) else { return 0.0 };
        if !self.hinge {
            return (to - from).dot(&axis);
        }
        let flat = |p: &Vector3<f64>| {
            let r = p - anchor;
            r - axis * r.dot(&axis)
        };
        let (a, b) = (flat(from), flat(to));
        a.cross(&b).dot(&axis).atan2(a.dot(&b))
    }
}

/// What the gripper can hold: an object or a handle, by index into the grasp's lists.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Grip {
    Object(usize),
    Handle(usize),
}

/// What the gripper holds, with how it was taken.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Held {
    /// The object's orientation in the world: a held object keeps it (its position is the
    /// end-effector's), so it is put down as it was picked up, upright, however the wrist turns.
    Object { index: usize, rotation: UnitQuaternion<f64> },
    /// The joint position and end-effector position at the grasp, and the joint position at
    /// the start of the control step.
    Handle { index: usize, joint: f64, end_effector: Vector3<f64>, step_start: f64 },
}

/// For this many control steps after a release (a third of a second), what was let go still
/// passes through the robot: the abstract grasp holds an object inside the closed gripper, and
/// without the fingers' opening, contact would fling it (or knock a handle's door) away.
pub const RELEASE_STEPS: usize = 10;

#[derive(Debug, Clone)]
pub struct Grasp {
    pub objects: Vec<Graspable>,
    pub handles: Vec<Handle>,
    held: Option<Held>,
    /// The body just let go and the control steps it still passes through the robot.
    letting_go: Option<(usize, usize)>,
}

impl Grasp {
    pub fn new(objects: Vec<Graspable>, handles: Vec<Handle>) -> Grasp {
        Grasp { objects, handles, held: None, letting_go: None }
    }

    fn body(&self, grip: Grip) -> usize {
        match grip {
            Grip::Object(i) => self.objects[i].body,
            Grip::Handle(i) => self.handles[i].body,
        }
    }

    /// What is held.
    pub fn held(&self) -> Option<Grip> {
        self.held.map(|h| match h {
            Held::Object { index, .. } => Grip::Object(index),
            Held::Handle { index, .. } => Grip::Handle(index),
        })
    }

    /// Index (into `objects`) of the object held, if an object is.
    pub fn held_object(&self) -> Option<usize> {
        match self.held {
            Some(Held::Object { index, .. }) => Some(index),
            _ => None,
        }
    }

    /// Grasps the closest object (its origin) or handle (its site) within [`GRASP_RANGE`] of
    /// `end_effector`; returns what, or `None` when nothing is in range.
    pub fn grasp(&mut self, data: &mut Data, end_effector: &Isometry3<f64>) -> Result<Option<Grip>, MujocoError> {
        let Some(grip) = self.closest_in_range(data, end_effector.translation.vector)? else { return Ok(None) };
        match grip {
            Grip::Object(index) => self.attach(index, data, end_effector)?,
            Grip::Handle(index) => {
                let handle = self.handles[index];
                let joint = handle.position(data);
                self.held = Some(Held::Handle { index, joint, end_effector: end_effector.translation.vector, step_start: joint });
                self.letting_go = None;
                set_held_body(data, Some(handle.body));
            }
        }
        Ok(Some(grip))
    }

    /// What [`Grasp::grasp`] would take with the end-effector at `ee`: the closest object or
    /// handle within [`GRASP_RANGE`].
    pub fn closest_in_range(&self, data: &Data, ee: Vector3<f64>) -> Result<Option<Grip>, MujocoError> {
        let mut best: Option<(Grip, f64)> = None;
        let mut consider = |grip: Grip, position: Vector3<f64>| {
            let d = (position - ee).norm();
            if d <= GRASP_RANGE && best.is_none_or(|b| d < b.1) {
                best = Some((grip, d));
            }
        };
        for (i, object) in self.objects.iter().enumerate() {
            consider(Grip::Object(i), data.body_pose(object.body)?.translation.vector);
        }
        for (i, handle) in self.handles.iter().enumerate() {
            consider(Grip::Handle(i), handle.handle_position(data));
        }
        Ok(best.map(|(grip, _)| grip))
    }

    /// Puts object `index` in the gripper, whatever its distance (a skill that starts holding).
    pub fn attach(&mut self, index: usize, data: &mut Data, end_effector: &Isometry3<f64>) -> Result<(), MujocoError> {
        let pose = data.body_pose(self.objects[index].body)?;
        self.held = Some(Held::Object { index, rotation: pose.rotation });
        self.letting_go = None;
        set_held_body(data, Some(self.objects[index].body));
        self.follow(data, end_effector);
        Ok(())
    }

    /// Lets go; what was held still passes through the robot for [`RELEASE_STEPS`] steps.
    pub fn release(&mut self, data: &mut Data) {
        if let Some(grip) = self.held() {
            let body = self.body(grip);
            self.letting_go = Some((body, RELEASE_STEPS));
            set_held_body(data, Some(body));
        }
        self.held = None;
    }

    /// Counts a control step (call before its physics steps): a held handle's joint is where
    /// the step starts from; once the release's grace is over, what was let go touches the
    /// robot again.
    pub fn tick(&mut self, data: &mut Data) {
        if let Some(Held::Handle { index, step_start, .. }) = &mut self.held {
            *step_start = self.handles[*index].position(data);
        }
        if let Some((body, steps)) = self.letting_go {
            if steps <= 1 {
                self.letting_go = None;
                if self.held.is_none() {
                    set_held_body(data, None);
                }
            } else {
                self.letting_go = Some((body, steps - 1));
            }
        }
    }

    /// Puts the held object at the end-effector, or moves the held handle's joint with it
    /// (call before each physics step).
    pub fn follow(&self, data: &mut Data, end_effector: &Isometry3<f64>) {
        match self.held {
            Some(Held::Object { index, rotation }) => {
                let pose = Isometry3::from_parts(end_effector.translation, rotation);
                self.objects[index].set_pose(data, &pose);
            }
            Some(Held::Handle { index, joint, end_effector: at_grasp, step_start }) => {
                let handle = &self.handles[index];
                let q = joint + handle.motion(data, &at_grasp, &end_effector.translation.vector);
                let velocity = if handle.hinge { 0.0 } else { (q - step_start) / crate::task::state::CONTROL_DT };
                handle.set_moving(data, q, velocity);
            }
            None => {}
        }
    }
}

/// Tells the contact filter which body is held (user number 0 holds its id + 1).
fn set_held_body(data: &mut Data, body: Option<usize>) {
    if let Some(slot) = data.userdata_mut().first_mut() {
        *slot = body.map_or(0.0, |b| (b + 1) as f64);
    }
}

/// Tells the contact filter whose robot holds things (user number 1 holds its root body + 1).
pub fn set_holding_robot(data: &mut Data, robot_root: usize) {
    if let Some(slot) = data.userdata_mut().get_mut(1) {
        *slot = (robot_root + 1) as f64;
    }
}
