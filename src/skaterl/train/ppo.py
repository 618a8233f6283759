"""PPO, top to bottom, on Brax's networks, losses and observation normaliser.

Why not `brax.training.agents.ppo.train`: a run must resume exactly (optimiser state, RNG and
every world's state are part of a checkpoint; Brax drops the optimiser state, brax#655) and
report progress as it goes. The algorithm and its hyper-parameter names are Brax's, so
numbers carry over: each iteration collects `batch_size × num_minibatches` unrolls of
`unroll_length` steps from `num_envs` worlds, updates the normaliser, then runs
`num_updates_per_batch` epochs of `num_minibatches` minibatches.

Every array in `Carry` has a leading axis over local devices; `iteration` is `pmap`ped, with
gradients, normaliser statistics and metrics averaged over all devices of all processes.
"""

from __future__ import annotations

import dataclasses
import functools
from typing import Any

import jax
import jax.numpy as jnp
import optax
from brax import envs
from brax.training import distribution, types
from brax.training.acme import running_statistics, specs
from brax.training.agents.ppo import losses as ppo_losses
from brax.training.agents.ppo import networks as ppo_networks
from flax import struct

AXIS = "devices"


@struct.dataclass
class TrainState:
    params: ppo_losses.PPONetworkParams
    normalizer: running_statistics.RunningStatisticsState
    opt_state: Any
    env_steps: jax.Array


@struct.dataclass
class Episodes:
    """Running return and length of each world's current episode."""

    reward: jax.Array
    length: jax.Array


@struct.dataclass
class Carry:
    train: TrainState
    env_state: envs.State
    episodes: Episodes
    key: jax.Array


@dataclasses.dataclass(frozen=True)
class Layout:
    """How a run's worlds and steps divide over devices and iterations."""

    num_envs: int
    num_devices: int           # over all processes
    local_devices: int
    steps_per_iteration: int
    unrolls_per_iteration: int
    iterations: int

    @classmethod
    def of(cls, ppo, num_devices: int, local_devices: int) -> Layout:
        if ppo.num_envs % num_devices:
            raise ValueError(f"ppo.num_envs = {ppo.num_envs} must divide evenly over "
                             f"{num_devices} devices")
        samples = ppo.batch_size * ppo.num_minibatches
        if samples % ppo.num_envs:
            raise ValueError(f"ppo.batch_size × ppo.num_minibatches = {samples} must be a "
                             f"multiple of ppo.num_envs = {ppo.num_envs}")
        if (ppo.batch_size * ppo.num_minibatches // num_devices) % ppo.num_minibatches:
            raise ValueError("ppo.batch_size must divide evenly over devices")
        steps = samples * ppo.unroll_length
        return cls(num_envs=ppo.num_envs, num_devices=num_devices, local_devices=local_devices,
                   steps_per_iteration=steps, unrolls_per_iteration=samples // ppo.num_envs,
                   iterations=max(1, -(-ppo.num_timesteps // steps)))


def make_networks(observation_size: int, action_size: int, ppo,
                  privileged_size: int = 0) -> ppo_networks.PPONetworks:
    """Brax's PPO networks, the actor's tanh-normal spread × `ppo.noise_scale`. With
    `privileged_size` > 0 (an asymmetric actor-critic) the networks read the observation
    followed by that many privileged inputs: the actor the normalised observation alone, the
    critic that and the privileged inputs as they come (the task scales them)."""
    sizes = dict(policy_hidden_layer_sizes=tuple(ppo.policy_hidden_layer_sizes),
                 value_hidden_layer_sizes=tuple(ppo.value_hidden_layer_sizes))
    if privileged_size == 0:
        networks = ppo_networks.make_ppo_networks(
            observation_size, action_size,
            preprocess_observations_fn=running_statistics.normalize, **sizes)
    else:
        n = observation_size

        def actor_input(obs, normalizer):
            return running_statistics.normalize(obs[..., :n], normalizer)

        def critic_input(obs, normalizer):
            return jnp.concatenate([actor_input(obs, normalizer), obs[..., n:]], axis=-1)

        networks = ppo_networks.make_ppo_networks(
            n, action_size, preprocess_observations_fn=actor_input, **sizes)
        critic = ppo_networks.make_ppo_networks(
            n + privileged_size, action_size, preprocess_observations_fn=critic_input, **sizes)
        networks = networks.replace(value_network=critic.value_network)
    if ppo.noise_scale == 1.0:
        return networks
    return networks.replace(parametric_action_distribution=distribution.NormalTanhDistribution(
        event_size=action_size, var_scale=ppo.noise_scale))


def entropy_cost(ppo, env_steps):
    """The entropy bonus's weight after `env_steps`: `ppo.entropy_cost`, then linearly to
    `ppo.entropy_cost_end` over `ppo.entropy_decay_env_steps` (start, end)."""
    start, end = ppo.entropy_decay_env_steps
    done = jnp.clip((env_steps - start) / max(end - start, 1), 0.0, 1.0)
    return ppo.entropy_cost + (ppo.entropy_cost_end - ppo.entropy_cost) * done


def make_optimizer(ppo) -> optax.GradientTransformation:
    adam = optax.adam(ppo.learning_rate)
    if ppo.max_grad_norm > 0:
        return optax.chain(optax.clip_by_global_norm(ppo.max_grad_norm), adam)
    return adam


def wrap_for_training(env: envs.Env) -> envs.Env:
    """Batched, with Brax's auto-reset (the task itself keeps time limits and fresh episodes)."""
    return envs.training.AutoResetWrapper(envs.training.VmapWrapper(env))


class PPO:
    """The algorithm for one task environment and one `ppo` config."""

    def __init__(self, env: envs.Env, ppo, layout: Layout):
        self.env = wrap_for_training(env)
        self.ppo = ppo
        self.layout = layout
        self.observation_size = env.observation_size
        # what the critic sees besides the observation: the task's `info["privileged"]`
        self.privileged_size = getattr(env, "privileged_size", 0)
        self.networks = make_networks(env.observation_size, env.action_size, ppo,
                                      self.privileged_size)
        self.optimizer = make_optimizer(ppo)
        self.make_policy = ppo_networks.make_inference_fn(self.networks)
        self.envs_per_device = ppo.num_envs // layout.num_devices
        self.iteration = jax.pmap(self._iteration, axis_name=AXIS)
        self._on_devices = jax.pmap(lambda carry: carry, axis_name=AXIS)

    def place(self, carry: Carry) -> Carry:
        """`carry` (e.g. read from a checkpoint) laid out over local devices exactly as
        `iteration` returns it, so the compiled iteration is reused, not rebuilt."""
        return self._on_devices(carry)

    # -- initial state --------------------------------------------------------------------
    def init(self, key: jax.Array, process_index: int = 0) -> Carry:
        """Identical parameters on every device; worlds and keys differ per device."""
        k_policy, k_value, k_envs = jax.random.split(key, 3)
        obs_size = self.env.observation_size
        params = ppo_losses.PPONetworkParams(
            policy=self.networks.policy_network.init(k_policy),
            value=self.networks.value_network.init(k_value))
        train = TrainState(
            params=params,
            normalizer=running_statistics.init_state(
                specs.Array((obs_size,), jnp.dtype("float32"))),
            opt_state=self.optimizer.init(params), env_steps=jnp.zeros((), jnp.int32))
        n = self.layout.local_devices
        first = process_index * n
        device_keys = jax.random.split(k_envs, self.layout.num_devices)[first:first + n]
        reset = jax.pmap(self._reset_device)
        env_state, episodes, keys = reset(device_keys)
        replicated = jax.tree.map(lambda x: jnp.broadcast_to(x, (n,) + jnp.shape(x)), train)
        return self.place(Carry(train=replicated, env_state=env_state, episodes=episodes, key=keys))

    def _reset_device(self, key):
        k_reset, k_loop = jax.random.split(key)
        state = self.env.reset(jax.random.split(k_reset, self.envs_per_device))
        zeros = jnp.zeros(self.envs_per_device)
        return state, Episodes(reward=zeros, length=zeros), k_loop

    # -- one iteration --------------------------------------------------------------------
    def _networks_input(self, state):
        """What a transition stores for the networks: the observation, then the critic's
        privileged inputs where it has them (the actor reads the first part)."""
        if not self.privileged_size:
            return state.obs
        return jnp.concatenate([state.obs, state.info["privileged"]], axis=-1)

    def _env_step(self, policy, carry, key):
        state, episodes = carry
        action, policy_extras = policy(state.obs, key)
        next_state = self.env.step(state, action)
        reward = episodes.reward + next_state.reward
        length = episodes.length + 1
        done = next_state.done
        finished = {"episodes": jnp.sum(done), "episode_reward": jnp.sum(reward * done),
                    "episode_length": jnp.sum(length * done)}
        episodes = Episodes(reward=reward * (1 - done), length=length * (1 - done))
        transition = types.Transition(
            observation=self._networks_input(state), action=action, reward=next_state.reward,
            discount=1 - next_state.done, next_observation=self._networks_input(next_state),
            extras={"policy_extras": policy_extras,
                    "state_extras": {"truncation": next_state.info["truncation"]}})
        step_metrics = {k: jnp.mean(v) for k, v in next_state.metrics.items()}
        return (next_state, episodes), (transition, finished, step_metrics)

    def _collect(self, train: TrainState, env_state, episodes, key):
        policy = self.make_policy((train.normalizer, train.params.policy))

        def unroll(carry, key):
            keys = jax.random.split(key, self.ppo.unroll_length)
            return jax.lax.scan(functools.partial(self._env_step, policy), carry, keys)

        keys = jax.random.split(key, self.layout.unrolls_per_iteration)
        (env_state, episodes), (data, finished, step_metrics) = jax.lax.scan(
            unroll, (env_state, episodes), keys)
        # (unrolls, T, envs, ...) → (unrolls × envs, T, ...)
        data = jax.tree.map(lambda x: jnp.swapaxes(x, 1, 2), data)
        data = jax.tree.map(lambda x: x.reshape((-1,) + x.shape[2:]), data)
        finished = jax.tree.map(jnp.sum, finished)
        step_metrics = jax.tree.map(jnp.mean, step_metrics)
        return env_state, episodes, data, finished, step_metrics

    def _loss(self, params, normalizer, data, key, entropy):
        p = self.ppo
        return ppo_losses.compute_ppo_loss(
            params, normalizer, data, key, self.networks, entropy_cost=entropy,
            discounting=p.discounting, reward_scaling=p.reward_scaling, gae_lambda=p.gae_lambda,
            clipping_epsilon=p.clipping_epsilon, normalize_advantage=p.normalize_advantage,
            vf_coefficient=p.vf_coefficient)

    def _minibatch(self, normalizer, entropy, carry, data):
        params, opt_state, key = carry
        key, k_loss = jax.random.split(key)
        (_, metrics), grads = jax.value_and_grad(self._loss, has_aux=True)(
            params, normalizer, data, k_loss, entropy)
        grads = jax.lax.pmean(grads, AXIS)
        updates, opt_state = self.optimizer.update(grads, opt_state, params)
        return (optax.apply_updates(params, updates), opt_state, key), metrics

    def _epoch(self, normalizer, entropy, data, carry, _):
        params, opt_state, key = carry
        key, k_perm, k_grad = jax.random.split(key, 3)
        n = self.ppo.num_minibatches
        shuffled = jax.tree.map(
            lambda x: jax.random.permutation(k_perm, x).reshape((n, -1) + x.shape[1:]), data)
        (params, opt_state, _), metrics = jax.lax.scan(
            functools.partial(self._minibatch, normalizer, entropy), (params, opt_state, k_grad),
            shuffled)
        return (params, opt_state, key), metrics

    def _iteration(self, carry: Carry):
        train = carry.train
        key, k_collect, k_sgd = jax.random.split(carry.key, 3)
        env_state, episodes, data, finished, step_metrics = self._collect(
            train, carry.env_state, carry.episodes, k_collect)
        normalizer = running_statistics.update(
            train.normalizer, data.observation[..., :self.observation_size], pmap_axis_name=AXIS)
        entropy = entropy_cost(self.ppo, train.env_steps)
        (params, opt_state, _), loss_metrics = jax.lax.scan(
            functools.partial(self._epoch, normalizer, entropy, data),
            (train.params, train.opt_state, k_sgd), None, length=self.ppo.num_updates_per_batch)
        train = TrainState(params=params, normalizer=normalizer, opt_state=opt_state,
                           env_steps=train.env_steps + self.layout.steps_per_iteration)
        finished = jax.lax.psum(finished, AXIS)
        metrics = {f"loss/{k}": jnp.mean(v) for k, v in loss_metrics.items()}
        metrics["loss/entropy_cost"] = entropy
        metrics.update({f"train/{k}": v for k, v in step_metrics.items()})
        metrics = jax.lax.pmean(metrics, AXIS)
        count = jnp.maximum(finished["episodes"], 1)
        metrics.update({"train/episodes": finished["episodes"],
                        "train/episode_reward": finished["episode_reward"] / count,
                        "train/episode_length": finished["episode_length"] / count,
                        "finite": _all_finite((params, metrics))})
        return Carry(train=train, env_state=env_state, episodes=episodes, key=key), metrics


def _all_finite(tree) -> jax.Array:
    leaves = [jnp.all(jnp.isfinite(x)) for x in jax.tree.leaves(tree)
              if jnp.issubdtype(jnp.asarray(x).dtype, jnp.floating)]
    return jnp.all(jnp.stack(leaves))


def evaluate(env: envs.Env, networks, params, num_envs: int, length: int, key: jax.Array):
    """Deterministic policy on fresh worlds: mean return, length and task metrics of one
    episode each (steps after a world's first `done` are not counted)."""
    policy = ppo_networks.make_inference_fn(networks)(params, deterministic=True)
    env = envs.training.VmapWrapper(env)
    k_reset, k_run = jax.random.split(key)
    state = env.reset(jax.random.split(k_reset, num_envs))

    def step(carry, key):
        state, alive, total, steps, sums = carry
        action, _ = policy(state.obs, key)
        state = env.step(state, action)
        total = total + state.reward * alive
        steps = steps + alive
        sums = {k: sums[k] + v * alive for k, v in state.metrics.items()}
        alive = alive * (1 - state.done)
        return (state, alive, total, steps, sums), None

    zeros = jnp.zeros(num_envs)
    sums = {k: zeros for k in state.metrics}
    (_, _, total, steps, sums), _ = jax.lax.scan(
        step, (state, jnp.ones(num_envs), zeros, zeros, sums), jax.random.split(k_run, length))
    out = {"eval/episode_reward": jnp.mean(total), "eval/episode_length": jnp.mean(steps)}
    out.update({f"eval/{k}": jnp.sum(v) / jnp.maximum(jnp.sum(steps), 1) for k, v in sums.items()})
    return out
