//! A whole training run: rollouts from a vector environment, PPO updates, periodic evaluation
//! on held-out initial states, logs, checkpoints, and resuming from the last checkpoint.

use std::path::{Path, PathBuf};
use std::time::Instant;

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

use super::RlError;
use super::act::Acting;
use super::adam::Adam;
use super::checkpoint::{self, Checkpoint, Metadata, Progress, Spaces};
use super::config::TrainConfig;
use super::log::{COLUMNS, TrainingLog};
use super::network::ActorCritic;
use super::ppo;
use super::rollout::{Rollout, RolloutShape, StepEnd};
use crate::task::{EnvConfig, VectorEnv};

/// Evaluation episodes draw from seeds salted with this, which training never uses.
const EVALUATION_SALT: u64 = 0x5EED_E7A1_0000_0000;

pub struct TrainOptions {
    pub skill_path: PathBuf,
    pub skill: EnvConfig,
    pub train: TrainConfig,
    pub seed: u64,
    pub out: PathBuf,
    pub resume: bool,
    /// Environment threads.
    pub threads: usize,
    /// Stop (with a checkpoint) after this many updates in this invocation, to resume later:
    /// a job that must fit a cluster's time slots.
    pub stop_after: Option<u64>,
}

/// What one update reports (to the progress bar and the logs).
#[derive(Debug, Clone, Copy, Default)]
pub struct UpdateReport {
    pub env_steps: u64,
    pub total_steps: u64,
    pub update: u64,
    pub steps_per_second: f64,
    pub episodes: usize,
    pub mean_return: f64,
    pub success_rate: f64,
    pub eval_success_rate: Option<f64>,
    pub stats: ppo::UpdateStats,
}

#[derive(Debug, Clone, Serialize)]
pub struct Evaluation {
    pub episodes: usize,
    pub success_rate: f64,
    pub mean_return: f64,
    pub mean_length: f64,
}

#[derive(Debug, Clone, Serialize)]
pub struct TrainSummary {
    pub skill: String,
    pub seed: u64,
    pub env_steps: u64,
    pub updates: u64,
    pub seconds: f64,
    pub steps_per_second: f64,
    /// On the held-out starts, once the run has reached its total steps.
    pub final_evaluation: Option<Evaluation>,
}

/// glibc returns freed memory to the kernel eagerly, and zeroing the pages it maps again cost
/// 30–45% of a depth update here (feasibility.md): keep freed memory in the process.
pub fn keep_freed_memory() {
    // SAFETY: mallopt only changes allocator tunables; it is called before training allocates.
    unsafe {
        libc::mallopt(libc::M_MMAP_MAX, 0);
        libc::mallopt(libc::M_TRIM_THRESHOLD, -1);
    }
}

pub fn checkpoint_path(out: &Path) -> PathBuf {
    out.join("checkpoint.safetensors")
}

/// Runs `policy` on `episodes` starts of `env` drawn from seeds training never uses (each of up
/// to 16 environments runs its share), acting with the Gaussian's mean or the most likely
/// discrete action.
pub fn evaluate(policy: &ActorCritic, env: &EnvConfig, episodes: usize, seed: u64, threads: usize) -> Result<Evaluation, RlError> {
    let envs = episodes.clamp(1, 16);
    let mut vector = VectorEnv::new(env, envs, threads, seed ^ EVALUATION_SALT)?;
    let quota: Vec<usize> = (0..envs).map(|i| episodes / envs + usize::from(i < episodes % envs)).collect();
    let mut done = vec![0usize; envs];
    let (mut returns, mut lengths) = (vec![0.0f64; envs], vec![0usize; envs]);
    let (mut successes, mut total_return, mut total_length) = (0usize, 0.0, 0usize);
    let mut acting = Acting::new(policy, envs);
    let mut observations = vector.reset()?;
    while done.iter().zip(&quota).any(|(d, q)| d < q) {
        let inputs = acting.inputs(&observations);
        let decision = acting.decide(policy, &inputs, None)?;
        let steps = vector.step(&decision.actions)?;
        observations.clear();
        for (i, step) in steps.into_iter().enumerate() {
            returns[i] += step.result.reward;
            lengths[i] += 1;
            if step.result.terminated || step.result.truncated {
                if done[i] < quota[i] {
                    done[i] += 1;
                    successes += usize::from(step.result.info.success);
                    total_return += returns[i];
                    total_length += lengths[i];
                }
                returns[i] = 0.0;
                lengths[i] = 0;
                acting.episode_ended(i);
            }
            observations.push(step.result.observation);
        }
    }
    let n = episodes.max(1) as f64;
    Ok(Evaluation { episodes, success_rate: successes as f64 / n, mean_return: total_return / n, mean_length: total_length as f64 / n })
}

/// The policy for `env` with `train`'s sizes, seeded by `seed`.
pub fn build_policy(env: &EnvConfig, train: &TrainConfig, seed: u64) -> Result<ActorCritic, RlError> {
    Ok(ActorCritic::new(&train.policy, &env.observation.space(), env.action_space(), seed)?)
}

/// Trains to `options.train.total_steps`, calling `report` after every update.
pub fn train(options: &TrainOptions, mut report: impl FnMut(&UpdateReport)) -> Result<TrainSummary, RlError> {
    let config = &options.train;
    config.ppo.check()?;
    let env = config.environment(&options.skill)?;
    // Held out: the skill config's own episodes (an evaluation split: scene configurations the
    // training never sees), seen as the policy sees its training.
    let held_out = EnvConfig { observation: env.observation.clone(), ..options.skill.clone() };
    let policy = build_policy(&env, config, options.seed)?;
    let spaces = Spaces::of(&policy.observation_space, policy.action_space);
    let batch = (config.ppo.num_envs * config.ppo.steps) as u64;
    let total_updates = config.total_steps.div_ceil(batch).max(1);
    let path = checkpoint_path(&options.out);

    let (mut adam, mut rng, mut env_steps, mut updates) = if options.resume {
        let checkpoint = Checkpoint::load(&path)?;
        checkpoint.check_spaces(&spaces)?;
        if checkpoint.metadata.policy != config.policy {
            return Err(RlError::Checkpoint { path: path.clone(), message: "was trained with other network sizes than this config's".into() });
        }
        checkpoint.restore_policy(&policy)?;
        let progress = &checkpoint.metadata.progress;
        let rng = progress.restore_rng().map_err(|message| RlError::Checkpoint { path: path.clone(), message })?;
        (checkpoint.restore_adam(&policy)?, rng, progress.env_steps, progress.updates)
    } else {
        (Adam::new(&policy.params)?, ChaCha8Rng::seed_from_u64(options.seed), 0, 0)
    };
    let mut log = TrainingLog::open(&options.out, options.resume.then_some(env_steps))?;

    let shape = RolloutShape::of(&policy, config.ppo.steps, config.ppo.num_envs);
    // A resumed run's environments start new episodes from a seed stream of their own.
    let mut vector = VectorEnv::new(&env, shape.envs, options.threads, options.seed.wrapping_add(updates.wrapping_mul(0x9E37_79B9)))?;
    let mut observations = vector.reset()?;
    let mut acting = Acting::new(&policy, shape.envs);
    let mut rollout = Rollout::new(shape);
    let (mut returns, mut lengths) = (vec![0.0f64; shape.envs], vec![0usize; shape.envs]);
    let started = Instant::now();
    let steps_at_start = env_steps;

    let save = |policy: &ActorCritic, adam: &Adam, rng: &ChaCha8Rng, env_steps: u64, updates: u64| {
        let (rng_seed, rng_stream, rng_word_pos) = checkpoint::rng_state(rng);
        let metadata = Metadata {
            format: 1,
            skill: options.skill_path.display().to_string(),
            seed: options.seed,
            spaces: spaces.clone(),
            policy: config.policy.clone(),
            train: config.clone(),
            progress: Progress { env_steps, updates, total_updates, adam_steps: adam.steps, rng_seed, rng_stream, rng_word_pos },
        };
        checkpoint::save(&path, policy, adam, &metadata)
    };

    let last_update = options.stop_after.map_or(total_updates, |n| total_updates.min(updates + n));
    while updates < last_update {
        let update_started = Instant::now();
        rollout.clear();
        rollout.initial_hidden = acting.hidden.clone();
        let (mut finished, mut finished_return, mut finished_success, mut finished_length) = (0usize, 0.0f64, 0usize, 0usize);
        for _ in 0..shape.steps {
            let inputs = acting.inputs(&observations);
            let decision = acting.decide(&policy, &inputs, Some(&mut rng))?;
            rollout.record(&inputs, &decision);
            let steps = vector.step(&decision.actions)?;
            let truncated: Vec<usize> = (0..shape.envs).filter(|&i| steps[i].result.truncated).collect();
            let mut bootstrap = vec![0.0f32; shape.envs];
            if !truncated.is_empty() {
                let finals: Vec<_> = truncated.iter().map(|&i| steps[i].final_observation.as_ref().expect("an ended episode hands over its last observation")).collect();
                for (&i, v) in truncated.iter().zip(acting.values(&policy, &finals, &truncated)?) {
                    bootstrap[i] = v;
                }
            }
            observations.clear();
            for (i, step) in steps.into_iter().enumerate() {
                let result = step.result;
                rollout.rewards.push(result.reward as f32);
                rollout.bootstrap_values.push(bootstrap[i]);
                returns[i] += result.reward;
                lengths[i] += 1;
                let end = if result.terminated {
                    StepEnd::Terminated
                } else if result.truncated {
                    StepEnd::Truncated
                } else {
                    StepEnd::Running
                };
                rollout.ends.push(end);
                if end != StepEnd::Running {
                    finished += 1;
                    finished_return += returns[i];
                    finished_success += usize::from(result.info.success);
                    finished_length += lengths[i];
                    returns[i] = 0.0;
                    lengths[i] = 0;
                    acting.episode_ended(i);
                }
                observations.push(result.observation);
            }
        }
        let rows: Vec<usize> = (0..shape.envs).collect();
        let refs: Vec<_> = observations.iter().collect();
        rollout.last_values = acting.values(&policy, &refs, &rows)?;
        env_steps += (shape.steps * shape.envs) as u64;

        let learning_rate = config.ppo.learning_rate_at(updates, total_updates);
        let stats = ppo::update(&config.ppo, &policy, &mut adam, &rollout, learning_rate, &mut rng)?;
        updates += 1;

        let evaluation = if config.evaluation.every > 0 && updates % config.evaluation.every == 0 && updates < total_updates {
            Some(evaluate(&policy, &held_out, config.evaluation.episodes, options.seed, options.threads)?)
        } else {
            None
        };
        let seconds = update_started.elapsed().as_secs_f64();
        let per = |x: f64| if finished > 0 { x / finished as f64 } else { f64::NAN };
        let update_report = UpdateReport {
            env_steps,
            total_steps: total_updates * batch,
            update: updates,
            steps_per_second: (shape.steps * shape.envs) as f64 / seconds,
            episodes: finished,
            mean_return: per(finished_return),
            success_rate: per(finished_success as f64),
            eval_success_rate: evaluation.as_ref().map(|e| e.success_rate),
            stats,
        };
        log.write(&log_row(&update_report, started.elapsed().as_secs_f64(), learning_rate, per(finished_length as f64)))?;
        report(&update_report);
        if updates % config.checkpoint_every.max(1) == 0 || updates == last_update {
            save(&policy, &adam, &rng, env_steps, updates)?;
        }
    }
    drop(vector);

    // A run stopped early is evaluated when it finishes.
    let final_evaluation = if updates == total_updates {
        Some(evaluate(&policy, &held_out, config.evaluation.final_episodes, options.seed, options.threads)?)
    } else {
        None
    };
    let seconds = started.elapsed().as_secs_f64();
    let summary = TrainSummary {
        skill: options.skill_path.display().to_string(),
        seed: options.seed,
        env_steps,
        updates,
        seconds,
        steps_per_second: (env_steps - steps_at_start) as f64 / seconds.max(1e-9),
        final_evaluation,
    };
    let json = serde_json::to_string_pretty(&summary).map_err(|e| RlError::Training(e.to_string()))?;
    crate::io::write_atomic(&options.out.join("summary.json"), json.as_bytes())?;
    super::log::plot_learning_curve(&options.out, &format!("{} (seed {})", options.skill_path.display(), options.seed))?;
    Ok(summary)
}

fn log_row(r: &UpdateReport, wall: f64, learning_rate: f64, mean_length: f64) -> [f64; COLUMNS.len()] {
    [
        r.env_steps as f64,
        r.update as f64,
        wall,
        r.steps_per_second,
        learning_rate,
        r.episodes as f64,
        r.mean_return,
        r.success_rate,
        mean_length,
        r.stats.policy_loss,
        r.stats.value_loss,
        r.stats.entropy,
        r.stats.approx_kl,
        r.stats.clip_fraction,
        r.stats.grad_norm,
        r.eval_success_rate.unwrap_or(f64::NAN),
    ]
}
