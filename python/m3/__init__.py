"""m3's skill environments (Pick, Place, Open/Close drawer and fridge, Navigate; mobile and
stationary) as Gymnasium environments and vector environments over the Rust core.

>>> import gymnasium, m3
>>> env = gymnasium.make("m3/PickMobile-v0")            # configs/skills/pick_mobile.toml
>>> env = m3.make("configs/skills/pick_mobile.toml", train="configs/train/cpu.toml")
>>> envs = m3.make_vec("configs/skills/pick_mobile.toml", num_envs=16, threads=2)

docs/python.md lists the environment ids, their spaces and the vector environment's rules.
"""

from __future__ import annotations

from pathlib import Path

import gymnasium as gym

from ._m3 import Error, Policy, episode_seed, repository
from .env import M3Env
from .vector import M3VectorEnv

__all__ = ["Error", "M3Env", "M3VectorEnv", "Policy", "episode_seed", "make", "make_vec", "repository", "environment_ids"]


def make(config, train=None, checkpoint=None, render_mode=None) -> M3Env:
    """The environment of any skill config file (relative paths are read from the current
    directory, else from the repository the package was built from)."""
    return M3Env(config, train=train, checkpoint=checkpoint, render_mode=render_mode)


def make_vec(config, num_envs: int, threads: int = 1, train=None) -> M3VectorEnv:
    """``num_envs`` environments of a skill config on ``threads`` Rust threads."""
    return M3VectorEnv(config, num_envs=num_envs, threads=threads, train=train)


def environment_id(config: Path) -> str:
    """``m3/PickMobile-v0`` for ``configs/skills/pick_mobile.toml``."""
    return "m3/" + "".join(word.capitalize() for word in config.stem.split("_")) + "-v0"


def _skill_configs() -> list[Path]:
    skills = Path(repository()) / "configs" / "skills"
    return sorted(skills.glob("*.toml")) + sorted((skills / "ablations").glob("*.toml"))


#: Every registered id and the skill config it makes.
environment_ids: dict[str, Path] = {environment_id(path): path for path in _skill_configs()}

for _id, _config in environment_ids.items():
    if _id not in gym.registry:
        gym.register(
            id=_id,
            entry_point="m3.env:M3Env",
            vector_entry_point="m3.vector:M3VectorEnv",
            kwargs={"config": str(_config)},
        )
