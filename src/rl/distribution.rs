//! The policy's action distributions: a Gaussian with a tanh-squashed mean and a
//! state-independent log standard deviation for continuous actions, a categorical for
//! navigation's discrete ones. Samples are drawn from the run's own generator; the environment
//! clips continuous samples to [−1, 1], and the log-probability is of the sample as drawn.

use candle_core::{D, Result, Tensor};
use rand::RngExt;
use rand_chacha::ChaCha8Rng;

use crate::task::ActionSpace;

const LN_2PI: f64 = 1.837_877_066_409_345_3;

/// The log-probability (steps,) of `actions` (steps, dim or 1) under the network's output, and
/// the entropy (steps,).
pub fn log_prob_and_entropy(space: ActionSpace, action_params: &Tensor, log_std: Option<&Tensor>, actions: &Tensor) -> Result<(Tensor, Tensor)> {
    match space {
        ActionSpace::Continuous { .. } => {
            let log_std = log_std.expect("a continuous policy has a log standard deviation");
            let standardized = actions.sub(action_params)?.broadcast_div(&log_std.exp()?)?;
            let per_dim = (standardized.sqr()? * -0.5)?.broadcast_sub(log_std)?.affine(1.0, -0.5 * LN_2PI)?;
            let log_prob = per_dim.sum(D::Minus1)?;
            let entropy = log_std.affine(1.0, 0.5 + 0.5 * LN_2PI)?.sum_all()?;
            let entropy = entropy.broadcast_as(log_prob.shape())?.contiguous()?;
            Ok((log_prob, entropy))
        }
        ActionSpace::Discrete { .. } => {
            let log_probs = candle_nn::ops::log_softmax(action_params, D::Minus1)?;
            let index = actions.to_dtype(candle_core::DType::U32)?;
            let log_prob = log_probs.gather(&index, D::Minus1)?.squeeze(D::Minus1)?;
            let entropy = (log_probs.exp()? * &log_probs)?.sum(D::Minus1)?.neg()?;
            Ok((log_prob, entropy))
        }
    }
}

/// Draws one action per row of the network's output (steps, width): `dim` values, or one
/// action index as a float.
pub fn sample(space: ActionSpace, action_params: &[f32], log_std: Option<&[f32]>, rng: &mut ChaCha8Rng) -> Vec<Vec<f32>> {
    match space {
        ActionSpace::Continuous { dim } => {
            let log_std = log_std.expect("a continuous policy has a log standard deviation");
            action_params.chunks_exact(dim).map(|mean| mean.iter().zip(log_std).map(|(m, s)| m + s.exp() * standard_normal(rng)).collect()).collect()
        }
        ActionSpace::Discrete { n } => action_params
            .chunks_exact(n)
            .map(|logits| {
                let top = logits.iter().cloned().fold(f32::NEG_INFINITY, f32::max);
                let weights: Vec<f32> = logits.iter().map(|l| (l - top).exp()).collect();
                let mut u = rng.random::<f32>() * weights.iter().sum::<f32>();
                let mut choice = n - 1;
                for (i, w) in weights.iter().enumerate() {
                    if u < *w {
                        choice = i;
                        break;
                    }
                    u -= w;
                }
                vec![choice as f32]
            })
            .collect(),
    }
}

/// The most likely action per row (deterministic evaluation).
pub fn mode(space: ActionSpace, action_params: &[f32]) -> Vec<Vec<f32>> {
    match space {
        ActionSpace::Continuous { dim } => action_params.chunks_exact(dim).map(<[f32]>::to_vec).collect(),
        ActionSpace::Discrete { n } => action_params
            .chunks_exact(n)
            .map(|logits| {
                let best = logits.iter().enumerate().fold(0, |best, (i, l)| if *l > logits[best] { i } else { best });
                vec![best as f32]
            })
            .collect(),
    }
}

/// Box–Muller.
fn standard_normal(rng: &mut ChaCha8Rng) -> f32 {
    let u: f64 = rng.random_range(f64::EPSILON..1.0);
    let v: f64 = rng.random();
    ((-2.0 * u.ln()).sqrt() * (2.0 * std::f64::consts::PI * v).cos()) as f32
}
