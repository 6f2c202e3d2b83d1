//! N environments on M threads, stepped together, resetting themselves when an episode ends
//! (Gymnasium's `VectorEnv` with auto-reset). Each thread builds and owns its environments, and
//! so its own renderer: an OpenGL context belongs to one thread.
//!
//! Environment i's k-th episode starts from seed `seed ⊕ i ⊕ k` (SplitMix64), so results do not
//! depend on the number of threads.

use std::sync::{Arc, mpsc};
use std::thread::JoinHandle;

use super::TaskError;
use super::env::{EnvConfig, RearrangeEnv, StepResult};
use super::observation::Observation;
use crate::episode::{Episode, read_episodes};

/// One environment's step in a vector: the step, and when the episode ended there, the
/// observation it ended with (`result.observation` is then the next episode's first).
#[derive(Debug, Clone, PartialEq)]
pub struct VectorStep {
    pub result: StepResult,
    /// Present when the episode ended; PPO bootstraps a truncated episode from it.
    pub final_observation: Option<Observation>,
}

enum Command {
    Reset,
    /// Back to each environment's first episode of a seed's streams, then a reset.
    Restart(u64),
    Step(Vec<Vec<f32>>),
}

/// One environment's answer to a command: its observation, the step's result (none after a
/// reset) and, where the step ended the episode and auto-reset it, the episode's last observation.
type EnvReply = (Observation, Option<StepResult>, Option<Observation>);

type Reply = Result<Vec<EnvReply>, String>;

struct Worker {
    commands: mpsc::Sender<Command>,
    replies: mpsc::Receiver<Reply>,
    /// Indices of the environments this worker owns.
    envs: std::ops::Range<usize>,
    handle: Option<JoinHandle<()>>,
}

pub struct VectorEnv {
    workers: Vec<Worker>,
    num_envs: usize,
    /// To check every action before any environment moves.
    config: EnvConfig,
    /// The seed of the environments' episode streams.
    seed: u64,
}

/// The seed environment `env`'s `episode`-th episode (from 0) starts from, in a vector of `seed`.
pub fn episode_seed(seed: u64, env: usize, episode: u64) -> u64 {
    let mut x = seed ^ (env as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ episode.wrapping_mul(0xBF58_476D_1CE4_E5B9);
    x = (x ^ (x >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    x = (x ^ (x >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    x ^ (x >> 31)
}

/// One environment inside a worker, with its episode counter.
struct Slot {
    env: RearrangeEnv,
    index: usize,
    episodes: u64,
}

impl Slot {
    fn reset(&mut self, seed: u64) -> Result<Observation, TaskError> {
        let observation = self.env.reset(Some(episode_seed(seed, self.index, self.episodes)))?;
        self.episodes += 1;
        Ok(observation)
    }
}

fn serve(config: EnvConfig, episodes: Arc<[Episode]>, envs: std::ops::Range<usize>, mut seed: u64, commands: mpsc::Receiver<Command>, replies: mpsc::Sender<Reply>) {
    let built: Result<Vec<Slot>, TaskError> =
        envs.map(|index| Ok(Slot { env: RearrangeEnv::with_episodes(config.clone(), episodes.clone())?, index, episodes: 0 })).collect();
    let mut slots = match built {
        Ok(slots) => slots,
        Err(e) => {
            // Report the failure on the first command, then stop.
            if commands.recv().is_ok() {
                let _ = replies.send(Err(e.to_string()));
            }
            return;
        }
    };
    for command in commands {
        let reply = match command {
            Command::Reset => slots.iter_mut().map(|s| s.reset(seed).map(|o| (o, None, None))).collect::<Result<Vec<_>, _>>(),
            Command::Restart(new_seed) => {
                seed = new_seed;
                slots
                    .iter_mut()
                    .map(|s| {
                        s.episodes = 0;
                        s.reset(seed).map(|o| (o, None, None))
                    })
                    .collect::<Result<Vec<_>, _>>()
            }
            Command::Step(actions) => slots
                .iter_mut()
                .zip(actions)
                .map(|(slot, action)| {
                    let result = slot.env.step(&action)?;
                    if result.terminated || result.truncated {
                        let next = slot.reset(seed)?;
                        let last = result.observation.clone();
                        Ok((next, Some(result), Some(last)))
                    } else {
                        Ok((result.observation.clone(), Some(result), None))
                    }
                })
                .collect(),
        };
        if replies.send(reply.map_err(|e: TaskError| e.to_string())).is_err() {
            return;
        }
    }
}

impl VectorEnv {
    /// `num_envs` copies of the environment `config` on `threads` threads.
    pub fn new(config: &EnvConfig, num_envs: usize, threads: usize, seed: u64) -> Result<VectorEnv, TaskError> {
        if num_envs == 0 || threads == 0 {
            return Err(TaskError::State(format!("a vector of {num_envs} environments on {threads} threads")));
        }
        let threads = threads.min(num_envs);
        // One parsed copy of the episodes for all the environments (a train split is 13 MB
        // compressed; 32 copies held 2.3 GB).
        let episodes: Arc<[Episode]> = read_episodes(&config.episodes)?.into();
        let workers = (0..threads)
            .map(|t| {
                let envs = (t * num_envs / threads)..((t + 1) * num_envs / threads);
                let (commands, inbox) = mpsc::channel();
                let (outbox, replies) = mpsc::channel();
                let (config, episodes) = (config.clone(), episodes.clone());
                let range = envs.clone();
                let handle = std::thread::Builder::new()
                    .name(format!("env-worker-{t}"))
                    .spawn(move || serve(config, episodes, range, seed, inbox, outbox))
                    .map_err(|e| TaskError::State(format!("cannot start an environment thread: {e}")))?;
                Ok(Worker { commands, replies, envs, handle: Some(handle) })
            })
            .collect::<Result<_, TaskError>>()?;
        Ok(VectorEnv { workers, num_envs, config: config.clone(), seed })
    }

    pub fn num_envs(&self) -> usize {
        self.num_envs
    }

    fn exchange(&mut self, make: impl Fn(&Worker) -> Command) -> Result<Vec<EnvReply>, TaskError> {
        for worker in &self.workers {
            worker.commands.send(make(worker)).map_err(|_| TaskError::State("an environment thread has stopped".into()))?;
        }
        let mut all = Vec::with_capacity(self.num_envs);
        for worker in &self.workers {
            let reply = worker.replies.recv().map_err(|_| TaskError::State("an environment thread has stopped".into()))?;
            all.extend(reply.map_err(TaskError::State)?);
        }
        Ok(all)
    }

    /// Resets every environment (each to the next episode of its own seed stream).
    pub fn reset(&mut self) -> Result<Vec<Observation>, TaskError> {
        Ok(self.exchange(|_| Command::Reset)?.into_iter().map(|(o, _, _)| o).collect())
    }

    /// Starts every environment over from its first episode: the same starts, in the same
    /// order, as a new vector of the same config and seed gives (held-out evaluations reuse one
    /// vector this way instead of building their environments again).
    pub fn restart(&mut self) -> Result<Vec<Observation>, TaskError> {
        self.restart_with_seed(self.seed)
    }

    /// Starts every environment over from its first episode of `seed`'s streams: what a new
    /// vector of the same config with seed `seed` gives (Gymnasium's `reset(seed=…)`).
    pub fn restart_with_seed(&mut self, seed: u64) -> Result<Vec<Observation>, TaskError> {
        self.seed = seed;
        Ok(self.exchange(|_| Command::Restart(seed))?.into_iter().map(|(o, _, _)| o).collect())
    }

    /// Steps environment i with `actions[i]`; ended episodes reset themselves.
    pub fn step(&mut self, actions: &[Vec<f32>]) -> Result<Vec<VectorStep>, TaskError> {
        if actions.len() != self.num_envs {
            return Err(TaskError::InvalidAction(format!("{} actions for {} environments", actions.len(), self.num_envs)));
        }
        // Check every action first, so that a bad one moves no environment.
        for (i, action) in actions.iter().enumerate() {
            self.config.parse_action(action).map_err(|e| match e {
                TaskError::InvalidAction(message) => TaskError::InvalidAction(format!("environment {i}: {message}")),
                other => other,
            })?;
        }
        let steps = self.exchange(|w| Command::Step(actions[w.envs.clone()].to_vec()))?;
        Ok(steps
            .into_iter()
            .map(|(next, result, final_observation)| {
                let mut result = result.expect("a step reply carries its result");
                result.observation = next;
                VectorStep { result, final_observation }
            })
            .collect())
    }
}

impl Drop for VectorEnv {
    fn drop(&mut self) {
        for worker in &mut self.workers {
            // Closing the channel ends the worker's loop.
            let (dead, _) = mpsc::channel();
            worker.commands = dead;
            if let Some(handle) = worker.handle.take() {
                let _ = handle.join();
            }
        }
    }
}
