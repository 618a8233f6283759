"""Eval every checkpoint of one or more runs on the same worlds: survival, deck speed, clock
agreement, touchdowns, air time, heading drift, where the pelvis and the CoM stand in the swing,
seconds up and speed error per commanded speed, and how smooth its servos run (nominal physics,
or the trucks of the curriculum's stiff start; the deterministic policy).

    python bench/checkpoint_sweep.py runs/skate-r7 [runs/skate-r6 ...] [--episodes 16]
        [--stiff-trucks 4] [--condition shove=0.5 ...] [--average-from ITER ...]

A run's deterministic policy can change a lot from one checkpoint to the next (r6's survival at
0.4 m/s went 0.81 → 0.00 → 0.94 within 4M steps, docs/reward_audit.md, "r6 and r7"), so a run
is judged over several checkpoints, and the mean of its last ones (`--average-from`) can ride
better than any of them. A run folder keeps its last `run.keep_checkpoints`; copy older ones
aside while it trains to sweep more. The rollout is compiled once, with the policy's weights as
its arguments.
"""

from __future__ import annotations

import argparse
import dataclasses

import jax
import jax.numpy as jnp
import numpy as np
import rollouts

from skaterl.deploy import policy as policies
from skaterl.eval import evaluate
from skaterl.tasks import metrics


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    rollouts.add_sweep_options(parser)                # run folders: same task and layout
    parser.add_argument("--stiff-trucks", type=float, default=None,
                        help="× the trucks' stiffness and damping (skaterl eval --stiff-trucks)")
    rollouts.add_condition_option(parser)
    args = parser.parse_args()
    template = policies.load(args.runs[0])       # the task config every checkpoint runs on
    conditions = rollouts.conditions(parser, args.condition)
    if args.stiff_trucks is not None:
        conditions["stiff_trucks"] = args.stiff_trucks
    config = evaluate.eval_config(template, args.seconds, conditions)
    speeds = np.asarray(args.speeds, np.float32)
    n = len(speeds) * args.episodes
    env = evaluate.make_env(template.meta["task"], config, conditions, n)
    command = jnp.zeros((n, 3)).at[:, 0].set(jnp.repeat(jnp.asarray(speeds), args.episodes))

    @jax.jit
    def rollout(kernels, biases, obs_mean, obs_std, key):
        pol = dataclasses.replace(template, kernels=kernels, biases=biases, obs_mean=obs_mean,
                                  obs_std=obs_std)
        act = jax.vmap(lambda obs: pol.act(obs, jnp))
        state = jax.vmap(env.reset)(jax.random.split(key, n), command)

        def step(state, _):
            state = jax.vmap(env.step)(state, act(state.obs))
            return state, state.metrics

        return jax.lax.scan(step, state, None, length=config.episode_length)[1]

    print("| run | iteration | survival at " + " / ".join(f"{s:.1f}" for s in speeds)
          + " m/s | mean | s up at each speed | deck m/s | clock agreement | touchdowns a cycle "
          + "| air s a swing "
          + "| drift °/10 m | pelvis beside the deck in the swing, m "
          + "| CoM beside the deck's line in the swing, m | speed error m/s "
          + "| servos at their limit | Σ(Δa)² a step |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for run in args.runs:
        for label, (kernels, biases, obs_mean, obs_std, _) in rollouts.sweep_candidates(
                parser, run, args.average_from):
            records = jax.device_get(rollout(
                [jnp.asarray(k) for k in kernels], [jnp.asarray(b) for b in biases],
                jnp.asarray(obs_mean), jnp.asarray(obs_std), jax.random.PRNGKey(args.seed)))
            records = {k: np.asarray(v).T for k, v in records.items()}   # (worlds, steps)
            alive, terminated = metrics.alive_mask(records["terminated"])
            rows = []
            for i in range(len(speeds)):
                sl = slice(i * args.episodes, (i + 1) * args.episodes)
                rows.append(env.task.episode_metrics({k: v[sl] for k, v in records.items()},
                                                     alive[sl], terminated[sl], env.dt))

            def span(key, fmt):
                values = [r[key] for r in rows]
                return f"{fmt.format(min(values))}–{fmt.format(max(values))}"

            survival = [r["survival_rate"] for r in rows]
            print(f"| {run.name} | {label} | "
                  + " / ".join(f"{s:.2f}" for s in survival) + f" | {np.mean(survival):.2f} | "
                  + " / ".join(f"{r['mean_episode_s']:.1f}" for r in rows) + " | "
                  + span("mean_deck_speed_mps", "{:.2f}") + " | "
                  + span("clock_agreement", "{:.2f}") + " | "
                  + span("pushes_per_cycle", "{:.1f}") + " | "
                  + span("air_time_per_swing_s", "{:.2f}") + " | "
                  + span("heading_drift_deg_per_10m", "{:.0f}") + " | "
                  + span("pelvis_beside_deck_in_swing_m", "{:.2f}") + " | "
                  + span("com_beside_deck_in_swing_m", "{:.3f}") + " | "
                  + " / ".join(f"{r['speed_error_mps']:.3f}" for r in rows) + " | "
                  + span("torque_at_limit_share", "{:.2f}") + " | "
                  + span("action_change", "{:.3f}") + " |", flush=True)


if __name__ == "__main__":
    main()
