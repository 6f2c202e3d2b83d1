//! The custom ops against stock candle: the same values and the same gradients (within 1e-4).

use candle_core::{D, DType, Device, Tensor, Var};
use m3::rl::ops::{conv2d, gru_sequence};

fn random(shape: &[usize], seed: u64) -> Tensor {
    // A fixed pseudo-random fill, so failures reproduce.
    let n: usize = shape.iter().product();
    let mut x = seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1;
    let values: Vec<f32> = (0..n)
        .map(|_| {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            (x % 2001) as f32 / 1000.0 - 1.0
        })
        .collect();
    Tensor::from_vec(values, shape, &Device::Cpu).unwrap()
}

fn max_difference(a: &Tensor, b: &Tensor) -> f32 {
    assert_eq!(a.dims(), b.dims());
    a.sub(b).unwrap().abs().unwrap().flatten_all().unwrap().max(0).unwrap().to_scalar::<f32>().unwrap()
}

/// Backpropagates the same random probe of `ours` and of `stock` and checks each variable's
/// gradient agrees within 1e-4; gives our gradients.
fn assert_same_gradients(op: &str, ours: &Tensor, stock: &Tensor, probe_seed: u64, vars: &[(&Var, &str)]) -> candle_core::backprop::GradStore {
    let probe = random(ours.dims(), probe_seed);
    let ours_grads = (ours * &probe).unwrap().sum_all().unwrap().backward().unwrap();
    let stock_grads = (stock * &probe).unwrap().sum_all().unwrap().backward().unwrap();
    for (var, what) in vars {
        let (a, b) = (ours_grads.get(var.as_tensor()).unwrap(), stock_grads.get(var.as_tensor()).unwrap());
        assert!(max_difference(a, b) < 1e-4, "{op} {what} gradients differ by {}", max_difference(a, b));
    }
    ours_grads
}

#[test]
fn conv2d_matches_stock_candle_in_values_and_gradients() {
    for &(batch, side, channels, kernel, stride, out_channels, relu) in &[(2, 12, 3, 4, 2, 5, true), (3, 9, 2, 3, 1, 4, false), (70, 17, 1, 8, 4, 6, true)] {
        let input = Var::from_tensor(&random(&[batch, side, side, channels], 1)).unwrap();
        let weight = Var::from_tensor(&random(&[kernel * kernel * channels, out_channels], 2)).unwrap();
        let bias = Var::from_tensor(&random(&[out_channels], 3)).unwrap();
        let ours = conv2d(input.as_tensor(), weight.as_tensor(), bias.as_tensor(), kernel, stride, relu).unwrap();
        // Stock candle: NCHW input, (out, in, kh, kw) kernel, then the bias and the ReLU.
        let stock_kernel = weight.as_tensor().reshape((kernel, kernel, channels, out_channels)).unwrap().permute((3, 2, 0, 1)).unwrap();
        let mut stock = input.as_tensor().permute((0, 3, 1, 2)).unwrap().conv2d(&stock_kernel, 0, stride, 1, 1).unwrap().permute((0, 2, 3, 1)).unwrap().broadcast_add(bias.as_tensor()).unwrap();
        if relu {
            stock = stock.relu().unwrap();
        }
        assert!(max_difference(&ours, &stock) < 1e-4, "conv2d values differ");

        assert_same_gradients("conv2d", &ours, &stock, 4, &[(&input, "input"), (&weight, "weight"), (&bias, "bias")]);
    }
}

#[test]
fn conv2d_on_a_constant_image_gives_only_the_weight_gradients() {
    let input = random(&[2, 10, 10, 2], 4);
    let weight = Var::from_tensor(&random(&[3 * 3 * 2, 4], 5)).unwrap();
    let bias = Var::from_tensor(&random(&[4], 6)).unwrap();
    let grads = conv2d(&input, weight.as_tensor(), bias.as_tensor(), 3, 1, true).unwrap().sum_all().unwrap().backward().unwrap();
    assert!(grads.get(&input).is_none());
    assert!(grads.get(weight.as_tensor()).is_some() && grads.get(bias.as_tensor()).is_some());
}

#[test]
fn conv2d_rejects_mismatched_shapes_with_an_error() {
    let input = random(&[1, 10, 10, 2], 6);
    let weight = random(&[3 * 3 * 3, 4], 7);
    let bias = random(&[4], 8);
    let message = conv2d(&input, &weight, &bias, 3, 1, true).unwrap_err().to_string();
    assert!(message.contains("needs 18"), "{message}");
}

/// The same GRU from stock candle ops, one step at a time.
fn stock_gru(inputs: &Tensor, initial: &Tensor, weight: &Tensor, masks: &[f32], batch: usize, hidden: usize) -> Tensor {
    let time = inputs.dim(0).unwrap();
    let recurrent = weight.narrow(0, 0, hidden).unwrap();
    let bias = weight.narrow(0, hidden, 1).unwrap();
    let mut h = initial.clone();
    let mut outputs = Vec::new();
    for t in 0..time {
        let mask = Tensor::from_vec(masks[t * batch..(t + 1) * batch].to_vec(), (batch, 1), &Device::Cpu).unwrap();
        let previous = h.broadcast_mul(&mask).unwrap();
        let gh = previous.matmul(&recurrent).unwrap().broadcast_add(&bias).unwrap();
        let x = inputs.get(t).unwrap();
        let part = |t: &Tensor, i: usize| t.narrow(D::Minus1, i * hidden, hidden).unwrap();
        let r = candle_nn::ops::sigmoid(&(part(&x, 0) + part(&gh, 0)).unwrap()).unwrap();
        let z = candle_nn::ops::sigmoid(&(part(&x, 1) + part(&gh, 1)).unwrap()).unwrap();
        let n = (part(&x, 2) + (&r * part(&gh, 2)).unwrap()).unwrap().tanh().unwrap();
        h = ((z.affine(-1.0, 1.0).unwrap() * n).unwrap() + (&z * &previous).unwrap()).unwrap();
        outputs.push(h.clone());
    }
    Tensor::stack(&outputs, 0).unwrap()
}

#[test]
fn gru_sequence_matches_a_stock_candle_unroll_in_values_and_gradients() {
    let (time, batch, hidden) = (7, 3, 5);
    let inputs = Var::from_tensor(&random(&[time, batch, 3 * hidden], 11)).unwrap();
    let initial = Var::from_tensor(&random(&[batch, hidden], 12)).unwrap();
    let weight = Var::from_tensor(&(random(&[hidden + 1, 3 * hidden], 13) * 0.5).unwrap()).unwrap();
    // Episodes start at step 0 of env 1 and step 4 of env 0 and env 2.
    let mut masks = vec![1.0f32; time * batch];
    masks[1] = 0.0;
    masks[4 * batch] = 0.0;
    masks[4 * batch + 2] = 0.0;
    let ours = gru_sequence(inputs.as_tensor(), initial.as_tensor(), weight.as_tensor(), masks.clone()).unwrap();
    let stock = stock_gru(inputs.as_tensor(), initial.as_tensor(), weight.as_tensor(), &masks, batch, hidden);
    assert!(max_difference(&ours, &stock) < 1e-5, "GRU values differ");

    let ours_grads = assert_same_gradients("GRU", &ours, &stock, 14, &[(&inputs, "inputs"), (&initial, "initial state"), (&weight, "weight")]);
    // Env 1 forgets its initial state at step 0: no gradient reaches it.
    let initial_grad = ours_grads.get(initial.as_tensor()).unwrap().get(1).unwrap();
    assert_eq!(initial_grad.abs().unwrap().sum_all().unwrap().to_scalar::<f32>().unwrap(), 0.0);
}

#[test]
fn gru_sequence_rejects_a_wrong_mask_count() {
    let inputs = Tensor::zeros((2, 3, 12), DType::F32, &Device::Cpu).unwrap();
    let initial = Tensor::zeros((3, 4), DType::F32, &Device::Cpu).unwrap();
    let weight = Tensor::zeros((5, 12), DType::F32, &Device::Cpu).unwrap();
    let message = gru_sequence(&inputs, &initial, &weight, vec![1.0; 5]).unwrap_err().to_string();
    assert!(message.contains("5 masks"), "{message}");
}
