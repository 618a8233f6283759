"""Training: smoke runs end to end, exact resume, checkpoint errors, overrides, devices."""

import json
import os
import socket
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from skaterl import train
from skaterl.train import checkpoint as ckpt


def _smoke(tmp_path, name, **overrides):
    config = train.make_config("skate", "smoke")
    config.run.runs_dir = str(tmp_path)
    config.run.name = name
    config.run.eval_every = 0
    for key, value in overrides.items():
        train.apply_override(config, f"{key}={value!r}")
    return config


def _arrays(run_dir):
    path = ckpt.latest(Path(run_dir) / "checkpoints")
    with np.load(path / "process_0.npz") as data:
        return path, {k: data[k] for k in data.files}


def test_smoke_preset_trains_end_to_end_and_fills_the_run_folder(smoke_run):
    run = smoke_run.run_dir
    assert smoke_run.finished and smoke_run.iteration == 4
    saved = json.loads((run / "config.json").read_text())
    assert saved["task"] == "skate" and saved["ppo"]["num_envs"] == 8
    assert {"mujoco", "jax", "brax"} <= set(saved["versions"])
    lines = [json.loads(line) for line in (run / "metrics.jsonl").read_text().splitlines()]
    iterations = [r for r in lines if "loss/total_loss" in r]
    assert [r["iteration"] for r in iterations] == [1, 2, 3, 4]
    assert all(np.isfinite(r["loss/total_loss"]) for r in iterations)
    assert all(r["loss/entropy_cost"] == pytest.approx(1e-2) for r in iterations)
    evals = [r for r in lines if "eval/episode_reward" in r]
    assert [r["iteration"] for r in evals] == [2, 4]
    assert any((run / "tb").iterdir())
    assert "steps/s" in (run / "train.log").read_text()
    path, arrays = _arrays(run)
    assert path.name == "00000004"
    assert all(np.all(np.isfinite(a)) for a in arrays.values() if a.dtype.kind == "f")


def test_resume_after_two_iterations_matches_an_uninterrupted_run(tmp_path):
    straight = train.train(_smoke(tmp_path, "straight"), progress=False)
    stopped = train.train(_smoke(tmp_path, "stopped"), progress=False, stop_after=2)
    assert not stopped.finished and stopped.iteration == 2
    resumed = train.train(train.load_run_config(stopped.run_dir), run_dir=stopped.run_dir,
                          resume=True, progress=False)
    assert resumed.finished and resumed.iteration == 4
    (_, a), (_, b) = _arrays(straight.run_dir), _arrays(resumed.run_dir)
    assert a.keys() == b.keys()
    for key in a:
        np.testing.assert_array_equal(a[key], b[key], err_msg=key)
    unchanged = json.loads((stopped.run_dir / "config.json").read_text())
    assert not list(stopped.run_dir.glob("config.until-*.json"))

    longer = train.load_run_config(stopped.run_dir)        # extend the finished run
    train.apply_override(longer, "ppo.num_timesteps=640")
    extended = train.train(longer, run_dir=stopped.run_dir, resume=True, progress=False,
                           stop_after=1)
    assert extended.iteration == 5
    assert train.load_run_config(stopped.run_dir).ppo.num_timesteps == 640
    before = json.loads((stopped.run_dir / "config.until-00000004.json").read_text())
    assert before == unchanged and before["ppo"]["num_timesteps"] == 320


def test_a_run_resumed_from_an_older_checkpoint_logs_its_later_iterations_once(tmp_path):
    """Rows logged after the checkpoint a run resumes from (before a kill, or when resuming
    from an older checkpoint kept aside) are dropped, as is a line cut short; the run then logs
    those iterations anew."""
    from skaterl.train import progress
    rows = [json.dumps({"iteration": i, "env_steps": 10 * i}) for i in range(1, 6)]
    (tmp_path / "metrics.jsonl").write_text("\n".join(rows) + '\n{"iteration": 6, "env_')
    logger = progress.Logger(tmp_path, True, iteration=3, steps_per_iteration=10)
    logger.write({"iteration": 4, "env_steps": 40, "loss": 0.5})
    logger.close()
    logged = [json.loads(line) for line in (tmp_path / "metrics.jsonl").read_text().splitlines()]
    assert [r["iteration"] for r in logged] == [1, 2, 3, 4] and logged[-1]["loss"] == 0.5


def test_bad_checkpoints_get_one_clear_error(smoke_run, tmp_path):
    import shutil
    run = tmp_path / "copy"
    shutil.copytree(smoke_run.run_dir, run)
    config = train.load_run_config(run)
    newest = ckpt.latest(run / "checkpoints")
    (newest / "process_0.npz").write_bytes(b"not a zip file")
    with pytest.raises(ckpt.CheckpointError, match="corrupt"):
        train.train(config, run_dir=run, resume=True, progress=False)
    meta = json.loads((newest / "meta.json").read_text())
    meta["task"] = "walk"
    (newest / "meta.json").write_text(json.dumps(meta))
    with pytest.raises(ckpt.CheckpointError, match="task = 'walk'.*'skate'"):
        train.train(config, run_dir=run, resume=True, progress=False)
    shutil.rmtree(run / "checkpoints")
    with pytest.raises(ckpt.CheckpointError, match="no checkpoint"):
        train.train(config, run_dir=run, resume=True, progress=False)
    with pytest.raises(FileNotFoundError, match="no config.json"):
        train.load_run_config(tmp_path / "nothing")


def test_non_finite_training_stops_with_a_message(tmp_path):
    config = _smoke(tmp_path, "diverge", **{"ppo.learning_rate": 1e30, "ppo.max_grad_norm": 0.0})
    with pytest.raises(train.TrainingDiverged, match="non-finite.*last good checkpoint"):
        train.train(config, progress=False)


@pytest.mark.parametrize("assignment, message", [
    ("ppo.learning_rat=1e-3", "no key 'learning_rat' in ppo"),
    ("ppo.num_envs=1.5", "expected a int"),
    ("env.reward.scales.flying=1.0", "no key 'flying'"),
    ("ppo=3", "names a group"),
    ("ppo.learning_rate", "key=value"),
])
def test_bad_overrides_are_refused_by_name(assignment, message):
    with pytest.raises(ValueError, match=message):
        train.apply_override(train.make_config("skate", "smoke"), assignment)


def test_overrides_parse_numbers_tuples_and_booleans():
    config = train.make_config("walk", "cpu")
    train.apply_override(config, "ppo.learning_rate=1e-4")
    train.apply_override(config, "ppo.policy_hidden_layer_sizes=(64, 64)")
    train.apply_override(config, "env.noise.enabled=false")
    train.apply_override(config, "ppo.max_grad_norm=2")
    assert config.ppo.learning_rate == 1e-4 and config.ppo.policy_hidden_layer_sizes == (64, 64)
    assert config.env.noise.enabled is False and config.ppo.max_grad_norm == 2.0
    with pytest.raises(ValueError, match="unknown preset 'huge'"):
        train.make_config("skate", "huge")


def test_a_run_names_the_commit_it_trains_from_even_from_a_copy_of_the_source(monkeypatch):
    from skaterl.train import run
    monkeypatch.delenv("SKATERL_GIT_COMMIT", raising=False)
    head = run.git_commit()
    assert len(head) == 40 or head == ""        # a clone, or an unpacked source archive
    monkeypatch.setenv("SKATERL_GIT_COMMIT", "f3dabdb")
    assert run.git_commit() == "f3dabdb"


def test_smoke_preset_trains_on_mjx(tmp_path):
    config = _smoke(tmp_path, "mjx", backend="mjx", **{"ppo.num_timesteps": 80})
    result = train.train(config, progress=False)
    assert result.finished
    _, arrays = _arrays(result.run_dir)
    assert all(np.all(np.isfinite(a)) for a in arrays.values() if a.dtype.kind == "f")


def _cli(args, env=None, **kwargs):
    return subprocess.Popen([sys.executable, "-m", "skaterl.cli", "train", *args],
                            env={**os.environ, **(env or {})}, stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True, **kwargs)


def _replicas_agree(npz, meta, devices):
    """Each device's copy of the parameters (the `train` part of the carry) is the same."""
    with np.load(npz) as data:
        for i, path in enumerate(meta["paths"]):
            if path.startswith(".train"):
                leaf = data[f"leaf_{i:05d}"]
                assert leaf.shape[0] == devices
                for d in range(1, devices):
                    np.testing.assert_array_equal(leaf[0], leaf[d], err_msg=path)


def test_two_simulated_devices_share_one_run(tmp_path):
    proc = _cli(["--preset", "smoke", "--runs-dir", str(tmp_path), "--name", "pmap",
                 "--no-progress", "--set", "run.eval_every=0"],
                env={"XLA_FLAGS": "--xla_force_host_platform_device_count=2"})
    out, _ = proc.communicate(timeout=600)
    assert proc.returncode == 0, out
    path = ckpt.latest(tmp_path / "pmap" / "checkpoints")
    meta = ckpt.read_meta(path)
    assert meta["num_devices"] == 2
    _replicas_agree(path / "process_0.npz", meta, 2)


_WARP_ON_CPU_TRAINING = """
import sys
from skaterl import sim, train
from skaterl.tasks import base

make = sim.make_backend
seen = []
def on_cpu_kernels(name, model, n_substeps, **options):
    seen.append(options.get("nworld"))
    return make(name, model, n_substeps, device="cpu", **options)
base.sim.make_backend = on_cpu_kernels

config = train.make_config("skate", "smoke")
config.backend = "warp"
config.run.runs_dir, config.run.name, config.run.eval_every = sys.argv[1], "warp", 2
config.ppo.num_timesteps = 160
result = train.train(config, progress=False)
print("nworld", seen, "finished", result.finished)
"""


def test_warp_trains_on_two_simulated_devices(tmp_path):
    """PPO over pmap on warp (MuJoCo Warp's CPU kernels): each device's buffers are sized
    for its share of the worlds (8 envs / 2 devices) and the eval batch (4)."""
    from skaterl import sim
    if sim.warp_unavailable_reason("cpu") is not None:
        pytest.skip(f"warp backend not checked: {sim.warp_unavailable_reason('cpu')}")
    proc = subprocess.run([sys.executable, "-c", _WARP_ON_CPU_TRAINING, str(tmp_path)],
                          env={**os.environ,
                               "XLA_FLAGS": "--xla_force_host_platform_device_count=2"},
                          capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "nworld [4, 4] finished True" in proc.stdout
    _, arrays = _arrays(tmp_path / "warp")
    assert all(np.all(np.isfinite(a)) for a in arrays.values() if a.dtype.kind == "f")


def test_two_local_processes_train_together_through_jax_distributed(tmp_path):
    with socket.socket() as s:
        s.bind(("localhost", 0))
        port = s.getsockname()[1]
    common = ["--preset", "smoke", "--runs-dir", str(tmp_path), "--name", "hosts",
              "--no-progress", "--set", "run.eval_every=0", "--coordinator", f"localhost:{port}",
              "--num-processes", "2"]
    procs = [_cli(common + ["--process-id", str(i)]) for i in range(2)]
    outs = [p.communicate(timeout=600)[0] for p in procs]
    assert [p.returncode for p in procs] == [0, 0], outs
    path = ckpt.latest(tmp_path / "hosts" / "checkpoints")
    meta = ckpt.read_meta(path)
    assert meta["num_devices"] == 2
    with np.load(path / "process_0.npz") as a, np.load(path / "process_1.npz") as b:
        for i, p in enumerate(meta["paths"]):
            if p.startswith(".train"):
                np.testing.assert_array_equal(a[f"leaf_{i:05d}"], b[f"leaf_{i:05d}"], err_msg=p)
            if p.startswith(".env_state.obs"):
                assert not np.array_equal(a[f"leaf_{i:05d}"], b[f"leaf_{i:05d}"])


def test_ctrl_c_writes_a_checkpoint_and_kill_9_loses_only_the_time_since_the_last(tmp_path):
    import signal
    import time
    args = ["--preset", "smoke", "--runs-dir", str(tmp_path), "--no-progress",
            "--set", "run.eval_every=0", "--set", "ppo.num_timesteps=8000",
            "--set", "run.checkpoint_every_s=1e9"]           # only on stop or at the end
    log = tmp_path / "ctrlc" / "train.log"

    def wait_for_iterations(n, proc):
        deadline = time.monotonic() + 300
        while time.monotonic() < deadline and proc.poll() is None:
            if log.is_file() and log.read_text().count("steps/s") >= n:
                return
            time.sleep(0.5)
        raise AssertionError(f"run did not reach {n} iterations: {proc.poll()}")

    proc = _cli(args + ["--name", "ctrlc"])
    wait_for_iterations(3, proc)
    proc.send_signal(signal.SIGINT)
    out, _ = proc.communicate(timeout=120)
    assert proc.returncode == 130, out
    assert "skaterl train --resume" in out
    stopped_at = int(ckpt.latest(tmp_path / "ctrlc" / "checkpoints").name)
    assert stopped_at >= 3

    proc = _cli(["--resume", str(tmp_path / "ctrlc"), "--no-progress"])
    wait_for_iterations(stopped_at + 2, proc)
    proc.kill()                                             # kill -9: no chance to save
    proc.communicate(timeout=60)
    assert int(ckpt.latest(tmp_path / "ctrlc" / "checkpoints").name) == stopped_at
    config = train.load_run_config(tmp_path / "ctrlc")
    assert config.ppo.num_timesteps == 8000


def test_a_checkpoint_counts_only_once_every_process_has_written_its_part(tmp_path):
    """Processes of one run add their arrays to the same checkpoint one by one (whoever is
    first renames the folder into place); `latest` skips it until all are there."""
    tree = {"w": np.arange(3.0)}
    meta = {"task": "skate", "num_processes": 2}
    ckpt.save(tmp_path, 1, tree, meta, process_index=0)
    ckpt.save(tmp_path, 1, tree, meta, process_index=1)
    ckpt.save(tmp_path, 2, tree, meta, process_index=1)      # process 0 not done with 2 yet
    assert ckpt.latest(tmp_path) == tmp_path / "00000001"
    ckpt.save(tmp_path, 2, tree, meta, process_index=0)
    assert ckpt.latest(tmp_path) == tmp_path / "00000002"
    assert sorted(p.name for p in (tmp_path / "00000002").iterdir()) == [
        "meta.json", "process_0.npz", "process_1.npz"]
    assert not list(tmp_path.glob(".tmp-*"))



@pytest.mark.parametrize("preset", ["paper", "cpu"])
def test_the_skate_discount_horizon_outlasts_the_swing(preset):
    """1/(1 − γ) control steps must outlast the 1.0 s swing, or a fall that follows a lifted
    foot is discounted away before the policy that lifted it pays for it."""
    config = train.make_config("skate", preset)
    horizon_s = config.env.ctrl_dt / (1.0 - config.ppo.discounting)
    assert horizon_s > config.env.gait.single_support + config.env.gait.double_support


def test_the_entropy_weight_decays_over_its_steps_and_a_run_saved_before_keeps_its_own():
    from skaterl.train import config as train_config
    from skaterl.train import ppo as ppo_lib
    cpu = train.make_config("skate", "cpu").ppo
    start, end = cpu.entropy_decay_env_steps
    weights = [float(ppo_lib.entropy_cost(cpu, steps)) for steps in
               (0, start, (start + end) // 2, end, 2 * end)]
    assert weights == pytest.approx([cpu.entropy_cost, cpu.entropy_cost,
                                     (cpu.entropy_cost + cpu.entropy_cost_end) / 2,
                                     cpu.entropy_cost_end, cpu.entropy_cost_end])
    assert cpu.entropy_cost_end < cpu.entropy_cost
    paper = train.make_config("skate", "paper").ppo
    assert float(ppo_lib.entropy_cost(paper, 10 ** 8)) == pytest.approx(paper.entropy_cost)
    saved = json.loads(json.dumps(train.make_config("skate", "cpu").to_dict()))
    saved["ppo"]["entropy_cost"] = 0.005
    del saved["ppo"]["entropy_cost_end"], saved["ppo"]["entropy_decay_env_steps"]
    old = train_config.from_dict(saved).ppo
    assert float(ppo_lib.entropy_cost(old, 10 ** 8)) == pytest.approx(0.005)
    config = train.make_config("skate", "cpu")
    train.apply_override(config, "ppo.entropy_decay_env_steps=(2, 1)")
    with pytest.raises(ValueError, match="entropy_decay_env_steps"):
        train_config.validate(config)
    train.apply_override(config, "ppo.entropy_decay_env_steps=(1, 2, 3)")
    with pytest.raises(ValueError, match=r"entropy_decay_env_steps = \(1, 2, 3\): must be"):
        train_config.validate(config)


def test_the_noise_scale_narrows_the_sampled_actions_and_leaves_the_policy_alone():
    """`ppo.noise_scale` multiplies the spread of the actor's tanh-normal (the training
    noise); the same weights give the same deterministic action. Saved runs predate it (1),
    and a scale that is not > 0 is refused by name."""
    import jax
    import jax.numpy as jnp

    from skaterl.train import config as train_config
    from skaterl.train import ppo as ppo_lib
    config = train.make_config("skate", "smoke")
    wide = ppo_lib.make_networks(8, 3, config.ppo)
    train.apply_override(config, "ppo.noise_scale=0.25")
    narrow = ppo_lib.make_networks(8, 3, config.ppo)
    params = jnp.linspace(-1.0, 1.0, 6)[None]               # (loc, raw scale) of 3 actions
    samples = {}
    for name, nets in (("wide", wide), ("narrow", narrow)):
        dist = nets.parametric_action_distribution
        raw = dist.sample_no_postprocessing(params, jax.random.PRNGKey(0))
        samples[name] = np.asarray(raw - params[:, :3])
        np.testing.assert_allclose(dist.mode(params), jnp.tanh(params[:, :3]), atol=1e-6)
    np.testing.assert_allclose(samples["narrow"], 0.25 * samples["wide"], rtol=1e-5)
    saved = json.loads(json.dumps(train.make_config("skate", "cpu").to_dict()))
    del saved["ppo"]["noise_scale"]
    assert train_config.from_dict(saved).ppo.noise_scale == 1.0
    train.apply_override(config, "ppo.noise_scale=0.0")
    with pytest.raises(ValueError, match=r"ppo.noise_scale = 0.0: must be > 0"):
        train_config.validate(config)


def test_a_run_saved_before_the_curriculum_and_reference_resumes_without_them():
    """Keys a saved run or policy predates take the value it was trained with, in a resumed
    run and in a loaded policy's task alike; a task without the key does not get it."""
    from skaterl import tasks
    from skaterl.tasks import config as task_config
    from skaterl.train import config as train_config
    saved = json.loads(json.dumps(train.make_config("skate", "cpu").to_dict()))
    assert saved["env"]["curriculum"]["truck_stiffness_start"] > 1.0   # today's runs have one
    assert saved["env"]["reference"] == "push"
    assert saved["env"]["gait"]["push_window"] == "reach"
    del saved["env"]["curriculum"], saved["env"]["reference"], saved["env"]["gait"]["push_window"]
    del saved["env"]["reward"]["scales"]["right_foot_placement"]
    old = train_config.from_dict(saved)
    assert old.env.curriculum.swing_start == 1.0
    assert old.env.curriculum.truck_stiffness_start == 1.0
    assert old.env.reference == "none"          # nor the reference motion
    assert old.env.gait.push_window == "full"   # and the paper's 0.75 s of contact
    assert old.env.reward.scales.right_foot_placement == 0.0   # nor a newer reward term
    policy_env = task_config.with_defaults(saved["env"], tasks.default_config("skate"))
    assert policy_env.reference == "none" and policy_env.gait.push_window == "full"
    assert policy_env.gait.double_support == saved["env"]["gait"]["double_support"]
    walk = json.loads(json.dumps(train.make_config("walk", "cpu").to_dict()))
    assert "push_window" not in train_config.from_dict(walk).env.gait


def test_a_run_folder_keeps_its_newest_keep_checkpoints_and_refuses_none(tmp_path):
    from skaterl.train import config as train_config
    for iteration in (1, 2, 3, 10, 11):
        ckpt.save(tmp_path, iteration, {"w": np.full(3, float(iteration))}, {"task": "skate"},
                  keep=2)
    assert [int(p.name) for p in ckpt.complete(tmp_path)] == [10, 11]
    assert ckpt.latest(tmp_path).name == "00000011"
    config = train.make_config("skate", "cpu")
    assert config.run.keep_checkpoints == 12
    train.apply_override(config, "run.keep_checkpoints=0")
    with pytest.raises(ValueError, match=r"run.keep_checkpoints = 0: must be a whole number ≥ 1"):
        train_config.validate(config)


def test_a_privileged_critic_sees_the_hidden_state_and_a_run_resumed_with_it_keeps_its_critic(
        tmp_path):
    import jax

    from skaterl import tasks
    from skaterl.deploy import policy as policy_lib
    from skaterl.train import loop as loop_lib
    from skaterl.train import ppo as ppo_lib

    # a run from before the key (a critic on the observation alone), two iterations of four
    plain = train.train(_smoke(tmp_path, "plain", **{"env.privileged_critic": False}),
                        progress=False, stop_after=2)
    run = plain.run_dir
    config = train.load_run_config(run)
    assert not config.env.privileged_critic
    assert train.make_config("skate", "smoke").env.privileged_critic    # the skate default
    train.apply_override(config, "env.privileged_critic=True")
    env = tasks.make("skate", config.env, backend="cpu", curriculum_worlds=config.ppo.num_envs)
    n, k = env.observation_size, env.privileged_size
    # outside training (eval, deploy-sim, play) there is none
    assert tasks.make("skate", config.env, backend="cpu").privileged_size == 0
    # the physics (base velocities, soles' loads, deck roll and pitch, CoM beside the line),
    # then the episode's five hidden draws; right after a reset, the first state's physics
    state = env.reset(jax.random.PRNGKey(3))
    privileged = np.asarray(state.info["privileged"])
    assert privileged.shape == (k,) and k == 11 + 5
    np.testing.assert_array_equal(privileged[:-5], state.info["first_privileged"])
    assert np.abs(privileged[6:8]).sum() > 0.5          # the soles carry the robot
    shove = state.info["shove_countdown"] * env.dt / config.env.shoves.interval[1]
    np.testing.assert_allclose(privileged[-2], shove, rtol=1e-6)
    assert privileged[-1] == 0.0                        # no free foot (shoves.free_foot_s 0)

    # resumed with it turned on: the critic's first layer gains zero rows, so it values every
    # state as the saved critic did, whatever the new inputs read; the actor is the saved one
    algo = ppo_lib.PPO(env, config.ppo, ppo_lib.Layout.of(config.ppo, 1, 1))
    template = loop_lib.local(algo.init(jax.random.PRNGKey(config.seed)))
    saved = ckpt.latest(run / "checkpoints")
    loaded, _ = ckpt.load(saved, template, expect={"observation_size": n})
    first = lambda tree: jax.tree.map(lambda x: x[0], tree)   # noqa: E731  device 0
    old_value = first(ckpt.read_subtree(saved, ("train", "params", "value")))
    new_value = first(loaded.train.params.value)
    kernel = new_value["params"]["hidden_0"]["kernel"]
    assert old_value["params"]["hidden_0"]["kernel"].shape[0] == n and kernel.shape[0] == n + k
    np.testing.assert_array_equal(kernel[:n], old_value["params"]["hidden_0"]["kernel"])
    assert not np.any(kernel[n:])
    normalizer = first(loaded.train.normalizer)
    rng = np.random.default_rng(0)
    obs = rng.normal(size=(6, n)).astype(np.float32)
    both = np.concatenate([obs, rng.normal(size=(6, k)).astype(np.float32)], axis=-1)
    without = ppo_lib.make_networks(n, env.action_size, config.ppo)
    np.testing.assert_allclose(algo.networks.value_network.apply(normalizer, new_value, both),
                               without.value_network.apply(normalizer, old_value, obs),
                               rtol=1e-5, atol=1e-5)
    actor = first(loaded.train.params.policy)
    np.testing.assert_array_equal(algo.networks.policy_network.apply(normalizer, actor, both),
                                  without.policy_network.apply(normalizer, actor, obs))

    # and it trains on to the end, finite, the exported actor still the observation's
    resumed = train.train(config, run_dir=run, resume=True, progress=False)
    assert resumed.finished and resumed.iteration == 4
    path, arrays = _arrays(run)
    assert all(np.all(np.isfinite(a)) for a in arrays.values() if a.dtype.kind == "f")
    assert policy_lib.load(run).observation_size == n


def test_a_run_resumed_observing_more_acts_and_values_as_it_did_and_trains_on(tmp_path):
    """`env.observe_roll_pitch_rate` turned on in a resumed run: the observation gains the
    gyro's roll and pitch rates at its end; both networks' first layers gain zero rows for them
    (the critic's before its privileged inputs), so the resumed actor and critic give exactly
    what the saved ones did whatever the new inputs read; it trains on, and its exported policy
    observes them. Resumed without it again, the grown checkpoint is refused."""
    import jax

    from skaterl import tasks
    from skaterl.deploy import policy as policy_lib
    from skaterl.train import loop as loop_lib
    from skaterl.train import ppo as ppo_lib

    run = train.train(_smoke(tmp_path, "gyro"), progress=False, stop_after=2).run_dir
    config = train.load_run_config(run)
    assert not config.env.observe_roll_pitch_rate
    train.apply_override(config, "env.observe_roll_pitch_rate=True")
    env = tasks.make("skate", config.env, backend="cpu", curriculum_worlds=config.ppo.num_envs)
    n, k = env.observation_size, env.privileged_size
    assert env.observation_layout()[-1] == ("roll_pitch_rate", 2)
    state = env.reset(jax.random.PRNGKey(3))
    assert state.obs.shape == (n,) and np.all(np.isfinite(state.obs))

    algo = ppo_lib.PPO(env, config.ppo, ppo_lib.Layout.of(config.ppo, 1, 1))
    template = loop_lib.local(algo.init(jax.random.PRNGKey(config.seed)))
    saved = ckpt.latest(run / "checkpoints")
    loaded, _ = ckpt.load(saved, template, expect={}, observation=ckpt.Observed.of(env.task))
    first = lambda tree: jax.tree.map(lambda x: x[0], tree)   # noqa: E731  device 0
    old = first(ckpt.read_subtree(saved, ("train",)))
    new_params, normalizer = first(loaded.train.params), first(loaded.train.normalizer)
    old_normalizer = normalizer.replace(**{key: old["normalizer"][key]
                                           for key in ("mean", "std", "summed_variance")})
    np.testing.assert_array_equal(normalizer.mean[:n - 2], old_normalizer.mean)
    # the new rates' statistics start as the yaw rate's (first entry), over the count seen
    assert np.all(normalizer.mean[n - 2:] == 0)
    np.testing.assert_allclose(normalizer.std[n - 2:], old_normalizer.std[0], rtol=1e-6)
    count = float(normalizer.count.hi) * 2.0 ** 32 + float(normalizer.count.lo)
    assert count > 0
    np.testing.assert_allclose(normalizer.summed_variance[n - 2:],
                               count * old_normalizer.std[0] ** 2, rtol=1e-5)
    rng = np.random.default_rng(0)
    obs = rng.normal(size=(6, n - 2)).astype(np.float32)
    privileged = rng.normal(size=(6, k)).astype(np.float32)
    rates = rng.normal(size=(6, 2)).astype(np.float32) * 3
    grown = np.concatenate([obs, rates, privileged], axis=-1)
    without = ppo_lib.make_networks(n - 2, env.action_size, config.ppo, k)
    before = np.concatenate([obs, privileged], axis=-1)
    np.testing.assert_allclose(
        algo.networks.policy_network.apply(normalizer, new_params.policy, grown),
        without.policy_network.apply(old_normalizer, old["params"]["policy"], before),
        rtol=1e-5, atol=1e-6)
    np.testing.assert_allclose(
        algo.networks.value_network.apply(normalizer, new_params.value, grown),
        without.value_network.apply(old_normalizer, old["params"]["value"], before),
        rtol=1e-5, atol=1e-5)

    resumed = train.train(config, run_dir=run, resume=True, progress=False)
    assert resumed.finished and resumed.iteration == 4
    _, arrays = _arrays(run)
    assert all(np.all(np.isfinite(a)) for a in arrays.values() if a.dtype.kind == "f")
    assert policy_lib.load(run).observation_size == n
    back = train.load_run_config(run)
    train.apply_override(back, "env.observe_roll_pitch_rate=False")
    train.apply_override(back, f"ppo.num_timesteps={2 * back.ppo.num_timesteps}")
    with pytest.raises(ckpt.CheckpointError, match=rf"observation_size = {n}, this run needs "
                                                   rf"{n - 2}"):
        train.train(back, run_dir=run, resume=True, progress=False)
    # the refused resume left the run's config as it was; each checkpoint reads its own
    assert train.load_run_config(run).env.observe_roll_pitch_rate
    assert not train.load_run_config(run, 2).env.observe_roll_pitch_rate
    assert train.load_run_config(run, 3).env.observe_roll_pitch_rate


def test_a_staged_run_is_the_run_resumed_with_each_stages_overrides_where_it_begins(tmp_path):
    """`run.stages`: from a stage's env steps on, its `env.` overrides hold, exactly as if the
    run had been stopped there and resumed with them (here the critic turned privileged at
    iteration 2 of 4); a policy read from the run folder has the task of its checkpoint."""
    from skaterl.deploy import policy as policy_lib
    staged = _smoke(tmp_path, "staged", **{"env.privileged_critic": False,
                                           "run.stages": ("160 env.privileged_critic=True",)})
    straight = train.train(staged, progress=False)
    assert straight.finished and straight.iteration == 4
    assert "stage from iteration 2: env.privileged_critic=True" in (
        straight.run_dir / "train.log").read_text()
    by_hand = train.train(_smoke(tmp_path, "by-hand", **{"env.privileged_critic": False}),
                          progress=False, stop_after=2)
    config = train.load_run_config(by_hand.run_dir)
    train.apply_override(config, "env.privileged_critic=True")
    train.train(config, run_dir=by_hand.run_dir, resume=True, progress=False)
    (_, a), (_, b) = _arrays(straight.run_dir), _arrays(by_hand.run_dir)
    assert a.keys() == b.keys()
    for key in a:
        np.testing.assert_array_equal(a[key], b[key], err_msg=key)
    assert policy_lib.load(straight.run_dir).meta["env_config"]["privileged_critic"]

    # stopped inside the first stretch, it resumes into the stages as they fall
    stopped = train.train(_smoke(tmp_path, "stopped", **{
        "env.privileged_critic": False, "run.stages": ("160 env.privileged_critic=True",)}),
        progress=False, stop_after=1)
    assert stopped.iteration == 1 and not stopped.finished
    assert not policy_lib.load(stopped.run_dir).meta["env_config"]["privileged_critic"]
    resumed = train.train(train.load_run_config(stopped.run_dir), run_dir=stopped.run_dir,
                          resume=True, progress=False)
    assert resumed.finished
    for key, value in _arrays(resumed.run_dir)[1].items():
        np.testing.assert_array_equal(value, a[key], err_msg=key)


@pytest.mark.parametrize("stages, message", [
    (("160",), r"'160': must be 'ENV_STEPS key=value …'"),
    (("x env.privileged_critic=True",), r"'x env.privileged_critic=True': must be"),
    (("160 env.privileged_critic=True", "80 env.privileged_critic=False"),
     r"above the stage before \(160\)"),
    (("160 ppo.learning_rate=1e-4",), r"'ppo.learning_rate=1e-4' is not an env. key"),
    (("160 env.no_such_key=1",), r"no key 'no_such_key' in env"),
    (("160 env.privileged_critic=3",), r"expected a bool"),
])
def test_bad_stages_are_refused_by_name(stages, message):
    from skaterl.train import config as train_config
    config = train.make_config("skate", "smoke")
    config.run.stages = stages
    with pytest.raises(ValueError, match=message):
        train_config.validate(config)


def test_the_cpu_presets_skate_stages_are_the_shipped_policys_training():
    """`skaterl train --task skate --preset cpu` trains the shipped skater's recipe: at each
    stretch of the shipped policy's run in `resume/` (its config.until-* files) the staged
    config's task is the one that run trained with, and it ends at the shipped iteration."""
    from skaterl.deploy import policy as policy_lib
    from skaterl.train import config as train_config
    shipped = policy_lib.load(None).meta["provenance"]
    run = Path(__file__).resolve().parents[1] / "resume" / shipped["run"]
    cpu = train.make_config("skate", "cpu")
    per_iteration = 40_960
    assert cpu.ppo.batch_size * cpu.ppo.num_minibatches * cpu.ppo.unroll_length == per_iteration
    assert cpu.ppo.num_timesteps == shipped["env_steps"] == shipped["iteration"] * per_iteration
    stretches = sorted(run.glob("config.until-*.json"))
    begin = 0
    for path in [*stretches, run / "config.json"]:
        saved = train_config.from_dict(json.loads(path.read_text()))
        until = int(path.stem.split("-")[-1]) if path in stretches else shipped["iteration"]
        for iteration in (begin, until - 1):
            env = train_config.staged(cpu, iteration * per_iteration).env
            assert env.to_dict() == saved.env.to_dict(), (path.name, iteration)
        begin = until
    # a run saved before the recipe (no stages, no hand) resumes as it was
    before = json.loads(json.dumps(cpu.to_dict()))
    del before["run"]["stages"], before["env"]["assist"], before["env"]["privileged_critic"]
    old = train_config.from_dict(before)
    assert old.run.stages == () and old.env.assist.stiffness == 0.0
    assert not old.env.privileged_critic
