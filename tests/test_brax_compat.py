"""The tasks under the ecosystem's stock training clients: Brax's own `ppo.train` (its wrappers
and evaluator) and MuJoCo Playground's `wrapper.wrap_for_brax_training`, a few tiny iterations
each on the cpu backend."""

import functools

import jax
import numpy as np
import pytest
from brax.envs import base as brax_base
from brax.training.agents.ppo import networks as ppo_networks
from brax.training.agents.ppo import train as brax_ppo

from skaterl import tasks
from skaterl.tasks import config as task_config

TINY = dict(num_timesteps=80, num_envs=4, batch_size=4, num_minibatches=2, unroll_length=5,
            num_updates_per_batch=1, episode_length=20, num_evals=2, num_eval_envs=4,
            normalize_observations=True, seed=0,
            network_factory=functools.partial(ppo_networks.make_ppo_networks,
                                              policy_hidden_layer_sizes=(16,),
                                              value_hidden_layer_sizes=(16,)))


@pytest.fixture(scope="module")
def skate():
    return tasks.make("skate", task_config.disable_randomness(tasks.default_config("skate")))


def _train(environment, **options):
    evals = []
    make_policy, params, metrics = brax_ppo.train(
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
    make_policy, params, evals = _train(skate, wrap_env=True)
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


def test_playground_wrap_for_brax_training_trains_skate_through_a_state_adapter(skate):
    wrapper = pytest.importorskip("mujoco_playground").wrapper
    env = PlaygroundTask(skate)
    make_policy, params, evals = _train(env, wrap_env_fn=wrapper.wrap_for_brax_training)
    _check(make_policy, params, evals, env)
