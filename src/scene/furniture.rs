//! The furniture of the apartments, in primitive geometry with real-world sizes (metres).
//!
//! Each piece is built in its own frame: origin on the floor at the centre of its footprint,
//! +x its front (the side a person uses), +z up. "Left" and "right" are as seen by someone
//! standing in front of it, facing it (so left is −y). Sizes:
//!
//! | piece | footprint x × y | height | surfaces |
//! |---|---|---|---|
//! | kitchen counter | 0.6 × 2.4 | 0.90 | left and right halves of the top; 3 top drawers 0.74 wide, 0.51 deep, 0.14 inside, sliding 0–0.5 m |
//! | fridge | 0.75 × 0.8 | 1.80 | middle shelf at 0.91, top shelf at 1.31; door hinged on the right, 0–2.356 rad |
//! | table 1 | 0.8 × 1.2 | 0.76 | top |
//! | table 2 | 0.9 × 0.9 | 0.74 | top |
//! | chair | 0.46 × 0.46 | seat 0.46, back 0.95 | seat |
//! | TV stand | 0.45 × 1.6 | 0.50 (TV to 1.2) | top, in front of the TV |
//! | sofa | 0.9 × 2.0 | seat 0.45, back 0.85 | seat |

use nalgebra::Vector3;

use crate::mujoco::mjcf::Element;

/// What a piece of furniture is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum FurnitureKind {
    Counter,
    Fridge,
    Table1,
    Table2,
    Chair,
    TvStand,
    Sofa,
}

impl FurnitureKind {
    pub fn name(self) -> &'static str {
        match self {
            FurnitureKind::Counter => "counter",
            FurnitureKind::Fridge => "fridge",
            FurnitureKind::Table1 => "table1",
            FurnitureKind::Table2 => "table2",
            FurnitureKind::Chair => "chair",
            FurnitureKind::TvStand => "tv_stand",
            FurnitureKind::Sofa => "sofa",
        }
    }

    /// Half extents of the footprint in the piece's frame (centred on its origin), handles and
    /// the closed fridge door included.
    pub fn footprint(self) -> [f64; 2] {
        match self {
            FurnitureKind::Counter => [0.33, 1.2],
            FurnitureKind::Fridge => [0.445, 0.4],
            FurnitureKind::Table1 => [0.4, 0.6],
            FurnitureKind::Table2 => [0.45, 0.45],
            FurnitureKind::Chair => [0.23, 0.23],
            FurnitureKind::TvStand => [0.225, 0.8],
            FurnitureKind::Sofa => [0.45, 1.0],
        }
    }
}

/// A surface objects are placed on: a box (centre and half extents, in the frame of `body`)
/// whose bottom face is the support surface.
#[derive(Debug, Clone, PartialEq)]
pub struct ReceptacleShape {
    pub name: String,
    pub body: String,
    /// Where `body` sits in the furniture's frame (drawers closed).
    pub body_offset: Vector3<f64>,
    pub center: Vector3<f64>,
    pub half_extents: Vector3<f64>,
    /// The articulation (drawer, door) that must be open to reach in, if any.
    pub container: Option<String>,
    /// A table top is worked from any side; the other surfaces have a back (a backrest, the
    /// TV, the wall or the fridge's walls) and are worked from their front (+x).
    pub open_on_all_sides: bool,
}

impl ReceptacleShape {
    fn inside(mut self, articulation: &str) -> ReceptacleShape {
        self.container = Some(articulation.to_string());
        self
    }

    fn open_on_all_sides(mut self) -> ReceptacleShape {
        self.open_on_all_sides = true;
        self
    }
}

/// Which container an articulation opens: a drawer (it slides) or the fridge (its door hinges).
/// The one vocabulary of containers: the plans' steps, the skills' starts, the oracles and the
/// stages all speak it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Deserialize, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Container {
    Drawer,
    Fridge,
}

/// A drawer or door: its joint, and the site on its handle.
#[derive(Debug, Clone, PartialEq)]
pub struct ArticulationShape {
    pub name: String,
    pub kind: Container,
    pub joint: String,
    pub handle_site: String,
    /// The handle site in the furniture's frame, closed.
    pub handle_offset: Vector3<f64>,
    pub range: [f64; 2],
}

/// A piece as MJCF (its body, in its own frame) with its receptacles and articulations.
#[derive(Debug, Clone)]
pub struct FurnitureModel {
    pub body: Element,
    pub receptacles: Vec<ReceptacleShape>,
    pub articulations: Vec<ArticulationShape>,
}

/// The front of the fridge's body in its frame (m along +x); the door closes against it.
pub const FRIDGE_FRONT: f64 = 0.375;

const WOOD: &str = "0.62 0.45 0.3 1";
const DARK_WOOD: &str = "0.4 0.28 0.18 1";
const WHITE: &str = "0.92 0.92 0.9 1";
const STEEL: &str = "0.75 0.77 0.8 1";
const FABRIC: &str = "0.35 0.42 0.55 1";
const BLACK: &str = "0.08 0.08 0.08 1";

/// A box geom spanning `lo`..`hi` (corners, in the body's frame).
fn slab(lo: [f64; 3], hi: [f64; 3], rgba: &str) -> Element {
    let center: Vec<f64> = (0..3).map(|i| (lo[i] + hi[i]) / 2.0).collect();
    let half: Vec<f64> = (0..3).map(|i| (hi[i] - lo[i]) / 2.0).collect();
    Element::new("geom")
        .attr("type", "box")
        .vector("pos", &center)
        .vector("size", &half)
        .attr("rgba", rgba)
}

fn receptacle(
    name: &str,
    body: &str,
    body_offset: Vector3<f64>,
    lo: [f64; 3],
    hi: [f64; 3],
) -> ReceptacleShape {
    ReceptacleShape {
        name: name.to_string(),
        body: body.to_string(),
        body_offset,
        center: Vector3::new(
            (lo[0] + hi[0]) / 2.0,
            (lo[1] + hi[1]) / 2.0,
            (lo[2] + hi[2]) / 2.0,
        ),
        half_extents: Vector3::new(
            (hi[0] - lo[0]) / 2.0,
            (hi[1] - lo[1]) / 2.0,
            (hi[2] - lo[2]) / 2.0,
        ),
        container: None,
        open_on_all_sides: false,
    }
}

/// Four legs under a top spanning ±hx × ±hy at height `top`.
fn legs(hx: f64, hy: f64, top: f64, side: f64, rgba: &str) -> Vec<Element> {
    let mut legs = Vec::new();
    for sx in [-1.0, 1.0] {
        for sy in [-1.0, 1.0] {
            let (x, y) = (sx * (hx - side), sy * (hy - side));
            legs.push(slab(
                [x - side, y - side, 0.0],
                [x + side, y + side, top],
                rgba,
            ));
        }
    }
    legs
}

/// Joint limits of drawers and doors: stiffer than MuJoCo's default (0.02 s), so that a
/// pulled drawer stops at its end within a centimetre.
const LIMIT_SOLREF: &str = "0.005 1";

/// Height to which receptacle boxes reach above their surface.
const SURFACE_CLEARANCE: f64 = 0.25;

impl FurnitureKind {
    /// The piece as an MJCF body named after it, with `pos`/`euler` left to the caller.
    pub fn model(self) -> FurnitureModel {
        let name = self.name();
        let mut body = Element::new("body").attr("name", name);
        let mut receptacles = Vec::new();
        let mut articulations = Vec::new();
        let add =
            |geoms: Vec<Element>, body: &mut Element| geoms.into_iter().for_each(|g| body.push(g));
        match self {
            FurnitureKind::Counter => {
                add(
                    vec![
                        slab([-0.3, -1.2, 0.86], [0.3, 1.2, 0.9], "0.85 0.83 0.78 1"),
                        slab([-0.3, -1.2, 0.0], [0.28, 1.2, 0.64], WHITE),
                        slab([-0.3, -1.2, 0.64], [-0.28, 1.2, 0.86], WHITE),
                    ],
                    &mut body,
                );
                for (y0, y1) in [(-1.2, -1.18), (-0.41, -0.39), (0.39, 0.41), (1.18, 1.2)] {
                    add(
                        vec![slab([-0.28, y0, 0.64], [0.3, y1, 0.86], WHITE)],
                        &mut body,
                    );
                }
                for (side, y) in [("left", -0.8), ("middle", 0.0), ("right", 0.8)] {
                    let drawer_name = format!("drawer_{side}");
                    let mut drawer = Element::new("body")
                        .attr("name", &drawer_name)
                        .attr("pos", format!("0 {y} 0"));
                    drawer.push(
                        Element::new("joint")
                            .attr("name", &drawer_name)
                            .attr("type", "slide")
                            .attr("axis", "1 0 0")
                            .attr("range", "0 0.5")
                            .attr("damping", "20")
                            .attr("frictionloss", "1")
                            .attr("solreflimit", LIMIT_SOLREF),
                    );
                    drawer.push(
                        Element::new("inertial")
                            .attr("pos", "0 0 0.75")
                            .attr("mass", "2")
                            .attr("diaginertia", "0.05 0.05 0.05"),
                    );
                    for geom in [
                        slab([0.28, -0.37, 0.65], [0.3, 0.37, 0.855], WHITE),
                        // 5 cm thick, so that nothing sinks through it. (A drawer must not overlap
                        // the counter's geoms: MuJoCo does not filter contacts between a moving
                        // body and a parent that is welded to the world.)
                        slab([-0.25, -0.35, 0.65], [0.28, 0.35, 0.70], WHITE),
                        slab([-0.25, -0.37, 0.65], [0.28, -0.35, 0.84], WHITE),
                        slab([-0.25, 0.35, 0.65], [0.28, 0.37, 0.84], WHITE),
                        slab([-0.27, -0.37, 0.65], [-0.25, 0.37, 0.84], WHITE),
                        slab([0.3, -0.1, 0.765], [0.33, 0.1, 0.785], STEEL),
                    ] {
                        drawer.push(geom);
                    }
                    drawer.push(
                        Element::new("site")
                            .attr("name", format!("{drawer_name}_handle"))
                            .attr("pos", "0.33 0 0.775")
                            .attr("size", "0.01")
                            .attr("group", 3),
                    );
                    body.push(drawer);
                    receptacles.push(receptacle(
                        &drawer_name,
                        &drawer_name,
                        Vector3::new(0.0, y, 0.0),
                        [-0.24, -0.34, 0.70],
                        [0.27, 0.34, 0.84],
                    )
                    .inside(&drawer_name));
                    articulations.push(ArticulationShape {
                        name: drawer_name.clone(),
                        kind: Container::Drawer,
                        joint: drawer_name.clone(),
                        handle_site: format!("{drawer_name}_handle"),
                        handle_offset: Vector3::new(0.33, y, 0.775),
                        range: [0.0, 0.5],
                    });
                }
                receptacles.push(receptacle(
                    "counter_left",
                    name,
                    Vector3::zeros(),
                    [-0.25, -1.15, 0.9],
                    [0.25, -0.05, 0.9 + SURFACE_CLEARANCE],
                ));
                receptacles.push(receptacle(
                    "counter_right",
                    name,
                    Vector3::zeros(),
                    [-0.25, 0.05, 0.9],
                    [0.25, 1.15, 0.9 + SURFACE_CLEARANCE],
                ));
            }
            FurnitureKind::Fridge => {
                add(
                    vec![
                        slab([-0.375, -0.4, 0.0], [-0.345, 0.4, 1.8], WHITE),
                        slab([-0.345, -0.4, 0.0], [0.375, -0.37, 1.8], WHITE),
                        slab([-0.345, 0.37, 0.0], [0.375, 0.4, 1.8], WHITE),
                        slab([-0.345, -0.37, 0.0], [0.375, 0.37, 0.1], WHITE),
                        slab([-0.345, -0.37, 1.77], [0.375, 0.37, 1.8], WHITE),
                        slab([-0.345, -0.37, 0.89], [0.35, 0.37, 0.91], "0.8 0.85 0.9 1"),
                        slab([-0.345, -0.37, 1.29], [0.35, 0.37, 1.31], "0.8 0.85 0.9 1"),
                    ],
                    &mut body,
                );
                let mut door = Element::new("body")
                    .attr("name", "fridge_door")
                    .attr("pos", "0.375 0.4 0");
                door.push(
                    Element::new("joint")
                        .attr("name", "fridge_door")
                        .attr("type", "hinge")
                        .attr("axis", "0 0 1")
                        .attr("range", "0 2.356")
                        .attr("damping", "15")
                        .attr("frictionloss", "1")
                        .attr("solreflimit", LIMIT_SOLREF),
                );
                door.push(
                    Element::new("inertial")
                        .attr("pos", "0.02 -0.4 0.9")
                        .attr("mass", "8")
                        .attr("diaginertia", "2.2 2.6 0.45"),
                );
                door.push(slab([0.0, -0.8, 0.01], [0.04, 0.0, 1.79], WHITE));
                door.push(slab([0.04, -0.75, 0.8], [0.07, -0.72, 1.2], STEEL));
                door.push(
                    Element::new("site")
                        .attr("name", "fridge_handle")
                        .attr("pos", "0.07 -0.735 1.0")
                        .attr("size", "0.01")
                        .attr("group", 3),
                );
                body.push(door);
                receptacles.push(receptacle(
                    "fridge_middle_shelf",
                    name,
                    Vector3::zeros(),
                    [-0.32, -0.34, 0.91],
                    [0.33, 0.34, 1.15],
                )
                .inside("fridge_door"));
                receptacles.push(receptacle(
                    "fridge_top_shelf",
                    name,
                    Vector3::zeros(),
                    [-0.32, -0.34, 1.31],
                    [0.33, 0.34, 1.55],
                )
                .inside("fridge_door"));
                articulations.push(ArticulationShape {
                    name: "fridge_door".into(),
                    kind: Container::Fridge,
                    joint: "fridge_door".into(),
                    handle_site: "fridge_handle".into(),
                    handle_offset: Vector3::new(0.375 + 0.07, 0.4 - 0.735, 1.0),
                    range: [0.0, 2.356],
                });
            }
            FurnitureKind::Table1 | FurnitureKind::Table2 => {
                let [hx, hy] = self.footprint();
                let top = if self == FurnitureKind::Table1 {
                    0.76
                } else {
                    0.74
                };
                add(
                    vec![slab([-hx, -hy, top - 0.04], [hx, hy, top], WOOD)],
                    &mut body,
                );
                add(legs(hx, hy, top - 0.04, 0.03, DARK_WOOD), &mut body);
                receptacles.push(
                    receptacle(
                        name,
                        name,
                        Vector3::zeros(),
                        [-hx + 0.05, -hy + 0.05, top],
                        [hx - 0.05, hy - 0.05, top + SURFACE_CLEARANCE],
                    )
                    .open_on_all_sides(),
                );
            }
            FurnitureKind::Chair => {
                add(
                    vec![
                        slab([-0.23, -0.23, 0.42], [0.23, 0.23, 0.46], WOOD),
                        slab([-0.23, -0.23, 0.46], [-0.19, 0.23, 0.95], WOOD),
                    ],
                    &mut body,
                );
                add(legs(0.23, 0.23, 0.42, 0.02, DARK_WOOD), &mut body);
                receptacles.push(receptacle(
                    name,
                    name,
                    Vector3::zeros(),
                    [-0.16, -0.19, 0.46],
                    [0.19, 0.19, 0.46 + SURFACE_CLEARANCE],
                ));
            }
            FurnitureKind::TvStand => {
                add(
                    vec![
                        slab([-0.225, -0.8, 0.0], [0.225, 0.8, 0.5], DARK_WOOD),
                        slab([-0.2, -0.1, 0.5], [-0.15, 0.1, 0.55], BLACK),
                        slab([-0.19, -0.55, 0.55], [-0.16, 0.55, 1.2], BLACK),
                    ],
                    &mut body,
                );
                receptacles.push(receptacle(
                    name,
                    name,
                    Vector3::zeros(),
                    [-0.1, -0.75, 0.5],
                    [0.2, 0.75, 0.5 + SURFACE_CLEARANCE],
                ));
            }
            FurnitureKind::Sofa => {
                add(
                    vec![
                        slab([-0.45, -1.0, 0.0], [0.45, 1.0, 0.45], FABRIC),
                        slab([-0.45, -1.0, 0.45], [-0.25, 1.0, 0.85], FABRIC),
                        slab([-0.25, -1.0, 0.45], [0.45, -0.85, 0.62], FABRIC),
                        slab([-0.25, 0.85, 0.45], [0.45, 1.0, 0.62], FABRIC),
                    ],
                    &mut body,
                );
                receptacles.push(receptacle(
                    name,
                    name,
                    Vector3::zeros(),
                    [-0.2, -0.8, 0.45],
                    [0.4, 0.8, 0.45 + SURFACE_CLEARANCE],
                ));
            }
        }
        FurnitureModel {
            body,
            receptacles,
            articulations,
        }
    }
}
