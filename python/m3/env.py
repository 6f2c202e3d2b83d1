"""One m3 skill environment as a Gymnasium environment (docs/python.md)."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from . import _m3

#: The picture sizes ``render`` draws (width, height): the third-person RGB and the head depth.
RGB_SIZE = (320, 240)
DEPTH_SIZE = (128, 128)


def observation_space(parts) -> spaces.Dict:
    """The Dict of Boxes for the observation parts the Rust side describes."""
    return spaces.Dict(
        {name: spaces.Box(low, high, tuple(shape), np.float32) for name, shape, low, high in parts}
    )


def action_space(kind: tuple[str, int]) -> spaces.Space:
    """Discrete(20) for navigation's actions, else Box(-1, 1, (10,))."""
    name, size = kind
    if name == "discrete":
        return spaces.Discrete(size)
    return spaces.Box(-1.0, 1.0, (size,), np.float32)


def action_values(space: spaces.Space, action) -> list[float]:
    """An action as the Rust environment takes it: the index of a discrete one as one value."""
    if isinstance(space, spaces.Discrete):
        value = np.asarray(action)
        if value.shape not in ((), (1,)):
            raise ValueError(f"invalid action: a discrete action is one index, not an array of shape {value.shape}")
        return [float(value.reshape(()))]
    values = np.asarray(action, dtype=np.float32)
    if values.shape != space.shape:
        raise ValueError(f"invalid action: shape {values.shape}, the environment takes {space.shape}")
    return values.tolist()


class M3Env(gym.Env):
    """A skill's environment from its config file (``configs/skills/*.toml``).

    ``train`` (a training config, e.g. ``configs/train/cpu.toml``) turns its observations and
    episodes as that training does; ``checkpoint`` gives it the observations a checkpoint's
    policy was trained with. ``terminated`` is the subtask's end (success or failure),
    ``truncated`` its time limit; ``info`` has ``success``, ``failure`` (the reason, or None),
    ``failure_kind``, ``force`` and ``accumulated_force`` (N) and ``base_blocked``.
    """

    metadata = {"render_modes": ["rgb_array", "depth_array"], "render_fps": 30}

    def __init__(self, config, train=None, checkpoint=None, render_mode: str | None = None):
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode {render_mode!r} is not one of {self.metadata['render_modes']}")
        self._env = _m3.Env(str(config), None if train is None else str(train), None if checkpoint is None else str(checkpoint))
        self.observation_space = observation_space(self._env.observation_parts())
        self.action_space = action_space(self._env.action_kind())
        self.render_mode = render_mode
        self._seeded = False

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        if seed is not None:
            self._seeded = True
            observation = self._env.reset(seed)
        elif not self._seeded:
            # Gymnasium's rule: an environment never seeded starts from fresh entropy.
            self._seeded = True
            observation = self._env.reset(int(self.np_random.integers(2**63)))
        else:
            observation = self._env.reset(None)
        return observation, {}

    def step(self, action):
        return self._env.step(action_values(self.action_space, action))

    def render(self):
        if self.render_mode == "rgb_array":
            return self._env.render(False, *RGB_SIZE)
        if self.render_mode == "depth_array":
            return self._env.render(True, *DEPTH_SIZE)
        return None

    def close(self):
        self._env.close()
        super().close()
