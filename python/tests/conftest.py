"""Shared by the tests: the repository's configs and the fixed action sequences."""

from pathlib import Path

import numpy as np
import pytest

import m3

REPOSITORY = Path(m3.repository())
LASER = Path(__file__).with_name("laser.toml")


def skill(name: str) -> str:
    return str(REPOSITORY / "configs" / "skills" / f"{name}.toml")


def fixed_action(space, step: int, env: int = 0):
    """A deterministic action for `step` that is the same bits in Rust's
    examples/fixed_actions.rs: continuous values ((3k + 5j + 7i) mod 11) / 5 − 1 in float32,
    discrete indices (3k + 7i) mod 20."""
    if hasattr(space, "n"):
        return (3 * step + 7 * env) % space.n
    j = np.arange(space.shape[0])
    return (np.float32((3 * step + 5 * j + 7 * env) % 11) / np.float32(5.0) - np.float32(1.0)).astype(np.float32)


@pytest.fixture
def laser_config():
    return str(LASER)
