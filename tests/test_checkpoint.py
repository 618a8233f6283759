"""Checkpoint layout checks: a per-step metric or an episode-state entry added or dropped since
a checkpoint was written does not stop a resume; any other difference in the state is a clear
error."""

from pathlib import Path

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


def test_a_trailing_window_resized_by_the_config_keeps_its_newest_entries(tmp_path):
    """`reward.deck_tracking_average_s` set anew on a resume: the deck's velocity window, newest
    first, is cut to the new length or grown with episode-start (template) entries at its old
    end; the same entry under another name is refused as any resized leaf is."""
    history = jnp.arange(8.0, dtype=jnp.float32).reshape(1, 4, 2) + 1
    ckpt.save(tmp_path, 5, _carry({}, info={"deck_velocity_history": history}),
              {"task": "skate"})
    for length in (1, 4, 6):
        fresh = {"deck_velocity_history": jnp.full((1, length, 2), -1.0, jnp.float32)}
        tree, _ = ckpt.load(tmp_path / "00000005", _carry({}, info=fresh), {"task": "skate"})
        got = np.asarray(tree.env_state.info["deck_velocity_history"])
        kept = min(length, 4)
        np.testing.assert_array_equal(got[:, :kept], np.asarray(history)[:, :kept])
        assert got.shape == (1, length, 2) and np.all(got[:, kept:] == -1.0)
    ckpt.save(tmp_path, 6, _carry({}, info={"other_history": history}), {"task": "skate"})
    with pytest.raises(ckpt.CheckpointError, match=r"other_history'\] is float32\[1, 4, 2\]"):
        ckpt.load(tmp_path / "00000006",
                  _carry({}, info={"other_history": jnp.zeros((1, 2, 2), jnp.float32)}),
                  {"task": "skate"})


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
    same = (0, 0)
    np.testing.assert_array_equal(ckpt._widened(kernel, got, np.zeros((4, 2)), same, None),
                                  [[0, 1], [2, 3], [4, 5], [0, 0]])
    inputs = ".env_state.info['privileged']"
    saved = np.ones((1, 2, 3))
    widened = ckpt._widened(inputs, saved, np.zeros((1, 2, 4)), same, None)
    assert widened.shape == (1, 2, 4) and np.all(widened[..., 3] == 0)
    assert ckpt._widened(inputs, saved, np.zeros((1, 2, 2)), same, None).shape == (1, 2, 3)
    assert ckpt._widened(".env_state.info['phase']", saved, np.zeros((1, 2, 4)), same,
                         None).shape == (1, 2, 3)


def test_an_observation_grown_at_its_end_enters_both_networks_at_zero_weight():
    """Observed 2 → 3 inputs and 1 → 2 privileged ones: the actor's first layer gains a zero
    row at the end, the critic's one after the observation's rows and one at the very end;
    the normaliser's statistics for the new input start as given (mean 0); the observations in
    the state read 0. Layouts that do not begin alike are refused, naming where they part."""
    grown = (2, 3)
    starts = {"std": np.array([[0.5]]), "summed_variance": np.array([[10.0]])}   # one device
    actor = "train.opt_state[1][0].mu.policy['params']['hidden_0']['kernel']"
    got = np.arange(4.0).reshape(1, 2, 2) + 1
    np.testing.assert_array_equal(ckpt._widened(actor, got, np.zeros((1, 3, 2)), grown, starts),
                                  [[[1, 2], [3, 4], [0, 0]]])
    critic = "train.params.value['params']['hidden_0']['kernel']"
    got = np.arange(6.0).reshape(1, 3, 2) + 1      # rows: obs 0, obs 1, privileged 0
    np.testing.assert_array_equal(
        ckpt._widened(critic, got, np.zeros((1, 5, 2)), grown, starts),
        [[[1, 2], [3, 4], [0, 0], [5, 6], [0, 0]]])
    for leaf, fill in (("mean", 0.0), ("std", 0.5), ("summed_variance", 10.0)):
        out = ckpt._widened(f".train.normalizer.{leaf}", np.full((1, 2), 7.0), np.zeros((1, 3)),
                            grown, starts)
        np.testing.assert_array_equal(out, [[7.0, 7.0, fill]])
    for obs in (".env_state.obs", ".env_state.info['first_obs']"):
        out = ckpt._widened(obs, np.full((1, 5, 2), 7.0), np.zeros((1, 5, 3)), grown, starts)
        assert out.shape == (1, 5, 3) and not np.any(out[..., 2]) and np.all(out[..., :2] == 7)

    path = Path("run/checkpoints/00000003")
    layout = [["a", 1], ["b", 1]]
    run = ckpt.Observed(layout + [["c", 1]], own=2, like={"c": "a"})
    assert ckpt._observed(path, {"observation_size": 2, "observation_layout": layout},
                          run) == (2, 3)
    assert ckpt._observed(path, {"observation_size": 3}, run) == (3, 3)
    # a checkpoint that recorded no layout observed the task's own parts, and maybe more
    assert ckpt._observed(path, {"observation_size": 2}, run) == (2, 3)
    with pytest.raises(ckpt.CheckpointError, match=r"observation_size = 1, this run needs 3"):
        ckpt._observed(path, {"observation_size": 1}, run)
    with pytest.raises(ckpt.CheckpointError, match=r"observation_size = 2, this run needs 3: "
                                                   r"only inputs added at the end .* part 0 "
                                                   r"\(b against a\)"):
        ckpt._observed(path, {"observation_size": 2, "observation_layout": layout[::-1]}, run)
    with pytest.raises(ckpt.CheckpointError, match="observation_size = 4"):
        ckpt._observed(path, {"observation_size": 4}, run)
