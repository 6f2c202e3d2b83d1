//! The abstract ("magic") grasp of Habitat 2.0: a grasp command snaps the closest graspable
//! object within reach to the end-effector, and it then follows the end-effector until released
//! (keeping its orientation in the world). The held object is moved kinematically before every physics step (its free joint
//! set, its velocity zeroed), so it still pushes what it meets, but it does not touch the robot
//! holding it: the contact filter in `mujoco/guard.c` reads the held body from the simulation's
//! user numbers. The shared MuJoCo model is not changed (welds would need a model per
//! environment in MuJoCo 2.2).

use nalgebra::{Isometry3, UnitQuaternion};

use crate::mujoco::{Data, Model, MujocoError};

/// Objects farther than this from the end-effector cannot be grasped (m).
pub const GRASP_RANGE: f64 = 0.15;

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

    fn set_pose(&self, data: &mut Data, pose: &Isometry3<f64>) {
        let t = pose.translation.vector;
        let q = pose.rotation.quaternion();
        data.qpos_mut()[self.qpos..self.qpos + 7].copy_from_slice(&[t.x, t.y, t.z, q.w, q.i, q.j, q.k]);
        data.qvel_mut()[self.dof..self.dof + 6].fill(0.0);
    }
}

/// What the gripper holds: index into the graspables and the orientation it was taken at.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Held {
    index: usize,
    /// The object's orientation in the world: a held object keeps it (its position is the
    /// end-effector's), so it is put down as it was picked up, upright, however the wrist turns.
    rotation: UnitQuaternion<f64>,
}

#[derive(Debug, Clone)]
pub struct Grasp {
    pub objects: Vec<Graspable>,
    held: Option<Held>,
}

impl Grasp {
    pub fn new(objects: Vec<Graspable>) -> Grasp {
        Grasp { objects, held: None }
    }

    /// Index (into `objects`) of what is held.
    pub fn held(&self) -> Option<usize> {
        self.held.map(|h| h.index)
    }

    /// Grasps the closest object whose origin lies within [`GRASP_RANGE`] of `end_effector`;
    /// returns its index, or `None` when nothing is in range.
    pub fn grasp(&mut self, data: &mut Data, end_effector: &Isometry3<f64>) -> Result<Option<usize>, MujocoError> {
        let mut best: Option<(usize, f64, Isometry3<f64>)> = None;
        for (i, object) in self.objects.iter().enumerate() {
            let pose = data.body_pose(object.body)?;
            let d = (pose.translation.vector - end_effector.translation.vector).norm();
            if d <= GRASP_RANGE && best.as_ref().is_none_or(|b| d < b.1) {
                best = Some((i, d, pose));
            }
        }
        let Some((index, _, pose)) = best else { return Ok(None) };
        self.hold(index, pose.rotation, data, end_effector);
        Ok(Some(index))
    }

    fn hold(&mut self, index: usize, rotation: UnitQuaternion<f64>, data: &mut Data, end_effector: &Isometry3<f64>) {
        self.held = Some(Held { index, rotation });
        set_held_body(data, Some(self.objects[index].body));
        self.follow(data, end_effector);
    }

    /// Puts object `index` in the gripper, whatever its distance (a skill that starts holding).
    pub fn attach(&mut self, index: usize, data: &mut Data, end_effector: &Isometry3<f64>) -> Result<(), MujocoError> {
        let pose = data.body_pose(self.objects[index].body)?;
        self.hold(index, pose.rotation, data, end_effector);
        Ok(())
    }

    pub fn release(&mut self, data: &mut Data) {
        self.held = None;
        set_held_body(data, None);
    }

    /// Puts the held object at the end-effector (call before each physics step).
    pub fn follow(&self, data: &mut Data, end_effector: &Isometry3<f64>) {
        if let Some(held) = self.held {
            let pose = Isometry3::from_parts(end_effector.translation, held.rotation);
            self.objects[held.index].set_pose(data, &pose);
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
