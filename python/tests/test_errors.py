"""Bad input gets a Python exception with the Rust error's text, and the environment lives on."""

import numpy as np
import pytest

import m3
from conftest import LASER, REPOSITORY, fixed_action, skill


def test_a_config_that_does_not_exist():
    with pytest.raises(m3.Error, match="no_such_skill.toml"):
        m3.make("configs/skills/no_such_skill.toml")
    with pytest.raises(m3.Error, match="no_such_skill.toml"):
        m3.make_vec("configs/skills/no_such_skill.toml", num_envs=2)


def test_a_malformed_config_names_its_file(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text('episodes = "episodes/tidy_house/cross_configuration.jsonl.gz"\ninitial_state = "mobile"\nmax_steps = 0\n[subtask]\nkind = "pick"\n[observation]\nsensors = ["holding"]\n')
    with pytest.raises(m3.Error, match=r"bad\.toml.*max_steps"):
        m3.make(bad)


def test_an_action_of_the_wrong_shape_or_with_nan_changes_nothing():
    env = m3.make(skill("pick_mobile"), train=LASER)
    env.reset(seed=0)
    with pytest.raises(ValueError, match="shape"):
        env.step(np.zeros(9, dtype=np.float32))
    nan = np.zeros(10, dtype=np.float32)
    nan[3] = np.nan
    with pytest.raises(ValueError, match="NaN"):
        env.step(nan)
    # The environment is still usable.
    env.step(fixed_action(env.action_space, 0))


def test_a_discrete_action_out_of_range():
    env = m3.make(skill("navigate_region"), train=LASER)
    env.reset(seed=0)
    with pytest.raises(ValueError, match="not an integer in 0..20"):
        env.step(20)


def test_the_vectors_actions_are_checked_before_any_environment_moves():
    vector = m3.make_vec(skill("pick_mobile"), num_envs=2, train=LASER)
    vector.reset(seed=0)
    with pytest.raises(ValueError, match="shape"):
        vector.step(np.zeros((3, 10), dtype=np.float32))
    bad = np.zeros((2, 10), dtype=np.float32)
    bad[1, 0] = np.nan
    with pytest.raises(ValueError, match="environment 1"):
        vector.step(bad)
    vector.step(np.zeros((2, 10), dtype=np.float32))
    vector.close()
    with pytest.raises(m3.Error, match="closed"):
        vector.step(np.zeros((2, 10), dtype=np.float32))


def test_stepping_before_reset_or_after_close():
    env = m3.make(skill("pick_mobile"), train=LASER)
    with pytest.raises(m3.Error, match="call reset"):
        env.step(np.zeros(10, dtype=np.float32))
    env.reset(seed=0)
    env.close()
    with pytest.raises(m3.Error, match="closed"):
        env.step(np.zeros(10, dtype=np.float32))
    with pytest.raises(m3.Error, match="closed"):
        env.reset(seed=0)


def test_a_checkpoint_for_another_skill_or_a_corrupt_one(tmp_path):
    checkpoint = REPOSITORY / "checkpoints" / "cpu" / "pick_mobile" / "seed0" / "checkpoint.safetensors"
    with pytest.raises(m3.Error, match="was trained for"):
        m3.Policy(str(checkpoint), skill("place_mobile"))
    # A checkpoint written with its tensors' checksums (the CPU-budget ones predate them).
    checked = REPOSITORY / "checkpoints" / "recipe" / "baseline" / "pick_mobile" / "seed0" / "checkpoint.safetensors"
    corrupt = tmp_path / "checkpoint.safetensors"
    data = bytearray(checked.read_bytes())
    data[-100] ^= 0xFF
    corrupt.write_bytes(bytes(data))
    with pytest.raises(m3.Error, match="corrupt"):
        m3.Policy(str(corrupt), skill("pick_mobile"))
