#!/usr/bin/env python3
"""The Python package's speed beside the Rust core's, in one run (BENCHMARKS.md, "The Python
package"): a vector environment's steps per second from Python (m3.make_vec) and from Rust
(VectorEnv, examples/fixed_actions.rs rate), on the same config, training config, threads and
action sequence, in alternating turns; and the median single-environment step from Python
(m3.make) against RearrangeEnv::step's on the same steps, whose difference is the Python side's overhead per step.

    target/python-venv/bin/python scripts/bench-python.py [--rounds 3] [--steps 300]
"""

import argparse
import json
import statistics
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

REPOSITORY = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPOSITORY / "python" / "tests"))

import m3  # noqa: E402
from conftest import fixed_action  # noqa: E402  (the Rust example's action sequence)


def rust(config, train, num_envs, threads, steps):
    command = ["cargo", "run", "--release", "--quiet", "--example", "fixed_actions", "--", "rate", config, train, str(num_envs), str(threads), str(steps)]
    return json.loads(subprocess.run(command, cwd=REPOSITORY, check=True, capture_output=True, text=True).stdout)


def python(config, train, num_envs, threads, steps):
    envs = m3.make_vec(config, num_envs=num_envs, threads=threads, train=train)
    space = envs.single_action_space
    actions = [np.stack([fixed_action(space, k, i) for i in range(num_envs)]) for k in range(steps)]
    envs.reset(seed=0)
    start = time.perf_counter()
    for step in actions:
        envs.step(step)
    rate = steps * num_envs / (time.perf_counter() - start)
    envs.close()
    env = m3.make(config, train=train)
    env.reset(seed=0)
    times = []
    for k in range(steps):
        action = fixed_action(space, k)
        start = time.perf_counter()
        _, _, terminated, truncated, _ = env.step(action)
        times.append(time.perf_counter() - start)
        if terminated or truncated:
            env.reset()
    return {"vector_steps_per_second": rate, "single_step_us": statistics.median(times) * 1e6}


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--config", default="configs/skills/pick_mobile.toml")
    p.add_argument("--train", default="configs/train/cpu.toml")
    p.add_argument("--num-envs", type=int, default=32)
    p.add_argument("--rounds", type=int, default=3)
    p.add_argument("--steps", type=int, default=300)
    args = p.parse_args()
    print("| threads | Rust VectorEnv steps/s | Python make_vec steps/s | Python / Rust | RearrangeEnv::step µs | Python step µs | Python overhead µs |")
    print("|---|---|---|---|---|---|---|")
    for threads in [1, 2]:
        runs = {"rust": [], "python": []}
        for _ in range(args.rounds):
            runs["rust"].append(rust(args.config, args.train, args.num_envs, threads, args.steps))
            runs["python"].append(python(args.config, args.train, args.num_envs, threads, args.steps))
        median = {side: {key: statistics.median(r[key] for r in results) for key in results[0]} for side, results in runs.items()}
        r, py = median["rust"], median["python"]
        print(
            f"| {threads} | {r['vector_steps_per_second']:.0f} | {py['vector_steps_per_second']:.0f} | "
            f"{py['vector_steps_per_second'] / r['vector_steps_per_second']:.3f} | {r['single_step_us']:.0f} | "
            f"{py['single_step_us']:.0f} | {py['single_step_us'] - r['single_step_us']:.0f} |"
        )


if __name__ == "__main__":
    main()
