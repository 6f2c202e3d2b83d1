//! Navigate(s), with the paper's two rewards (Section 4.2, Eqs. 1 and 2):
//!
//! point goal:  r_t = −Δ_geo(g) − λ_ang Δ_ang·I[d_geo ≤ D̃] + λ_succ I_succ − r_slack
//! region goal: r_t = −Δ_geo({g}) + λ_succ I_succ − min(λ_col C_t, 0.2) − r_slack
//!
//! The goal is where the next manipulation skill starts: a region (the mobile skills' start
//! candidates: cells within 0.8 m of an object on an open receptacle, or a box in front of the
//! fridge or the drawer) or one point of it (where the stationary skill would start). Success
//! needs the stop action, within the distance and angle thresholds. Both rewards are one
//! formula here: the point-goal ablation with a collision penalty is a config.

use serde::Deserialize;

use super::state::{Distances, EnvState, StepEvents};
use super::subtask::{End, Failure, FailureKind, Verdict};
use nalgebra::Vector3;

use crate::scene::{Apartment, Container, Cell, DistanceField, NavGrid};

/// Which navigation goal.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum GoalKind {
    Point,
    Region,
}

/// Which end of a target the skill works at: one (for navigation: s0 before Pick or Open, s*
/// before Place), or either, drawn per episode. Configs write `"start"`, `"goal"` or `"either"`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(from = "TowardsName")]
pub enum Towards {
    To(End),
    Either,
}

/// How a config names a [`Towards`].
#[derive(Deserialize)]
#[serde(rename_all = "snake_case")]
enum TowardsName {
    Start,
    Goal,
    Either,
}

impl From<TowardsName> for Towards {
    fn from(name: TowardsName) -> Towards {
        match name {
            TowardsName::Start => Towards::To(End::Start),
            TowardsName::Goal => Towards::To(End::Goal),
            TowardsName::Either => Towards::Either,
        }
    }
}

/// Navigate's goal, coefficients and thresholds. The defaults are the region goal's; the
/// point-goal configs set the rest (see `configs/skills/navigate_point.toml`).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct NavigateConfig {
    pub goal: GoalKind,
    pub towards: Towards,
    /// Start holding the target when the goal is its s*, as the chain's Navigate before Place
    /// does (and the reference implementation's navigation training, whose place goals are half
    /// of its starts, as `towards = "either"` draws them here).
    pub hold_towards_goal: bool,
    /// Open receptacles: the region is the navigable cells within this distance (m).
    pub region_radius: f64,
    /// Success: within this geodesic distance (m) and angle (rad) of the goal, stop called.
    pub success_distance: f64,
    pub success_angle: f64,
    pub success_bonus: f64,
    /// λ_ang, and D̃: the angular term counts within this geodesic distance.
    pub angle_coefficient: f64,
    pub angle_radius: f64,
    /// λ_col and the cap of the collision penalty.
    pub collision_coefficient: f64,
    pub max_collision_penalty: f64,
    pub slack: f64,
}

impl Default for NavigateConfig {
    fn default() -> NavigateConfig {
        NavigateConfig {
            goal: GoalKind::Region,
            towards: Towards::Either,
            hold_towards_goal: true,
            region_radius: 0.8,
            success_distance: 0.1,
            success_angle: 0.25,
            success_bonus: 2.5,
            angle_coefficient: 0.0,
            angle_radius: 0.9,
            collision_coefficient: 0.001,
            max_collision_penalty: 0.2,
            slack: 0.002,
        }
    }
}

/// How far beyond the nearest cell's distance the region of a target out of `region_radius`'s
/// reach extends (m).
pub const REGION_SLACK: f64 = 0.1;

/// The region in front of the fridge (its frame) and of a drawer (its handle's frame) that the
/// mobile skills start from (hab-m3-facts.md).
pub const FRIDGE_REGION: [[f64; 2]; 2] = [[1.0, -0.5], [1.8, 0.5]];
pub const DRAWER_REGION: [[f64; 2]; 2] = [[0.30, -0.35], [0.45, 0.35]];

/// The navigable cells the skill at `receptacle` (around `target`) may start from: inside the
/// box in front of its container, or within `radius` of the target on an open receptacle. A
/// target farther than `radius` from every cell (at the back of the counter or of the sofa's
/// seat) has the cells within [`REGION_SLACK`] of the nearest's distance as its region instead:
/// the arm reaches it from there, and a region left empty would leave navigation without a goal.
pub fn region_cells(apartment: &Apartment, receptacle: &str, target: [f64; 2], radius: f64) -> Vec<Cell> {
    let grid = &apartment.grid;
    let Some(container) = apartment.container_of(receptacle) else {
        let cells = grid.cells_within(target[0], target[1], radius);
        if !cells.is_empty() {
            return cells;
        }
        let Some(nearest) = grid.nearest_navigable(target[0], target[1]) else { return cells };
        let [x, y] = grid.center(nearest);
        return grid.cells_within(target[0], target[1], (x - target[0]).hypot(y - target[1]) + REGION_SLACK);
    };
    let [min, max] = match container.shape.kind {
        Container::Fridge => FRIDGE_REGION,
        Container::Drawer => DRAWER_REGION,
    };
    grid.cells_in_box(&container.region_frame(), min, max)
}

/// One point of the region: the cell nearest the target (open receptacles) or nearest the
/// box's middle (containers), where a stationary skill would start.
pub fn point_cell(grid: &NavGrid, region: &[Cell], target: [f64; 2], container: bool) -> Option<Cell> {
    let aim = if container {
        let n = region.len().max(1) as f64;
        let (sx, sy) = region.iter().map(|c| grid.center(*c)).fold((0.0, 0.0), |(x, y), [cx, cy]| (x + cx, y + cy));
        [sx / n, sy / n]
    } else {
        target
    };
    region.iter().copied().min_by(|a, b| {
        let d = |c: &Cell| {
            let [x, y] = grid.center(*c);
            (x - aim[0]).hypot(y - aim[1])
        };
        d(a).total_cmp(&d(b))
    })
}

/// Navigation's goal for a target at `goal` on `receptacle`: its region's cells, or the one cell
/// of a point goal, as a geodesic field; `None` when no cell qualifies.
pub fn goal_field(config: &NavigateConfig, apartment: &Apartment, receptacle: &str, goal: Vector3<f64>) -> Option<DistanceField> {
    let region = region_cells(apartment, receptacle, [goal.x, goal.y], config.region_radius);
    let cells = match config.goal {
        GoalKind::Region => region,
        GoalKind::Point => {
            let container = apartment.container_of(receptacle).is_some();
            vec![point_cell(&apartment.grid, &region, [goal.x, goal.y], container)?]
        }
    };
    (!cells.is_empty()).then(|| apartment.grid.distances_from(&cells))
}

pub fn at_goal(config: &NavigateConfig, d: &Distances) -> bool {
    d.geodesic <= config.success_distance && d.angle <= config.success_angle
}

/// Why a navigation episode failed: only the stop action called away from the goal.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct StoppedAway;

impl From<StoppedAway> for Failure {
    fn from(_: StoppedAway) -> Failure {
        Failure { reason: "stopped away from the goal", kind: FailureKind::StoppedAway }
    }
}

/// Success (stop called at the goal) and failure (stop called anywhere else) after the step
/// from `_before` to `s`.
pub fn evaluate(config: &NavigateConfig, _before: &Distances, s: &EnvState, events: &StepEvents) -> Verdict<StoppedAway> {
    let success = events.stopped && at_goal(config, &Distances::of(s));
    Verdict { success, failure: (events.stopped && !success).then_some(StoppedAway) }
}

/// The reward of the step from `before` to `s`, whose `verdict` [`evaluate`] gave.
pub fn reward(config: &NavigateConfig, before: &Distances, s: &EnvState, _events: &StepEvents, verdict: &Verdict<StoppedAway>) -> f64 {
    let now = Distances::of(s);
    // Off the grid's field (never, for a base the grid moves), count no progress.
    let progress = if now.geodesic.is_finite() && before.geodesic.is_finite() { before.geodesic - now.geodesic } else { 0.0 };
    let mut r = progress;
    if now.geodesic <= config.angle_radius && before.angle.is_finite() {
        r -= config.angle_coefficient * (now.angle - before.angle);
    }
    if verdict.success {
        r += config.success_bonus;
    }
    r -= s.force.penalty(config.collision_coefficient, config.max_collision_penalty);
    r - config.slack
}
