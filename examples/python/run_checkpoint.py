"""Runs a committed checkpoint's policy in the Python environment: the policy is loaded and run
by the Rust side (m3.Policy, its most likely action), the environment is the Gymnasium one, with
the observations the checkpoint was trained with.

    python examples/python/run_checkpoint.py \
        --checkpoint checkpoints/cpu/pick_mobile/seed0/checkpoint.safetensors \
        --config configs/skills/pick_mobile.toml --episodes 20

Prints each episode's ending and the success rate. The starts are the skill config's own
episodes from seeds 0, 1, …, so the numbers are those of
`cargo run --release --example skill_endings -- CONFIG CHECKPOINT N`.
"""

import argparse

import m3


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--checkpoint", default="checkpoints/cpu/pick_mobile/seed0/checkpoint.safetensors")
    p.add_argument("--config", default="configs/skills/pick_mobile.toml")
    p.add_argument("--episodes", type=int, default=20)
    args = p.parse_args()

    env = m3.make(args.config, checkpoint=args.checkpoint)
    policy = m3.Policy(args.checkpoint, args.config)
    successes = 0
    for seed in range(args.episodes):
        observation, _ = env.reset(seed=seed)
        policy.reset()
        total, steps = 0.0, 0
        while True:
            observation, reward, terminated, truncated, info = env.step(policy.act(observation))
            total, steps = total + reward, steps + 1
            if terminated or truncated:
                break
        ending = "success" if info["success"] else info["failure"] or "time limit"
        successes += info["success"]
        print(f"seed {seed}: {ending} after {steps} steps, return {total:.2f}")
    print(f"{successes}/{args.episodes} succeeded")
    env.close()


if __name__ == "__main__":
    main()
