"""The Python examples run: PPO's loop on the vector environment, and a committed checkpoint
whose episodes end as the Rust example skill_endings says they do."""

import os
import subprocess
import sys

from conftest import LASER, REPOSITORY, skill

EXAMPLES = REPOSITORY / "examples" / "python"


def test_ppo_trains_a_few_updates_on_the_vector_environment():
    for config in ["navigate_region", "pick_mobile"]:
        command = [sys.executable, str(EXAMPLES / "ppo.py"), "--config", skill(config), "--train", str(LASER), "--num-envs", "4", "--threads", "2", "--steps", "32", "--updates", "2"]
        out = subprocess.run(command, check=True, capture_output=True, text=True).stdout
        assert "update 2/2  steps 256" in out


def test_a_committed_checkpoint_ends_its_episodes_as_the_rust_side_does():
    checkpoint = REPOSITORY / "checkpoints" / "cpu" / "pick_mobile" / "seed0" / "checkpoint.safetensors"
    python = subprocess.run([sys.executable, str(EXAMPLES / "run_checkpoint.py"), "--checkpoint", str(checkpoint), "--config", skill("pick_mobile"), "--episodes", "4"], check=True, capture_output=True, text=True).stdout
    rust = subprocess.run(
        ["cargo", "run", "--release", "--quiet", "--example", "skill_endings", "--", skill("pick_mobile"), str(checkpoint), "4"],
        cwd=REPOSITORY, check=True, capture_output=True, text=True, env={**os.environ, "RUST_BACKTRACE": "0"},
    ).stdout
    endings = [line.split(": ", 1)[1].split(" after ")[0] for line in python.splitlines() if line.startswith("seed ")]
    steps = [int(line.split(" after ")[1].split()[0]) for line in python.splitlines() if line.startswith("seed ")]
    rows = [line.split(",") for line in rust.splitlines()[1:] if line and line[0].isdigit()]
    assert len(rows) == len(endings) == 4
    for row, ending, n in zip(rows, endings, steps):
        assert (row[1], int(row[2])) == (ending, n)
