//! The episode generator, per task as the paper's appendix describes, with stable placement:
//! an object is sampled on its receptacle's surface (clear of the others there, and within the
//! arm's reach of a navigable cell), then the whole scene is simulated for a second; objects
//! that moved, toppled or penetrate are sampled again, until all rest. Goals are checked the
//! same way, with the targets put at their goals among the clutter.

use std::collections::BTreeMap;
use std::sync::{Arc, OnceLock};

use nalgebra::{Point3, UnitQuaternion, Vector3};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

use super::split::{Split, Task};
use super::{Episode, EpisodeError, FORMAT, PlacedObject, SceneId, Target, VERSION};
use crate::mujoco::{Data, Model};
use crate::robot::{BasePose, Robot, RobotModel};
use crate::scene::Apartment;
use crate::scene::objects::{CATALOG, ObjectKind};

/// The receptacles that are open to the room.
pub const OPEN_RECEPTACLES: [&str; 7] = ["chair", "table1", "table2", "tv_stand", "counter_left", "counter_right", "sofa"];
pub const DRAWERS: [&str; 3] = ["drawer_left", "drawer_middle", "drawer_right"];
const COUNTERS: [&str; 2] = ["counter_left", "counter_right"];
const TABLES: [&str; 2] = ["table1", "table2"];
const MIDDLE_SHELF: &str = "fridge_middle_shelf";
const TOP_SHELF: &str = "fridge_top_shelf";
/// The open receptacles and the fridge's top shelf: where PrepareGroceries and SetTable put
/// most of their clutter.
const OPEN_AND_TOP_SHELF: [&str; 8] = ["chair", "table1", "table2", "tv_stand", "counter_left", "counter_right", "sofa", TOP_SHELF];

/// The fridge door's position when "fully open", rad (its upper limit).
pub const FRIDGE_FULLY_OPEN: f64 = 2.356;

/// Simulated time for an object to prove it rests (120 steps = 1 s).
const SETTLE_STEPS: usize = 120;
/// An object at rest moves less than this in the settling second (m)…
pub const MAX_SETTLE_MOVE: f64 = 0.01;
/// …turns less than this (rad)…
const MAX_SETTLE_TURN: f64 = 0.17;
/// …and penetrates nothing deeper than this (m).
const MAX_PENETRATION: f64 = 0.005;
/// A placement is reachable when a navigable cell lies this close in the plane (m): the
/// Fetch's arm reaches about 1 m from its base's centre.
pub const ARM_REACH: f64 = 1.0;
/// Gap kept between the footprints of objects on one receptacle (m).
const OBJECT_GAP: f64 = 0.01;
/// Objects are put this far above their surface and dropped.
const DROP: f64 = 0.002;
const SAMPLE_TRIES: usize = 60;
const SETTLE_ROUNDS: usize = 8;
const EPISODE_TRIES: usize = 10;

/// The clutter and target objects (the bowl and the apple are SetTable's targets).
fn groceries() -> &'static [ObjectKind] {
    &CATALOG[..8]
}

/// How often each receptacle's placements were sampled and rejected.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct GenerationStats {
    /// receptacle → (placements simulated, placements rejected after settling).
    pub receptacles: BTreeMap<String, (usize, usize)>,
    /// Placements refused before simulation (no room, or out of reach), per receptacle.
    pub refused: BTreeMap<String, usize>,
    pub settle_rounds: usize,
    /// Settling runs in which the simulation diverged (the episode was drawn again).
    pub diverged: usize,
}

impl GenerationStats {
    pub fn merge(&mut self, other: &GenerationStats) {
        for (name, (sampled, rejected)) in &other.receptacles {
            let entry = self.receptacles.entry(name.clone()).or_default();
            entry.0 += sampled;
            entry.1 += rejected;
        }
        for (name, refused) in &other.refused {
            *self.refused.entry(name.clone()).or_default() += refused;
        }
        self.settle_rounds += other.settle_rounds;
        self.diverged += other.diverged;
    }
}

/// What the plan asks for one object.
#[derive(Debug, Clone)]
struct ObjectPlan {
    kind: &'static ObjectKind,
    receptacle: String,
    goal_receptacle: Option<String>,
    /// For clutter: the receptacles it may go to instead, when its own has no room for it.
    alternatives: &'static [&'static str],
}

/// Which placement of the objects is being made.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Phase {
    Start,
    Goal,
}

impl ObjectPlan {
    fn target(kind: &'static ObjectKind, start: &str, goal: &str) -> ObjectPlan {
        ObjectPlan { kind, receptacle: start.into(), goal_receptacle: Some(goal.into()), alternatives: &[] }
    }

    /// The receptacle of this phase (a clutter object's goal is where it starts).
    fn receptacle(&self, phase: Phase) -> &str {
        match (phase, &self.goal_receptacle) {
            (Phase::Goal, Some(goal)) => goal,
            _ => &self.receptacle,
        }
    }
}

fn pick<'a>(rng: &mut ChaCha8Rng, choices: &[&'a str]) -> &'a str {
    choices[rng.random_range(0..choices.len())]
}

fn pick_other<'a>(rng: &mut ChaCha8Rng, choices: &[&'a str], not: &str) -> &'a str {
    let others: Vec<&str> = choices.iter().copied().filter(|c| *c != not).collect();
    pick(rng, &others)
}

/// The objects of one episode and the articulations' initial state, as the appendix says.
fn plan(task: Task, rng: &mut ChaCha8Rng) -> (Vec<ObjectPlan>, BTreeMap<String, f64>) {
    let grocery = |rng: &mut ChaCha8Rng| &groceries()[rng.random_range(0..groceries().len())];
    let mut objects = Vec::new();
    let clutter = |rng: &mut ChaCha8Rng, objects: &mut Vec<ObjectPlan>, receptacles: &'static [&'static str], count: usize| {
        for _ in 0..count {
            let receptacle = pick(rng, receptacles).to_string();
            objects.push(ObjectPlan { kind: grocery(rng), receptacle, goal_receptacle: None, alternatives: receptacles });
        }
    };
    let mut articulations: BTreeMap<String, f64> = DRAWERS.iter().map(|d| (d.to_string(), 0.0)).collect();
    articulations.insert("fridge_door".into(), 0.0);
    match task {
        Task::TidyHouse => {
            for _ in 0..5 {
                let start = pick(rng, &OPEN_RECEPTACLES);
                let goal = pick_other(rng, &OPEN_RECEPTACLES, start).to_string();
                objects.push(ObjectPlan::target(grocery(rng), start, &goal));
            }
            clutter(rng, &mut objects, &OPEN_RECEPTACLES, 20);
        }
        Task::PrepareGroceries => {
            for _ in 0..2 {
                let goal = pick(rng, &COUNTERS).to_string();
                objects.push(ObjectPlan::target(grocery(rng), MIDDLE_SHELF, &goal));
            }
            let start = pick(rng, &COUNTERS);
            objects.push(ObjectPlan::target(grocery(rng), start, MIDDLE_SHELF));
            clutter(rng, &mut objects, &OPEN_AND_TOP_SHELF, 21);
            clutter(rng, &mut objects, &[MIDDLE_SHELF], 1);
            articulations.insert("fridge_door".into(), FRIDGE_FULLY_OPEN);
        }
        Task::SetTable => {
            let bowl = ObjectKind::by_id("024_bowl").expect("the catalog has the bowl");
            let apple = ObjectKind::by_id("013_apple").expect("the catalog has the apple");
            let drawer = pick(rng, &DRAWERS);
            let (bowl_goal, apple_goal) = (pick(rng, &TABLES), pick(rng, &TABLES));
            objects.push(ObjectPlan::target(bowl, drawer, bowl_goal));
            objects.push(ObjectPlan::target(apple, MIDDLE_SHELF, apple_goal));
            clutter(rng, &mut objects, &OPEN_AND_TOP_SHELF, 21);
            clutter(rng, &mut objects, &[MIDDLE_SHELF], 1);
        }
    }
    (objects, articulations)
}

/// A pose on a receptacle.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Pose {
    position: [f64; 3],
    quaternion: [f64; 4],
}

/// Room that an object takes on a receptacle.
#[derive(Debug, Clone)]
struct Occupied {
    receptacle: String,
    x: f64,
    y: f64,
    radius: f64,
}

/// A pose for `kind` on `receptacle`, clear of `occupied` and within reach; `None` when the
/// receptacle is too small or too low for it, or no try found room.
fn sample_pose(apartment: &Apartment, receptacle: &str, kind: &ObjectKind, occupied: &[Occupied], rng: &mut ChaCha8Rng) -> Option<Pose> {
    let r = apartment.receptacle(receptacle)?;
    let half = r.shape.half_extents;
    if kind.height() > 2.0 * half.z {
        return None;
    }
    let radius = kind.footprint_radius();
    for _ in 0..SAMPLE_TRIES {
        let mut span = |h: f64| if h > radius { rng.random_range(-(h - radius)..(h - radius)) } else { 0.0 };
        let (dx, dy) = (span(half.x), span(half.y));
        let local = Point3::new(r.shape.center.x + dx, r.shape.center.y + dy, r.shape.center.z - half.z + kind.rest_height() + DROP);
        let world = r.body_frame * local;
        let clear = occupied.iter().filter(|o| o.receptacle == receptacle).all(|o| (o.x - world.x).hypot(o.y - world.y) >= o.radius + radius + OBJECT_GAP);
        if !clear || apartment.grid.cells_within(world.x, world.y, ARM_REACH).is_empty() {
            continue;
        }
        let yaw = rng.random_range(-std::f64::consts::PI..std::f64::consts::PI);
        let q = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw).into_inner();
        return Some(Pose { position: [world.x, world.y, world.z], quaternion: [q.w, q.i, q.j, q.k] });
    }
    None
}

fn footprint(receptacle: &str, kind: &ObjectKind, pose: &Pose) -> Occupied {
    Occupied { receptacle: receptacle.to_string(), x: pose.position[0], y: pose.position[1], radius: kind.footprint_radius() }
}

fn robot_model() -> Result<&'static RobotModel, EpisodeError> {
    static FETCH: OnceLock<Result<RobotModel, String>> = OnceLock::new();
    FETCH
        .get_or_init(|| RobotModel::fetch().map_err(|e| e.to_string()))
        .as_ref()
        .map_err(|e| EpisodeError::Generation(e.clone()))
}

/// One object in a settling run.
struct Body<'a> {
    name: String,
    kind: &'a ObjectKind,
    pose: Pose,
}

/// Where each body came to rest, and whether it rests.
struct Settled {
    pose: Pose,
    rests: bool,
}

/// A compiled episode scene at its initial state: the apartment, the objects, the
/// articulations set, and the robot at rest where it was asked for.
pub struct EpisodeScene {
    pub model: Arc<Model>,
    pub data: Data,
    pub robot: Option<Robot>,
    /// Body id of each object, in the episode's order.
    pub object_bodies: Vec<usize>,
}

fn build_scene(
    apartment: &Apartment,
    bodies: &[Body],
    articulations: &BTreeMap<String, f64>,
    robot_at: Option<BasePose>,
) -> Result<EpisodeScene, EpisodeError> {
    let robot_model = match robot_at {
        Some(base) => Some((robot_model()?, base)),
        None => None,
    };
    let elements = bodies.iter().map(|b| b.kind.body(&b.name, b.pose.position, b.pose.quaternion)).collect();
    let xml = apartment.mjcf(robot_model, elements)?;
    let model = Arc::new(Model::from_xml_string(&xml)?);
    let robot = robot_model.map(|(r, _)| Robot::bind(&model, r)).transpose()?;
    let mut data = Data::new(&model)?;
    if let Some(robot) = &robot {
        robot.reset_to_rest(&mut data)?;
    }
    for (joint, &value) in articulations {
        let address = model.joint_qpos_address(model.joint_id(joint)?)?;
        data.qpos_mut()[address] = value;
    }
    data.forward()?;
    let object_bodies = bodies.iter().map(|b| model.body_id(&b.name)).collect::<Result<_, _>>()?;
    Ok(EpisodeScene { model, data, robot, object_bodies })
}

impl Episode {
    /// The episode's scene, compiled, at its initial state, with the robot at rest at `robot_at`
    /// (or without it).
    pub fn load_scene(&self, robot_at: Option<BasePose>) -> Result<EpisodeScene, EpisodeError> {
        self.load_scene_in(&Apartment::new(self.scene.macro_id, self.scene.micro_id)?, robot_at)
    }

    /// Like [`Episode::load_scene`], in `apartment` (which must be the episode's scene), for a
    /// caller that already built it.
    pub fn load_scene_in(&self, apartment: &Apartment, robot_at: Option<BasePose>) -> Result<EpisodeScene, EpisodeError> {
        let bodies: Vec<Body> = self
            .objects
            .iter()
            .map(|o| {
                let kind = ObjectKind::by_id(&o.ycb_id).ok_or_else(|| EpisodeError::Generation(format!("episode {} names unknown object {}", self.episode_id, o.ycb_id)))?;
                Ok(Body { name: o.name.clone(), kind, pose: Pose { position: o.position, quaternion: o.quaternion } })
            })
            .collect::<Result<_, EpisodeError>>()?;
        build_scene(apartment, &bodies, &self.articulations, robot_at)
    }

    /// How far (m) each object moves in `steps` physics steps from the episode's initial
    /// state, with no robot: a check that the episode starts at rest.
    pub fn drift(&self, steps: usize) -> Result<Vec<f64>, EpisodeError> {
        let EpisodeScene { mut data, object_bodies, .. } = self.load_scene(None)?;
        let start: Vec<_> = object_bodies.iter().map(|&b| data.body_pose(b)).collect::<Result<_, _>>()?;
        for _ in 0..steps {
            data.step()?;
        }
        object_bodies
            .iter()
            .zip(&start)
            .map(|(&b, s)| Ok((data.body_pose(b)?.translation.vector - s.translation.vector).norm()))
            .collect()
    }
}

/// Simulates the bodies for a second and reports where each came to rest; `None` when the
/// simulation diverged (MuJoCo reset it), which condemns the whole placement. The robot is not
/// there: an episode does not say where it stands, and its arm could reach over a table.
fn settle(apartment: &Apartment, bodies: &[Body], articulations: &BTreeMap<String, f64>) -> Result<Option<Vec<Settled>>, EpisodeError> {
    let EpisodeScene { mut data, object_bodies, .. } = build_scene(apartment, bodies, articulations, None)?;
    let start: Vec<_> = object_bodies.iter().map(|&b| data.body_pose(b)).collect::<Result<_, _>>()?;
    for _ in 0..SETTLE_STEPS {
        if data.step()?.reset_the_state() {
            return Ok(None);
        }
    }
    let mut penetrating = vec![false; bodies.len()];
    for contact in data.contacts().filter(|c| c.distance < -MAX_PENETRATION) {
        for (i, &b) in object_bodies.iter().enumerate() {
            if contact.body1 == b || contact.body2 == b {
                penetrating[i] = true;
            }
        }
    }
    let settled = object_bodies
        .iter()
        .enumerate()
        .map(|(i, &b)| {
            let end = data.body_pose(b)?;
            let moved = (end.translation.vector - start[i].translation.vector).norm();
            let turned = end.rotation.angle_to(&start[i].rotation);
            let t = end.translation.vector;
            let q = end.rotation.into_inner();
            Ok(Settled {
                pose: Pose { position: [t.x, t.y, t.z], quaternion: [q.w, q.i, q.j, q.k] },
                rests: moved < MAX_SETTLE_MOVE && turned < MAX_SETTLE_TURN && !penetrating[i],
            })
        })
        .collect::<Result<_, EpisodeError>>()?;
    Ok(Some(settled))
}

/// Samples poses for every object in `todo` on its receptacle of `phase`, clear of `occupied`
/// (which grows with each placement). A clutter object whose receptacle has no room for it goes
/// to another of its alternatives; a target whose receptacle has none fails the placement.
#[allow(clippy::too_many_arguments)]
fn place(
    apartment: &Apartment,
    plans: &mut [ObjectPlan],
    todo: &[usize],
    phase: Phase,
    occupied: &mut Vec<Occupied>,
    poses: &mut [Option<Pose>],
    stats: &mut GenerationStats,
    rng: &mut ChaCha8Rng,
) -> bool {
    for &i in todo {
        let mut candidates = vec![plans[i].receptacle(phase).to_string()];
        if phase == Phase::Start {
            let mut others: Vec<String> = plans[i].alternatives.iter().map(|r| r.to_string()).filter(|r| *r != candidates[0]).collect();
            while !others.is_empty() {
                candidates.push(others.swap_remove(rng.random_range(0..others.len())));
            }
        }
        let placed = candidates.into_iter().find_map(|receptacle| {
            let pose = sample_pose(apartment, &receptacle, plans[i].kind, occupied, rng);
            if pose.is_none() {
                *stats.refused.entry(receptacle.clone()).or_default() += 1;
            }
            pose.map(|p| (receptacle, p))
        });
        let Some((receptacle, pose)) = placed else { return false };
        if phase == Phase::Start {
            plans[i].receptacle = receptacle.clone();
        }
        occupied.push(footprint(&receptacle, plans[i].kind, &pose));
        poses[i] = Some(pose);
    }
    true
}

/// Places and settles the objects `movable` on their receptacles of `phase` (the others stay
/// where `poses` has them) until all rest; returns the settled poses of all, or `None` when it
/// did not converge.
#[allow(clippy::too_many_arguments)]
fn place_and_settle(
    apartment: &Apartment,
    plans: &mut [ObjectPlan],
    movable: &[usize],
    phase: Phase,
    mut occupied: Vec<Occupied>,
    poses: &mut [Option<Pose>],
    articulations: &BTreeMap<String, f64>,
    stats: &mut GenerationStats,
    rng: &mut ChaCha8Rng,
) -> Result<Option<Vec<Pose>>, EpisodeError> {
    let mut todo = movable.to_vec();
    for _ in 0..SETTLE_ROUNDS {
        if !place(apartment, plans, &todo, phase, &mut occupied, poses, stats, rng) {
            return Ok(None);
        }
        let bodies: Vec<Body> = poses
            .iter()
            .enumerate()
            .map(|(i, p)| Body { name: format!("obj{i:02}"), kind: plans[i].kind, pose: p.expect("every object placed") })
            .collect();
        stats.settle_rounds += 1;
        let Some(settled) = settle(apartment, &bodies, articulations)? else {
            stats.diverged += 1;
            return Ok(None);
        };
        for &i in &todo {
            stats.receptacles.entry(plans[i].receptacle(phase).to_string()).or_default().0 += 1;
        }
        todo = movable.iter().copied().filter(|&i| !settled[i].rests).collect();
        for &i in &todo {
            let receptacle = plans[i].receptacle(phase).to_string();
            stats.receptacles.entry(receptacle.clone()).or_default().1 += 1;
            let p = poses[i].expect("placed");
            occupied.retain(|o| !(o.receptacle == receptacle && o.x == p.position[0] && o.y == p.position[1]));
        }
        if todo.is_empty() {
            return Ok(Some(settled.into_iter().map(|s| s.pose).collect()));
        }
        // The next round samples the restless ones again and simulates everything afresh from
        // the sampled poses, so a neighbour they disturbed is judged undisturbed.
    }
    Ok(None)
}

/// Episode `index` of (task, split) in `scene`, drawn from `seed`.
pub fn generate_episode(task: Task, split: Split, index: usize, scene: SceneId, seed: u64) -> Result<(Episode, GenerationStats), EpisodeError> {
    let apartment = Apartment::new(scene.macro_id, scene.micro_id)?;
    let mut stats = GenerationStats::default();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    for _ in 0..EPISODE_TRIES {
        if let Some(episode) = try_episode(task, split, index, scene, seed, &apartment, &mut stats, &mut rng)? {
            return Ok((episode, stats));
        }
    }
    Err(EpisodeError::Generation(format!(
        "episode {index} of {} {} in scene ({}, {}): no stable placement in {EPISODE_TRIES} tries",
        task.name(), split.name(), scene.macro_id, scene.micro_id
    )))
}

#[allow(clippy::too_many_arguments)]
fn try_episode(
    task: Task,
    split: Split,
    index: usize,
    scene: SceneId,
    seed: u64,
    apartment: &Apartment,
    stats: &mut GenerationStats,
    rng: &mut ChaCha8Rng,
) -> Result<Option<Episode>, EpisodeError> {
    let (mut plans, articulations) = plan(task, rng);
    let n = plans.len();
    let all: Vec<usize> = (0..n).collect();
    let mut poses = vec![None; n];
    let Some(starts) = place_and_settle(apartment, &mut plans, &all, Phase::Start, Vec::new(), &mut poses, &articulations, stats, rng)? else {
        return Ok(None);
    };

    // Goals: each target at its goal among the settled clutter, clear of every object's start
    // (targets are moved one after another, so another target may still stand there) and of
    // the other goals.
    let targets: Vec<usize> = (0..n).filter(|&i| plans[i].goal_receptacle.is_some()).collect();
    let occupied: Vec<Occupied> = (0..n).map(|i| footprint(&plans[i].receptacle, plans[i].kind, &starts[i])).collect();
    let mut goal_poses: Vec<Option<Pose>> = starts.iter().copied().map(Some).collect();
    let Some(goals) = place_and_settle(apartment, &mut plans, &targets, Phase::Goal, occupied, &mut goal_poses, &articulations, stats, rng)? else {
        return Ok(None);
    };

    let name = |i: usize| format!("obj{i:02}");
    let objects = (0..n)
        .map(|i| PlacedObject {
            name: name(i),
            ycb_id: plans[i].kind.id.to_string(),
            receptacle: plans[i].receptacle.clone(),
            position: starts[i].position,
            quaternion: starts[i].quaternion,
        })
        .collect();
    let targets = targets
        .iter()
        .map(|&i| Target {
            object: name(i),
            start: starts[i].position,
            start_receptacle: plans[i].receptacle.clone(),
            goal: goals[i].position,
            goal_quaternion: goals[i].quaternion,
            goal_receptacle: plans[i].receptacle(Phase::Goal).to_string(),
        })
        .collect();
    Ok(Some(Episode {
        format: FORMAT.into(),
        version: VERSION,
        task,
        split,
        episode_id: index,
        seed,
        scene,
        objects,
        targets,
        articulations,
    }))
}
