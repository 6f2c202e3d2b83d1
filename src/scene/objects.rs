//! The YCB objects of the Home Assistant Benchmark as primitive stand-ins, with the real sizes
//! and masses (YCB's object sheet; dimensions from the scanned meshes).
//!
//! Resting stably matters more than looks. MuJoCo 2.2 finds a single contact point between a
//! cylinder and a box, so a can standing on a shelf would rock; each can therefore also carries
//! the square box inscribed in its cylinder, whose face contacts hold it still. The apple gets
//! rolling friction (condim 6) so that it does not roll away. The bowl is hollow: a flat base and
//! twelve tilted wall panels, so that an apple rests inside it.

use nalgebra::{UnitQuaternion, Vector3};

use crate::mujoco::mjcf::{Element, numbers};

/// The shape of an object's stand-in.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ObjectShape {
    /// Half extents, m.
    Box([f64; 3]),
    /// Radius and half height, m.
    Can { radius: f64, half_height: f64 },
    Sphere { radius: f64 },
    /// Outer radius at the rim, radius of the base, height (m).
    Bowl { rim_radius: f64, base_radius: f64, height: f64 },
}

/// One catalog entry.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ObjectKind {
    /// YCB id, such as "003_cracker_box".
    pub id: &'static str,
    pub shape: ObjectShape,
    pub mass: f64,
    pub rgba: [f64; 4],
}

/// The ten objects HAB uses (hab-m3-facts.md), standing upright.
pub const CATALOG: [ObjectKind; 10] = [
    ObjectKind { id: "002_master_chef_can", shape: ObjectShape::Can { radius: 0.0511, half_height: 0.0701 }, mass: 0.414, rgba: [0.15, 0.3, 0.6, 1.0] },
    ObjectKind { id: "003_cracker_box", shape: ObjectShape::Box([0.082, 0.0359, 0.1067]), mass: 0.411, rgba: [0.85, 0.15, 0.1, 1.0] },
    ObjectKind { id: "004_sugar_box", shape: ObjectShape::Box([0.0466, 0.0239, 0.088]), mass: 0.514, rgba: [0.95, 0.9, 0.55, 1.0] },
    ObjectKind { id: "005_tomato_soup_can", shape: ObjectShape::Can { radius: 0.0338, half_height: 0.051 }, mass: 0.349, rgba: [0.8, 0.1, 0.1, 1.0] },
    ObjectKind { id: "007_tuna_fish_can", shape: ObjectShape::Can { radius: 0.0427, half_height: 0.0168 }, mass: 0.171, rgba: [0.3, 0.45, 0.7, 1.0] },
    ObjectKind { id: "008_pudding_box", shape: ObjectShape::Box([0.0564, 0.0449, 0.0194]), mass: 0.187, rgba: [0.45, 0.25, 0.15, 1.0] },
    ObjectKind { id: "009_gelatin_box", shape: ObjectShape::Box([0.0446, 0.0365, 0.0151]), mass: 0.097, rgba: [0.9, 0.3, 0.4, 1.0] },
    ObjectKind { id: "010_potted_meat_can", shape: ObjectShape::Box([0.0508, 0.0286, 0.0418]), mass: 0.37, rgba: [0.2, 0.35, 0.75, 1.0] },
    ObjectKind { id: "024_bowl", shape: ObjectShape::Bowl { rim_radius: 0.0805, base_radius: 0.045, height: 0.055 }, mass: 0.147, rgba: [0.9, 0.2, 0.2, 1.0] },
    ObjectKind { id: "013_apple", shape: ObjectShape::Sphere { radius: 0.0369 }, mass: 0.068, rgba: [0.8, 0.15, 0.1, 1.0] },
];

/// Number of wall panels of the bowl.
const BOWL_PANELS: usize = 12;
const BOWL_WALL: f64 = 0.004;

impl ObjectKind {
    /// The catalog entry with YCB id `id`.
    pub fn by_id(id: &str) -> Option<&'static ObjectKind> {
        CATALOG.iter().find(|k| k.id == id)
    }

    /// Height of the object's centre (its body origin) above the surface it stands on.
    pub fn rest_height(&self) -> f64 {
        match self.shape {
            ObjectShape::Box(half) => half[2],
            ObjectShape::Can { half_height, .. } => half_height,
            ObjectShape::Sphere { radius } => radius,
            // The bowl's origin is at the centre of its base's underside.
            ObjectShape::Bowl { .. } => 0.0,
        }
    }

    /// Radius of the smallest circle around the body origin that covers the footprint, for
    /// keeping objects apart when sampling.
    pub fn footprint_radius(&self) -> f64 {
        match self.shape {
            ObjectShape::Box(h) => h[0].hypot(h[1]),
            ObjectShape::Can { radius, .. } => radius,
            ObjectShape::Sphere { radius } => radius,
            ObjectShape::Bowl { rim_radius, .. } => rim_radius,
        }
    }

    /// Height of the object when standing.
    pub fn height(&self) -> f64 {
        match self.shape {
            ObjectShape::Bowl { height, .. } => height,
            _ => 2.0 * self.rest_height(),
        }
    }

    /// The geoms of the object, in its body frame.
    pub fn geoms(&self) -> Vec<Element> {
        let rgba = numbers(&self.rgba);
        let geom = |kind: &str, size: &[f64]| Element::new("geom").attr("type", kind).vector("size", size).attr("rgba", &rgba);
        match self.shape {
            ObjectShape::Box(half) => vec![geom("box", &half).attr("mass", numbers(&[self.mass]))],
            ObjectShape::Can { radius, half_height } => {
                let square = radius / std::f64::consts::SQRT_2;
                vec![
                    geom("cylinder", &[radius, half_height]).attr("mass", numbers(&[self.mass * 0.5])),
                    geom("box", &[square, square, half_height]).attr("mass", numbers(&[self.mass * 0.5])).attr("group", 3),
                ]
            }
            ObjectShape::Sphere { radius } => vec![
                geom("sphere", &[radius]).attr("mass", numbers(&[self.mass])).attr("condim", 6).attr("friction", "1 0.005 0.002"),
            ],
            ObjectShape::Bowl { rim_radius, base_radius, height } => {
                let parts = BOWL_PANELS + 1;
                let mass = numbers(&[self.mass / parts as f64]);
                let base = base_radius / std::f64::consts::SQRT_2;
                let mut geoms = vec![
                    geom("box", &[base, base, BOWL_WALL / 2.0]).vector("pos", &[0.0, 0.0, BOWL_WALL / 2.0]).attr("mass", &mass),
                ];
                // Panels from the base's edge out and up to the rim, tilted by the wall's slope.
                let run = rim_radius - base_radius;
                let slant = run.hypot(height);
                let tilt = run.atan2(height);
                let middle = (rim_radius + base_radius) / 2.0;
                let width = 2.0 * middle * (std::f64::consts::PI / BOWL_PANELS as f64).tan();
                for i in 0..BOWL_PANELS {
                    let azimuth = i as f64 * std::f64::consts::TAU / BOWL_PANELS as f64;
                    let rotation = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), azimuth)
                        * UnitQuaternion::from_axis_angle(&Vector3::y_axis(), tilt);
                    let q = rotation.quaternion();
                    geoms.push(
                        geom("box", &[BOWL_WALL / 2.0, width / 2.0, slant / 2.0])
                            .vector("pos", &[middle * azimuth.cos(), middle * azimuth.sin(), height / 2.0])
                            .vector("quat", &[q.w, q.i, q.j, q.k])
                            .attr("mass", &mass),
                    );
                }
                geoms
            }
        }
    }

    /// A free-jointed body (and joint) named `name`, its origin at `pos`, oriented by `quat`
    /// (w, x, y, z).
    pub fn body(&self, name: &str, pos: [f64; 3], quat: [f64; 4]) -> Element {
        let mut body = Element::new("body").attr("name", name).vector("pos", &pos).vector("quat", &quat).child(Element::new("freejoint").attr("name", name));
        for g in self.geoms() {
            body.push(g);
        }
        body
    }
}
