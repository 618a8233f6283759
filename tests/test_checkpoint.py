"""Checkpoint layout checks: a per-step metric or an episode-state entry added or dropped since
a checkpoint was written does not stop a resume; any other difference in the state is a clear
error."""

import jax.numpy as jnp
import numpy as np
import pytest
from flax import struct

from skaterl.train import checkpoint as ckpt


@struct.dataclass
class EnvState:
    obs: jnp.ndarray
    metrics: dict
    info: dict


@struct.dataclass
class Carry:
    env_state: EnvState
    params: jnp.ndarray


def _carry(metrics, obs_size=3, info=None):
    info = {"phase": jnp.float32(0.25)} if info is None else info
    return Carry(EnvState(jnp.arange(obs_size, dtype=jnp.float32),
                          {k: jnp.float32(v) for k, v in metrics.items()}, info),
                 jnp.ones(2, jnp.float32))


def test_a_checkpoint_resumes_after_a_metric_was_added_or_dropped(tmp_path):
    ckpt.save(tmp_path, 7, _carry({"speed": 1.5, "old": 2.0}), {"task": "skate"})
    tree, meta = ckpt.load(tmp_path / "00000007", _carry({"speed": 0.0, "new": 0.0}),
                           {"task": "skate"})
    assert meta["iteration"] == 7
    assert float(tree.env_state.metrics["speed"]) == 1.5          # kept from the checkpoint
    assert float(tree.env_state.metrics["new"]) == 0.0            # the template's value
    np.testing.assert_array_equal(tree.env_state.obs, [0, 1, 2])


def test_a_checkpoint_resumes_after_the_task_added_or_dropped_episode_state(tmp_path):
    ckpt.save(tmp_path, 3, _carry({}, info={"phase": jnp.float32(0.6), "old": jnp.int32(4)}),
              {"task": "skate"})
    fresh = {"phase": jnp.float32(0.0), "history": jnp.zeros((4, 2), jnp.float32)}
    tree, _ = ckpt.load(tmp_path / "00000003", _carry({}, info=fresh), {"task": "skate"})
    assert float(tree.env_state.info["phase"]) == pytest.approx(0.6)   # kept
    np.testing.assert_array_equal(tree.env_state.info["history"], np.zeros((4, 2)))  # fresh
    assert "old" not in tree.env_state.info


def test_any_other_layout_change_is_a_clear_error(tmp_path):
    ckpt.save(tmp_path, 1, _carry({"speed": 1.5}), {"task": "skate"})
    with pytest.raises(ckpt.CheckpointError, match="obs is float32"):
        ckpt.load(tmp_path / "00000001", _carry({"speed": 0.0}, obs_size=4), {"task": "skate"})
    with pytest.raises(ckpt.CheckpointError, match="task = 'skate', this run needs 'walk'"):
        ckpt.load(tmp_path / "00000001", _carry({"speed": 0.0}), {"task": "walk"})


def test_a_critic_whose_inputs_grew_resumes_with_zeros_for_the_new_ones():
    """The critic's first layer (and its moments) gains zero rows, the privileged inputs kept
    in the episode state zero entries at the end (a task that added one, e.g. the free foot's
    share); any other leaf, or a shrunk one, is left as saved for the shape check to refuse."""
    kernel = "train.params.value['params']['hidden_0']['kernel']"
    got = np.arange(6.0).reshape(3, 2)
    np.testing.assert_array_equal(ckpt._widened_critic(kernel, got, np.zeros((4, 2))),
                                  [[0, 1], [2, 3], [4, 5], [0, 0]])
    inputs = ".env_state.info['privileged']"
    saved = np.ones((1, 2, 3))
    widened = ckpt._widened_critic(inputs, saved, np.zeros((1, 2, 4)))
    assert widened.shape == (1, 2, 4) and np.all(widened[..., 3] == 0)
    assert ckpt._widened_critic(inputs, saved, np.zeros((1, 2, 2))).shape == (1, 2, 3)
    assert ckpt._widened_critic(".env_state.info['phase']", saved,
                                np.zeros((1, 2, 4))).shape == (1, 2, 3)
