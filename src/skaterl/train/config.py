"""Training configs: presets (`paper`, `cpu`, `smoke`) and validated `key=value` overrides.

A run's config holds everything: the task's own config under `env`, PPO under `ppo` (Brax's
names), the run folder, logging and evaluation under `run`, and multi-host settings under
`distributed`. It is saved as the run's config.json and read back for `--resume`.
"""

from __future__ import annotations

import ast

import ml_collections

from skaterl import tasks
from skaterl.sim import BACKENDS
from skaterl.tasks import config as task_config

PRESETS = ("paper", "cpu", "smoke")


def _ppo(**changes) -> dict:
    ppo = {   # Brax `ppo.train` names; values from the Barkour tutorial / Playground locomotion
        "num_timesteps": 200_000_000,   # (skate paper)
        "num_envs": 8192,               # (skate paper)
        "unroll_length": 20,
        "batch_size": 256,
        "num_minibatches": 32,
        "num_updates_per_batch": 4,
        "discounting": 0.97,            # the task's own (`Task.discounting`) in the presets
        "gae_lambda": 0.95,
        "learning_rate": 3e-4,
        "entropy_cost": 1e-2,
        # The entropy weight goes linearly from `entropy_cost` to `entropy_cost_end` over these
        # env steps (`train.ppo.entropy_cost`); equal weights keep it constant, as Brax does.
        "entropy_cost_end": 1e-2,
        "entropy_decay_env_steps": (0, 0),
        # × the spread of the actor's tanh-normal (Brax's `var_scale`): the sampling noise of
        # training, for a policy resumed as for a new one; the deterministic policy (eval,
        # export) does not change. 1: Brax's.
        "noise_scale": 1.0,
        "clipping_epsilon": 0.3,        # Brax default
        "vf_coefficient": 0.5,
        "max_grad_norm": 1.0,           # Playground locomotion; 0 turns clipping off
        "reward_scaling": 1.0,
        "normalize_advantage": True,
        "policy_hidden_layer_sizes": (128, 128, 128, 128),   # (walking paper) 4 × 128
        "value_hidden_layer_sizes": (256, 256, 256, 256, 256),   # Brax default (paper silent)
    }
    ppo.update(changes)
    return ppo


def _run(**changes) -> dict:
    run = {"runs_dir": "runs", "name": "",          # "" = <task>-<YYYYmmdd-HHMMSS>
           # 12 × 5 min: the last hour, for `--average-from` (3.9 MB each for the skate actor)
           "checkpoint_every_s": 300.0, "keep_checkpoints": 12,
           "eval_every": 10,                        # iterations (and at the end); 0 = never
           "num_eval_envs": 128, "eval_length": 1000,
           # "ENV_STEPS key=value …": from that many env steps on, the run trains with those
           # `env.` overrides on top of the ones before (`staged`); () = one config throughout
           "stages": ()}
    run.update(changes)
    return run


# The shipped skater's recipe (`resume/skate-s42`, iteration 4348; README, "The shipped
# policy"), as the cpu preset's skate stages: each is a `--set` the run was resumed with, at the
# env steps where it was (40,960 a cpu iteration). It starts with training's hand on the CoM
# (`env.assist`, whole to 6M steps and faded out by 26M) and a critic on the observation alone;
# docs/reward_audit.md: "A hand on the rider" (s15–s19), "A critic that sees the deck"
# (s20–s22), "Faster commands" (s23–s25).
SKATE_CPU_ENV = {"assist.stiffness": 1000.0, "assist.damping": 300.0,
                 "assist.env_steps": (6_000_000, 26_000_000), "privileged_critic": False}
SKATE_CPU_STAGES = (
    "15278080 env.assist.adapt=0.05",                        # s16: each world's own hand
    "46899200 env.assist.unaided=0.3 env.command.curriculum.adapt=0.05",   # s19
    "63078400 env.assist.unaided=1.0",                       # s21: every episode without it
    "66068480 env.privileged_critic=True",                   # s22
    "93470720 env.command.curriculum.start=0.7",             # s23: commands up to ≥ 0.7 m/s
    "100147200 env.command.curriculum.adapt=0.0",            # s25: the whole 0.15–1.05 m/s
    # s27: 40 s episodes and the right sole's place paid (docs/reward_audit.md, "Longer rides")
    "114442240 env.episode_length=2000 env.reward.scales.right_foot_placement_tracking=1.0",
    # s28: shoves up to 0.7 m/s, the servos charged for flipping ("A bang-bang rider")
    "124395520 env.shoves.speed=(0.1,0.7) env.reward.scales.action_rate=-1.0",
    "140083200 env.sim_dt=0.002",                            # s31: a 2 ms physics step
    "148971520 env.observe_roll_pitch_rate=True",            # s32: the gyro's tilt rates
    "159866880 env.noslip_iterations=10",                    # s33: no creep across the tape
    # s36: more shoves, none past what the board can hold ("Shoves to the push foot's side")
    "162570240 env.shoves.speed=(0.2,0.5) env.shoves.interval=(3.0,6.0)",
    "166297600 env.shoves.free_yaw_s=1.0 env.shoves.free_foot_s=1.0",   # s37: let be after one
    "169451520 env.reward.deck_tracking_sigma=0.02",         # s38: a narrower deck kernel
    # s39: the deck's roll charged from the lean the commanded turn needs
    "172523520 env.reward.deck_roll_reference=turn env.heading.min_turn_radius=1.0",
    # s42: a stiffer heading hold below 0.4 m/s ("A heading gain that rises as the board slows")
    "175800320 env.heading.gain_at_rest=3.0 env.heading.target_offset=(-0.1,0.1)",
)
SKATE_CPU_STEPS = 178_094_080                                # s42's 4348


def make_config(task: str = "skate", preset: str = "cpu",
                recipe: bool = True) -> ml_collections.ConfigDict:
    """A preset's config; for skate on `cpu`, with the shipped skater's recipe (its starting
    task, `SKATE_CPU_ENV`, and `run.stages`) unless `recipe` is False: the base a saved
    config is read onto (`from_dict`), so that a run saved before the recipe keeps its own."""
    if preset not in PRESETS:
        raise ValueError(f"unknown preset {preset!r}; choose one of {', '.join(PRESETS)}")
    env = tasks.default_config(task)
    discounting = tasks.task_class(task).discounting
    if preset == "paper":      # one GPU, the papers' scale
        backend, ppo, run = "mjx", _ppo(discounting=discounting), _run(eval_every=100)
    elif preset == "cpu":      # a few CPU cores, hours; C MuJoCo physics
        backend = "cpu"
        # 256 worlds: where `mujoco.rollout` on 2 cores reaches its ceiling. Value net 3 × 256 and
        # 2 epochs (Brax's default) keep SGD below a fifth of an iteration on a CPU
        # (`skaterl bench-train`); the policy keeps the paper's 4 × 128.
        # (choice, measured on skate) Entropy 0.01 → 0.0025 over 20M–34M steps. At 0.01 r2's
        # action std sat at 0.43–0.44 from 20M steps on (0.09 rad of noise on every joint,
        # against the 0.2 rad residual); its fine-tunes at 0.0025 from 34M steps (r4, r5, r7)
        # rode longer and followed the clock better (docs/reward_audit.md, "Exploration noise",
        # "r4 and r5", "r6 and r7").
        ppo = _ppo(num_timesteps=100_000_000, num_envs=256, num_minibatches=8,
                   num_updates_per_batch=2, value_hidden_layer_sizes=(256, 256, 256),
                   discounting=discounting, entropy_cost_end=2.5e-3,
                   entropy_decay_env_steps=(20_000_000, 34_000_000))
        run = _run(eval_every=20, num_eval_envs=32, eval_length=500)
        if task == "skate" and recipe:
            for dotted, value in SKATE_CPU_ENV.items():
                task_config.set_dotted(env, dotted, value)
            ppo["num_timesteps"], run["stages"] = SKATE_CPU_STEPS, SKATE_CPU_STAGES
    else:                      # a minute: tests and a first look
        backend = "cpu"
        ppo = _ppo(num_timesteps=320, num_envs=8, unroll_length=5, batch_size=8,
                   num_minibatches=2, num_updates_per_batch=2,
                   policy_hidden_layer_sizes=(32, 32), value_hidden_layer_sizes=(32, 32))
        run = _run(checkpoint_every_s=0.0, eval_every=2, num_eval_envs=4, eval_length=20)
        env.episode_length = 50
    return ml_collections.ConfigDict({
        "task": task, "preset": preset, "backend": backend, "seed": 0,
        "env": env, "ppo": ppo, "run": run,
        "distributed": {"coordinator": "", "num_processes": 1, "process_id": 0},
    })


def validate(config) -> None:
    if config.backend not in BACKENDS:
        raise ValueError(f"backend = {config.backend!r}; choose one of {', '.join(BACKENDS)}")
    tasks.task_class(config.task)
    p = config.ppo
    for key in ("num_timesteps", "num_envs", "unroll_length", "batch_size", "num_minibatches",
                "num_updates_per_batch"):
        if not (isinstance(p[key], int) and p[key] > 0):
            raise ValueError(f"ppo.{key} = {p[key]!r}: must be a positive integer")
    if not (p.entropy_cost >= 0 and p.entropy_cost_end >= 0):
        raise ValueError(f"ppo.entropy_cost = {p.entropy_cost!r}, ppo.entropy_cost_end = "
                         f"{p.entropy_cost_end!r}: must be ≥ 0")
    steps = tuple(p.entropy_decay_env_steps)
    if len(steps) != 2 or not all(isinstance(x, int) for x in steps):
        raise ValueError(f"ppo.entropy_decay_env_steps = {steps!r}: must be (start, end), two "
                         "whole numbers of env steps")
    start, end = steps
    if not 0 <= start <= end:
        raise ValueError(f"ppo.entropy_decay_env_steps = {tuple(p.entropy_decay_env_steps)!r}: "
                         "must be (start, end) env steps with 0 ≤ start ≤ end")
    for key in ("learning_rate", "discounting", "reward_scaling", "noise_scale"):
        if not p[key] > 0:
            raise ValueError(f"ppo.{key} = {p[key]!r}: must be > 0")
    if not 0 < p.discounting <= 1 or not 0 <= p.gae_lambda <= 1:
        raise ValueError("ppo.discounting and ppo.gae_lambda must lie in (0, 1]")
    keep = config.run.keep_checkpoints
    if not (isinstance(keep, int) and keep >= 1):
        raise ValueError(f"run.keep_checkpoints = {keep!r}: must be a whole number ≥ 1 (the "
                         "newest checkpoints a run folder keeps)")
    parse_stages(config)
    d = config.distributed
    if not 0 <= d.process_id < d.num_processes:
        raise ValueError(f"distributed.process_id = {d.process_id} must be in "
                         f"[0, num_processes = {d.num_processes})")
    if d.num_processes > 1 and not d.coordinator:
        raise ValueError("distributed.coordinator (host:port) is needed with num_processes > 1")


def parse_stages(config) -> list[tuple[int, list[str]]]:
    """`run.stages` as (env steps, overrides), each checked against the config as it stands
    when the stage begins: env steps > 0 and rising, `env.` keys only, values of their types."""
    stages, last = [], 0
    staged_config = ml_collections.ConfigDict(config.to_dict())
    for text in config.run.stages:
        start, *assignments = str(text).split()
        if not (start.isdigit() and int(start) > last and assignments):
            raise ValueError(f"run.stages entry {text!r}: must be 'ENV_STEPS key=value …', "
                             f"env steps a whole number above the stage before ({last})")
        for assignment in assignments:
            if not assignment.startswith("env."):
                raise ValueError(f"run.stages entry {text!r}: {assignment!r} is not an env. "
                                 "key; a stage changes the task, not PPO or the run")
            apply_override(staged_config, assignment)
        last = int(start)
        stages.append((last, assignments))
    return stages


def staged(config, env_steps: int) -> ml_collections.ConfigDict:
    """The config a run trains with from `env_steps` on: its `run.stages` begun by then
    applied, in order."""
    config = ml_collections.ConfigDict(config.to_dict())
    for start, assignments in parse_stages(config):
        if start <= env_steps:
            for assignment in assignments:
                apply_override(config, assignment)
    return config


def stage_iterations(config, steps_per_iteration: int) -> list[int]:
    """The iterations at which a stage begins: the first whose env steps reach its own."""
    return [-(-start // steps_per_iteration) for start, _ in parse_stages(config)]


def _parse(text: str):
    lowered = text.strip().lower()
    if lowered in ("true", "false"):
        return lowered == "true"
    try:
        return ast.literal_eval(text)
    except (ValueError, SyntaxError):
        return text


def apply_override(config: ml_collections.ConfigDict, assignment: str) -> None:
    """`ppo.learning_rate=1e-4`: the key must exist and the value must have its type."""
    if "=" not in assignment:
        raise ValueError(f"override {assignment!r} must look like key=value "
                         "(e.g. ppo.learning_rate=1e-4)")
    path, text = assignment.split("=", 1)
    *parents, leaf = path.strip().split(".")
    node = config
    for depth, part in enumerate(parents):
        if not isinstance(node, ml_collections.ConfigDict) or part not in node:
            where = ".".join(parents[:depth]) or "the config"
            raise ValueError(f"override {path!r}: no key {part!r} in {where}; keys: "
                             f"{', '.join(sorted(node.keys()))}")
        node = node[part]
    if not isinstance(node, ml_collections.ConfigDict) or leaf not in node:
        where = ".".join(parents) or "the config"
        raise ValueError(f"override {path!r}: no key {leaf!r} in {where}; keys: "
                         f"{', '.join(sorted(node.keys()))}")
    old, value = node[leaf], _parse(text)
    if isinstance(old, ml_collections.ConfigDict):
        raise ValueError(f"override {path!r} names a group; set one of its keys: "
                         f"{', '.join(sorted(old.keys()))}")
    if isinstance(old, tuple) and isinstance(value, list):
        value = tuple(value)
    if isinstance(old, float) and isinstance(value, int) and not isinstance(value, bool):
        value = float(value)
    if type(value) is not type(old):
        raise ValueError(f"override {path}={text!r}: expected a {type(old).__name__} "
                         f"like {old!r}, got a {type(value).__name__}")
    node[leaf] = value


def from_dict(saved: dict) -> ml_collections.ConfigDict:
    """A config read back from JSON, with the presets' types (tuples, floats) restored."""
    config = make_config(saved["task"], saved["preset"], recipe=False)

    def merge(node, values, prefix):
        for key, value in values.items():
            if key not in node:
                raise ValueError(f"saved config has unknown key {prefix}{key}")
            if isinstance(node[key], ml_collections.ConfigDict):
                merge(node[key], value, f"{prefix}{key}.")
            else:
                old = node[key]
                if isinstance(old, tuple):
                    value = tuple(tuple(v) if isinstance(v, list) else v for v in value)
                elif isinstance(old, float) and isinstance(value, int):
                    value = float(value)
                node[key] = value

    merge(config, {k: v for k, v in saved.items() if k not in ("versions", "git_commit")}, "")
    # A run saved before the entropy schedule resumes with its constant entropy weight.
    saved_ppo = saved.get("ppo", {})
    if "entropy_cost" in saved_ppo and "entropy_cost_end" not in saved_ppo:
        config.ppo.entropy_cost_end = float(saved_ppo["entropy_cost"])
        config.ppo.entropy_decay_env_steps = (0, 0)
    # A run saved before a task key existed resumes as it was trained (e.g. no curriculum).
    for dotted, value in task_config.predated(saved.get("env", {}), config.env.to_dict()).items():
        task_config.set_dotted(config.env, dotted, value)
    return config
