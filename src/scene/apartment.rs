//! ReplicaCAD-style apartments: 5 macro layouts (walls, kitchen counter, fridge, sofa and TV
//! stand) × 21 micro variations (tables and chair moved and turned; sofa and TV stand nudged),
//! each a pure function of `(macro, micro)`.
//!
//! The apartment is 10 m × 7 m inside, walls 0.1 m thick and 2.2 m high. A layout is accepted
//! only when every receptacle and handle has navigable cells within reach; otherwise the draw
//! is repeated from the same seeded stream, so the result stays deterministic.

use std::collections::BTreeMap;
use std::sync::Mutex;

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::SceneError;
use super::furniture::{ArticulationShape, FurnitureKind, FurnitureModel, ReceptacleShape};
use super::navgrid::{NavGrid, ROBOT_RADIUS, Rect};

pub const MACRO_LAYOUTS: usize = 5;
pub const MICRO_VARIATIONS: usize = 21;
pub const WIDTH: f64 = 10.0;
pub const DEPTH: f64 = 7.0;
const WALL_THICKNESS: f64 = 0.1;
pub const WALL_HEIGHT: f64 = 2.2;
/// How close (m) some navigable cell must be to a receptacle's centre, in the plane.
pub const REACH: f64 = 1.0;
/// Free space kept between sampled furniture, so that the robot (0.6 m wide) passes.
const PASSAGE: f64 = 0.8;

use std::f64::consts::{FRAC_PI_2, PI};

/// A piece of furniture placed in the apartment.
#[derive(Debug, Clone, PartialEq)]
pub struct Placement {
    pub kind: FurnitureKind,
    pub x: f64,
    pub y: f64,
    pub yaw: f64,
}

impl Placement {
    fn new(kind: FurnitureKind, x: f64, y: f64, yaw: f64) -> Placement {
        Placement { kind, x, y, yaw }
    }

    pub fn frame(&self) -> Isometry3<f64> {
        Isometry3::from_parts(
            Translation3::new(self.x, self.y, 0.0),
            UnitQuaternion::from_axis_angle(&Vector3::z_axis(), self.yaw),
        )
    }

    pub fn footprint(&self) -> Rect {
        Rect {
            x: self.x,
            y: self.y,
            yaw: self.yaw,
            half: self.kind.footprint(),
        }
    }
}

/// A door open less than this (rad) stays out of the navigation grid.
const DOOR_CLOSED: f64 = 0.05;

/// The navigation grid of walls, furniture and any extra obstacles (open doors).
fn navigation_grid(walls: &[Rect], furniture: &[Placement], extra: &[Rect]) -> NavGrid {
    let mut obstacles: Vec<Rect> = walls.to_vec();
    obstacles.extend(furniture.iter().map(Placement::footprint));
    obstacles.extend_from_slice(extra);
    let t = WALL_THICKNESS;
    NavGrid::build([-t, -t], [WIDTH + t, DEPTH + t], &obstacles, ROBOT_RADIUS)
}

/// The footprint of drawer `drawer` open `q` m, where it stands out of its furniture: 0.74 m
/// wide, from the front of the top (3 cm behind the closed handle, which its handle frame sits
/// at) to the handle (`furniture.rs`).
fn drawer_footprint(drawer: &Articulation, q: f64) -> Rect {
    let (half_width, front) = (0.37, -0.03);
    let middle = drawer.handle_frame * nalgebra::Point3::new(0.5 * (front + q), 0.0, 0.0);
    let (_, _, yaw) = drawer.handle_frame.rotation.euler_angles();
    Rect { x: middle.x, y: middle.y, yaw, half: [0.5 * (q - front), half_width] }
}

/// The footprint of door `door` open `q` rad: its leaf (0.8 m, with the handle 0.07 m thick)
/// turned about its hinge. The hinge is where the handle's offset says the leaf starts: the
/// closed handle lies 0.735 m along the leaf from it (`furniture.rs`).
fn door_footprint(door: &Articulation, q: f64) -> Rect {
    let (leaf, thickness) = (0.8, 0.07);
    // The hinge in the furniture's frame: the closed leaf runs along −y from it.
    let hinge = door.furniture_frame * nalgebra::Point3::new(door.shape.handle_offset.x - thickness, door.shape.handle_offset.y + 0.735, 0.0);
    let (_, _, yaw) = door.furniture_frame.rotation.euler_angles();
    // Open by q, the leaf points along the furniture's (sin q, −cos q), its outer face (and
    // handle) toward (cos q, sin q).
    let direction = yaw + q - std::f64::consts::FRAC_PI_2;
    let outward = yaw + q;
    let middle = [
        hinge.x + 0.5 * leaf * direction.cos() + 0.5 * thickness * outward.cos(),
        hinge.y + 0.5 * leaf * direction.sin() + 0.5 * thickness * outward.sin(),
    ];
    Rect { x: middle[0], y: middle[1], yaw: direction, half: [0.5 * leaf, 0.5 * thickness] }
}

/// One macro layout: the large furniture and interior walls, and where the sofa and TV stand
/// stand before the micro variation nudges them.
struct MacroLayout {
    counter: (f64, f64, f64),
    fridge: (f64, f64, f64),
    sofa: (f64, f64, f64),
    tv_stand: (f64, f64, f64),
    /// Interior wall segments, (x0, y0) to (x1, y1), axis-aligned.
    walls: &'static [(f64, f64, f64, f64)],
}

/// Yaw that makes a piece face +x, +y, −x, −y (into the room from the west, south, east, north wall).
const FACE_EAST: f64 = 0.0;
const FACE_NORTH: f64 = FRAC_PI_2;
const FACE_WEST: f64 = PI;
const FACE_SOUTH: f64 = -FRAC_PI_2;

const LAYOUTS: [MacroLayout; MACRO_LAYOUTS] = [
    // 0: kitchen along the north wall at the west end; a partition in from the south wall.
    MacroLayout {
        counter: (2.2, 6.67, FACE_SOUTH),
        fridge: (4.0, 6.555, FACE_SOUTH),
        sofa: (9.45, 2.5, FACE_WEST),
        tv_stand: (6.3, 2.5, FACE_EAST),
        walls: &[(5.2, 0.0, 5.2, 2.6)],
    },
    // 1: kitchen along the west wall; a partition in from the north wall.
    MacroLayout {
        counter: (0.33, 3.6, FACE_EAST),
        fridge: (0.445, 1.8, FACE_EAST),
        sofa: (6.5, 0.48, FACE_NORTH),
        tv_stand: (6.5, 3.6, FACE_SOUTH),
        walls: &[(3.6, 7.0, 3.6, 4.6)],
    },
    // 2: kitchen along the north wall at the east end; a partition in from the north wall.
    MacroLayout {
        counter: (7.6, 6.67, FACE_SOUTH),
        fridge: (5.8, 6.555, FACE_SOUTH),
        sofa: (0.48, 3.0, FACE_EAST),
        tv_stand: (3.4, 3.0, FACE_WEST),
        walls: &[(4.6, 7.0, 4.6, 4.4)],
    },
    // 3: kitchen along the south wall; a partition in from the east wall.
    MacroLayout {
        counter: (3.2, 0.33, FACE_NORTH),
        fridge: (1.3, 0.445, FACE_NORTH),
        sofa: (5.0, 6.52, FACE_SOUTH),
        tv_stand: (5.0, 3.6, FACE_NORTH),
        walls: &[(10.0, 3.2, 7.4, 3.2)],
    },
    // 4 (held out for cross-layout evaluation): kitchen along the east wall; a wall with a door.
    MacroLayout {
        counter: (9.67, 3.9, FACE_WEST),
        fridge: (9.555, 5.8, FACE_WEST),
        sofa: (0.48, 3.5, FACE_EAST),
        tv_stand: (3.3, 3.5, FACE_WEST),
        walls: &[(6.3, 0.0, 6.3, 2.4), (6.3, 4.6, 6.3, 7.0)],
    },
];

/// A receptacle placed in the world: its box in the frame of MuJoCo body `body`, and that
/// body's world frame with drawers and doors closed.
#[derive(Debug, Clone, PartialEq)]
pub struct Receptacle {
    pub shape: ReceptacleShape,
    pub body_frame: Isometry3<f64>,
}

impl Receptacle {
    pub fn name(&self) -> &str {
        &self.shape.name
    }

    /// World position of the centre of the receptacle's support surface (closed state).
    pub fn surface_center(&self) -> Vector3<f64> {
        let s = &self.shape;
        let bottom = nalgebra::Point3::from(s.center - Vector3::new(0.0, 0.0, s.half_extents.z));
        (self.body_frame * bottom).coords
    }
}

/// A drawer or door placed in the world, with its handle's frame (closed state): +x points out
/// of the furniture.
#[derive(Debug, Clone, PartialEq)]
pub struct Articulation {
    pub shape: ArticulationShape,
    pub handle_frame: Isometry3<f64>,
    pub furniture_frame: Isometry3<f64>,
}

impl Articulation {
    /// Its footprint open `q` (m or rad): a door's leaf turned about its hinge, or the part of
    /// a drawer that stands out of its furniture.
    pub fn footprint(&self, q: f64) -> Rect {
        match self.shape.kind {
            super::Container::Drawer => drawer_footprint(self, q),
            super::Container::Fridge => door_footprint(self, q),
        }
    }

    /// The frame the regions in front of it are given in (hab-m3-facts.md): a drawer's handle
    /// (closed), a door's furniture.
    pub fn region_frame(&self) -> Isometry3<f64> {
        match self.shape.kind {
            super::Container::Drawer => self.handle_frame,
            super::Container::Fridge => self.furniture_frame,
        }
    }
}

/// One apartment: its walls, furniture, receptacles, articulations and navigation grid.
#[derive(Debug, Clone)]
pub struct Apartment {
    pub macro_id: usize,
    pub micro_id: usize,
    pub furniture: Vec<Placement>,
    /// Wall footprints (perimeter and interior).
    pub walls: Vec<Rect>,
    pub receptacles: Vec<Receptacle>,
    pub articulations: Vec<Articulation>,
    pub grid: NavGrid,
    /// The footprints of the open doors the grid was built with (see [`Apartment::open_doors`]).
    doors_in_grid: Vec<Rect>,
}

/// Every apartment built in this process, by (macro, micro): an apartment is a pure function of
/// the two, and building one (furniture sampling and the navigation grid, ~5 ms) is a fifth of
/// an environment's reset, which training does every few steps.
static BUILT: Mutex<BTreeMap<(usize, usize), Apartment>> = Mutex::new(BTreeMap::new());

fn wall(x0: f64, y0: f64, x1: f64, y1: f64) -> Rect {
    let half_t = WALL_THICKNESS / 2.0;
    Rect {
        x: (x0 + x1) / 2.0,
        y: (y0 + y1) / 2.0,
        yaw: 0.0,
        half: [
            ((x1 - x0).abs() / 2.0).max(half_t),
            ((y1 - y0).abs() / 2.0).max(half_t),
        ],
    }
}

fn perimeter() -> Vec<Rect> {
    let t = WALL_THICKNESS / 2.0;
    vec![
        wall(-t, -t, WIDTH + t, -t),
        wall(-t, DEPTH + t, WIDTH + t, DEPTH + t),
        wall(-t, -t, -t, DEPTH + t),
        wall(WIDTH + t, -t, WIDTH + t, DEPTH + t),
    ]
}

/// Do two rectangles, each grown by `margin`, overlap? (Separating-axis test.)
fn overlap(a: &Rect, b: &Rect, margin: f64) -> bool {
    let axes = [a.yaw, a.yaw + FRAC_PI_2, b.yaw, b.yaw + FRAC_PI_2];
    axes.iter().all(|&angle| {
        let (s, c) = angle.sin_cos();
        let project = |r: &Rect| {
            let center = r.x * c + r.y * s;
            let (rs, rc) = r.yaw.sin_cos();
            let extent = r.half[0] * (rc * c + rs * s).abs() + r.half[1] * (-rs * c + rc * s).abs();
            (center, extent + margin)
        };
        let ((ca, ea), (cb, eb)) = (project(a), project(b));
        (ca - cb).abs() < ea + eb
    })
}

fn inside_walls(r: &Rect) -> bool {
    let corners = [(-1.0, -1.0), (-1.0, 1.0), (1.0, -1.0), (1.0, 1.0)];
    let (s, c) = r.yaw.sin_cos();
    corners.iter().all(|&(sx, sy)| {
        let (lx, ly) = (sx * r.half[0], sy * r.half[1]);
        let (x, y) = (r.x + c * lx - s * ly, r.y + s * lx + c * ly);
        (0.02..=WIDTH - 0.02).contains(&x) && (0.02..=DEPTH - 0.02).contains(&y)
    })
}

/// The region in front of a piece that sampled furniture must leave free (for doors, drawers
/// and the robot working at them): its footprint extended 1.5 m forward.
fn keep_out(p: &Placement) -> Rect {
    let [hx, hy] = p.kind.footprint();
    let (s, c) = p.yaw.sin_cos();
    let forward = 0.75;
    Rect {
        x: p.x + c * forward,
        y: p.y + s * forward,
        yaw: p.yaw,
        half: [hx + forward, hy + 0.2],
    }
}

impl Apartment {
    /// Apartment `(macro_id, micro_id)`, the same every time: built once per process, then
    /// copied.
    pub fn new(macro_id: usize, micro_id: usize) -> Result<Apartment, SceneError> {
        // A poisoned lock only means that another thread panicked while holding it: each entry
        // is inserted whole.
        let built = || BUILT.lock().unwrap_or_else(|e| e.into_inner());
        if let Some(apartment) = built().get(&(macro_id, micro_id)) {
            return Ok(apartment.clone());
        }
        let apartment = Apartment::build(macro_id, micro_id)?;
        built().insert((macro_id, micro_id), apartment.clone());
        Ok(apartment)
    }

    fn build(macro_id: usize, micro_id: usize) -> Result<Apartment, SceneError> {
        if macro_id >= MACRO_LAYOUTS || micro_id >= MICRO_VARIATIONS {
            return Err(SceneError::UnknownScene { macro_id, micro_id });
        }
        let layout = &LAYOUTS[macro_id];
        let mut walls = perimeter();
        walls.extend(
            layout
                .walls
                .iter()
                .map(|&(x0, y0, x1, y1)| wall(x0, y0, x1, y1)),
        );
        let fixed = [
            Placement::new(
                FurnitureKind::Counter,
                layout.counter.0,
                layout.counter.1,
                layout.counter.2,
            ),
            Placement::new(
                FurnitureKind::Fridge,
                layout.fridge.0,
                layout.fridge.1,
                layout.fridge.2,
            ),
        ];
        let seed = 0x4d33_0000_0000 + (macro_id as u64) * 1000 + micro_id as u64;
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        const ATTEMPTS: usize = 200;
        for _ in 0..ATTEMPTS {
            let Some(furniture) = sample_furniture(layout, &fixed, &walls, micro_id, &mut rng)
            else {
                continue;
            };
            let apartment = Apartment::assemble(macro_id, micro_id, furniture, walls.clone());
            if apartment.all_reachable() {
                return Ok(apartment);
            }
        }
        Err(SceneError::NoLayout {
            macro_id,
            micro_id,
            attempts: ATTEMPTS,
        })
    }

    fn assemble(
        macro_id: usize,
        micro_id: usize,
        furniture: Vec<Placement>,
        walls: Vec<Rect>,
    ) -> Apartment {
        let grid = navigation_grid(&walls, &furniture, &[]);
        let mut receptacles = Vec::new();
        let mut articulations = Vec::new();
        for placement in &furniture {
            let frame = placement.frame();
            let FurnitureModel {
                receptacles: shapes,
                articulations: joints,
                ..
            } = placement.kind.model();
            for shape in shapes {
                let body_frame = frame * Isometry3::from(Translation3::from(shape.body_offset));
                receptacles.push(Receptacle { shape, body_frame });
            }
            for shape in joints {
                let handle_frame = frame * Isometry3::from(Translation3::from(shape.handle_offset));
                articulations.push(Articulation {
                    shape,
                    handle_frame,
                    furniture_frame: frame,
                });
            }
        }
        Apartment {
            macro_id,
            micro_id,
            furniture,
            walls,
            receptacles,
            articulations,
            grid,
            doors_in_grid: Vec::new(),
        }
    }

    /// Rebuilds the navigation grid with the doors that `joints` (joint name → position, as an
    /// episode gives them) hold open standing in the way: an open fridge door reaches 0.8 m
    /// into the room from floor to top. (Open drawers hang above the base and stay out.)
    pub fn open_doors(&mut self, joints: &BTreeMap<String, f64>) {
        let doors: Vec<Rect> = self
            .articulations
            .iter()
            .filter(|a| a.shape.kind == super::Container::Fridge)
            .filter_map(|a| Some((a, *joints.get(&a.shape.joint)?)))
            .filter(|&(_, q)| q > DOOR_CLOSED)
            .map(|(a, q)| a.footprint(q))
            .collect();
        // The same doors give the same grid: building it is a fifth of a reset.
        if doors != self.doors_in_grid {
            self.grid = navigation_grid(&self.walls, &self.furniture, &doors);
            self.doors_in_grid = doors;
        }
    }

    /// The navigation grid with `extra` obstacles besides the doors it holds: for planning
    /// the base's way around what the grid leaves out, such as an open drawer (the base drives
    /// on under one; its torso and shoulder meet it).
    pub fn grid_with(&self, extra: &[Rect]) -> NavGrid {
        let obstacles: Vec<Rect> = self.doors_in_grid.iter().chain(extra).copied().collect();
        navigation_grid(&self.walls, &self.furniture, &obstacles)
    }

    /// Every receptacle and handle has navigable cells within [`REACH`] in the plane.
    pub fn all_reachable(&self) -> bool {
        let near = |p: Vector3<f64>| !self.grid.cells_within(p.x, p.y, REACH).is_empty();
        self.receptacles.iter().all(|r| near(r.surface_center()))
            && self
                .articulations
                .iter()
                .all(|a| near(a.handle_frame.translation.vector))
    }

    /// Where the robot starts when nothing else says: the navigable cell nearest the middle of
    /// the apartment, facing +x.
    pub fn default_robot_start(&self) -> crate::robot::BasePose {
        let middle = [WIDTH / 2.0, DEPTH / 2.0];
        let cell = self.grid.nearest_navigable(middle[0], middle[1]);
        let [x, y] = cell.map_or(middle, |c| self.grid.center(c));
        crate::robot::BasePose::new(x, y, 0.0)
    }

    /// The paper's evaluation start: a navigable cell (clear of everything for the base's
    /// radius) and a heading, both uniform, drawn from `seed`.
    pub fn random_robot_start(&self, seed: u64) -> crate::robot::BasePose {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let cells: Vec<_> = self.grid.navigable_cells().collect();
        let yaw = rng.random_range(-PI..PI);
        match cells.get(rng.random_range(0..cells.len().max(1))) {
            Some(&cell) => {
                let [x, y] = self.grid.center(cell);
                crate::robot::BasePose::new(x, y, yaw)
            }
            None => self.default_robot_start(),
        }
    }

    pub fn receptacle(&self, name: &str) -> Option<&Receptacle> {
        self.receptacles.iter().find(|r| r.name() == name)
    }

    pub fn articulation(&self, name: &str) -> Option<&Articulation> {
        self.articulations.iter().find(|a| a.shape.name == name)
    }

    /// The drawer or door that must be open to reach into receptacle `name`.
    pub fn container_of(&self, receptacle: &str) -> Option<&Articulation> {
        self.articulations.get(self.container_index(receptacle)?)
    }

    /// Index (into `articulations`) of the container of receptacle `name`.
    pub fn container_index(&self, receptacle: &str) -> Option<usize> {
        let name = self.receptacle(receptacle)?.shape.container.as_deref()?;
        self.articulations.iter().position(|a| a.shape.name == name)
    }

    pub fn placement(&self, kind: FurnitureKind) -> Option<&Placement> {
        self.furniture.iter().find(|p| p.kind == kind)
    }
}

/// Draws the small furniture: the sofa and TV stand near their layout's places, the tables and
/// the chair anywhere free. `None` when a piece found no free spot.
fn sample_furniture(
    layout: &MacroLayout,
    fixed: &[Placement],
    walls: &[Rect],
    micro_id: usize,
    rng: &mut ChaCha8Rng,
) -> Option<Vec<Placement>> {
    let mut placed: Vec<Placement> = fixed.to_vec();
    let mut blocked: Vec<Rect> = walls.to_vec();
    blocked.extend(fixed.iter().map(keep_out));
    let fits = |candidate: &Placement, placed: &[Placement], blocked: &[Rect], margin: f64| {
        let r = candidate.footprint();
        inside_walls(&r)
            && placed.iter().all(|p| !overlap(&r, &p.footprint(), margin))
            && blocked.iter().all(|b| !overlap(&r, b, 0.0))
    };
    // Micro variation 0 keeps the sofa and TV stand where the layout puts them.
    let nudge = if micro_id == 0 { 0.0 } else { 1.0 };
    for (kind, (x, y, yaw)) in [
        (FurnitureKind::Sofa, layout.sofa),
        (FurnitureKind::TvStand, layout.tv_stand),
    ] {
        let candidate = (0..50)
            .map(|_| {
                let along = nudge * rng.random_range(-0.6..0.6);
                let (s, c) = yaw.sin_cos();
                // Slide along the wall the piece backs onto (its local y axis).
                Placement::new(
                    kind,
                    x - s * along,
                    y + c * along,
                    yaw + nudge * rng.random_range(-0.1..0.1),
                )
            })
            .find(|p| fits(p, &placed, &blocked, 0.0))?;
        placed.push(candidate);
    }
    for kind in [
        FurnitureKind::Table1,
        FurnitureKind::Table2,
        FurnitureKind::Chair,
    ] {
        let candidate = (0..400)
            .map(|_| {
                Placement::new(
                    kind,
                    rng.random_range(0.5..WIDTH - 0.5),
                    rng.random_range(0.5..DEPTH - 0.5),
                    rng.random_range(-PI..PI),
                )
            })
            .find(|p| fits(p, &placed, &blocked, PASSAGE))?;
        placed.push(candidate);
    }
    Some(placed)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_copied_apartment_is_a_fresh_build_and_the_grid_follows_the_doors() {
        let built = Apartment::build(2, 7).unwrap();
        assert_eq!(format!("{built:?}"), format!("{:?}", Apartment::build(2, 7).unwrap()), "a build is deterministic");
        Apartment::new(2, 7).unwrap();
        let mut copied = Apartment::new(2, 7).unwrap();
        assert_eq!(format!("{copied:?}"), format!("{built:?}"));
        let closed = copied.grid.navigable_cells().count();
        let door = built.articulations.iter().find(|a| a.shape.kind == super::super::Container::Fridge).unwrap();
        copied.open_doors(&BTreeMap::from([(door.shape.joint.clone(), 1.5)]));
        assert!(copied.grid.navigable_cells().count() < closed, "the open door takes cells");
        copied.open_doors(&BTreeMap::new());
        assert_eq!(format!("{copied:?}"), format!("{built:?}"), "closed again, the grid is the closed one");
    }

    #[test]
    fn an_open_drawer_stands_out_of_its_counter_and_a_planning_grid_keeps_clear_of_it() {
        let apartment = Apartment::new(0, 0).unwrap();
        let drawer = apartment.articulations.iter().find(|a| a.shape.kind == super::super::Container::Drawer).unwrap();
        let (out, q) = (drawer.handle_frame.rotation * Vector3::x(), 0.45);
        let handle = drawer.handle_frame.translation.vector;
        let footprint = drawer.footprint(q);
        let at = |along: f64, across: f64| {
            let p = handle + out * along + drawer.handle_frame.rotation * Vector3::y() * across;
            footprint.distance(p.x, p.y)
        };
        assert_eq!(at(0.2, 0.0), 0.0, "the open drawer covers the floor in front of its closed handle");
        assert_eq!(at(0.44, 0.36), 0.0, "to its handle, across its width");
        assert!((at(0.55, 0.0) - 0.1).abs() < 1e-9, "and ends at the handle, 0.45 m out");
        assert!((at(0.2, 0.47) - 0.1).abs() < 1e-9, "0.74 m wide");
        let planning = apartment.grid_with(&[footprint]);
        let in_front = handle + out * 0.6;
        let cell = apartment.grid.cell_at(in_front.x, in_front.y).unwrap();
        assert!(apartment.grid.is_navigable(cell), "the environment's grid leaves the drawer out");
        assert!(!planning.is_navigable(cell), "a base there would stand within its radius of the drawer");
        assert!(planning.navigable_cells().count() < apartment.grid.navigable_cells().count());
    }

    #[test]
    fn overlap_of_rotated_rectangles() {
        let a = Rect {
            x: 0.0,
            y: 0.0,
            yaw: 0.0,
            half: [1.0, 0.5],
        };
        let b = Rect {
            x: 2.2,
            y: 0.0,
            yaw: 0.0,
            half: [1.0, 0.5],
        };
        assert!(!overlap(&a, &b, 0.0));
        assert!(overlap(&a, &b, 0.15));
        let turned = Rect {
            x: 1.6,
            y: 0.0,
            yaw: FRAC_PI_2,
            half: [1.0, 0.5],
        };
        assert!(
            !overlap(&a, &turned, 0.0),
            "turned, it is only 0.5 wide in x"
        );
        let diagonal = Rect {
            x: 1.5,
            y: 0.0,
            yaw: PI / 4.0,
            half: [0.5, 0.5],
        };
        assert!(
            overlap(&a, &diagonal, 0.0),
            "its corner reaches x = 1.5 − 0.707"
        );
    }
}
