"""N m3 skill environments on Rust threads as one Gymnasium vector environment (docs/python.md)."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.vector import AutoresetMode
from gymnasium.vector.utils import batch_space

from . import _m3
from .env import action_space, observation_space


class M3VectorEnv(gym.vector.VectorEnv):
    """``num_envs`` environments of a skill config stepped together on ``threads`` Rust threads.

    One ``step`` moves every environment with Python's lock released and gives the
    observations as arrays batched on the first axis. An environment whose episode ends resets
    in that same step (``AutoresetMode.SAME_STEP``): its row of the observations is the next
    episode's first, ``info["final_obs"][i]`` the observation it ended with and
    ``info["final_info"]`` that step's info (masked by ``info["_final_info"]``). Environment i's
    k-th episode after ``reset(seed=s)`` is the one ``M3Env.reset(seed=m3.episode_seed(s, i, k))``
    gives.
    """

    metadata = {"autoreset_mode": AutoresetMode.SAME_STEP, "render_modes": []}

    def __init__(self, config, num_envs: int, threads: int = 1, train=None):
        self._envs = _m3.VecEnv(str(config), num_envs, threads, 0, None if train is None else str(train))
        self.num_envs = num_envs
        self.single_observation_space = observation_space(self._envs.observation_parts())
        self.single_action_space = action_space(self._envs.action_kind())
        self.observation_space = batch_space(self.single_observation_space, num_envs)
        self.action_space = batch_space(self.single_action_space, num_envs)
        self._discrete = isinstance(self.single_action_space, gym.spaces.Discrete)
        self._seeded = False

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        if seed is not None and not isinstance(seed, (int, np.integer)):
            raise ValueError("reset takes one seed for the whole vector (environment i's episodes follow from it: m3.episode_seed)")
        super().reset(seed=seed)
        if seed is None and not self._seeded:
            seed = int(self.np_random.integers(2**63))
        self._seeded = True
        return self._envs.reset(None if seed is None else int(seed)), {}

    def step(self, actions):
        if self._discrete:
            rows = np.asarray(actions).reshape(self.num_envs, 1).astype(np.float32)
        else:
            rows = np.ascontiguousarray(actions, dtype=np.float32)
        observations, rewards, terminated, truncated, step_info, ended, finals = self._envs.step(rows)
        ended_mask = np.zeros(self.num_envs, dtype=np.bool_)
        ended_mask[ended] = True
        # The step's info belongs to the episodes that go on; an ended one's is its final_info
        # (its row of the info is the new episode's, which has none).
        info = masked(step_info, ~ended_mask)
        if ended:
            final_obs = np.full(self.num_envs, None, dtype=object)
            for row, i in enumerate(ended):
                final_obs[i] = {name: values[row] for name, values in finals.items()}
            info.update(final_obs=final_obs, _final_obs=ended_mask, final_info=masked(step_info, ended_mask), _final_info=ended_mask.copy())
        return (
            observations,
            np.asarray(rewards, dtype=np.float64),
            np.asarray(terminated, dtype=np.bool_),
            np.asarray(truncated, dtype=np.bool_),
            info,
        )

    def close_extras(self, **kwargs):
        self._envs.close()


def masked(info: dict, mask: np.ndarray) -> dict:
    """Gymnasium's vector info: each key an array over the environments, with a ``_key`` mask
    of those that have it (the others zero or None)."""
    out = {}
    for key, values in info.items():
        if isinstance(values, list):
            array = np.full(len(values), None, dtype=object)
            array[mask] = np.asarray(values, dtype=object)[mask]
        else:
            array = np.where(mask, values, np.zeros_like(values))
        out[key], out[f"_{key}"] = array, mask.copy()
    return out
