"""The vector environment: batched arrays, same-step autoreset, and N single environments' numbers."""

import gymnasium
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode

import m3
from conftest import LASER, fixed_action, skill

NUM_ENVS = 3
SEED = 7


def actions(space, step):
    return np.stack([fixed_action(space, step, env=i) for i in range(NUM_ENVS)])


@pytest.mark.parametrize("name", ["navigate_region", "pick_mobile"])
def test_the_vector_matches_n_single_environments(name):
    """Every row of every step equals environment i's own run, episode after episode, where
    environment i's k-th episode is M3Env.reset(seed=episode_seed(SEED, i, k))."""
    vector = m3.make_vec(skill(name), num_envs=NUM_ENVS, threads=2, train=LASER)
    singles = [m3.make(skill(name), train=LASER) for _ in range(NUM_ENVS)]
    episodes = [0] * NUM_ENVS
    observations, _ = vector.reset(seed=SEED)
    for i, env in enumerate(singles):
        single, _ = env.reset(seed=m3.episode_seed(SEED, i, 0))
        for key in single:
            np.testing.assert_array_equal(observations[key][i], single[key])
    ended_any = False
    for k in range(60):
        step = actions(vector.single_action_space, k)
        observations, rewards, terminated, truncated, info = vector.step(step)
        assert rewards.shape == (NUM_ENVS,) and rewards.dtype == np.float64
        for i, env in enumerate(singles):
            single, reward, single_terminated, single_truncated, single_info = env.step(step[i])
            assert (rewards[i], terminated[i], truncated[i]) == (reward, single_terminated, single_truncated)
            if single_terminated or single_truncated:
                ended_any = True
                assert info["_final_obs"][i] and info["_final_info"][i] and not info["_success"][i]
                for key in single:
                    np.testing.assert_array_equal(info["final_obs"][i][key], single[key])
                assert info["final_info"]["success"][i] == single_info["success"]
                assert info["final_info"]["failure"][i] == single_info["failure"]
                episodes[i] += 1
                single, _ = env.reset(seed=m3.episode_seed(SEED, i, episodes[i]))
            else:
                assert info["_success"][i] and info["force"][i] == single_info["force"]
            for key in single:
                np.testing.assert_array_equal(observations[key][i], single[key])
    if name == "navigate_region":
        assert ended_any, "the fixed actions call stop, so episodes end and reset within the run"
    vector.close()


def test_the_vector_speaks_gymnasiums_vector_contract():
    vector = gymnasium.make_vec("m3/NavigateRegion-v0", num_envs=2)
    assert isinstance(vector.unwrapped, m3.M3VectorEnv)
    assert vector.metadata["autoreset_mode"] == AutoresetMode.SAME_STEP
    observations, info = vector.reset(seed=1)
    assert info == {}
    assert observations["head_depth"].shape == (2, 128, 128, 1)
    assert vector.observation_space.contains(observations)
    assert vector.action_space == gymnasium.spaces.MultiDiscrete([20, 20])
    observations, rewards, terminated, truncated, info = vector.step(vector.action_space.sample())
    assert vector.observation_space.contains(observations)
    assert terminated.dtype == np.bool_ and truncated.dtype == np.bool_
    vector.close()


def test_reset_with_a_seed_starts_the_same_episodes_again():
    vector = m3.make_vec(skill("pick_mobile"), num_envs=2, train=LASER)
    first, _ = vector.reset(seed=3)
    vector.step(actions(vector.single_action_space, 0)[:2])
    vector.reset()
    again, _ = vector.reset(seed=3)
    for key in first:
        np.testing.assert_array_equal(first[key], again[key])
    vector.close()
