"""Checkpoints: every array a run needs to continue exactly, as npz, written atomically.

    checkpoints/<iteration:08d>/meta.json         what it is (task, sizes, step, tree paths)
    checkpoints/<iteration:08d>/process_<i>.npz   that process's arrays, one leaf each

A checkpoint is built in a hidden folder and renamed into place, so a crash never leaves a
half-written one where `latest` looks. Loading checks the format, the task and the shape and
dtype of every leaf against the state the run expects, and says which one differs.
"""

from __future__ import annotations

import dataclasses
import json
import os
import re
import shutil
import zipfile
from pathlib import Path

import jax
import numpy as np

FORMAT = "skaterl-checkpoint"
VERSION = 1


class CheckpointError(ValueError):
    pass


def _leaves(tree):
    paths_leaves, treedef = jax.tree_util.tree_flatten_with_path(tree)
    return ([jax.tree_util.keystr(p) for p, _ in paths_leaves],
            [leaf for _, leaf in paths_leaves], treedef)


def save(directory: Path, iteration: int, tree, meta: dict, process_index: int = 0,
         keep: int = 3) -> Path:
    """Writes `tree` (host copy) as checkpoint `iteration`; keeps the newest `keep`."""
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    final = directory / f"{iteration:08d}"
    tmp = directory / f".tmp-{iteration:08d}-{process_index}-{os.getpid()}"
    shutil.rmtree(tmp, ignore_errors=True)
    tmp.mkdir()
    paths, leaves, _ = _leaves(jax.device_get(tree))
    np.savez(tmp / f"process_{process_index}.npz",
             **{f"leaf_{i:05d}": np.asarray(x) for i, x in enumerate(leaves)})
    if process_index == 0:
        (tmp / "meta.json").write_text(json.dumps(
            {"format": FORMAT, "version": VERSION, "iteration": iteration, **meta,
             "paths": paths}, indent=1))
    try:
        os.replace(tmp, final)
    except OSError:                  # another process of this run made it first: add our files
        if not final.is_dir():
            raise
        for file in tmp.iterdir():
            os.replace(file, final / file.name)
        shutil.rmtree(tmp)
    for old in sorted(p for p in directory.iterdir() if p.name.isdigit())[:-keep]:
        shutil.rmtree(old, ignore_errors=True)
    return final


def _complete(path: Path) -> bool:
    """meta.json and every process's arrays are there (processes add theirs one by one)."""
    try:
        meta = json.loads((path / "meta.json").read_text())
    except (OSError, ValueError):
        return False
    return all((path / f"process_{i}.npz").is_file() for i in range(meta.get("num_processes", 1)))


def latest(directory: Path) -> Path | None:
    """The newest complete checkpoint in `directory`, or None."""
    done = complete(directory)
    return done[-1] if done else None


def complete(directory: Path, start: int = 0) -> list[Path]:
    """Every complete checkpoint in `directory` from iteration `start` on, oldest first."""
    directory = Path(directory)
    if not directory.is_dir():
        return []
    return sorted((p for p in directory.iterdir()
                   if p.name.isdigit() and int(p.name) >= start and _complete(p)),
                  key=lambda p: int(p.name))


def read_meta(path: Path) -> dict:
    path = Path(path)
    try:
        meta = json.loads((path / "meta.json").read_text())
    except FileNotFoundError:
        raise CheckpointError(f"{path} is not a checkpoint: no meta.json") from None
    except (json.JSONDecodeError, UnicodeDecodeError) as e:
        raise CheckpointError(f"{path}/meta.json is corrupt: {e}") from None
    if meta.get("format") != FORMAT or meta.get("version") != VERSION:
        raise CheckpointError(f"{path} is not a {FORMAT} v{VERSION} checkpoint "
                              f"(format {meta.get('format')!r}, version {meta.get('version')!r})")
    return meta


# Leaves recomputed on every step (a task's per-step metrics): a checkpoint written before a
# metric was added or removed still resumes exactly.
STEP_OUTPUTS = ".env_state.metrics["
# Episode state (`info`): a checkpoint written before a task added an entry resumes with that
# entry at its value in `template`, a freshly reset batch (its episode-start value); an entry
# the task no longer has is dropped.
EPISODE_STATE = ".env_state.info["


# The critic's first layer, in the parameters and in the optimiser's moments: a checkpoint
# whose critic read fewer inputs (a run resumed with `privileged_critic` turned on) resumes with
# the saved layer and the new inputs' rows at 0, so the critic starts as the saved one.
CRITIC_FIRST_LAYER = "value['params']['hidden_0']['kernel']"


# The critic's inputs themselves, carried in the episode state: a checkpoint from before a task
# added privileged inputs (at the end) resumes with them at 0 until the next step sets them.
PRIVILEGED_INPUTS = ".env_state.info['privileged']"


# Trailing windows in the episode state, newest entry first along the given axis, whose length
# a config sets (`reward.deck_tracking_average_s`): a run resumed with another length keeps the
# newest entries that fit, and a longer window's older end starts as the template's (episode
# start) entries.
WINDOWS = {".env_state.info['deck_velocity_history']": -2}


# The policy's observation, grown at its end (a run resumed with `observe_roll_pitch_rate`
# turned on): the new inputs enter both networks' first layers at zero weight (the critic's
# rows go after the observation's, before its privileged inputs), so the actor acts and the
# critic values as the saved ones did. The normaliser's statistics for them start as those of
# the part each is `like` (mean 0: the roll and pitch rates as the yaw rate, same gyro and
# scale), weighed as the count it has seen; the observation in the state reads 0 until the
# next step observes them, as a rest start's rates are. Leaf-name ending → axis, and what the
# new entries start as (a number, or the `_observation_starts` entry of that name).
OBSERVATION_LEAVES = {
    "policy['params']['hidden_0']['kernel']": (-2, 0.0),
    CRITIC_FIRST_LAYER: (-2, 0.0),
    ".train.normalizer.mean": (-1, 0.0),
    ".train.normalizer.std": (-1, "std"),
    ".train.normalizer.summed_variance": (-1, "summed_variance"),
    ".env_state.obs": (-1, 0.0),
    ".env_state.info['first_obs']": (-1, 0.0),
}


@dataclasses.dataclass(frozen=True)
class Observed:
    """The run's observation, to resume a checkpoint that observed less (`load`)."""

    layout: list[tuple[str, int]]   # (part, size) in order
    own: int                        # the leading parts the task always observes; a checkpoint
                                    # that recorded no layout observed these and maybe more
    like: dict[str, str]            # an added part → the part its statistics start from

    @classmethod
    def of(cls, task) -> Observed:
        return cls([(p.name, p.size) for p in task.observed_parts()],
                   len(task.observation_parts()),
                   {p.name: p.like for p in task.added_parts() if p.like})

    def offsets(self) -> dict[str, int]:
        out, at = {}, 0
        for name, size in self.layout:
            out[name] = at
            at += size
        return out


def _insert(got: np.ndarray, axis: int, at: int, size: int, fill) -> np.ndarray:
    """`got` with `size` entries of `fill` (broadcast over the leading axes) inserted before
    index `at` of `axis` (< 0)."""
    axis += got.ndim
    shape = list(got.shape)
    shape[axis] = size
    fill = np.reshape(fill, np.shape(fill) + (1,) * (got.ndim - np.ndim(fill)))
    block = np.broadcast_to(fill, shape).astype(got.dtype)
    return np.concatenate([got[(slice(None),) * axis + (slice(None, at),)], block,
                           got[(slice(None),) * axis + (slice(at, None),)]], axis=axis)


def _widened(name: str, got: np.ndarray, want, observed: tuple[int, int],
             starts: dict | None = None) -> np.ndarray:
    """`got` grown to `want`'s shape where the inputs grew: the observation from `observed`
    = (saved, new) sizes (`OBSERVATION_LEAVES`, the new entries' `starts`), then the critic's
    privileged inputs at the end (zero rows of its first layer and its moments, zero
    entries); else `got`."""
    shape = tuple(np.shape(want))
    old, new = observed
    for ending, (axis, fill) in OBSERVATION_LEAVES.items():
        if (new > old and name.endswith(ending) and got.ndim == len(shape) >= -axis
                and got.shape[axis] >= old):
            got = _insert(got, axis, old, new - old, starts[fill] if isinstance(fill, str)
                          else fill)
            break
    axis = (-2 if name.endswith(CRITIC_FIRST_LAYER)
            else -1 if name.endswith(PRIVILEGED_INPUTS) else None)
    if axis is None or got.ndim != len(shape) or got.ndim < -axis:
        return got
    at = axis + got.ndim
    if (got.shape[:at] != shape[:at] or got.shape[at + 1:] != shape[at + 1:]
            or got.shape[at] >= shape[at]):
        return got
    return _insert(got, axis, got.shape[at], shape[at] - got.shape[at], 0.0)


def _rewindowed(name: str, got: np.ndarray, want) -> np.ndarray:
    """`got` cut or grown along a trailing window's axis (`WINDOWS`) to `want`'s length, the
    newest entries kept and any older ones added from `want`; else `got`."""
    axis = next((a for ending, a in WINDOWS.items() if name.endswith(ending)), None)
    shape = tuple(np.shape(want))
    if axis is None or got.ndim != len(shape) or got.ndim < -axis:
        return got
    at = axis + got.ndim
    if got.shape[:at] != shape[:at] or got.shape[at + 1:] != shape[at + 1:]:
        return got
    index = (slice(None),) * at
    kept = got[index + (slice(None, shape[at]),)]
    older = np.asarray(want)[index + (slice(kept.shape[at], None),)].astype(got.dtype)
    return np.concatenate([kept, older], axis=at)


def _observed(path: Path, meta: dict, observation: Observed | None) -> tuple[int, int]:
    """(saved, new) observation sizes. The saved layout must begin the new one; a checkpoint
    that recorded none must have observed the task's own parts and some of the added ones."""
    old = meta.get("observation_size")
    if observation is None or old is None:
        return 0, 0
    layout = [list(p) for p in observation.layout]
    sizes = np.cumsum([0] + [size for _, size in layout])
    new = int(sizes[-1])
    saved = meta.get("observation_layout")
    begins = (layout[:len(saved)] == saved if saved is not None
              else old in sizes[observation.own:].tolist())
    if not begins:
        first = next((i for i, (a, b) in enumerate(zip(saved or [], layout)) if a != b), None)
        where = (f"; they differ from part {first} ({saved[first][0]} against "
                 f"{layout[first][0]})" if first is not None else "")
        raise CheckpointError(
            f"checkpoint {path} has observation_size = {old}, this run needs {new}: only "
            f"inputs added at the end of the observation resume{where}")
    return old, new


def _observation_starts(data, saved: dict, observation: Observed,
                        observed: tuple[int, int]) -> dict:
    """The normaliser's std and summed variance for the new inputs (per device): each `like`
    part's (its first entry), else 1, weighed as the saved count of observations."""
    prefix = ".train.normalizer."
    std = np.asarray(data[f"leaf_{saved[prefix + 'std']:05d}"], np.float64)
    if prefix + "count" in saved:
        count = np.asarray(data[f"leaf_{saved[prefix + 'count']:05d}"], np.float64)
    else:                            # brax's UInt64 count, in halves
        hi, lo = (np.asarray(data[f"leaf_{saved[f'{prefix}count.{h}']:05d}"], np.float64)
                  for h in ("hi", "lo"))
        count = hi * 2.0 ** 32 + lo
    old, new = observed
    offsets = observation.offsets()
    start = np.ones(std.shape[:-1] + (new - old,))
    for name, size in observation.layout:
        like = observation.like.get(name)
        if offsets[name] >= old and like in offsets and offsets[like] < old:
            at = offsets[name] - old
            start[..., at:at + size] = std[..., offsets[like], None]
    return {"std": start, "summed_variance": count[..., None] * start ** 2}


def load(path: Path, template, expect: dict, process_index: int = 0,
         observation: Observed | None = None):
    """The checkpoint's arrays in the structure of `template`, after checking `expect`
    (e.g. task, observation size) against its meta and every leaf's shape and dtype. With
    `observation`, the run's, a checkpoint that observed less at the end resumes grown
    (`OBSERVATION_LEAVES`); its size and layout are checked there, not in `expect`."""
    path = Path(path)
    meta = read_meta(path)
    observed = _observed(path, meta, observation)
    for key, value in expect.items():
        if observation is not None and key in ("observation_size", "observation_layout"):
            continue
        if meta.get(key) != value:
            raise CheckpointError(f"checkpoint {path} has {key} = {meta.get(key)!r}, this run "
                                  f"needs {value!r}")
    paths, leaves, treedef = _leaves(template)
    saved = {name: i for i, name in enumerate(meta["paths"])}
    differ = sorted(set(paths) ^ set(saved))
    if any(not name.startswith((STEP_OUTPUTS, EPISODE_STATE)) for name in differ) or (
            not differ and meta["paths"] != paths):
        raise CheckpointError(f"checkpoint {path} holds a different state layout "
                              f"(first differing entry: {differ[0] if differ else 'order'})")
    file = path / f"process_{process_index}.npz"
    try:
        with np.load(file, allow_pickle=False) as data:
            starts = (_observation_starts(data, saved, observation, observed)
                      if observed[1] > observed[0] else None)
            # A per-step output or episode state the checkpoint predates starts as the
            # template's value; a trailing window whose length the run changed is cut or grown.
            arrays = [_rewindowed(name, _widened(name, data[f"leaf_{saved[name]:05d}"], want,
                                                 observed, starts), want)
                      if name in saved else np.asarray(want)
                      for name, want in zip(paths, leaves)]
    except FileNotFoundError:
        raise CheckpointError(f"checkpoint {path} has no arrays for process "
                              f"{process_index}") from None
    except (zipfile.BadZipFile, KeyError, ValueError, OSError, EOFError) as e:
        raise CheckpointError(f"checkpoint file {file} is corrupt: {e}") from None
    for name, want, got in zip(paths, leaves, arrays):
        want = np.asarray(want) if not hasattr(want, "shape") else want
        if tuple(got.shape) != tuple(want.shape) or got.dtype != want.dtype:
            raise CheckpointError(f"checkpoint {path}: {name} is {got.dtype}{list(got.shape)}, "
                                  f"expected {want.dtype}{list(want.shape)}")
    return jax.tree_util.tree_unflatten(treedef, arrays), meta


def _keys(keystr: str) -> tuple:
    """The keys of a `jax.tree_util.keystr` path: `.a['b'][0]` → ("a", "b", 0)."""
    keys = []
    for attr, name, index in re.findall(r"\.(\w+)|\['([^']*)'\]|\[(\d+)\]", keystr):
        keys.append(int(index) if index else attr or name)
    return tuple(keys)


def read_subtree(path: Path, prefix: tuple, process_index: int = 0) -> dict:
    """The arrays of checkpoint `path` under `prefix` (keys as `_keys` gives them), as nested
    dicts keyed by the rest of each path, without building the run's state."""
    path = Path(path)
    meta = read_meta(path)
    file = path / f"process_{process_index}.npz"
    tree: dict = {}
    try:
        with np.load(file, allow_pickle=False) as data:
            for i, name in enumerate(meta["paths"]):
                keys = _keys(name)
                if keys[:len(prefix)] != tuple(prefix):
                    continue
                node = tree
                for key in keys[len(prefix):-1]:
                    node = node.setdefault(key, {})
                node[keys[-1]] = data[f"leaf_{i:05d}"]
    except FileNotFoundError:
        raise CheckpointError(f"checkpoint {path} has no arrays for process "
                              f"{process_index}") from None
    except (zipfile.BadZipFile, KeyError, ValueError, OSError, EOFError) as e:
        raise CheckpointError(f"checkpoint file {file} is corrupt: {e}") from None
    if not tree:
        raise CheckpointError(f"checkpoint {path} holds nothing under {'.'.join(map(str, prefix))}")
    return tree


# Where a run's state (`train.run`: the PPO training state of `train.ppo`) keeps the actor and
# the observation normaliser, each leaf with a leading device axis.
POLICY_PARAMS = ("train", "params", "policy", "params")
NORMALIZER = ("train", "normalizer")


def read_policy(path: Path) -> tuple[list[np.ndarray], list[np.ndarray], np.ndarray, np.ndarray,
                                     dict]:
    """Device 0's actor layers (kernels, biases, in order), the normaliser's mean and std, and
    the checkpoint's meta, from checkpoint `path`."""
    layers = read_subtree(path, POLICY_PARAMS)
    norm = read_subtree(path, NORMALIZER)
    try:
        names = sorted(layers, key=lambda name: int(str(name).rsplit("_", 1)[1]))
        kernels = [layers[n]["kernel"][0] for n in names]
        biases = [layers[n]["bias"][0] for n in names]
        mean, std = norm["mean"][0], norm["std"][0]
    except (KeyError, IndexError, ValueError) as e:
        raise CheckpointError(f"checkpoint {path} holds no actor in the expected layout "
                              f"(hidden_<i> kernel/bias, normaliser mean/std): {e}") from None
    return kernels, biases, mean, std, read_meta(path)


def read_average_policy(paths: list[Path]) -> tuple[list[np.ndarray], list[np.ndarray],
                                                    np.ndarray, np.ndarray, dict]:
    """`read_policy` averaged over checkpoints `paths` of one run, leaf by leaf (the actor's
    layers and the normaliser's mean and std; the meta of the newest). A PPO run's
    deterministic policy changes a lot between neighbouring checkpoints and their mean rides
    better than most of them (tail averaging; docs/reward_audit.md, "Averaged checkpoints")."""
    if not paths:
        raise CheckpointError("no checkpoints to average")
    read = [read_policy(p) for p in paths]
    kernels, biases, mean, std, meta = read[-1]
    for name, got in (("kernels", [r[0] for r in read]), ("biases", [r[1] for r in read])):
        if any([a.shape for a in g] != [a.shape for a in got[-1]] for g in got):
            raise CheckpointError(f"checkpoints {[str(p) for p in paths]} hold actors of "
                                  f"different shapes ({name}); average one run's")

    def average(arrays):
        return np.mean(arrays, axis=0).astype(arrays[-1].dtype)

    return ([average([r[0][i] for r in read]) for i in range(len(kernels))],
            [average([r[1][i] for r in read]) for i in range(len(biases))],
            average([r[2] for r in read]), average([r[3] for r in read]), meta)
