//! Rollout storage: `steps × envs` transitions as flat arrays (time outer), and the advantages
//! and value targets computed from them by GAE.
//!
//! Time-limit truncation is not termination (the paper's "Other Implementation Details"): a
//! terminated step's value target stops at its reward, a truncated step's adds the discounted
//! critic value of the observation the episode was cut at.

use candle_core::{Device, Result, Tensor};

use super::act::{Decision, StepInputs};
use super::network::{ActorCritic, Inputs, action_width};
use crate::task::ActionSpace;

/// How one step ended its episode, if it did.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StepEnd {
    Running,
    /// Success or failure: nothing follows.
    Terminated,
    /// The time limit: the critic's value of the final observation stands in for what follows.
    Truncated,
}

/// The sizes of one rollout's observations.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RolloutShape {
    pub steps: usize,
    pub envs: usize,
    pub state_dim: usize,
    /// Values per depth observation (side² × sensors), 0 without depth.
    pub depth_len: usize,
    pub depth_side: usize,
    pub depth_sensors: usize,
    /// The previous-action input's width.
    pub action_width: usize,
    /// Values per stored action (the continuous dimension, or 1 for a discrete index).
    pub action_len: usize,
    pub hidden: usize,
}

impl RolloutShape {
    /// The rollout of `steps` × `envs` for `policy`'s observations and actions.
    pub fn of(policy: &ActorCritic, steps: usize, envs: usize) -> RolloutShape {
        let side = policy.observation_space.depth.first().map_or(0, |&(_, s)| s);
        let sensors = policy.observation_space.depth.len();
        RolloutShape {
            steps,
            envs,
            state_dim: policy.observation_space.state.iter().map(|(_, n)| n).sum(),
            depth_len: side * side * sensors,
            depth_side: side,
            depth_sensors: sensors,
            action_width: action_width(policy.action_space),
            action_len: match policy.action_space {
                ActionSpace::Continuous { dim } => dim,
                ActionSpace::Discrete { .. } => 1,
            },
            hidden: policy.hidden_size(),
        }
    }
}

pub struct Rollout {
    pub shape: RolloutShape,
    pub state: Vec<f32>,
    pub depth: Vec<f32>,
    pub previous_action: Vec<f32>,
    /// 0 where the step starts an episode (the GRU forgets there).
    pub masks: Vec<f32>,
    pub actions: Vec<f32>,
    pub log_probs: Vec<f32>,
    pub values: Vec<f32>,
    pub rewards: Vec<f32>,
    pub ends: Vec<StepEnd>,
    /// For truncated steps: the critic's value of the final observation.
    pub bootstrap_values: Vec<f32>,
    /// (envs, hidden): the GRU state before the first step.
    pub initial_hidden: Vec<f32>,
    /// (envs,): the critic's value of the observation after the last step.
    pub last_values: Vec<f32>,
}

impl Rollout {
    pub fn new(shape: RolloutShape) -> Rollout {
        let n = shape.steps * shape.envs;
        Rollout {
            shape,
            state: Vec::with_capacity(n * shape.state_dim),
            depth: Vec::with_capacity(n * shape.depth_len),
            previous_action: Vec::with_capacity(n * shape.action_width),
            masks: Vec::with_capacity(n),
            actions: Vec::with_capacity(n * shape.action_len),
            log_probs: Vec::with_capacity(n),
            values: Vec::with_capacity(n),
            rewards: Vec::with_capacity(n),
            ends: Vec::with_capacity(n),
            bootstrap_values: Vec::with_capacity(n),
            initial_hidden: Vec::new(),
            last_values: Vec::new(),
        }
    }

    /// Stores what the policy saw and decided at one step of every environment (the step's
    /// outcome, rewards and ends, comes after the environments have stepped).
    pub fn record(&mut self, inputs: &StepInputs, decision: &Decision) {
        self.state.extend_from_slice(&inputs.state);
        self.depth.extend_from_slice(&inputs.depth);
        self.previous_action.extend_from_slice(&inputs.previous_action);
        self.masks.extend_from_slice(&inputs.masks);
        self.actions.extend(decision.actions.iter().flatten());
        self.log_probs.extend_from_slice(&decision.log_probs);
        self.values.extend_from_slice(&decision.values);
    }

    pub fn clear(&mut self) {
        for v in [&mut self.state, &mut self.depth, &mut self.previous_action, &mut self.masks, &mut self.actions, &mut self.log_probs, &mut self.values, &mut self.rewards, &mut self.bootstrap_values] {
            v.clear();
        }
        self.ends.clear();
    }

    /// GAE(γ, λ): per step the advantage and the value target (advantage + value).
    pub fn advantages(&self, gamma: f32, lambda: f32) -> (Vec<f32>, Vec<f32>) {
        let RolloutShape { steps, envs, .. } = self.shape;
        let mut advantages = vec![0.0f32; steps * envs];
        for env in 0..envs {
            let mut running = 0.0f32;
            for t in (0..steps).rev() {
                let i = t * envs + env;
                let (reward, next_value, continues) = match self.ends[i] {
                    StepEnd::Terminated => (self.rewards[i], 0.0, 0.0),
                    StepEnd::Truncated => (self.rewards[i] + gamma * self.bootstrap_values[i], 0.0, 0.0),
                    StepEnd::Running => {
                        let next = if t + 1 == steps { self.last_values[env] } else { self.values[i + envs] };
                        (self.rewards[i], next, 1.0)
                    }
                };
                let delta = reward + gamma * next_value - self.values[i];
                running = delta + gamma * lambda * continues * running;
                advantages[i] = running;
            }
        }
        let targets = advantages.iter().zip(&self.values).map(|(a, v)| a + v).collect();
        (advantages, targets)
    }

    /// The network inputs of the given environments' whole sequences, time outer.
    pub fn inputs_of(&self, envs: &[usize]) -> Result<Inputs> {
        let s = self.shape;
        let rows: Vec<usize> = (0..s.steps).flat_map(|t| envs.iter().map(move |&e| t * s.envs + e)).collect();
        let n = rows.len();
        let state = Tensor::from_vec(gather(&self.state, &rows, s.state_dim), (n, s.state_dim), &Device::Cpu)?;
        let previous_action = Tensor::from_vec(gather(&self.previous_action, &rows, s.action_width), (n, s.action_width), &Device::Cpu)?;
        let depth = if s.depth_len > 0 {
            Some(Tensor::from_vec(gather(&self.depth, &rows, s.depth_len), (n, s.depth_side, s.depth_side, s.depth_sensors), &Device::Cpu)?)
        } else {
            None
        };
        Ok(Inputs { state, depth, previous_action })
    }
}

/// The rows `rows` of a flat (rows, width) array.
pub fn gather(values: &[f32], rows: &[usize], width: usize) -> Vec<f32> {
    let mut out = Vec::with_capacity(rows.len() * width);
    for &r in rows {
        out.extend_from_slice(&values[r * width..(r + 1) * width]);
    }
    out
}
