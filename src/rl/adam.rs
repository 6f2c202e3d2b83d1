//! Adam (β 0.9, 0.999, ε 1e-5 as habitat-lab's PPO) with its moments kept where a checkpoint
//! can reach them, and what PPO does to the gradients before each step: their mean over the
//! workers (DD-PPO) and the global gradient-norm clipping.

use candle_core::backprop::GradStore;
use candle_core::{Result, Tensor, Var};

use super::network::Params;
use crate::distributed::Workers;

const BETA1: f64 = 0.9;
const BETA2: f64 = 0.999;
const EPSILON: f64 = 1e-5;

pub struct Adam {
    /// First and second moments, one pair per parameter in `Params` order.
    pub moments: Vec<(Tensor, Tensor)>,
    /// Steps taken (for the bias correction).
    pub steps: u64,
}

impl Adam {
    pub fn new(params: &Params) -> Result<Adam> {
        let moments = params.iter().map(|(_, v)| Ok((v.zeros_like()?, v.zeros_like()?))).collect::<Result<_>>()?;
        Ok(Adam { moments, steps: 0 })
    }

    /// One step at `learning_rate` with the gradients in `grads` (a parameter without a
    /// gradient is left as it is).
    pub fn step(&mut self, params: &Params, grads: &GradStore, learning_rate: f64) -> Result<()> {
        self.steps += 1;
        let correction1 = 1.0 - BETA1.powi(self.steps as i32);
        let correction2 = 1.0 - BETA2.powi(self.steps as i32);
        for ((_, var), (m, v)) in params.iter().zip(&mut self.moments) {
            let Some(grad) = grads.get(var.as_tensor()) else { continue };
            // A gradient computed from the parameters carries their graph: detached, the
            // moments do not chain every update's graph to the next (memory grew without end).
            let grad = grad.detach();
            *m = ((&*m * BETA1)? + (&grad * (1.0 - BETA1))?)?.detach();
            *v = ((&*v * BETA2)? + (grad.sqr()? * (1.0 - BETA2))?)?.detach();
            let m_hat = (&*m / correction1)?;
            let v_hat = (&*v / correction2)?;
            let update = (m_hat / (v_hat.sqrt()? + EPSILON)?)?;
            var.set(&var.as_tensor().sub(&(update * learning_rate)?)?)?;
        }
        Ok(())
    }
}

/// Scales every gradient so that their joint L2 norm is at most `max_norm`; returns the norm
/// before clipping.
pub fn clip_grad_norm(params: &Params, grads: &mut GradStore, max_norm: f64) -> Result<f64> {
    let vars: Vec<&Var> = params.iter().map(|(_, v)| v).collect();
    let mut squares = 0.0f64;
    for var in &vars {
        if let Some(g) = grads.get(var.as_tensor()) {
            squares += f64::from(g.sqr()?.sum_all()?.to_scalar::<f32>()?);
        }
    }
    let norm = squares.sqrt();
    if norm > max_norm {
        let scale = max_norm / (norm + 1e-6);
        for var in vars {
            if let Some(g) = grads.remove(var.as_tensor()) {
                grads.insert(var.as_tensor(), (g * scale)?);
            }
        }
    }
    Ok(norm)
}

/// Replaces every gradient by its mean over the workers (DD-PPO's all-reduce; a gradient that
/// one worker lacks counts as zeros there), so that every worker takes the same step.
pub fn average_gradients(params: &Params, grads: &mut GradStore, workers: &dyn Workers) -> Result<()> {
    let mut flat = Vec::with_capacity(params.count());
    for (_, var) in params.iter() {
        match grads.get(var.as_tensor()) {
            Some(g) => flat.extend(g.flatten_all()?.to_vec1::<f32>()?),
            None => flat.extend(std::iter::repeat_n(0.0, var.elem_count())),
        }
    }
    workers.sum_f32(&mut flat);
    let scale = 1.0 / workers.count() as f32;
    let mut offset = 0;
    for (_, var) in params.iter() {
        let n = var.elem_count();
        let mean: Vec<f32> = flat[offset..offset + n].iter().map(|g| g * scale).collect();
        grads.insert(var.as_tensor(), Tensor::from_vec(mean, var.dims(), var.device())?);
        offset += n;
    }
    Ok(())
}
