//! Checkpoints: one safetensors file holding the network's weights, Adam's moments, and in its
//! metadata everything a run needs to continue (step and update counts, the generator's state,
//! the configs) and an evaluation needs to refuse a policy that does not fit its environment
//! (the observation and action spaces). Written atomically, so a crash leaves the last one whole.

use std::collections::{BTreeMap, HashMap};
use std::path::Path;

use candle_core::{Device, Tensor};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use super::RlError;
use super::adam::Adam;
use super::config::TrainConfig;
use super::network::{ActorCritic, PolicyConfig};
use super::normalize::RunningMoments;
use crate::task::observation::ObservationConfig;
use crate::task::{ActionSpace, EnvConfig, ObservationSpace};

const FORMAT: u32 = 1;
const METADATA_KEY: &str = "m3";

/// The observation and action spaces, as a checkpoint records them.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Spaces {
    /// (sensor, length) of the state parts, in order.
    pub state: Vec<(String, usize)>,
    /// (sensor, side) of the depth images.
    pub depth: Vec<(String, usize)>,
    /// "continuous 10" or "discrete 20".
    pub action: String,
}

impl Spaces {
    pub fn of(observation: &ObservationSpace, action: ActionSpace) -> Spaces {
        let own = |parts: &[(&str, usize)]| parts.iter().map(|&(n, s)| (n.to_string(), s)).collect();
        let action = match action {
            ActionSpace::Continuous { dim } => format!("continuous {dim}"),
            ActionSpace::Discrete { n } => format!("discrete {n}"),
        };
        Spaces { state: own(&observation.state), depth: own(&observation.depth), action }
    }
}

/// Where a run stands.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Progress {
    pub env_steps: u64,
    pub updates: u64,
    /// Updates the whole run takes at the batch of the workers that wrote this (an estimate
    /// where preemption shortens rollouts; the run ends at its total steps).
    pub total_updates: u64,
    pub adam_steps: u64,
    /// The run's generator (sampling, minibatch order): seed (hex), stream, word position.
    pub rng_seed: String,
    pub rng_stream: u64,
    pub rng_word_pos: String,
    /// Seconds of training up to this checkpoint, over every invocation (0 in checkpoints
    /// written before the time was kept).
    #[serde(default)]
    pub seconds: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Metadata {
    pub format: u32,
    /// The skill config the policy was trained on, as given.
    pub skill: String,
    pub seed: u64,
    pub spaces: Spaces,
    pub policy: PolicyConfig,
    pub train: TrainConfig,
    pub progress: Progress,
    /// The state observations' running moments, where the policy normalises them.
    #[serde(default)]
    pub state_moments: Option<RunningMoments>,
    /// The discounted return's running moments, where training normalises the rewards.
    #[serde(default)]
    pub reward_moments: Option<RunningMoments>,
    /// CRC-32C of each tensor's bytes, checked at load (`save` fills it in; checkpoints written
    /// before it was kept have none, and are read unchecked).
    #[serde(default)]
    pub checksums: BTreeMap<String, u32>,
}

pub fn rng_state(rng: &ChaCha8Rng) -> (String, u64, String) {
    let seed: String = rng.get_seed().iter().map(|b| format!("{b:02x}")).collect();
    (seed, rng.get_stream(), rng.get_word_pos().to_string())
}

impl Progress {
    pub fn restore_rng(&self) -> Result<ChaCha8Rng, String> {
        let bytes: Vec<u8> = (0..self.rng_seed.len())
            .step_by(2)
            .map(|i| self.rng_seed.get(i..i + 2).and_then(|h| u8::from_str_radix(h, 16).ok()).ok_or("a malformed generator seed"))
            .collect::<Result<_, _>>()?;
        let seed: [u8; 32] = bytes.try_into().map_err(|_| "a generator seed that is not 32 bytes")?;
        let word_pos: u128 = self.rng_word_pos.parse().map_err(|_| "a malformed generator position")?;
        let mut rng = ChaCha8Rng::from_seed(seed);
        rng.set_stream(self.rng_stream);
        rng.set_word_pos(word_pos);
        Ok(rng)
    }
}

/// The policy's and the optimizer's tensors under their checkpoint names.
fn named_tensors(policy: &ActorCritic, adam: &Adam) -> Vec<(String, Tensor)> {
    let mut tensors = Vec::new();
    for ((name, var), (m, v)) in policy.params.iter().zip(&adam.moments) {
        tensors.push((format!("policy.{name}"), var.as_tensor().clone()));
        tensors.push((format!("adam.m.{name}"), m.clone()));
        tensors.push((format!("adam.v.{name}"), v.clone()));
    }
    tensors
}

/// The first of the policy's or the optimizer's tensors that holds a value that is not finite.
pub fn first_non_finite(policy: &ActorCritic, adam: &Adam) -> Result<Option<String>, RlError> {
    for (name, tensor) in named_tensors(policy, adam) {
        if tensor.flatten_all()?.to_vec1::<f32>()?.iter().any(|v| !v.is_finite()) {
            return Ok(Some(name));
        }
    }
    Ok(None)
}

fn crc_of(tensor: &Tensor) -> Result<u32, RlError> {
    let bytes: Vec<u8> = tensor.flatten_all()?.to_vec1::<f32>()?.iter().flat_map(|v| v.to_le_bytes()).collect();
    Ok(crc32c::crc32c(&bytes))
}

/// Writes the policy, the optimizer and `metadata` (with the tensors' checksums) to `path`
/// atomically; refuses, leaving whatever `path` held, when a tensor is not finite.
pub fn save(path: &Path, policy: &ActorCritic, adam: &Adam, metadata: &Metadata) -> Result<(), RlError> {
    let fail = |message: String| RlError::Checkpoint { path: path.to_path_buf(), message };
    if let Some(name) = first_non_finite(policy, adam)? {
        return Err(fail(format!("not written: tensor {name} holds values that are not finite (the checkpoint there is kept)")));
    }
    let tensors = named_tensors(policy, adam);
    let mut metadata = metadata.clone();
    metadata.checksums = tensors.iter().map(|(name, t)| Ok((name.clone(), crc_of(t)?))).collect::<Result<_, RlError>>()?;
    let json = serde_json::to_string(&metadata).map_err(|e| RlError::Checkpoint { path: path.to_path_buf(), message: e.to_string() })?;
    let info = HashMap::from([(METADATA_KEY.to_string(), json)]);
    let bytes = safetensors::serialize(tensors.iter().map(|(n, t)| (n.as_str(), t)), Some(info))
        .map_err(|e| RlError::Checkpoint { path: path.to_path_buf(), message: e.to_string() })?;
    crate::io::write_atomic(path, &bytes)?;
    Ok(())
}

/// A checkpoint read back: its metadata and tensors, checked for readability only.
pub struct Checkpoint {
    pub metadata: Metadata,
    tensors: HashMap<String, Tensor>,
    path: std::path::PathBuf,
}

impl Checkpoint {
    pub fn load(path: &Path) -> Result<Checkpoint, RlError> {
        let fail = |message: String| RlError::Checkpoint { path: path.to_path_buf(), message };
        let bytes = std::fs::read(path).map_err(|e| fail(e.to_string()))?;
        let (_, header) = safetensors::SafeTensors::read_metadata(&bytes).map_err(|e| fail(format!("not a safetensors file ({e})")))?;
        let json = header.metadata().as_ref().and_then(|m| m.get(METADATA_KEY)).ok_or_else(|| fail("no m3 metadata: not a checkpoint written by train-skill".into()))?;
        let metadata: Metadata = serde_json::from_str(json).map_err(|e| fail(format!("unreadable metadata ({e})")))?;
        if metadata.format != FORMAT {
            return Err(fail(format!("format {} (this build reads format {FORMAT})", metadata.format)));
        }
        let tensors = candle_core::safetensors::load_buffer(&bytes, &Device::Cpu).map_err(|e| fail(format!("unreadable tensors ({e})")))?;
        if !metadata.checksums.is_empty() {
            let mut names: Vec<&String> = tensors.keys().collect();
            names.sort();
            for name in names {
                let Some(&expected) = metadata.checksums.get(name) else { return Err(fail(format!("tensor {name} has no checksum"))) };
                if crc_of(&tensors[name])? != expected {
                    return Err(fail(format!("tensor {name} does not match its checksum: the file is corrupt")));
                }
            }
            if let Some(missing) = metadata.checksums.keys().find(|name| !tensors.contains_key(*name)) {
                return Err(fail(format!("has no tensor {missing}, which its checksums list")));
            }
        }
        Ok(Checkpoint { metadata, tensors, path: path.to_path_buf() })
    }

    fn fail(&self, message: String) -> RlError {
        RlError::Checkpoint { path: self.path.clone(), message }
    }

    /// Refuses a checkpoint trained for another skill config than `skill` (compared by file
    /// name: the skill configs' names are unique, wherever a path is written from).
    pub fn check_skill(&self, skill: &Path, remedy: &str) -> Result<(), RlError> {
        if Path::new(&self.metadata.skill).file_name() != skill.file_name() {
            return Err(self.fail(format!("was trained for {}, not {} ({remedy})", self.metadata.skill, skill.display())));
        }
        Ok(())
    }

    /// Refuses a checkpoint whose policy sees or does other than `spaces`.
    pub fn check_spaces(&self, spaces: &Spaces) -> Result<(), RlError> {
        if &self.metadata.spaces != spaces {
            return Err(self.fail(format!(
                "was trained for observations {:?} + depth {:?} and actions \"{}\", the environment has {:?} + depth {:?} and \"{}\"",
                self.metadata.spaces.state, self.metadata.spaces.depth, self.metadata.spaces.action, spaces.state, spaces.depth, spaces.action
            )));
        }
        Ok(())
    }

    fn tensor(&self, name: &str, like: &Tensor) -> Result<Tensor, RlError> {
        let tensor = self.tensors.get(name).ok_or_else(|| self.fail(format!("has no tensor {name}")))?;
        if tensor.dims() != like.dims() || tensor.dtype() != like.dtype() {
            return Err(self.fail(format!("tensor {name} is {:?} {:?}, the network wants {:?} {:?}", tensor.dtype(), tensor.dims(), like.dtype(), like.dims())));
        }
        if tensor.flatten_all()?.to_vec1::<f32>()?.iter().any(|v| !v.is_finite()) {
            return Err(self.fail(format!("tensor {name} holds values that are not finite")));
        }
        Ok(tensor.clone())
    }

    /// Loads the weights, and the state observations' moments where the policy normalises
    /// them, into `policy` (everything checked before anything is set).
    pub fn restore_policy(&self, policy: &mut ActorCritic) -> Result<(), RlError> {
        let loaded = policy.params.iter().map(|(name, var)| self.tensor(&format!("policy.{name}"), var.as_tensor())).collect::<Result<Vec<_>, _>>()?;
        let moments = match (&policy.state_moments, &self.metadata.state_moments) {
            (None, _) => None,
            (Some(wanted), Some(moments)) if moments.is_valid() && moments.dim() == wanted.dim() => Some(moments.clone()),
            (Some(wanted), _) => return Err(self.fail(format!("holds no valid moments of the {} state features its policy normalises", wanted.dim()))),
        };
        for ((_, var), tensor) in policy.params.iter().zip(loaded) {
            var.set(&tensor)?;
        }
        policy.state_moments = moments;
        Ok(())
    }

    /// Adam's moments and step count, for `policy`'s parameters.
    pub fn restore_adam(&self, policy: &ActorCritic) -> Result<Adam, RlError> {
        let moments = policy
            .params
            .iter()
            .map(|(name, var)| Ok((self.tensor(&format!("adam.m.{name}"), var.as_tensor())?, self.tensor(&format!("adam.v.{name}"), var.as_tensor())?)))
            .collect::<Result<Vec<_>, RlError>>()?;
        Ok(Adam { moments, steps: self.metadata.progress.adam_steps })
    }
}

/// The policy of the checkpoint at `path`, ready to act in `skill`'s environment (the config
/// at `skill_path`), with the observations its training gave it: refused where it was trained
/// for another skill config (unless `other_skills`; `remedy` says how to ask for that) or for
/// other observations or actions than the skill's, as its training config turns them.
pub fn load_policy(path: &Path, skill_path: &Path, skill: &EnvConfig, other_skills: bool, remedy: &str) -> Result<(ActorCritic, ObservationConfig), RlError> {
    let checkpoint = Checkpoint::load(path)?;
    if !other_skills {
        checkpoint.check_skill(skill_path, remedy)?;
    }
    let observation = checkpoint.metadata.train.observation_for(&skill.observation);
    let space = observation.space();
    checkpoint.check_spaces(&Spaces::of(&space, skill.action_space()))?;
    let mut policy = ActorCritic::new(&checkpoint.metadata.policy, &space, skill.action_space(), 0)?;
    checkpoint.restore_policy(&mut policy)?;
    Ok((policy, observation))
}
