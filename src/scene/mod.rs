//! The world: ReplicaCAD-style apartments (`apartment`, `furniture`), their navigation grid
//! (`navgrid`), and the MJCF that puts an apartment, the robot and any objects in one model.

pub mod apartment;
pub mod furniture;
pub mod navgrid;
pub mod objects;
mod top_down;

pub use apartment::{
    Apartment, Articulation, MACRO_LAYOUTS, MICRO_VARIATIONS, Placement, Receptacle,
};
pub use furniture::{Container, FRIDGE_FRONT, FurnitureKind};
pub use navgrid::{Cell, DistanceField, NavGrid, Rect};
pub use top_down::top_down_map;

use nalgebra::Vector3;

use crate::mujoco::mjcf::{Element, camera_xyaxes, numbers};
use crate::robot::{BasePose, RobotError, RobotModel};

#[derive(Debug, thiserror::Error)]
pub enum SceneError {
    #[error("no scene ({macro_id}, {micro_id}): macro layouts are 0–{} and micro variations 0–{}", MACRO_LAYOUTS - 1, MICRO_VARIATIONS - 1)]
    UnknownScene { macro_id: usize, micro_id: usize },
    #[error(
        "scene ({macro_id}, {micro_id}): no layout with every receptacle reachable in {attempts} draws"
    )]
    NoLayout {
        macro_id: usize,
        micro_id: usize,
        attempts: usize,
    },
    #[error("scene: {0}")]
    Robot(#[from] RobotError),
}

/// Name of the third-person camera that looks over the whole apartment.
pub const OVERVIEW_CAMERA: &str = "overview";

/// Geom `contype`/`conaffinity` of the scene: everything touches everything but the robot's
/// geoms, which do not touch each other (see `robot::ROBOT_CONTYPE`).
const SCENE_CONTACT: u32 = 1;

impl Apartment {
    /// The whole model: apartment, the robot with its base at the given pose (if any), and
    /// `objects` (bodies for the worldbody, such as free-jointed clutter).
    pub fn mjcf(
        &self,
        robot: Option<(&RobotModel, BasePose)>,
        objects: Vec<Element>,
    ) -> Result<String, SceneError> {
        let robot = robot.map(|(model, base)| model.to_mjcf(base)).transpose()?;
        let mut world = Element::new("worldbody")
            .child(
                Element::new("light")
                    .attr("name", "sun")
                    .attr("pos", "5 3.5 6")
                    .attr("dir", "0 0 -1")
                    .attr("directional", "true")
                    .attr("castshadow", "true")
                    .attr("diffuse", "0.6 0.6 0.6"),
            )
            .child(
                Element::new("light")
                    .attr("pos", "2 2 2.1")
                    .attr("dir", "0.3 0.3 -1")
                    .attr("castshadow", "false")
                    .attr("diffuse", "0.3 0.3 0.3"),
            )
            .child(
                Element::new("geom")
                    .attr("name", "floor")
                    .attr("type", "plane")
                    .vector(
                        "pos",
                        &[apartment::WIDTH / 2.0, apartment::DEPTH / 2.0, 0.0],
                    )
                    .vector(
                        "size",
                        &[
                            apartment::WIDTH / 2.0 + 1.0,
                            apartment::DEPTH / 2.0 + 1.0,
                            0.1,
                        ],
                    )
                    .attr("material", "floor"),
            );
        let overview_eye = Vector3::new(-1.0, -3.0, 9.0);
        let target = Vector3::new(apartment::WIDTH / 2.0, apartment::DEPTH / 2.0, 0.0);
        let axes = camera_xyaxes(target - overview_eye, Vector3::z())
            .expect("the overview camera looks down at an angle");
        world.push(
            Element::new("camera")
                .attr("name", OVERVIEW_CAMERA)
                .vector("pos", overview_eye.as_slice())
                .vector("xyaxes", &axes)
                .attr("fovy", "60"),
        );
        for (i, wall) in self.walls.iter().enumerate() {
            world.push(
                Element::new("geom")
                    .attr("name", format!("wall{i}"))
                    .attr("type", "box")
                    .vector("pos", &[wall.x, wall.y, apartment::WALL_HEIGHT / 2.0])
                    .vector(
                        "size",
                        &[wall.half[0], wall.half[1], apartment::WALL_HEIGHT / 2.0],
                    )
                    .attr("rgba", "0.88 0.86 0.82 1"),
            );
        }
        for placement in &self.furniture {
            let body = placement
                .kind
                .model()
                .body
                .vector("pos", &[placement.x, placement.y, 0.0])
                .attr("euler", format!("0 0 {}", numbers(&[placement.yaw])));
            world.push(body);
        }
        let mut actuator = Element::new("actuator");
        if let Some(robot) = robot {
            world.push(robot.body);
            robot.actuators.into_iter().for_each(|a| actuator.push(a));
        }
        objects.into_iter().for_each(|o| world.push(o));
        let root = Element::new("mujoco")
            .attr(
                "model",
                format!("apartment_{}_{}", self.macro_id, self.micro_id),
            )
            .child(
                Element::new("compiler")
                    .attr("autolimits", "true")
                    .attr("angle", "radian"),
            )
            .child(
                Element::new("option")
                    .attr("timestep", crate::PHYSICS_TIMESTEP)
                    .attr("cone", "elliptic"),
            )
            // Room for a cluttered apartment without waste. MuJoCo 2.2 allocates njmax² numbers
            // per mjData and sizes its default stack from njmax²: 4000 rows cost 900 MB per
            // mjData, and zeroing it dominated episode generation. Measured with 25 objects at
            // rest: ~120 contacts, ~370 constraint rows, 137k stack numbers; the peaks over 6
            // starts of every skill config, by its oracle and by random actions: 180
            // contacts, 548 rows, 138k stack numbers. These sizes leave 1.7–7× headroom (a step
            // that still runs out is an error, not a crash). Fewer rows would make resets cheaper
            // (njmax 700: 6.2 ms a reset instead of 8.1, `cargo bench --bench reset`), but 548
            // rows were seen; the stack, 0.4 M instead of 1 M, made no measurable difference.
            .child(Element::new("size").attr("nconmax", "300").attr("njmax", "1000").attr("nstack", "1000000")
                    // Per-simulation collision switches for the grasp (see mujoco/guard.c).
                    .attr("nuserdata", "2"))
            .child(
                Element::new("visual")
                    .child(Element::new("map").attr("znear", "0.005").attr("zfar", "5"))
                    .child(Element::new("headlight").attr("ambient", "0.35 0.35 0.35")),
            )
            .child(
                Element::new("default").child(
                    Element::new("geom")
                        .attr("contype", SCENE_CONTACT)
                        .attr("conaffinity", SCENE_CONTACT)
                        .attr("friction", "1 0.005 0.0001"),
                ),
            )
            .child(
                Element::new("asset")
                    .child(
                        Element::new("texture")
                            .attr("name", "floor")
                            .attr("type", "2d")
                            .attr("builtin", "checker")
                            .attr("rgb1", "0.72 0.62 0.5")
                            .attr("rgb2", "0.66 0.56 0.45")
                            .attr("width", "256")
                            .attr("height", "256"),
                    )
                    .child(
                        Element::new("material")
                            .attr("name", "floor")
                            .attr("texture", "floor")
                            .attr("texrepeat", "10 7"),
                    ),
            )
            .child(world)
            .child(actuator);
        Ok(root.to_xml())
    }
}
