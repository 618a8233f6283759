"""The tasks under the ecosystem's stock clients, on the cpu backend: Brax's own `ppo.train`
(its wrappers and evaluator, a few tiny iterations) and MuJoCo Playground's
`wrapper.wrap_for_brax_training` (its vmap, episode and auto-reset wrappers)."""

import functools

import jax
import numpy as np
import pytest
from brax.envs import base as brax_base
from brax.training.agents.ppo import networks as ppo_networks
from brax.training.agents.ppo import train as brax_ppo

from skaterl import tasks
from skaterl.tasks import config as task_config

EPISODE = 10      # steps; the task's own time limit and the wrappers' agree (the task re-draws
                  # its command and clock only when it ends an episode itself)
TINY = dict(num_timesteps=80, num_envs=4, batch_size=4, num_minibatches=2, unroll_length=5,
            num_updates_per_batch=1, episode_length=EPISODE, num_evals=2, num_eval_envs=4,
            normalize_observations=True, seed=0,
            network_factory=functools.partial(ppo_networks.make_ppo_networks,
                                              policy_hidden_layer_sizes=(16,),
                                              value_hidden_layer_sizes=(16,)))


@pytest.fixture(scope="module")
def skate():
    config = task_config.disable_randomness(tasks.default_config("skate"))
    config.episode_length = EPISODE
    return tasks.make("skate", config)


def _train(environment, **options):
    evals = []
    make_policy, params, _ = brax_ppo.train(
        environment=environment, progress_fn=lambda step, m: evals.append((step, dict(m))),
        **{**TINY, **options})
    return make_policy, params, evals


def _check(make_policy, params, evals, env):
    steps = [step for step, _ in evals]
    assert steps[0] == 0 and steps[-1] >= TINY["num_timesteps"]
    for _, m in evals:            # the evaluator's episode sums: Brax's reward and our metrics
        assert np.isfinite(float(m["eval/episode_reward"]))
        assert np.isfinite(float(m["eval/episode_speed_error"]))
    act = make_policy(params, deterministic=True)
    state = env.reset(jax.random.PRNGKey(1))
    action, _ = act(state.obs[None], jax.random.PRNGKey(2))
    assert action.shape == (1, env.action_size) and np.all(np.abs(action) <= 1)


def test_brax_ppo_train_with_its_own_wrappers_and_evaluator_trains_skate(skate):
    try:
        make_policy, params, evals = _train(skate, wrap_env=True)
    except AttributeError as error:
        # Brax 0.14's ppo.train on jax >= 0.10, which removed jax.device_put_replicated
        # (skaterl's own PPO, train/ppo.py, does not call it).
        if "device_put_replicated" not in str(error):
            raise
        pytest.skip(f"Brax's ppo.train calls jax.device_put_replicated, which jax "
                    f"{jax.__version__} no longer has")
    _check(make_policy, params, evals, skate)


class PlaygroundTask:
    """A skaterl task as MuJoCo Playground's wrappers expect it: a `State` whose physics field
    is `data` (Playground's `mjx_env.State`) instead of Brax's `pipeline_state`."""

    def __init__(self, env):
        self.env = env

    @staticmethod
    def _playground(s):
        from mujoco_playground import State
        return State(data=s.pipeline_state, obs=s.obs, reward=s.reward, done=s.done,
                     metrics=s.metrics, info=s.info)

    def reset(self, rng):
        return self._playground(self.env.reset(rng))

    def step(self, state, action):
        brax_state = brax_base.State(pipeline_state=state.data, obs=state.obs, reward=state.reward,
                                     done=state.done, metrics=state.metrics, info=state.info)
        return self._playground(self.env.step(brax_state, action))

    def __getattr__(self, name):             # observation_size, action_size, dt …
        return getattr(self.env, name)

    @property
    def unwrapped(self):
        return self


def test_playground_wrap_for_brax_training_steps_and_auto_resets_skate(skate):
    """Playground's vmap, episode and auto-reset wrappers over the task (through the `data`
    adapter): episodes end by time, restart from the first state, and are counted."""
    wrapper = pytest.importorskip("mujoco_playground").wrapper
    env = wrapper.wrap_for_brax_training(PlaygroundTask(skate), episode_length=EPISODE)
    state = jax.jit(env.reset)(jax.random.split(jax.random.PRNGKey(0), 2))
    step = jax.jit(env.step)
    first = np.asarray(state.info["AutoResetWrapper_first_obs"])
    for k in range(1, EPISODE + 1):
        state = step(state, np.zeros((2, env.action_size), np.float32))
        assert np.all(np.isfinite(np.asarray(state.obs)))
        assert np.asarray(state.done).tolist() == [float(k == EPISODE)] * 2
    np.testing.assert_array_equal(np.asarray(state.obs), first)   # restarted at the first state
    assert np.asarray(state.info["AutoResetWrapper_done_count"]).tolist() == [1, 1]
