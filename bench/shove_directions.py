"""Which shoves a skate policy rides out: one shove per episode, of a set size and direction,
at a time spread over one gait cycle, and the share of the episodes still up `--after` seconds
later, per speed, size and direction; beside it, the capture point's reach across the deck.

    python bench/shove_directions.py POLICY [--speeds 0.4 0.8] [--sizes 0.3 0.5]
        [--directions 8] [--phases 4] [--at 6] [--after 6] [--seed 0]

A shove is what training's is (`Task._maybe_shove`): a change of the pelvis's horizontal
velocity, here at an angle to the rider's heading (0° ahead, 90° to the left, the push foot's
side; −90° to the right, off the deck foot's outside edge). Each (speed, size, direction) runs
`--phases` episodes, shoved at `--at` s plus k/phases of a cycle (k = 0 … phases − 1), so that
each cell sees the whole push and the whole swing.

The capture point (a linear inverted pendulum's, x + v/ω, ω = √(g/h) with h the CoM's height
over the deck) says how far beside its place the CoM must come to rest: a sideways shove of
v moves it by v/ω. A shove to the right, with the left foot up or behind, has only the deck foot
to stop it on; it can no longer be held once v/ω passes the right wheels' line (ω and that
margin, measured on the ride, are printed); one to the left, past the left wheels' line, needs
the push foot down on the ground (or the board turned under the CoM).

Each ride's own capture point is then taken at its shove: the CoM beside the deck's line, plus
its velocity across the line (the step before, and the shove's part across) over ω. A shove
whose capture point lands past the right wheels' line is one no rider holds on this deck: the
left foot cannot get to that side of the deck foot, so only stepping off the board (which ends
a ride) or a turn that rolls the wheels under the CoM is left. The rides are split by it, and
for training's shove schedule (`--interval`, the policy's own by default; 20 s rides) the
bench prints the share of rides with no such shove: the most any rider on this deck could
ride out, if every shove of that size fell like these.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import jax
import mujoco
import jax.numpy as jnp
import numpy as np

from skaterl.deploy import policy as policies
from skaterl.specs import skateboard as board
from skaterl.eval import evaluate
from skaterl.tasks import metrics
from skaterl.tasks.frames import roll_pitch_yaw

GRAVITY = 9.81


def com_height(model, qpos) -> float:
    """m of the rider's CoM over the deck's origin at `qpos`."""
    data = mujoco.MjData(model)
    data.qpos[:] = qpos
    mujoco.mj_kinematics(model, data)
    mujoco.mj_comPos(model, data)
    rider = model.body_rootid[model.jnt_bodyid[0]]
    return float(data.subtree_com[rider, 2] - data.xpos[model.body(board.DECK_BODY).id, 2])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("source", type=Path, help="run folder or policy folder")
    parser.add_argument("--speeds", type=float, nargs="+", default=[0.4, 0.8])
    parser.add_argument("--sizes", type=float, nargs="+", default=[0.3, 0.5], help="m/s")
    parser.add_argument("--directions", type=int, default=8, help="evenly spaced, from 0°")
    parser.add_argument("--phases", type=int, default=4, help="shove times over one cycle")
    parser.add_argument("--at", type=float, default=6.0, help="s, the first shove time")
    parser.add_argument("--after", type=float, default=6.0, help="s up after it to count")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--interval", type=float, nargs=2, default=None,
                        help="s between shoves for the 20 s bound (default: the policy's)")
    args = parser.parse_args()
    pol = policies.load(args.source)
    seconds = args.at + 1.75 + args.after
    config = evaluate.eval_config(pol, seconds, {})
    cycle = config.gait.double_support + config.gait.single_support
    angles = np.arange(args.directions) * 2 * np.pi / args.directions
    grid = np.array(np.meshgrid(args.speeds, args.sizes, angles, np.arange(args.phases),
                                indexing="ij")).reshape(4, -1).T     # speed, size, angle, k
    n = len(grid)
    env = evaluate.make_env(pol.meta["task"], config, {}, n, "cpu")
    dt = env.dt
    shove_step = np.round((args.at + grid[:, 3] / args.phases * cycle) / dt).astype(int)
    steps = int(shove_step.max() + round(args.after / dt)) + 1
    act = jax.vmap(lambda obs: pol.act(obs, jnp))
    speed, size, angle = (jnp.asarray(grid[:, i], jnp.float32) for i in range(3))

    def shove(state, fire):
        qpos = state.pipeline_state.measurements.qpos
        yaw = jax.vmap(lambda q: roll_pitch_yaw(q, jnp)[2])(qpos[:, 3:7])
        way = yaw + angle
        kick = jnp.zeros((n, env.model.nv)).at[:, :2].set(
            (fire * size)[:, None] * jnp.stack([jnp.cos(way), jnp.sin(way)], -1))
        return state.replace(pipeline_state=jax.vmap(env.physics.add_qvel)(
            state.pipeline_state, kick))

    @jax.jit
    def run(key):
        command = jnp.zeros((n, 3)).at[:, 0].set(speed)
        state = jax.vmap(env.reset)(jax.random.split(key, n), command)

        def step(state, i):
            state = shove(state, (i == jnp.asarray(shove_step)).astype(jnp.float32))
            state = jax.vmap(env.step)(state, act(state.obs))
            out = {k: state.metrics[k] for k in ("terminated", "com_beside_deck",
                                                 "left_foot_contact")}
            out["phase"] = state.info["phase"]
            return state, (out, state.pipeline_state.measurements.qpos)

        return jax.lax.scan(step, state, jnp.arange(steps))[1]

    records, qpos = jax.device_get(run(jax.random.PRNGKey(args.seed)))
    records = {k: np.asarray(v).T for k, v in records.items()}
    qpos = np.asarray(qpos)[shove_step, np.arange(n)]                 # (worlds, nq) at it
    alive, _ = metrics.alive_mask(records["terminated"])
    up = alive[np.arange(n), np.minimum(shove_step + int(round(args.after / dt)), steps - 1)]
    before = alive[np.arange(n), shove_step] > 0
    print(f"{args.source}: one shove per episode at {args.at:.1f} s + k/{args.phases} of a "
          f"{cycle:.2f} s cycle; share up {args.after:.0f} s later (of the episodes up at the "
          f"shove: {int(before.sum())} of {n})")
    height = np.median([com_height(env.model, q) for q in qpos[before]])
    omega = np.sqrt(GRAVITY / height)
    beside = records["com_beside_deck"][np.arange(n), shove_step]
    phase = records["phase"][np.arange(n), shove_step]
    swing = before & (phase * cycle >= config.gait.double_support)
    where = float(np.median(beside[swing if swing.any() else before]))   # + left of the line
    right, left = board.DEFAULT.track / 2 + where, board.DEFAULT.track / 2 - where
    print(f"CoM {height:.2f} m over the deck: ω {omega:.2f} /s; a sideways shove of v moves "
          f"the capture point v/ω: " + ", ".join(f"{v:.1f} m/s {v / omega:.3f} m"
                                                   for v in args.sizes)
          + f". In the swing (median) the CoM stands {where:+.3f} m beside the deck's line (+ "
          f"left): {right:.3f} m inside the right wheels' line and {left:.3f} m inside the "
          f"left's, the edges the board tips over. With the left foot up, a shove to the right "
          f"past {right * omega:.2f} m/s cannot be held on the deck alone; one to the left past "
          f"{left * omega:.2f} m/s takes a step onto the ground (or a turn under the CoM)")
    header = " ".join(f"{(np.degrees(a) + 180) % 360 - 180:+5.0f}°" for a in angles)
    for s in args.speeds:
        for v in args.sizes:
            row = []
            for a in angles:
                cell = (grid[:, 0] == s) & (grid[:, 1] == v) & (grid[:, 2] == a) & before
                row.append(f"{up[cell].mean():6.2f}" if cell.any() else "     –")
            print(f"{s:.2f} m/s, shove {v:.2f} m/s | {header}\n{'':22}| {' '.join(row)}")
    # by when in the cycle the shove came, all directions together (the swing: from 0.75 s)
    when = np.floor(phase * args.phases).astype(int) % args.phases
    at = [(k + 0.5) / args.phases * cycle for k in range(args.phases)]
    print("\nby when in the cycle the shove came (s after the double support began, bins of "
          f"{cycle / args.phases:.2f} s; the swing from {config.gait.double_support:.2f} s), "
          "all directions:")
    for s in args.speeds:
        for v in args.sizes:
            row = []
            for k in range(args.phases):
                cell = (grid[:, 0] == s) & (grid[:, 1] == v) & (when == k) & before
                row.append(f"{up[cell].mean():6.2f}" if cell.any() else "     –")
            print(f"{s:.2f} m/s, shove {v:.2f} m/s | "
                  + " ".join(f"{t:5.2f}s" for t in at) + f"\n{'':22}| {' '.join(row)}")

    # each ride's own capture point at its shove, across the deck's line (+ left): the CoM the
    # step before, its rate over the step before that, and the shove's part across
    i = np.arange(n)
    before_step = np.maximum(shove_step - 1, 1)
    com = records["com_beside_deck"]
    rate = (com[i, before_step] - com[i, before_step - 1]) / dt
    capture = com[i, before_step] + (rate + grid[:, 1] * np.sin(grid[:, 2])) / omega
    past_right = capture < -board.DEFAULT.track / 2
    left_up = records["left_foot_contact"][i, before_step] < 0.5
    low, high = args.interval or tuple(config.shoves.interval)
    counts = shove_counts(low, high, 20.0, np.random.default_rng(args.seed))
    print(f"\nby where the shove puts the capture point (each ride's own, at its shove): past the "
          f"right wheels' line, the deck foot's outside edge, which the deck alone cannot hold, "
          f"or inside it; and the share of 20 s rides under shoves every {low:g}–{high:g} s "
          f"(mean {counts.mean():.1f} shoves) that meet none past the line:")
    for s in args.speeds:
        for v in args.sizes:
            cell = (grid[:, 0] == s) & (grid[:, 1] == v) & before
            out, ins = cell & past_right, cell & ~past_right
            share = out.sum() / cell.sum()
            print(f"{s:.2f} m/s, shove {v:.2f} m/s | past the line {share:.2f} of the shoves "
                  f"({(out & left_up).sum()} of {out.sum()} with the left foot up), up "
                  f"{args.after:.0f} s later {_mean(up[out])}; inside it {_mean(up[ins])} | "
                  f"rides with none past it: {np.mean((1 - share) ** counts):.2f}")


def _mean(x) -> str:
    return f"{x.mean():.2f}" if x.size else "–"


def shove_counts(low: float, high: float, seconds: float, rng, episodes: int = 100_000):
    """Shoves in a ride of `seconds` when each comes U(low, high) s after the one before (the
    first after the episode's start), as `Task._maybe_shove` spaces them."""
    times = np.cumsum(rng.uniform(low, high, (episodes, int(seconds / low) + 1)), axis=1)
    return (times < seconds).sum(axis=1)


if __name__ == "__main__":
    main()
