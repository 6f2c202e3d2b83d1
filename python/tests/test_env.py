"""The single environment: Gymnasium's contract, seeding, and the Rust environment's numbers."""

import json
import os
import subprocess

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import m3
from conftest import LASER, REPOSITORY, fixed_action, skill


@pytest.mark.parametrize("env_id", sorted(m3.environment_ids))
def test_every_registered_environment_passes_gymnasiums_checker(env_id):
    env = gymnasium.make(env_id)
    check_env(env.unwrapped, skip_render_check=True)
    env.close()


def test_every_skill_config_is_registered():
    configs = sorted((REPOSITORY / "configs" / "skills").glob("*.toml"))
    assert configs
    registered = {path.resolve() for path in m3.environment_ids.values()}
    assert {path.resolve() for path in configs} <= registered
    assert m3.environment_ids["m3/PickMobile-v0"].name == "pick_mobile.toml"


def test_spaces_are_the_configs_observations_and_actions():
    pick = m3.make(skill("pick_mobile"))
    assert isinstance(pick.action_space, gymnasium.spaces.Box) and pick.action_space.shape == (10,)
    assert pick.observation_space["head_depth"].shape == (128, 128, 1)
    assert pick.observation_space["arm_joints"].shape == (7,)
    navigate = m3.make(skill("navigate_region"), train=LASER)
    assert navigate.action_space == gymnasium.spaces.Discrete(20)
    assert navigate.observation_space["laser"].shape == (32,)
    assert "head_depth" not in navigate.observation_space.spaces


def run(env, seed, steps):
    """Rewards, terminations and truncations of `steps` fixed actions from `seed`."""
    observation, _ = env.reset(seed=seed)
    trace, observations = [], [observation]
    for k in range(steps):
        observation, reward, terminated, truncated, info = env.step(fixed_action(env.action_space, k))
        trace.append((reward, terminated, truncated))
        observations.append(observation)
        if terminated or truncated:
            break
    return trace, observations


def test_the_same_seed_gives_the_same_trajectory():
    env = m3.make(skill("pick_mobile"), train=LASER)
    first, first_observations = run(env, 11, 40)
    second, second_observations = run(env, 11, 40)
    assert first == second
    for a, b in zip(first_observations, second_observations):
        for name in a:
            np.testing.assert_array_equal(a[name], b[name])
    other, _ = run(env, 12, 40)
    assert other != first


@pytest.mark.parametrize("name", ["pick_mobile", "navigate_region"])
def test_rewards_equal_the_rust_environments_to_the_last_bit(name):
    steps, seed = 60, 5
    command = ["cargo", "run", "--release", "--quiet", "--example", "fixed_actions", "--", "trace", skill(name), str(seed), str(steps), str(LASER)]
    rust = subprocess.run(command, cwd=REPOSITORY, check=True, capture_output=True, text=True, env={**os.environ, "RUST_BACKTRACE": "0"})
    expected = [json.loads(line) for line in rust.stdout.splitlines()]
    trace, _ = run(m3.make(skill(name), train=LASER), seed, steps)
    assert len(trace) == len(expected) > 0
    for (reward, terminated, truncated), want in zip(trace, expected):
        assert np.float64(reward).view(np.uint64) == int(want["reward_bits"], 16)
        assert (terminated, truncated) == (want["terminated"], want["truncated"])


def test_info_reports_success_failure_and_force():
    env = m3.make(skill("navigate_region"), train=LASER)
    env.reset(seed=3)
    # Action 7 calls stop: away from the goal the episode fails, so saying why.
    _, _, terminated, truncated, info = env.step(7)
    assert terminated and not truncated
    assert info["success"] is False
    assert info["failure_kind"] == "stopped_away" and isinstance(info["failure"], str)
    assert info["force"] == 0.0 and info["accumulated_force"] == 0.0


def test_render_draws_the_third_person_camera_and_the_head_depth():
    rgb = m3.make(skill("pick_mobile"), train=LASER, render_mode="rgb_array")
    rgb.reset(seed=0)
    picture = rgb.render()
    assert picture.shape == (240, 320, 3) and picture.dtype == np.uint8
    assert picture.std() > 5, "a picture with something in it"
    depth = m3.make(skill("pick_mobile"), train=LASER, render_mode="depth_array")
    depth.reset(seed=0)
    metres = depth.render()
    assert metres.shape == (128, 128, 1) and metres.dtype == np.float32
    assert 0.1 < np.median(metres) < 10.0


def test_a_committed_checkpoint_acts_through_the_rust_policy():
    checkpoint = REPOSITORY / "checkpoints" / "cpu" / "pick_mobile" / "seed0" / "checkpoint.safetensors"
    env = m3.make(skill("pick_mobile"), checkpoint=checkpoint)
    assert "laser" in env.observation_space.spaces, "the observations the checkpoint was trained with"
    policy = m3.Policy(str(checkpoint), skill("pick_mobile"))
    observation, _ = env.reset(seed=0)
    policy.reset()
    actions = []
    for _ in range(200):
        action = np.asarray(policy.act(observation), dtype=np.float32)
        assert env.action_space.contains(np.clip(action, -1, 1))
        actions.append(action)
        observation, _, terminated, truncated, _ = env.step(np.clip(action, -1, 1))
        if terminated or truncated:
            break
    assert len({a.tobytes() for a in actions}) > 1, "the policy's actions follow its observations"
