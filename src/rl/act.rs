//! Acting with a recurrent policy in N environments at once: the GRU state, the previous action
//! and the episode-start masks carried from step to step, and the observations laid out as the
//! network reads them. Shared by training's rollouts, its evaluations, and the chaining runner.

use candle_core::{Device, Result, Tensor};
use rand_chacha::ChaCha8Rng;

use super::distribution::{log_prob_and_entropy, mode, sample};
use super::network::{ActorCritic, Inputs, action_width};
use crate::task::{ActionSpace, Observation};

/// The flat network inputs of one step of N environments.
pub struct StepInputs {
    /// (N, state dim).
    pub state: Vec<f32>,
    /// (N, side, side, depth sensors), empty without depth.
    pub depth: Vec<f32>,
    /// (N, action width).
    pub previous_action: Vec<f32>,
    /// (N,): 0 where this step starts an episode.
    pub masks: Vec<f32>,
}

/// One step's decisions.
pub struct Decision {
    pub actions: Vec<Vec<f32>>,
    pub log_probs: Vec<f32>,
    pub values: Vec<f32>,
}

pub struct Acting {
    pub envs: usize,
    /// (N, hidden).
    pub hidden: Vec<f32>,
    /// (N, action width).
    pub previous_action: Vec<f32>,
    /// (N,): 0 where the next step starts an episode.
    pub masks: Vec<f32>,
}

/// The depth images of `observation` interleaved as channels (pixel-major), appended to `out`.
fn push_depth(observation: &Observation, out: &mut Vec<f32>) {
    let Some((_, side, _)) = observation.depth.first() else { return };
    for p in 0..side * side {
        for (_, _, image) in &observation.depth {
            out.push(image[p]);
        }
    }
}

impl Acting {
    /// Every environment about to start an episode.
    pub fn new(policy: &ActorCritic, envs: usize) -> Acting {
        Acting {
            envs,
            hidden: vec![0.0; envs * policy.hidden_size()],
            previous_action: vec![0.0; envs * action_width(policy.action_space)],
            masks: vec![0.0; envs],
        }
    }

    pub fn inputs(&self, observations: &[Observation]) -> StepInputs {
        let mut state = Vec::new();
        let mut depth = Vec::new();
        for observation in observations {
            state.extend_from_slice(&observation.state);
            push_depth(observation, &mut depth);
        }
        StepInputs { state, depth, previous_action: self.previous_action.clone(), masks: self.masks.clone() }
    }

    /// Runs the policy one step on `inputs` (of the environments `rows`, in order) from their
    /// carried GRU states; gives the network output, the values and the new GRU states.
    fn forward(&self, policy: &ActorCritic, inputs: &StepInputs, rows: &[usize]) -> Result<(Vec<f32>, Vec<f32>, Vec<f32>)> {
        let n = rows.len();
        let h = policy.hidden_size();
        let side = policy.observation_space.depth.first().map_or(0, |&(_, s)| s);
        let sensors = policy.observation_space.depth.len();
        let state_dim: usize = policy.observation_space.state.iter().map(|(_, n)| n).sum();
        let tensors = Inputs {
            state: Tensor::from_vec(inputs.state.clone(), (n, state_dim), &Device::Cpu)?,
            depth: if sensors > 0 { Some(Tensor::from_vec(inputs.depth.clone(), (n, side, side, sensors), &Device::Cpu)?) } else { None },
            previous_action: Tensor::from_vec(inputs.previous_action.clone(), (n, action_width(policy.action_space)), &Device::Cpu)?,
        };
        let hidden = Tensor::from_vec(super::rollout::gather(&self.hidden, rows, h), (n, h), &Device::Cpu)?;
        let output = policy.forward(&tensors, 1, n, &hidden, inputs.masks.clone())?;
        Ok((output.action_params.flatten_all()?.to_vec1()?, output.value.to_vec1()?, output.hidden.flatten_all()?.to_vec1()?))
    }

    /// Chooses every environment's action (sampled, or the most likely when `rng` is `None`)
    /// and advances the GRU state.
    pub fn decide(&mut self, policy: &ActorCritic, inputs: &StepInputs, rng: Option<&mut ChaCha8Rng>) -> Result<Decision> {
        let rows: Vec<usize> = (0..self.envs).collect();
        let (params, values, hidden) = self.forward(policy, inputs, &rows)?;
        let log_std = match &policy.log_std {
            Some(t) => Some(t.to_vec1::<f32>()?),
            None => None,
        };
        let actions = match rng {
            Some(rng) => sample(policy.action_space, &params, log_std.as_deref(), rng),
            None => mode(policy.action_space, &params),
        };
        let width = action_width(policy.action_space);
        let flat: Vec<f32> = actions.iter().flatten().copied().collect();
        let action_len = flat.len() / self.envs;
        let (log_prob, _) = log_prob_and_entropy(
            policy.action_space,
            &Tensor::from_vec(params, (self.envs, width), &Device::Cpu)?,
            policy.log_std.as_ref(),
            &Tensor::from_vec(flat, (self.envs, action_len), &Device::Cpu)?,
        )?;
        self.hidden = hidden;
        self.masks.fill(1.0);
        for (i, action) in actions.iter().enumerate() {
            let slot = &mut self.previous_action[i * width..(i + 1) * width];
            match policy.action_space {
                ActionSpace::Continuous { .. } => {
                    for (p, a) in slot.iter_mut().zip(action) {
                        *p = a.clamp(-1.0, 1.0);
                    }
                }
                ActionSpace::Discrete { .. } => {
                    slot.fill(0.0);
                    slot[action[0] as usize] = 1.0;
                }
            }
        }
        Ok(Decision { actions, log_probs: log_prob.to_vec1()?, values })
    }

    /// The critic's values of `observations` for the environments `rows`, from the state
    /// `decide` left (a truncated episode's final observation, or the rollout's last).
    pub fn values(&self, policy: &ActorCritic, observations: &[&Observation], rows: &[usize]) -> Result<Vec<f32>> {
        let width = action_width(policy.action_space);
        let mut inputs = StepInputs { state: Vec::new(), depth: Vec::new(), previous_action: Vec::new(), masks: vec![1.0; rows.len()] };
        for (observation, &r) in observations.iter().zip(rows) {
            inputs.state.extend_from_slice(&observation.state);
            push_depth(observation, &mut inputs.depth);
            inputs.previous_action.extend_from_slice(&self.previous_action[r * width..(r + 1) * width]);
        }
        Ok(self.forward(policy, &inputs, rows)?.1)
    }

    /// Environment `i`'s episode ended: its next step starts afresh.
    pub fn episode_ended(&mut self, i: usize) {
        self.masks[i] = 0.0;
        let width = self.previous_action.len() / self.envs;
        self.previous_action[i * width..(i + 1) * width].fill(0.0);
    }
}
