"""After training: policy extraction, ONNX parity, the JAX-free runner, eval, play, errors."""

import dataclasses
import json
import shutil
import os
import subprocess
import sys

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from brax.training.agents.ppo import networks as ppo_networks

from skaterl import tasks
from skaterl.cli import main as cli_main
from skaterl.deploy import export, policy, sim2sim
from skaterl.eval import evaluate
from skaterl.models import scene
from skaterl.specs import skateboard as board
from skaterl.tasks import config as task_config
from skaterl.tasks import gait, metrics
from skaterl.train import checkpoint as ckpt
from skaterl.train import ppo as ppo_lib
from skaterl.train.run import load_run_config


@pytest.fixture(scope="module")
def smoke_policy(smoke_run):
    return policy.load(smoke_run.run_dir)


@pytest.fixture(scope="module")
def exported(smoke_policy, tmp_path_factory):
    out = tmp_path_factory.mktemp("export") / "policy.onnx"
    export.export(smoke_policy, out)
    return out


def _real_observations(n=16):
    config = task_config.disable_randomness(tasks.default_config("skate"))
    env = tasks.make("skate", config)
    state = jax.jit(jax.vmap(env.reset))(jax.random.split(jax.random.PRNGKey(5), n))
    step = jax.jit(jax.vmap(env.step))
    for k in range(5):
        state = step(state, 0.3 * jnp.sin(jnp.arange(12.0) + k) * jnp.ones((n, 12)))
    return np.asarray(state.obs)


def test_policy_from_a_run_acts_like_brax_deterministic_inference(smoke_run, smoke_policy):
    config = load_run_config(smoke_run.run_dir)
    networks = ppo_lib.make_networks(54, 12, config.ppo)
    brax_policy = ppo_networks.make_inference_fn(networks)
    from brax.training.acme import running_statistics
    normalizer = running_statistics.RunningStatisticsState(
        count=jnp.ones(()), mean=jnp.asarray(smoke_policy.obs_mean),
        summed_variance=jnp.zeros(54), std=jnp.asarray(smoke_policy.obs_std))
    params = {"params": {f"hidden_{i}": {"kernel": jnp.asarray(w), "bias": jnp.asarray(b)}
                         for i, (w, b) in enumerate(zip(smoke_policy.kernels,
                                                        smoke_policy.biases))}}
    act = brax_policy((normalizer, params), deterministic=True)
    obs = np.random.default_rng(0).normal(size=(32, 54)).astype(np.float32)
    want = np.asarray(act(jnp.asarray(obs), jax.random.PRNGKey(0))[0])
    np.testing.assert_allclose(smoke_policy.act(obs), want, atol=1e-5)
    np.testing.assert_allclose(np.asarray(smoke_policy.act(jnp.asarray(obs), jnp)), want, atol=1e-5)
    assert smoke_policy.meta["task"] == "skate" and len(smoke_policy.meta["joint_names"]) == 12


def test_onnx_export_matches_the_jax_policy_on_random_and_real_observations(smoke_policy, exported):
    import onnxruntime
    session = onnxruntime.InferenceSession(str(exported), providers=["CPUExecutionProvider"])
    random_obs = np.random.default_rng(1).normal(0, 2, size=(64, 54)).astype(np.float32)
    for obs in (random_obs, _real_observations()):
        onnx_action = session.run(None, {"obs": obs})[0]
        jax_action = np.asarray(jax.jit(lambda o: smoke_policy.act(o, jnp))(jnp.asarray(obs)))
        np.testing.assert_allclose(onnx_action, jax_action, atol=1e-5)
    sidecar = json.loads(exported.with_suffix(".json").read_text())
    assert sidecar["observation_size"] == 54 and sidecar["ctrl_dt"] == 0.02
    assert [n for n, _ in sidecar["observation_layout"]][-3:] == ["deck_pos", "deck_linvel",
                                                                   "deck_angvel"]
    assert len(sidecar["default_pose"]) == 12
    assert sidecar["action_scale"] == [tasks.default_config("skate").action_scale] * 12
    assert sidecar["reference"] == "push" and "reference" in sidecar["action_to_target"]


def test_saved_policy_folder_loads_back_identically(smoke_policy, exported):
    again = policy.load(exported.parent)
    obs = _real_observations(4)
    np.testing.assert_array_equal(again.act(obs), smoke_policy.act(obs))
    # The saved reference table gives the targets the deploy runner sends to the servos.
    action = np.linspace(-1.0, 1.0, 12)
    np.testing.assert_allclose(again.targets(action, 0.6, 0.5),
                               smoke_policy.targets(action, 0.6, 0.5))
    runner = sim2sim.Runner(again, sim_dt=0.004, command=(0.5, 0.0, 0.0), phase=0.6)
    action = np.clip(np.asarray(again.act(runner.observation()), np.float64), -1.0, 1.0)
    runner.step()
    np.testing.assert_allclose(runner.data.ctrl[runner._ctrl],
                               again.targets(action, 0.6, 0.5, step=0), atol=1e-6)
    assert np.abs(again.targets(action, 0.6, 0.5)
                  - again.targets(action, 0.6, 0.0)).max() > 0.01   # the stroke follows speed


# Per unit group: the JAX task computes in float32, the runner in float64 from the same state
# (measured worst over the episode: positions 1.2e-7 to 2.4e-7, velocities 4.8e-7, clock
# 1.3e-5 as the float32 phase accumulates, last action 0). The command's yaw rate steers to a
# heading target that the JAX task advances in float32 by turn_rate * dt each step (the runner
# in float64): 2.4e-7 on jax 0.12.1, a few float32 ulps of a 0.5 command.
PARITY_TOLERANCE = {"position": 1e-6, "velocity": 5e-6, "clock": 5e-5, "command": 1e-6,
                    "action": 0.0}
# Per-step metrics, relative to max(1, |value|); the swing indicator (the clock through its
# smooth edges) 6e-5, the yaw-rate command (steered from that float32 heading target and the
# deck's float32 yaw) 1.0e-6 with 4348 as it topples, every other metric under 3e-7.
METRIC_TOLERANCE, SWING_TOLERANCE, YAW_COMMAND_TOLERANCE = 1e-6, 2e-4, 3e-6


def _parity_setup():
    """The shipped skate policy and a quiet skate config that never ends an episode early
    (so 5 s of riding, standing and falling are all compared) and steers to a 0.1 rad heading
    that turns on at a joystick's 0.05 rad/s."""
    shipped = policy.load(None)
    config = task_config.disable_randomness(task_config.with_defaults(
        shipped.meta["env_config"], tasks.default_config("skate")))
    config.reset.joint_noise, config.reset.random_phase = 0.0, False
    config.heading.target_offset = (0.1, 0.1)
    config.heading.turn_rate = (0.05, 0.05)
    config.termination.update(min_base_height=-10.0, max_tilt=10.0, joint_limit_margin=10.0)
    config.on_deck.max_off_time = 100.0
    shipped.meta = {**shipped.meta, "env_config": json.loads(config.to_json())}
    return shipped, config


def test_the_shipped_skater_stays_up_pushes_on_the_clock_and_rolls_the_board():
    """Four fixed-seed 8 s episodes a speed (the README's table has 64 of 20 s): the rider
    stays up, its left foot follows the clock, in the air most of each swing and down about
    once a cycle, and the board rolls at the commanded speed ± 0.15 m/s."""
    shipped = policy.load(None)
    assert shipped.meta["provenance"]["run"] == "skate-s42"
    rows = evaluate.evaluate(shipped, speeds=(0.2, 0.6), episodes=4, seconds=8.0)["rows"]
    for speed, row in rows.items():
        assert row["survival_rate"] == 1.0
        assert row["clock_agreement"] >= 0.8 and row["air_time_per_swing_s"] >= 0.7
        assert 0.7 <= row["pushes_per_cycle"] <= 1.4
        assert row["right_foot_on_deck"] >= 0.98
        assert abs(row["mean_deck_speed_mps"] - float(speed)) <= 0.15


def test_the_deck_starts_where_deck_foot_ahead_puts_the_right_foot_in_the_task_and_deploy_sim():
    """Today's default (and the shipped policy's) stands the right foot's centre over the
    deck's centre; a policy whose config predates the key keeps the front bolts' 0.08 m, in the
    JAX task (as eval builds it) and in deploy-sim's plain MuJoCo alike. The right-foot
    placement term measures from where the ride starts the foot."""
    import mujoco

    from skaterl.specs import reemc
    from skaterl.specs import skateboard as board

    def foot_ahead_of_deck(model, qpos):
        """m the right foot box's centre stands ahead of the deck's centre."""
        data = mujoco.MjData(model)
        data.qpos[:] = qpos
        mujoco.mj_kinematics(model, data)
        sole = data.site_xpos[model.site("right_sole").id]
        return float(sole[0] + reemc.FOOT_BOX_POS[2] - data.xpos[model.body(board.DECK_BODY).id][0])

    shipped = policy.load(None)
    older = dataclasses.replace(shipped, meta={**shipped.meta, "env_config": {
        k: v for k, v in shipped.meta["env_config"].items() if k != "deck_foot_ahead"}})
    saved = task_config.with_defaults(older.meta["env_config"], tasks.default_config("skate"))
    for config, want in ((tasks.default_config("skate"), 0.0), (saved, 0.08)):
        config.reset.joint_noise = 0.0
        env = tasks.make("skate", config)
        qpos = np.asarray(env.reset(jax.random.PRNGKey(0), jnp.asarray([0.5, 0.0, 0.0]))
                          .pipeline_state.measurements.qpos)
        assert foot_ahead_of_deck(env.model, qpos) == pytest.approx(want, abs=1e-5)
        assert env.task.right_foot_placement[0] == pytest.approx(want - reemc.FOOT_BOX_POS[2],
                                                                 abs=1e-5)
    for pol, want in ((shipped, 0.0), (older, 0.08)):
        runner = sim2sim.Runner(pol, sim_dt=0.005)
        assert foot_ahead_of_deck(runner.model, runner.data.qpos) == pytest.approx(want, abs=1e-6)


def test_deploy_runner_builds_the_tasks_observation_clock_and_metrics_over_5s():
    """5 s of the JAX skate task, 2.5 s under the shipped policy, then toppled by a fixed action;
    after every control step the deploy runner is given the same physics state and builds its
    observation, clock, command and per-step metrics with its own numpy calls of the task's
    functions, the gyro's roll and pitch rates (`observe_roll_pitch_rate`, which the shipped
    policy observes) included, after the task's own parts."""
    shipped, config = _parity_setup()
    config.observe_roll_pitch_rate = True
    shipped.meta = {**shipped.meta, "env_config": json.loads(config.to_json())}
    env = tasks.make("skate", config)
    reset, step = jax.jit(env.reset), jax.jit(env.step)
    command = np.array([0.5, 0.0, 0.0])
    state = reset(jax.random.PRNGKey(0), jnp.asarray(command))
    runner = sim2sim.Runner(shipped, sim_dt=config.sim_dt, command=tuple(command),
                            episode={"heading_target": 0.1, "turn_rate": 0.05})
    parts = env.task.observed_parts()
    assert parts[-1].name == "roll_pitch_rate" and runner.observation().shape == (56,)
    worst = {group: 0.0 for group in PARITY_TOLERANCE}
    worst_metric, on_deck_seen, yaw_commands = {}, set(), []
    steps = int(round(5.0 / env.dt))
    for k in range(steps + 1):
        obs, start = np.asarray(state.obs), 0
        for part in parts:
            sl = slice(start, start + part.size)
            start += part.size
            err = float(np.max(np.abs(runner.observation()[sl] - obs[sl])))
            worst[part.group] = max(worst[part.group], err)
        if k == steps:
            break
        # The shipped policy stands; from 2.5 s every joint is driven to +1 so that the rider
        # topples and the right foot leaves the deck (the episode does not end, see above).
        action = (np.clip(shipped.act(obs[:shipped.observation_size]), -1.0, 1.0)
                  if k < steps // 2 else np.ones(12))
        state = step(state, jnp.asarray(action))
        m = state.pipeline_state.measurements
        runner.data.qpos[:], runner.data.qvel[:] = np.asarray(m.qpos), np.asarray(m.qvel)
        runner.data.sensordata[:] = np.asarray(m.sensordata)
        record = runner.update(np.asarray(action, np.float64))
        on_deck_seen.add(record["right_foot_on_deck"])
        yaw_commands.append(float(runner.info["command"][2]))
        for name in record:
            if name in state.metrics:
                want = float(state.metrics[name])
                worst_metric[name] = max(worst_metric.get(name, 0.0),
                                         abs(record[name] - want) / max(1.0, abs(want)))
        assert float(state.done) == 0.0
    assert all(worst[g] <= tol for g, tol in PARITY_TOLERANCE.items()), worst
    assert set(worst_metric) >= {"deck_speed", "right_foot_on_deck", "left_swing", "speed",
                                 "left_foot_contact", "heading", "torque_rms"}
    assert worst_metric.pop("left_swing") <= SWING_TOLERANCE
    assert worst_metric.pop("yaw_rate_command") <= YAW_COMMAND_TOLERANCE
    assert max(worst_metric.values()) <= METRIC_TOLERANCE, worst_metric
    assert on_deck_seen == {0.0, 1.0}                # it stood on the deck, then fell off
    np.testing.assert_allclose(runner.info["command"], np.asarray(state.info["command"]),
                               atol=1e-6)             # steered to the heading alike
    np.testing.assert_allclose(runner.info["heading_target"], state.info["heading_target"],
                               atol=1e-6)             # which turned alike
    assert float(state.info["heading_target"]) == pytest.approx(0.1 + 0.05 * 5.0, abs=1e-4)
    assert max(abs(c) for c in yaw_commands) > 0.05   # towards the 0.1 rad target


def test_the_training_logs_air_per_swing_is_the_evals_air_time_per_swing():
    """The training log's `left_air_per_swing_s` (a per-step metric, averaged over steps) and
    the eval's air time per swing (`tasks.metrics`, swing by swing) agree on the same steps:
    two cycles of a foot that taps 40 ms down, 60 ms up in its swings and stands outside them."""
    runner = sim2sim.Runner(policy.load(None), sim_dt=0.005, command=(0.5, 0.0, 0.0))
    task, r = runner.task, runner.readings()
    steps = int(round(2 * task.schedule.period / task.dt))   # two whole cycles
    phase = (np.arange(steps) + 0.5) * task.dt / task.schedule.period % 1.0
    swing = np.array([gait.swing_indicator(task.schedule, "left", p, np) for p in phase])
    contact = np.where(swing > 0, np.arange(steps) % 5 < 2, True)
    info = {**runner.info, "previous_action": runner.info["last_action"]}
    logged = [task.step_metrics(r, info, np.array([c, True]), np.array([s, -1.0]), np)
              ["left_air_per_swing_s"] for c, s in zip(contact, swing)]
    air, _ = metrics.air_time_per_swing(contact[None].astype(float), swing[None],
                                        np.ones((1, steps)), task.dt)
    assert 0.5 < air[0] < 0.7                    # 3 of every 5 swing steps in the air
    np.testing.assert_allclose(np.mean(logged), air[0], rtol=1e-6)


def test_the_smoothness_metrics_count_servos_at_their_limits_and_the_actions_change():
    """`torque_at_limit`: the share of the 12 leg servos within 5 % of their force limit (PAL's
    URDF v1 efforts); `action_change`: Σ(a − a_prev)², as the action-rate term sums it."""
    runner = sim2sim.Runner(policy.load(None), sim_dt=0.005, command=(0.5, 0.0, 0.0))
    task, r = runner.task, runner.readings()
    limits = task.torque_limits
    assert limits.shape == (12,) and limits[3] == pytest.approx(140.4)     # the left knee
    force = np.zeros(12)
    force[[0, 3, 7]] = [-limits[0], 0.96 * limits[3], 0.9 * limits[7]]    # two at it, one not
    action, previous = np.full(12, 0.25), np.zeros(12)
    previous[0] = 1.25
    m = task.step_metrics(dataclasses.replace(r, actuator_force=force),
                          {**runner.info, "last_action": action, "previous_action": previous},
                          np.array([True, True]), np.array([-1.0, -1.0]), np)
    assert m["torque_at_limit"] == pytest.approx(2 / 12)
    assert m["action_change"] == pytest.approx(1.0 + 11 * 0.0625)


def test_eval_on_stiff_trucks_scales_their_stiffness_and_damping_and_keeps_the_whole_swing():
    """`--stiff-trucks 4`: the training curriculum's stiff start, held for the whole episode
    (the damping with the stiffness, which a stiffness-only scale leaves behind)."""
    env, _, records, _, _ = evaluate.run_batch(policy.load(None), (0.4,), 1, 0.04,
                                               {"stiff_trucks": 4.0})
    assert np.all(records["curriculum"] == 0.0) and np.all(records["swing_scale"] == 1.0)
    index, params = env._randomize_index, jax.jit(env.reset)(jax.random.PRNGKey(0)).info["params"]
    np.testing.assert_allclose(np.asarray(params["jnt_stiffness"])[index.truck_joints],
                               4.0 * env.model.jnt_stiffness[index.truck_joints], rtol=1e-6)
    np.testing.assert_allclose(np.asarray(params["dof_damping"])[index.truck_dofs],
                               4.0 * env.model.dof_damping[index.truck_dofs], rtol=1e-6)


def test_eval_scales_the_wheels_rolling_resistance_and_keeps_the_rest_nominal():
    """`--rolling 1.6`: the wheels' rolling resistance (friction loss on their spin hinges) at
    training's top draw, the ground and the grip tape at their nominal μ."""
    env, _, _, _, _ = evaluate.run_batch(policy.load(None), (0.4,), 1, 0.04, {"rolling": 1.6})
    index, params = env._randomize_index, jax.jit(env.reset)(jax.random.PRNGKey(0)).info["params"]
    wheels = index.wheel_dofs
    assert wheels.size == 4
    np.testing.assert_allclose(np.asarray(params["dof_frictionloss"])[wheels],
                               1.6 * env.model.dof_frictionloss[wheels], rtol=1e-6)
    friction = np.asarray(params["geom_friction"])[:, 0]
    assert friction[index.floor_geom] == pytest.approx(scene.FLOOR_FRICTION)
    assert friction[index.deck_geom] == pytest.approx(board.DEFAULT.grip_tape_friction)


def test_eval_holds_a_share_of_the_policys_own_training_assist_on_the_real_trucks():
    """`--assist 0.5`: half the stiffness and damping the policy trained with, all episode
    long and in every episode (none of training's unaided ones), the trucks and the swing real,
    no command curriculum; a policy trained without one has nothing to hold."""
    import copy
    import dataclasses

    shipped = policy.load(None)
    meta = copy.deepcopy(shipped.meta)
    meta["env_config"]["assist"].update(stiffness=0.0, damping=0.0)
    plain = dataclasses.replace(shipped, meta=meta)
    with pytest.raises(ValueError, match="assist = 0.5: the policy trained without an assist"):
        evaluate.run_batch(plain, (0.4,), 1, 0.04, {"assist": 0.5})
    meta = copy.deepcopy(shipped.meta)
    meta["env_config"]["assist"] = {"stiffness": 1000.0, "damping": 300.0,
                                    "env_steps": [0, 6000000], "unaided": 0.9}
    meta["env_config"]["command"]["curriculum"] = {"adapt": 0.05, "start": 0.2}
    assisted = dataclasses.replace(shipped, meta=meta)
    env, _, records, _, _ = evaluate.run_batch(assisted, (0.4,), 1, 0.2, {"assist": 0.5})
    assert (env.config.assist.stiffness, env.config.assist.damping) == (500.0, 150.0)
    assert "unaided" not in records and "command_max" not in records
    assert np.all(records["swing_scale"] == 1.0)
    params = jax.jit(env.reset)(jax.random.PRNGKey(0)).info["params"]
    trucks = env._randomize_index.truck_joints
    np.testing.assert_allclose(np.asarray(params["jnt_stiffness"])[trucks],
                               env.model.jnt_stiffness[trucks], rtol=1e-6)
    np.testing.assert_allclose(np.asarray(env.assist_share(jnp.asarray(10 ** 9))), 1.0)
    assert "assist_force" in records
    _, _, plain, _, _ = evaluate.run_batch(assisted, (0.4,), 1, 0.2, {"assist": 0.0})
    assert "assist_force" not in plain


def test_eval_on_slippery_ground_moves_the_deck_differently(smoke_policy):
    traces = {}
    for mu in (0.6, 1.0):
        _, _, records, _, _ = evaluate.run_batch(smoke_policy, (0.6,), 1, 0.6,
                                                 {"friction": mu})
        traces[mu] = records["deck_x"][0]
    assert np.max(np.abs(traces[0.6] - traces[1.0])) > 1e-4


def _all_finite(row) -> bool:
    """Every number of an eval row: scalars, [p5, p95] pairs and per-episode lists."""
    values = []
    for v in row.values():
        values += ([x for xs in v.values() for x in xs] if isinstance(v, dict)
                   else list(np.ravel(v)))
    return bool(np.all(np.isfinite(values)))


def test_eval_tells_a_rider_that_left_the_deck_from_one_that_fell_over():
    """Two riders that go down in plain MuJoCo: every joint driven to +1 lifts the right foot
    off the deck for the 0.3 s that ends an episode; driven to −1 the rider topples first.
    The row says which (`ended_off_deck_share`) and each episode's length."""
    shipped = policy.load(None)
    rows, off_at_end = {}, {}
    for name, action in (("left the deck", 1.0), ("fell over", -1.0)):
        driven = dataclasses.replace(shipped)
        driven.act = lambda obs, xp=np, a=action: np.full(12, a)
        runner = sim2sim.Runner(driven, sim_dt=0.005, command=(0.4, 0.0, 0.0))
        trace = runner.run(5.0)
        steps = len(trace["done"])
        records = {k: v[None] for k, v in sim2sim._padded(trace, 250).items()}
        alive, terminated = metrics.alive_mask(records["done"])
        rows[name] = runner.task.episode_metrics(records, alive, terminated, runner.task.dt)
        assert rows[name]["per_episode"]["episode_s"] == [pytest.approx(steps * runner.task.dt)]
        assert steps < 250 and rows[name]["survival_rate"] == 0.0
        off_at_end[name] = int(metrics.trailing_run(1.0 - records["right_foot_on_deck"],
                                                    alive)[0])
    # the rule ends an episode on its (max_off + 1)-th step off the deck: the row's criterion
    max_off = round(runner.config.on_deck.max_off_time / runner.task.dt)
    assert off_at_end["left the deck"] == max_off + 1 and off_at_end["fell over"] <= max_off
    assert rows["left the deck"]["ended_off_deck_share"] == 1.0
    assert rows["fell over"]["ended_off_deck_share"] == 0.0


def test_deploy_sim_runs_the_onnx_policy_at_1khz_and_reports_eval_metrics(exported):
    result = sim2sim.deploy_sim(exported, speeds=(0.3, 0.6), seconds=1.0, sim_dt=0.001)
    assert result["sim_dt"] == 0.001 and set(result["rows"]) == {"0.30", "0.60"}
    for row in result["rows"].values():
        assert {"survival_rate", "speed_error_mps", "right_foot_on_deck", "slip_distance_m",
                "pushes_per_cycle", "heading_drift_deg", "distance_m", "mech_power_W"} <= set(row)
        assert _all_finite(row) and 0.0 <= row["clock_agreement"] <= 1.0
    two = sim2sim.deploy_sim(exported, speeds=(0.3,), seconds=0.5, sim_dt=0.002, episodes=2)
    assert two["episodes_per_speed"] == 2
    assert len(two["rows"]["0.30"]["per_episode"]["clock_agreement"]) == 2
    policy = sim2sim.load_any(exported)
    # a policy already loaded rides as its file does (bench/deploy_sweep.py's checkpoints)
    assert sim2sim.deploy_sim(policy, speeds=(0.3,), seconds=0.5, sim_dt=0.002,
                              episodes=2)["rows"] == two["rows"]
    a, b, home = (sim2sim.Runner(policy, seed=s) for s in (1, 2, None))
    assert not np.allclose(a.data.qpos, b.data.qpos) and a.time_phase != b.time_phase
    assert home.time_phase == 0.0
    assert "jax" not in subprocess.run(
        [sys.executable, "-c", "import sys, skaterl.deploy.sim2sim as d; "
         "d.deploy_sim(sys.argv[1], (0.5,), 0.2); "
         "print(' '.join(m for m in sys.modules if m.split('.')[0] == 'jax'))",
         str(exported)], capture_output=True, text=True, check=True).stdout.split()


def test_eval_and_deploy_sim_start_a_ride_where_a_robot_at_rest_can_follow_the_clock(
        smoke_policy, exported):
    # skate: the 0.75 s double support less the reference's 0.5 s fade-in; walk's right swing
    # starts the cycle, so its rides start at phase 0
    skate, walk = (tasks.task_class(t) for t in ("skate", "walk"))
    assert skate.rest_start_phases(tasks.default_config("skate")) == pytest.approx(
        (0.0, 0.25 / 1.75))
    assert walk.rest_start_phases(tasks.default_config("walk")) == (0.0, 0.0)
    assert skate.gait_schedule(tasks.default_config("skate")).rest_start(0.9) == (0.0, 0.0)
    config = evaluate.eval_config(smoke_policy, 2.0, {})
    low, high = tasks.task_class(smoke_policy.meta["task"]).rest_start_phases(config)
    assert config.reset.random_phase and tuple(config.reset.phase_range) == (low, high) and high > 0
    env = tasks.make(smoke_policy.meta["task"], config)
    keys = jax.random.split(jax.random.PRNGKey(0), 16)
    phases = np.asarray(jax.vmap(env.reset)(keys).info["phase"])
    assert np.all((low <= phases) & (phases < high)) and np.ptp(phases) > 0.5 * (high - low)
    policy = sim2sim.load_any(exported)
    starts = [sim2sim.Runner(policy, seed=s).time_phase for s in range(8)]
    assert all(low <= p < high for p in starts) and len(set(starts)) == 8


def test_eval_writes_metrics_and_plots(smoke_policy, tmp_path):
    result = evaluate.evaluate(smoke_policy, speeds=(0.2, 0.6), episodes=2, seconds=1.0,
                               conditions={"friction": 0.6, "board_mass": 1.2}, out=tmp_path)
    saved = json.loads((tmp_path / "metrics.json").read_text())
    assert saved["rows"].keys() == {"0.20", "0.60"} and saved["conditions"]["friction"] == 0.6
    for row in result["rows"].values():
        assert row["episodes"] == 2 and 0.0 <= row["survival_rate"] <= 1.0
        assert _all_finite(row) and len(row["per_episode"]["clock_agreement"]) == 2
    for name in ("speed_vs_command.png", "gait_diagram.png", "joint_torques.png"):
        assert (tmp_path / name).stat().st_size > 10_000
    with pytest.raises(ValueError, match="unknown eval condition 'ice'"):
        evaluate.evaluate(smoke_policy, conditions={"ice": 1.0})


def test_eval_turn_holds_a_joystick_turn_within_the_policy_range(smoke_policy):
    """`turn`: every world's joystick turns at that rate the whole ride (its heading target
    turning with it, the rate fed forward into the command); past the policy's largest yaw-rate
    command it is refused by name."""
    top = smoke_policy.meta["env_config"]["heading"]["max_yaw_rate"]
    _, _, records, _, _ = evaluate.run_batch(smoke_policy, (0.4,), 2, 0.1, {"turn": 0.2})
    np.testing.assert_allclose(records["turn_rate"], 0.2)
    assert np.all(records["yaw_rate_command"] > 0.1)
    with pytest.raises(ValueError, match=rf"turn = {top + 0.1:g} rad/s: beyond the policy's "
                                         rf"largest yaw-rate command, heading.max_yaw_rate = "
                                         rf"{top:g} rad/s"):
        evaluate.run_batch(smoke_policy, (0.4,), 1, 0.1, {"turn": top + 0.1})


def test_eval_cli_on_a_run_adds_training_curves(smoke_run):
    code = cli_main(["eval", str(smoke_run.run_dir), "--speeds", "0.4", "--episodes", "2",
                     "--seconds", "0.5"])
    assert code == 0
    assert (smoke_run.run_dir / "eval" / "training_curves.png").stat().st_size > 10_000


def test_play_writes_an_mp4_and_an_eight_frame_strip(exported, tmp_path):
    from skaterl.view import play
    result = play.play(exported, tmp_path, speed=0.4, seconds=1.0, width=160, height=120)
    assert os.path.getsize(result["video"]) > 1_000
    import imageio.v3 as iio
    strip = iio.imread(result["strip"])
    assert strip.shape == (60, 8 * 80, 3)


def test_bad_policy_paths_and_files_get_clear_errors(tmp_path, exported, monkeypatch):
    with pytest.raises(policy.PolicyError, match="neither a run folder nor a policy"):
        policy.load(tmp_path / "missing")
    broken = tmp_path / "broken"
    broken.mkdir()
    (broken / "policy.json").write_text(
        json.dumps({"format": "skaterl-policy", "version": 1, "observation_size": 54}))
    (broken / "policy.npz").write_bytes(b"garbage")
    with pytest.raises(policy.PolicyError, match="corrupt"):
        policy.load(broken)
    bad_onnx = tmp_path / "bad.onnx"
    bad_onnx.write_bytes(b"garbage")
    assert cli_main(["deploy-sim", str(bad_onnx), "--seconds", "0.1"]) == 2
    edited = tmp_path / "edited"          # a config value edited off the deck by hand
    shutil.copytree(exported.parent, edited)
    meta = json.loads((edited / "policy.json").read_text())
    meta["env_config"]["deck_foot_ahead"] = 1.0
    (edited / "policy.json").write_text(json.dumps(meta))
    with pytest.raises(ValueError, match="deck_foot_ahead"):
        sim2sim.Runner(policy.load(edited))
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    assert cli_main(["view", str(exported)]) == 2


def test_export_and_deploy_sim_commands_on_a_run(smoke_run, tmp_path):
    assert cli_main(["export", str(smoke_run.run_dir), "--out", str(tmp_path / "policy.onnx")]) == 0
    for name in ("policy.onnx", "policy.json", "policy.npz"):
        assert (tmp_path / name).stat().st_size > 1_000
    out = tmp_path / "deploy.json"
    assert cli_main(["deploy-sim", str(tmp_path / "policy.onnx"), "--speeds", "0.5",
                     "--seconds", "0.2", "--out", str(out)]) == 0
    assert json.loads(out.read_text())["rows"]["0.50"]["episodes"] == 1


def test_a_runs_policy_averaged_over_its_last_checkpoints(smoke_run, exported, tmp_path):
    found = ckpt.complete(smoke_run.run_dir / "checkpoints")
    assert len(found) >= 2
    older, newer = ckpt.read_policy(found[-2]), ckpt.read_policy(found[-1])
    start = int(found[-2].name)
    averaged = policy.load(smoke_run.run_dir, average_from=start)
    for i, kernel in enumerate(averaged.kernels):
        np.testing.assert_allclose(kernel, (older[0][i] + newer[0][i]) / 2, rtol=1e-6, atol=1e-7)
        np.testing.assert_allclose(averaged.biases[i], (older[1][i] + newer[1][i]) / 2,
                                   rtol=1e-6, atol=1e-7)
    np.testing.assert_allclose(averaged.obs_mean, (older[2] + newer[2]) / 2, rtol=1e-6, atol=1e-7)
    assert not np.allclose(averaged.kernels[-1], newer[0][-1])   # an iteration moved the actor
    assert averaged.meta["provenance"]["averaged_iterations"] == [start, int(found[-1].name)]
    assert averaged.meta["provenance"]["iteration"] == int(found[-1].name)
    name = smoke_run.run_dir.name    # the source names the run, not a local checkpoint path
    newest = int(found[-1].name)
    assert averaged.meta["source"] == f"run {name}: the mean of 2 checkpoints, {start}…{newest}"
    assert policy.load(smoke_run.run_dir).meta["source"] == f"run {name}: checkpoint {newest}"

    assert cli_main(["export", str(smoke_run.run_dir), "--average-from", str(start),
                     "--out", str(tmp_path / "policy.onnx")]) == 0
    saved = policy.load(tmp_path)
    np.testing.assert_array_equal(saved.kernels[0], averaged.kernels[0])
    assert saved.meta["provenance"]["averaged_iterations"] == [start, int(found[-1].name)]

    with pytest.raises(policy.PolicyError, match=f"average_from = {int(found[-1].name) + 1}"):
        policy.load(smoke_run.run_dir, average_from=int(found[-1].name) + 1)
    with pytest.raises(policy.PolicyError, match="not a run folder"):
        policy.load(exported.parent, average_from=0)
