//! `RearrangeEnv`: one environment in Gymnasium's terms. `reset(seed) -> obs`,
//! `step(action) -> (obs, reward, terminated, truncated, info)`, with termination (success or
//! failure) and truncation (the time limit) kept apart.

use std::path::{Path, PathBuf};

use nalgebra::Vector3;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::Deserialize;

use super::action::{Action, GripperMask};
use super::observation::{Observation, ObservationConfig, ObservationSpace};
use super::state::{Distances, EnvState};
use super::subtask::SubtaskConfig;
use super::TaskError;
use crate::episode::{Episode, read_episodes};
use crate::mujoco::Renderer;
use crate::robot::BasePose;
use crate::robot::base::wrap_angle;
use crate::scene::NavGrid;

/// Where a skill starts (the paper's stationary and mobile variants).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum InitialState {
    /// The navigable cell closest to the target.
    Stationary,
    /// A navigable cell within `start_radius` of the target.
    Mobile,
}

/// Noise on every start (hab-m3-facts.md): Gaussian, clipped.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct StartNoise {
    pub position_sigma: f64,
    pub position_clip: f64,
    pub yaw_sigma: f64,
    pub yaw_clip: f64,
    /// Per axis, on the end-effector's start (m).
    pub end_effector_sigma: f64,
    pub end_effector_clip: f64,
}

impl Default for StartNoise {
    fn default() -> StartNoise {
        StartNoise {
            position_sigma: 0.1,
            position_clip: 0.2,
            yaw_sigma: 0.25,
            yaw_clip: 0.5,
            end_effector_sigma: 0.025,
            end_effector_clip: 0.05,
        }
    }
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EnvConfig {
    /// The episode file the starts are drawn from.
    pub episodes: PathBuf,
    pub initial_state: InitialState,
    #[serde(default = "default_start_radius")]
    pub start_radius: f64,
    #[serde(default)]
    pub start_noise: StartNoise,
    #[serde(default = "default_max_steps")]
    pub max_steps: usize,
    /// Base velocity per unit of action (1.5 for manipulation skills).
    #[serde(default = "default_base_scale")]
    pub base_scale: f64,
    /// Which subtask, with its reward coefficients and thresholds (the paper's by default).
    pub subtask: SubtaskConfig,
    pub observation: ObservationConfig,
}

fn default_start_radius() -> f64 {
    2.0
}
fn default_max_steps() -> usize {
    200
}
fn default_base_scale() -> f64 {
    1.5
}

impl EnvConfig {
    pub fn from_file(path: &Path) -> Result<EnvConfig, TaskError> {
        let fail = |message: String| TaskError::Config { path: path.to_path_buf(), message };
        let text = std::fs::read_to_string(path).map_err(|e| fail(e.to_string()))?;
        toml::from_str(&text).map_err(|e| fail(e.message().to_string()))
    }
}

/// What `step` returns.
#[derive(Debug, Clone, PartialEq)]
pub struct StepResult {
    pub observation: Observation,
    pub reward: f64,
    /// The subtask ended: success or failure. PPO does not bootstrap past it.
    pub terminated: bool,
    /// The time limit cut the episode short. PPO bootstraps from the critic here.
    pub truncated: bool,
    pub info: StepInfo,
}

#[derive(Debug, Clone, PartialEq, Default)]
pub struct StepInfo {
    pub success: bool,
    pub failure: Option<&'static str>,
    /// Collision force of the step and accumulated since reset (N).
    pub force: f64,
    pub accumulated_force: f64,
    pub base_blocked: bool,
}

pub struct RearrangeEnv {
    config: EnvConfig,
    episodes: Vec<Episode>,
    rng: ChaCha8Rng,
    state: Option<EnvState>,
    renderer: Option<Renderer>,
    before: Distances,
    done: bool,
}

/// Draws from N(0, σ) clipped to ±clip (Box–Muller).
fn clipped_normal(rng: &mut ChaCha8Rng, sigma: f64, clip: f64) -> f64 {
    let (u, v): (f64, f64) = (rng.random_range(f64::EPSILON..1.0), rng.random());
    ((-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos() * sigma).clamp(-clip, clip)
}

/// How many starts to try before giving up on an episode's target.
const START_TRIES: usize = 20;

impl RearrangeEnv {
    pub fn new(config: EnvConfig) -> Result<RearrangeEnv, TaskError> {
        let episodes = read_episodes(&config.episodes)?;
        Ok(RearrangeEnv {
            config,
            episodes,
            rng: ChaCha8Rng::seed_from_u64(0),
            state: None,
            renderer: None,
            before: Distances::default(),
            done: true,
        })
    }

    pub fn observation_space(&self) -> ObservationSpace {
        self.config.observation.space()
    }

    pub fn state(&self) -> Option<&EnvState> {
        self.state.as_ref()
    }

    /// The simulation itself, for privileged controllers (the oracles) and hand-built tests.
    pub fn state_mut(&mut self) -> Option<&mut EnvState> {
        self.state.as_mut()
    }

    /// A start for the base near `goal`, per the config's initial-state distribution and
    /// noise, facing the goal; `None` when no navigable cell qualifies.
    fn sample_base(&mut self, grid: &NavGrid, goal: Vector3<f64>) -> Option<BasePose> {
        let cell = match self.config.initial_state {
            InitialState::Stationary => grid.nearest_navigable(goal.x, goal.y)?,
            InitialState::Mobile => {
                let cells = grid.cells_within(goal.x, goal.y, self.config.start_radius);
                *cells.get(self.rng.random_range(0..cells.len().max(1)))?
            }
        };
        let [cx, cy] = grid.center(cell);
        let noise = self.config.start_noise.clone();
        let (x, y) = (
            cx + clipped_normal(&mut self.rng, noise.position_sigma, noise.position_clip),
            cy + clipped_normal(&mut self.rng, noise.position_sigma, noise.position_clip),
        );
        let (x, y) = if crate::robot::Footprint::is_free(grid, x, y) { (x, y) } else { (cx, cy) };
        let facing = (goal.y - y).atan2(goal.x - x);
        let yaw = wrap_angle(facing + clipped_normal(&mut self.rng, noise.yaw_sigma, noise.yaw_clip));
        Some(BasePose::new(x, y, yaw))
    }

    /// Starts a new episode: an episode and one of its targets drawn from `seed` (or from the
    /// environment's stream), the robot placed by the initial-state distribution, collision-free.
    pub fn reset(&mut self, seed: Option<u64>) -> Result<Observation, TaskError> {
        if let Some(seed) = seed {
            self.rng = ChaCha8Rng::seed_from_u64(seed);
        }
        for _ in 0..START_TRIES {
            let episode = self.episodes[self.rng.random_range(0..self.episodes.len())].clone();
            let target = &episode.targets[self.rng.random_range(0..episode.targets.len())];
            let index = episode.objects.iter().position(|o| o.name == target.object).ok_or_else(|| {
                TaskError::State(format!("episode {} has no object {}", episode.episode_id, target.object))
            })?;
            let goal = self.config.subtask.goal(target);
            let apartment = crate::scene::Apartment::new(episode.scene.macro_id, episode.scene.micro_id).map_err(crate::episode::EpisodeError::from)?;
            let Some(base) = self.sample_base(&apartment.grid, goal) else { continue };
            let receptacle = self.config.subtask.receptacle(target).to_string();
            let mut state = EnvState::new(&episode, apartment, base, index, goal, &receptacle)?;
            let noise = &self.config.start_noise;
            let offset = Vector3::from_fn(|_, _| clipped_normal(&mut self.rng, noise.end_effector_sigma, noise.end_effector_clip));
            state.perturb_end_effector(offset)?;
            if self.config.subtask.starts_holding() {
                let ee = state.robot.end_effector(state.data())?;
                state.grasp.attach(index, &mut state.scene.data, &ee)?;
            }
            // A start must be collision-free: one still control step with no contact force.
            let still = Action::from_normalized(&[0.0; super::action::ACTION_DIM], 0.0)?;
            state.control_step(&still, GripperMask::NoRelease)?;
            if state.force > 0.0 {
                continue;
            }
            state.force = 0.0;
            state.accumulated_force = 0.0;
            state.steps = 0;
            self.renderer = if self.config.observation.needs_renderer() { Some(Renderer::new(&state.scene.model)?) } else { None };
            self.before = Distances::of(&state);
            let observation = self.config.observation.observe(&mut state, self.renderer.as_mut())?;
            self.state = Some(state);
            self.done = false;
            return Ok(observation);
        }
        Err(TaskError::State(format!("no collision-free start found in {START_TRIES} tries")))
    }

    /// Applies one action. A malformed action is an error and changes nothing, so the
    /// environment stays usable; stepping after the episode ended is an error too.
    pub fn step(&mut self, action: &[f32]) -> Result<StepResult, TaskError> {
        let action = Action::from_normalized(action, self.config.base_scale)?;
        if self.done {
            return Err(TaskError::State("no episode is running (it ended, or reset was never called): call reset".into()));
        }
        let state = self.state.as_mut().expect("reset made a state");
        let (reward, success, failure, events) = match state.control_step(&action, self.config.subtask.gripper_mask()) {
            Ok(events) => {
                let judgement = self.config.subtask.judge(&self.before, state, &events);
                (judgement.reward, judgement.success, judgement.failure, events)
            }
            // MuJoCo reset the state: the episode cannot go on, and learning goes on without it.
            Err(TaskError::Diverged(_)) => (0.0, false, Some("the simulation diverged"), Default::default()),
            Err(e) => return Err(e),
        };
        self.before = Distances::of(state);
        let terminated = success || failure.is_some();
        let truncated = !terminated && state.steps >= self.config.max_steps;
        self.done = terminated || truncated;
        let info = StepInfo {
            success,
            failure,
            force: state.force,
            accumulated_force: state.accumulated_force,
            base_blocked: events.base_blocked,
        };
        let observation = self.config.observation.observe(state, self.renderer.as_mut())?;
        Ok(StepResult { observation, reward, terminated, truncated, info })
    }
}
