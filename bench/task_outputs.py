"""Records what the tasks compute, to check a refactor changes nothing: observations, rewards,
dones and every per-step metric of `skate` and `walk` (default configs: noise, shoves and
randomisation on) over 80 control steps of 3 worlds under seeded random actions, as npz.

    python bench/task_outputs.py after.npz
    PYTHONPATH=/tmp/before/src python bench/task_outputs.py before.npz   # e.g. `git archive`
    python bench/task_outputs.py --compare before.npz after.npz
"""

from __future__ import annotations

import argparse

import numpy as np


def record(path: str, steps: int = 80) -> None:
    import jax

    from skaterl import tasks
    out = {}
    for name in ("skate", "walk"):
        env = tasks.make(name)
        reset, step = jax.jit(jax.vmap(env.reset)), jax.jit(jax.vmap(env.step))
        state = reset(jax.random.split(jax.random.PRNGKey(7), 3))
        key = jax.random.PRNGKey(11)
        rows = {"obs": [state.obs], "reward": [], "done": []}
        for _ in range(steps):
            key, k = jax.random.split(key)
            state = step(state, jax.random.uniform(k, (3, 12), minval=-0.5, maxval=0.5))
            rows["obs"].append(state.obs)
            rows["reward"].append(state.reward)
            rows["done"].append(state.done)
            for metric, value in state.metrics.items():
                rows.setdefault(f"metric/{metric}", []).append(value)
        out.update({f"{name}/{k}": np.asarray(v) for k, v in rows.items()})
    np.savez(path, **out)
    print(f"wrote {path}: {len(out)} arrays")


def compare(before: str, after: str) -> bool:
    a, b = np.load(before), np.load(after)
    missing, added = sorted(set(a.files) - set(b.files)), sorted(set(b.files) - set(a.files))
    differ = [k for k in sorted(set(a.files) & set(b.files))
              if not np.array_equal(a[k], b[k], equal_nan=True)]
    print(f"{len(set(a.files) & set(b.files))} arrays compared; only before: {missing}; "
          f"only after: {added}; differing: {differ}")
    return not (missing or added or differ)


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("paths", nargs="+")
    parser.add_argument("--compare", action="store_true", help="compare two recordings")
    args = parser.parse_args()
    if args.compare:
        raise SystemExit(0 if compare(*args.paths) else 1)
    record(args.paths[0])
