"""PPO in one file, on m3's vector environment, with NumPy alone (no deep-learning framework to
install): an MLP actor and critic, generalised advantage estimation, the clipped objective and
Adam, written out by hand in the style of CleanRL's ppo.py. It shows the vector environment in a
training loop; the Rust trainer (train-skill) is the one that reaches the skills' success rates.

    python examples/python/ppo.py --config configs/skills/navigate_region.toml \
        --train configs/train/cpu.toml --num-envs 16 --threads 2 --updates 200

The observations are the state and laser parts of the dict flattened; a config with depth
images needs a training config that swaps them for the laser (configs/train/cpu.toml does).
"""

import argparse
import time

import numpy as np

import m3


def parse():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--config", default="configs/skills/navigate_region.toml")
    p.add_argument("--train", default="configs/train/cpu.toml", help="observations (and the train split) as this training config has them")
    p.add_argument("--num-envs", type=int, default=16)
    p.add_argument("--threads", type=int, default=2)
    p.add_argument("--steps", type=int, default=128, help="rollout length per environment")
    p.add_argument("--updates", type=int, default=100)
    p.add_argument("--epochs", type=int, default=4)
    p.add_argument("--minibatches", type=int, default=4)
    p.add_argument("--lr", type=float, default=3e-4)
    p.add_argument("--gamma", type=float, default=0.99)
    p.add_argument("--gae-lambda", type=float, default=0.95)
    p.add_argument("--clip", type=float, default=0.2)
    p.add_argument("--entropy-coef", type=float, default=0.01)
    p.add_argument("--value-coef", type=float, default=0.5)
    p.add_argument("--max-grad-norm", type=float, default=0.5)
    p.add_argument("--hidden", type=int, default=64)
    p.add_argument("--seed", type=int, default=0)
    return p.parse_args()


class MLP:
    """tanh hidden layers, a linear output; keeps its inputs for the backward pass."""

    def __init__(self, sizes, rng, last_scale):
        self.params = []
        for i, (n_in, n_out) in enumerate(zip(sizes[:-1], sizes[1:])):
            scale = last_scale if i == len(sizes) - 2 else np.sqrt(2.0)
            # Orthogonal initialisation, as CleanRL's layer_init.
            q, _ = np.linalg.qr(rng.standard_normal((max(n_in, n_out), min(n_in, n_out))))
            w = (q if n_in >= n_out else q.T)[:n_in, :n_out] * scale
            self.params += [w.astype(np.float64), np.zeros(n_out)]

    def forward(self, x):
        self.inputs = []
        for i in range(0, len(self.params), 2):
            self.inputs.append(x)
            x = x @ self.params[i] + self.params[i + 1]
            if i + 2 < len(self.params):
                x = np.tanh(x)
        return x

    def backward(self, grad):
        """Gradients of the parameters, given the loss's gradient at the output."""
        grads = [None] * len(self.params)
        for i in reversed(range(0, len(self.params), 2)):
            x = self.inputs[i // 2]
            grads[i], grads[i + 1] = x.T @ grad, grad.sum(0)
            if i > 0:
                grad = (grad @ self.params[i].T) * (1.0 - x**2)  # x is the tanh of the layer below
        return grads


class Adam:
    def __init__(self, params, lr):
        self.params, self.lr, self.t = params, lr, 0
        self.m = [np.zeros_like(p) for p in params]
        self.v = [np.zeros_like(p) for p in params]

    def step(self, grads, lr):
        self.t += 1
        for p, g, m, v in zip(self.params, grads, self.m, self.v):
            m *= 0.9
            m += 0.1 * g
            v *= 0.999
            v += 0.001 * g * g
            p -= lr * (m / (1 - 0.9**self.t)) / (np.sqrt(v / (1 - 0.999**self.t)) + 1e-5)


def flatten(observation, keys):
    return np.concatenate([observation[k].reshape(observation[k].shape[0], -1) for k in keys], axis=1).astype(np.float64)


def main():
    args = parse()
    rng = np.random.default_rng(args.seed)
    envs = m3.make_vec(args.config, num_envs=args.num_envs, threads=args.threads, train=args.train)
    spaces = envs.single_observation_space.spaces
    images = [k for k, s in spaces.items() if len(s.shape) > 1]
    if images:
        raise SystemExit(f"{args.config} observes images ({', '.join(images)}): pass a training config that swaps them for the laser, e.g. --train configs/train/cpu.toml")
    keys = sorted(spaces)
    obs_dim = sum(spaces[k].shape[0] for k in keys)
    discrete = hasattr(envs.single_action_space, "n")
    act_dim = envs.single_action_space.n if discrete else envs.single_action_space.shape[0]
    actor = MLP([obs_dim, args.hidden, args.hidden, act_dim], rng, 0.01)
    critic = MLP([obs_dim, args.hidden, args.hidden, 1], rng, 1.0)
    log_std = np.zeros(act_dim)
    params = actor.params + critic.params + ([] if discrete else [log_std])
    optimiser = Adam(params, args.lr)

    def distribution(x):
        out = actor.forward(x)
        if discrete:
            z = out - out.max(1, keepdims=True)
            return z - np.log(np.exp(z).sum(1, keepdims=True))  # log-probabilities
        return out  # the Gaussian's mean

    def log_prob(out, actions):
        if discrete:
            return out[np.arange(len(actions)), actions]
        std = np.exp(log_std)
        return (-0.5 * ((actions - out) / std) ** 2 - log_std - 0.5 * np.log(2 * np.pi)).sum(1)

    n, T = args.num_envs, args.steps
    observation, _ = envs.reset(seed=args.seed)
    x = flatten(observation, keys)
    episode_return = np.zeros(n)
    finished_returns, successes = [], []
    start = time.time()
    for update in range(1, args.updates + 1):
        lr = args.lr * (1.0 - (update - 1) / args.updates)
        xs, acts, logps, rewards, dones, values = [], [], [], [], [], []
        for _ in range(T):
            out = distribution(x)
            value = critic.forward(x)[:, 0]
            if discrete:
                p = np.exp(out)
                action = (p.cumsum(1) > rng.random((n, 1))).argmax(1)
            else:
                action = out + np.exp(log_std) * rng.standard_normal(out.shape)
            step_action = action if discrete else np.clip(action, -1, 1).astype(np.float32)
            observation, reward, terminated, truncated, info = envs.step(step_action)
            reward = reward.copy()
            # A truncated episode is not a failure: bootstrap from the observation it ended with.
            for i in np.flatnonzero(truncated):
                final = {k: v[None] for k, v in info["final_obs"][i].items()}
                reward[i] += args.gamma * critic.forward(flatten(final, keys))[0, 0]
            episode_return += reward
            for i in np.flatnonzero(terminated | truncated):
                finished_returns.append(episode_return[i])
                successes.append(bool(info["final_info"]["success"][i]))
                episode_return[i] = 0.0
            xs.append(x), acts.append(action), logps.append(log_prob(out, action)), rewards.append(reward)
            dones.append(terminated | truncated), values.append(value)
            x = flatten(observation, keys)
        # Generalised advantage estimation, over the rollout.
        next_value = critic.forward(x)[:, 0]
        advantages = np.zeros((T, n))
        last = np.zeros(n)
        for t in reversed(range(T)):
            following = next_value if t == T - 1 else values[t + 1]
            alive = 1.0 - dones[t]
            delta = rewards[t] + args.gamma * following * alive - values[t]
            last = delta + args.gamma * args.gae_lambda * alive * last
            advantages[t] = last
        returns = advantages + np.array(values)
        b_x, b_act = np.concatenate(xs), np.concatenate(acts)
        b_logp, b_adv, b_ret = np.concatenate(logps), advantages.reshape(-1), returns.reshape(-1)
        batch = n * T
        for _ in range(args.epochs):
            order = rng.permutation(batch)
            for mb in np.array_split(order, args.minibatches):
                adv = (b_adv[mb] - b_adv[mb].mean()) / (b_adv[mb].std() + 1e-8)
                out = distribution(b_x[mb])
                ratio = np.exp(log_prob(out, b_act[mb]) - b_logp[mb])
                # d(clipped objective)/d(log-prob): zero where the clip holds the ratio.
                clipped = ((adv > 0) & (ratio > 1 + args.clip)) | ((adv < 0) & (ratio < 1 - args.clip))
                d_logp = np.where(clipped, 0.0, -ratio * adv) / len(mb)
                if discrete:
                    p = np.exp(out)
                    onehot = np.eye(act_dim)[b_act[mb]]
                    entropy = -(p * out).sum(1, keepdims=True)
                    d_out = d_logp[:, None] * (onehot - p) + args.entropy_coef * p * (out + entropy) / len(mb)
                    d_log_std = None
                else:
                    std = np.exp(log_std)
                    diff = b_act[mb] - out
                    d_out = d_logp[:, None] * diff / std**2
                    d_log_std = (d_logp[:, None] * (diff**2 / std**2 - 1.0)).sum(0) - args.entropy_coef
                grads = actor.backward(d_out)
                value = critic.forward(b_x[mb])[:, 0]
                grads += critic.backward((args.value_coef * (value - b_ret[mb]) / len(mb))[:, None])
                if not discrete:
                    grads.append(d_log_std)
                norm = np.sqrt(sum((g**2).sum() for g in grads))
                scale = min(1.0, args.max_grad_norm / (norm + 1e-6))
                optimiser.step([g * scale for g in grads], lr)
        recent = slice(-100, None)
        steps = update * batch
        print(
            f"update {update}/{args.updates}  steps {steps}  steps/s {steps / (time.time() - start):.0f}  "
            f"episodes {len(successes)}  success {np.mean(successes[recent]) if successes else 0:.2f}  "
            f"return {np.mean(finished_returns[recent]) if finished_returns else 0:.2f}",
            flush=True,
        )
    envs.close()


if __name__ == "__main__":
    main()
