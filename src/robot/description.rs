//! A robot as m3 needs it: its URDF (read with urdf-rs) plus a spec file (TOML) with what a URDF
//! cannot say: which joints are the arm, the rest pose, PD tuning, cameras, the end-effector.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::Deserialize;

use super::RobotError;

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobotSpec {
    /// The URDF: a path that exists as given (say, relative to the current directory), or else
    /// one relative to the spec file's directory.
    pub urdf: PathBuf,
    /// The link that becomes the kinematically moved base.
    pub root_link: String,
    /// Joints held at a value and baked into the body tree.
    #[serde(default)]
    pub fixed_joints: BTreeMap<String, f64>,
    pub arm: ArmSpec,
    pub gripper: GripperSpec,
    pub end_effector: EndEffectorSpec,
    #[serde(default)]
    pub cameras: Vec<CameraSpec>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ArmSpec {
    pub joints: Vec<String>,
    pub rest_pose: Vec<f64>,
    /// Natural frequency of each joint's PD loop, rad/s.
    pub bandwidth: f64,
    pub damping_ratio: f64,
    /// Factor on each joint's rest-pose inertia, covering heavier configurations.
    pub inertia_margin: f64,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GripperSpec {
    pub joints: Vec<String>,
    /// Finger joint target when open, metres.
    pub open: f64,
    pub kp: f64,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EndEffectorSpec {
    pub link: String,
    /// In the link's frame.
    pub offset: [f64; 3],
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CameraSpec {
    pub name: String,
    pub link: String,
    /// In the link's frame.
    pub position: [f64; 3],
    /// A point the camera looks at (link frame), with the link's +z as up.
    pub look_at: Option<[f64; 3]>,
    /// Or the viewing direction and up direction (link frame).
    pub forward: Option<[f64; 3]>,
    pub up: Option<[f64; 3]>,
    /// Vertical field of view, degrees.
    pub fovy: f64,
}

/// A spec together with the URDF it names, read and checked against each other.
#[derive(Debug, Clone)]
pub struct RobotDescription {
    pub spec: RobotSpec,
    pub urdf: urdf_rs::Robot,
}

impl RobotSpec {
    pub fn from_file(path: &Path) -> Result<RobotSpec, RobotError> {
        let text = std::fs::read_to_string(path).map_err(|e| RobotError::Spec {
            path: path.to_path_buf(),
            message: e.to_string(),
        })?;
        RobotSpec::parse(&text, path)
    }

    /// A spec's text, `path` naming it in errors.
    fn parse(text: &str, path: &Path) -> Result<RobotSpec, RobotError> {
        toml::from_str(text).map_err(|e| RobotError::Spec {
            path: path.to_path_buf(),
            message: e.message().to_string(),
        })
    }
}

/// The Fetch's spec and URDF, compiled into the library so that it builds the robot from any
/// directory (the Python package, a program run outside the repository).
const FETCH_SPEC_PATH: &str = "configs/robots/fetch.toml";
const FETCH_SPEC: &str = include_str!("../../configs/robots/fetch.toml");
const FETCH_URDF: &str = include_str!("../../robots/fetch/fetch.urdf");

impl RobotDescription {
    /// The Fetch, as configured in `configs/robots/fetch.toml` when the library was built.
    pub fn fetch() -> Result<RobotDescription, RobotError> {
        let spec_path = Path::new(FETCH_SPEC_PATH);
        let spec = RobotSpec::parse(FETCH_SPEC, spec_path)?;
        let urdf_path = spec.urdf.clone();
        RobotDescription::assemble(spec, FETCH_URDF, &urdf_path)
    }

    /// Reads a spec file and the URDF it names, and checks that every name the spec uses exists.
    pub fn load(spec_path: &Path) -> Result<RobotDescription, RobotError> {
        let spec = RobotSpec::from_file(spec_path)?;
        let urdf_path = if spec.urdf.is_file() {
            spec.urdf.clone()
        } else {
            spec_path
                .parent()
                .unwrap_or(Path::new("."))
                .join(&spec.urdf)
        };
        let text = std::fs::read_to_string(&urdf_path).map_err(|e| RobotError::Urdf {
            path: urdf_path.clone(),
            message: e.to_string(),
        })?;
        RobotDescription::assemble(spec, &text, &urdf_path)
    }

    /// The spec with its URDF's text (`urdf_path` naming it in errors), checked.
    fn assemble(spec: RobotSpec, urdf_text: &str, urdf_path: &Path) -> Result<RobotDescription, RobotError> {
        let urdf = urdf_rs::read_from_string(urdf_text).map_err(|e| RobotError::Urdf {
            path: urdf_path.to_path_buf(),
            message: e
                .to_string()
                .lines()
                .next()
                .unwrap_or("unreadable")
                .to_string(),
        })?;
        let description = RobotDescription { spec, urdf };
        description.check(urdf_path)?;
        Ok(description)
    }

    fn check(&self, urdf_path: &Path) -> Result<(), RobotError> {
        let has_link = |name: &str| self.urdf.links.iter().any(|l| l.name == name);
        let has_joint = |name: &str| self.urdf.joints.iter().any(|j| j.name == name);
        let missing = |kind: &'static str, name: &str| RobotError::Missing {
            urdf: urdf_path.to_path_buf(),
            kind,
            name: name.to_string(),
        };
        let spec = &self.spec;
        for link in [&spec.root_link, &spec.end_effector.link]
            .into_iter()
            .chain(spec.cameras.iter().map(|c| &c.link))
        {
            if !has_link(link) {
                return Err(missing("link", link));
            }
        }
        for joint in spec
            .arm
            .joints
            .iter()
            .chain(&spec.gripper.joints)
            .chain(spec.fixed_joints.keys())
        {
            if !has_joint(joint) {
                return Err(missing("joint", joint));
            }
        }
        if spec.arm.rest_pose.len() != spec.arm.joints.len() {
            return Err(RobotError::Invalid(format!(
                "the rest pose has {} values for {} arm joints",
                spec.arm.rest_pose.len(),
                spec.arm.joints.len()
            )));
        }
        for camera in &spec.cameras {
            if camera.look_at.is_none() && (camera.forward.is_none() || camera.up.is_none()) {
                return Err(RobotError::Invalid(format!(
                    "camera {} needs look_at, or forward and up",
                    camera.name
                )));
            }
        }
        Ok(())
    }

    /// The arm joint's URDF joint element.
    pub(crate) fn joint(&self, name: &str) -> Option<&urdf_rs::Joint> {
        self.urdf.joints.iter().find(|j| j.name == name)
    }
}
