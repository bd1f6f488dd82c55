"""SAC with a behaviour-cloning term on the demonstrations (SBX), beyond the paper.

Nair et al. (2018, "Overcoming exploration in reinforcement learning with demonstrations")
add to the actor's loss a behaviour-cloning term on the demonstration part of each batch,
optionally with a *Q-filter*: a demonstration action is cloned only where the critic rates
it above the policy's own. :class:`BCSAC` is SBX's SAC with that term:

    actor loss = mean(alpha * log pi(a|s) - min Q(s, a))                       (SAC's)
               + bc_weight * sg(mean |min Q(s, a)|) * mean_demo |a - a_demo|^2  (BC)

``a`` is the actor's reparameterised sample and the demo rows are the first
``round(demo_ratio * batch_size)`` rows of each batch, where
:class:`~visreward.agents.demo_buffer.DemoReplayBuffer` puts them. The BC term is scaled by
the (gradient-stopped) mean |Q| of the batch, as TD3+BC (Fujimoto & Gu 2021) normalises
its two terms, so that ``bc_weight`` keeps its meaning whatever the reward's scale.

Hyperparameter keys (visreward's own, see :mod:`visreward.agents.algos`): ``bc_weight``
(> 0 selects :class:`BCSAC` or :class:`BCTD3`; SAC or TD3 on the ``sbx`` engine, with
``demo_ratio`` > 0), ``bc_qfilter`` (bool), ``bc_on_mean`` (bool: SAC's ``a`` above is the
actor's mean action, its mode, rather than its sample; TD3's actor is deterministic, so
there it changes nothing) and ``bc_decay_steps`` (0: the weight stays
``bc_weight``; N > 0: it falls linearly from ``bc_weight`` at step 0 to 0 at step N and
stays 0, so that what the actor learns after step N comes from the critic, that is from
the reward, alone). :func:`bc_weight_at` is the schedule.

:func:`clone_actor` (key ``bc_pretrain_steps``) initialises the actor by behaviour cloning
before RL starts, minimising the same error |a - a_demo|^2 over whole batches of
demonstrations (an SBX SAC or TD3 with a demonstration buffer, with or without the BC
term).

:func:`pretrain_critic` (key ``critic_pretrain_steps``, SAC only, after the cloning) fits
the critic to the demonstrations before RL: SBX SAC's own critic update and soft target
update, on batches of demonstration transitions only, bootstrapping from the (cloned)
actor's next actions with no entropy bonus (the entropy coefficient 0 for these updates: at
SAC's initial coefficient of 1, a clone's narrow distribution adds about -47 per step, and
the values measured on Pusher came out near -4700 whatever the reward). That is policy
evaluation of the clone on the demonstrations' states, so that the first online updates,
and the Q-filter, start from a critic that has learned what the demonstrated path is worth
(the offline-to-online idea of AWAC and Cal-QL; beyond the paper).

``critic_subset`` M (SAC on SBX; 0, the default: SBX's critic) makes the critic REDQ's
(Chen et al. 2021), as RLPD uses it with demonstrations (Ball et al. 2023): the TD target
is the minimum over M of the ``n_critics`` (``policy_kwargs``) target critics, drawn anew
for every update, instead of over all of them, and the actor's Q (its loss, the BC term's
scale, the Q-filter) is the mean over all critics instead of their minimum. A run with it
trains :class:`BCSAC` with or without a BC term. :func:`pretrain_critic` keeps SBX's
update.
"""

from __future__ import annotations

from functools import partial
from typing import Any

import flax
import jax
import jax.numpy as jnp
import numpy as np
from sbx import TD3

from visreward.agents.sbx_sac import SAC


def bc_weight_at(weight: float, decay_steps: int, step: int) -> float:
    """The BC term's weight at environment step ``step``: ``weight`` when ``decay_steps`` is
    0, else ``weight * max(0, 1 - step / decay_steps)``."""
    if not decay_steps:
        return float(weight)
    return float(weight) * max(0.0, 1.0 - step / decay_steps)


def _bc_error(pi: jax.Array, demo_actions: jax.Array) -> jax.Array:
    """Per row, the squared distance of the actor's actions from the demonstrations'."""
    return ((pi - demo_actions) ** 2).sum(axis=-1)


def clone_actor(model: Any, steps: int, seed: int) -> dict[str, Any]:
    """Behaviour-clone ``model``'s actor (SBX SAC or TD3) onto its replay buffer's demonstrations:
    ``steps`` gradient steps of its own optimiser, each on ``model.batch_size`` rows drawn
    (from ``seed``) with replacement, minimising :func:`_bc_error` of the actor's
    reparameterised sample (TD3: its action). Returns the first and last batches' mean error."""
    rb = model.replay_buffer
    if not getattr(rb, "demo_size", 0):
        raise ValueError("behaviour cloning needs the replay buffer's demonstrations")
    idx = np.random.default_rng(seed).integers(0, rb.demo_size, (steps, model.batch_size))
    state, key, losses = _clone_steps(model.policy.actor_state, jnp.asarray(rb.demo_obs),
                                      jnp.asarray(rb.demo_actions), jnp.asarray(idx), model.key)
    model.policy.actor_state, model.key = state, key
    return {"steps": int(steps), "first_loss": round(float(losses[0]), 6),
            "last_loss": round(float(losses[-1]), 6)}


def pretrain_critic(model: Any, steps: int, seed: int) -> dict[str, Any]:
    """``steps`` updates of an SBX SAC ``model``'s critic (and its target) on
    ``model.batch_size`` demonstration transitions each, drawn (from ``seed``) with
    replacement; no termination (the tasks' episodes end by their time limit), discount
    ``model.gamma``, no entropy bonus. Returns the first and last batches' critic loss."""
    rb = model.replay_buffer
    if not getattr(rb, "demo_size", 0):
        raise ValueError("critic pretraining needs the replay buffer's demonstrations")
    idx = np.random.default_rng(seed + 1).integers(0, rb.demo_size, (steps, model.batch_size))
    data = (jnp.asarray(rb.demo_obs), jnp.asarray(rb.demo_actions),
            jnp.asarray(rb.demo_next_obs), jnp.asarray(rb.demo_rewards))
    pol = model.policy
    qf_state, key, losses = _critic_steps(type(model), float(model.tau), float(model.gamma),
                                          pol.actor_state, pol.qf_state, _no_entropy_bonus(),
                                          data, jnp.asarray(idx), model.key)
    pol.qf_state, model.key = qf_state, key
    return {"steps": int(steps), "first_loss": round(float(losses[0]), 6),
            "last_loss": round(float(losses[-1]), 6)}


def _no_entropy_bonus() -> Any:
    """An entropy-coefficient state that SBX SAC's ``update_critic`` reads as 0."""
    import optax
    from flax.training.train_state import TrainState
    from sbx.sac.sac import ConstantEntropyCoef

    coef = ConstantEntropyCoef(0.0)
    params = coef.init(jax.random.PRNGKey(0))["params"]
    return TrainState.create(apply_fn=coef.apply, params=params, tx=optax.identity())


@partial(jax.jit, static_argnames=["cls"])
def _critic_steps(cls: Any, tau: float, gamma: float, actor_state: Any, qf_state: Any,
                  ent_coef_state: Any, data: Any, idx: jax.Array, key: jax.Array) -> Any:
    obs, act, next_obs, rewards = data
    zeros = jnp.zeros(idx.shape[1], jnp.float32)
    discounts = jnp.full(idx.shape[1], gamma, jnp.float32)

    def one(carry: Any, rows: jax.Array) -> Any:
        qf, key = carry
        qf, (loss, _), key = cls.update_critic(actor_state, qf, ent_coef_state, obs[rows],
                                               act[rows], next_obs[rows], rewards[rows],
                                               zeros, discounts, key)
        return (cls.soft_update(tau, qf), key), loss

    (qf_state, key), losses = jax.lax.scan(one, (qf_state, key), idx)
    return qf_state, key, losses


def _act(state: Any, params: Any, obs: jax.Array, key: jax.Array) -> jax.Array:
    """The actor's action: SAC's reparameterised sample, TD3's deterministic output."""
    out = state.apply_fn(params, obs)
    return out.sample(seed=key) if hasattr(out, "sample") else out


@jax.jit
def _clone_steps(actor_state: Any, obs: jax.Array, actions: jax.Array, idx: jax.Array,
                 key: jax.Array) -> Any:
    def one(carry: Any, rows: jax.Array) -> Any:
        state, key = carry
        key, noise_key = jax.random.split(key)

        def loss(params: flax.core.FrozenDict) -> jax.Array:
            return _bc_error(_act(state, params, obs[rows], noise_key), actions[rows]).mean()

        value, grads = jax.value_and_grad(loss)(state.params)
        return (state.apply_gradients(grads=grads), key), value

    (state, key), losses = jax.lax.scan(one, (actor_state, key), idx)
    return state, key, losses


def _actor_q(qf_state: Any, dropout_key: jax.Array, mean: bool = False) -> Any:
    """(obs, act) -> the Q the actor reads, (N, 1): the critics' minimum, or with ``mean``
    their mean (REDQ's actor)."""
    def actor_q(obs: jax.Array, act: jax.Array) -> jax.Array:
        q = qf_state.apply_fn(qf_state.params, obs, act, rngs={"dropout": dropout_key})
        return jnp.mean(q, axis=0) if mean else jnp.min(q, axis=0)

    return actor_q


def subset_min(q: jax.Array, key: jax.Array, subset: int) -> jax.Array:
    """The minimum over ``subset`` critics of ``q`` (n_critics, N, 1), drawn without
    replacement by ``key`` (REDQ's target); ``subset`` 0: over all."""
    if subset:
        q = q[jax.random.permutation(key, q.shape[0])[:subset]]
    return jnp.min(q, axis=0)


def _bc_term(actor_q: Any, observations: jax.Array, actions: jax.Array, pi: jax.Array,
             min_qf_pi: jax.Array, n_demo: int, bc_weight: jax.Array,
             qfilter: bool) -> jax.Array:
    """The BC term of the module docstring on the first ``n_demo`` rows (with the Q-filter:
    only where the critic rates the demonstration action above the actor's); 0 without
    demonstration rows (a run with no BC term)."""
    if not n_demo:
        return jnp.zeros(())
    err = _bc_error(pi[:n_demo], actions[:n_demo])
    if qfilter:
        q_demo = actor_q(observations[:n_demo], actions[:n_demo])[:, 0]
        keep = jax.lax.stop_gradient(q_demo > min_qf_pi[:n_demo, 0])
        err = err * keep.astype(err.dtype)
    scale = jax.lax.stop_gradient(jnp.abs(min_qf_pi).mean())
    return bc_weight * scale * err.mean()


class _WithBC:
    """What BCSAC and BCTD3 share: the settings (attributes, saved with the model) and a
    ``train`` whose engine loop (``self._train``) is, for that call, the class's
    ``_bc_train`` with them."""

    bc_weight: float = 0.0
    bc_qfilter: bool = False
    bc_decay_steps: int = 0
    bc_on_mean: bool = False
    num_timesteps: int
    replay_buffer: Any

    def _loop_options(self) -> dict[str, Any]:
        """The class's own static arguments of ``_bc_train`` (none here)."""
        return {}

    def train(self, gradient_steps: int, batch_size: int) -> None:
        n_demo = int(getattr(self.replay_buffer, "demo_per_batch", 0))
        # a traced scalar, not a static argument: a weight that decays compiles once
        weight = jnp.float32(bc_weight_at(self.bc_weight, int(self.bc_decay_steps),
                                          int(self.num_timesteps)))
        loop = partial(type(self)._bc_train, n_demo=n_demo,  # type: ignore[attr-defined]
                       bc_weight=weight, qfilter=bool(self.bc_qfilter),
                       on_mean=bool(self.bc_on_mean), **self._loop_options())
        self.__dict__["_train"] = loop  # shadows the class's loop for this call
        try:
            super().train(gradient_steps, batch_size)  # type: ignore[misc]
        finally:
            del self.__dict__["_train"]


class BCSAC(_WithBC, SAC):
    """SBX's SAC whose actor also clones the batch's demonstration actions, and whose critic
    may be REDQ's (``critic_subset``; see the module docstring)."""

    critic_subset: int = 0

    def _loop_options(self) -> dict[str, Any]:
        return {"subset": int(self.critic_subset)}

    @staticmethod
    @partial(jax.jit, static_argnames=["subset"])
    def update_critic_subset(actor_state: Any, qf_state: Any, ent_coef_state: Any,
                             observations: jax.Array, actions: jax.Array,
                             next_observations: jax.Array, rewards: jax.Array,
                             dones: jax.Array, discounts: jax.Array, key: jax.Array,
                             subset: int) -> Any:
        """SBX SAC's ``update_critic`` with the TD target's minimum over ``subset`` target
        critics drawn for this update (:func:`subset_min`)."""
        key, noise_key, target_key, current_key = jax.random.split(key, 4)  # SBX's keys
        subset_key = jax.random.fold_in(target_key, 1)
        dist = actor_state.apply_fn(actor_state.params, next_observations)
        next_actions = dist.sample(seed=noise_key)
        next_log_prob = dist.log_prob(next_actions)
        alpha = ent_coef_state.apply_fn({"params": ent_coef_state.params})
        q_next = qf_state.apply_fn(qf_state.target_params, next_observations, next_actions,
                                   rngs={"dropout": target_key})
        v_next = subset_min(q_next, subset_key, subset) - alpha * next_log_prob[:, None]
        target = rewards[:, None] + (1 - dones[:, None]) * discounts[:, None] * v_next

        def mse(params: flax.core.FrozenDict) -> jax.Array:
            q = qf_state.apply_fn(params, observations, actions, rngs={"dropout": current_key})
            return 0.5 * ((target - q) ** 2).mean(axis=1).sum()

        loss, grads = jax.value_and_grad(mse)(qf_state.params)
        return qf_state.apply_gradients(grads=grads), (loss, alpha), key

    @staticmethod
    @partial(jax.jit, static_argnames=["n_demo", "qfilter", "on_mean", "mean_q"])
    def update_actor_bc(actor_state: Any, qf_state: Any, ent_coef_state: Any,
                        observations: jax.Array, actions: jax.Array, key: jax.Array,
                        n_demo: int, bc_weight: jax.Array, qfilter: bool,
                        on_mean: bool = False, mean_q: bool = False) -> Any:
        key, dropout_key, noise_key = jax.random.split(key, 3)
        actor_q = _actor_q(qf_state, dropout_key, mean_q)

        def actor_loss(params: flax.core.FrozenDict) -> tuple[jax.Array, jax.Array]:
            dist = actor_state.apply_fn(params, observations)
            pi = dist.sample(seed=noise_key)
            log_prob = dist.log_prob(pi).reshape(-1, 1)
            min_qf_pi = actor_q(observations, pi)
            ent_coef_value = ent_coef_state.apply_fn({"params": ent_coef_state.params})
            loss = (ent_coef_value * log_prob - min_qf_pi).mean()
            cloned = dist.mode() if on_mean else pi  # on the mean: the spread left to alpha
            bc = _bc_term(actor_q, observations, actions, cloned, min_qf_pi, n_demo, bc_weight,
                          qfilter)
            return loss + bc, -log_prob.mean()

        (loss_value, entropy), grads = jax.value_and_grad(actor_loss, has_aux=True)(
            actor_state.params)
        actor_state = actor_state.apply_gradients(grads=grads)
        return actor_state, qf_state, loss_value, key, entropy

    @classmethod
    @partial(jax.jit, static_argnames=["cls", "gradient_steps", "policy_delay",
                                       "policy_delay_offset", "n_demo", "qfilter", "on_mean",
                                       "subset"])
    def _bc_train(cls, tau: float, target_entropy: Any, gradient_steps: int, data: Any,
                  policy_delay: int, policy_delay_offset: int, qf_state: Any, actor_state: Any,
                  ent_coef_state: Any, key: jax.Array, *, n_demo: int, bc_weight: jax.Array,
                  qfilter: bool, on_mean: bool = False, subset: int = 0) -> Any:
        """SBX SAC's ``_train`` (the same loop of critic, target and delayed actor updates
        over the batches of ``data``), the actor's update with the BC term; ``subset`` > 0:
        REDQ's critic update and actor's Q."""
        def critic_update(*args: Any) -> Any:
            if subset:
                return cls.update_critic_subset(*args, subset)
            return cls.update_critic(*args)
        batch_size = data.observations.shape[0] // gradient_steps
        zero = jnp.array(0.0)
        info0 = {"actor_loss": zero, "qf_loss": zero, "ent_coef_loss": zero,
                 "ent_coef_value": zero}
        carry = {"actor_state": actor_state, "qf_state": qf_state,
                 "ent_coef_state": ent_coef_state, "key": key, "info": info0}

        def one_update(i: int, carry: dict[str, Any]) -> dict[str, Any]:
            def rows(x: jax.Array) -> jax.Array:
                return jax.lax.dynamic_slice_in_dim(x, i * batch_size, batch_size)

            obs, act = rows(data.observations), rows(data.actions)
            qf, (qf_loss, ent_value), k = critic_update(
                carry["actor_state"], carry["qf_state"], carry["ent_coef_state"], obs, act,
                rows(data.next_observations), rows(data.rewards), rows(data.dones),
                rows(data.discounts), carry["key"])
            qf = cls.soft_update(tau, qf)

            def actor_step(operand: Any) -> Any:
                a_state, q_state, e_state, k = operand
                a_state, q_state, a_loss, k, entropy = cls.update_actor_bc(
                    a_state, q_state, e_state, obs, act, k, n_demo, bc_weight, qfilter,
                    on_mean, bool(subset))
                e_state, e_loss = cls.update_temperature(target_entropy, e_state, entropy)
                return a_state, q_state, e_state, a_loss, e_loss, k

            def no_step(operand: Any) -> Any:
                a_state, q_state, e_state, k = operand
                return (a_state, q_state, e_state, carry["info"]["actor_loss"],
                        carry["info"]["ent_coef_loss"], k)

            a_state, qf, e_state, a_loss, e_loss, k = jax.lax.cond(
                (policy_delay_offset + i) % policy_delay == 0, actor_step, no_step,
                (carry["actor_state"], qf, carry["ent_coef_state"], k))
            info = {"actor_loss": a_loss, "qf_loss": qf_loss, "ent_coef_loss": e_loss,
                    "ent_coef_value": ent_value}
            return {"actor_state": a_state, "qf_state": qf, "ent_coef_state": e_state,
                    "key": k, "info": info}

        out = jax.lax.fori_loop(0, gradient_steps, one_update, carry)
        info = out["info"]
        return (out["qf_state"], out["actor_state"], out["ent_coef_state"], out["key"],
                (info["actor_loss"], info["qf_loss"], info["ent_coef_loss"],
                 info["ent_coef_value"]))


class BCTD3(_WithBC, TD3):
    """SBX's TD3 whose actor also clones the batch's demonstration actions: its loss
    -mean Q(s, pi(s)) plus the BC term of :class:`BCSAC` (TD3+BC's form, Fujimoto & Gu
    2021, on the demonstration rows only)."""

    @staticmethod
    @partial(jax.jit, static_argnames=["n_demo", "qfilter"])
    def update_actor_bc(actor_state: Any, qf_state: Any, observations: jax.Array,
                        actions: jax.Array, key: jax.Array, n_demo: int, bc_weight: jax.Array,
                        qfilter: bool) -> Any:
        key, dropout_key = jax.random.split(key)
        actor_q = _actor_q(qf_state, dropout_key)

        def actor_loss(params: flax.core.FrozenDict) -> jax.Array:
            pi = actor_state.apply_fn(params, observations)
            min_qf_pi = actor_q(observations, pi)
            return -min_qf_pi.mean() + _bc_term(actor_q, observations, actions, pi, min_qf_pi,
                                                n_demo, bc_weight, qfilter)

        value, grads = jax.value_and_grad(actor_loss)(actor_state.params)
        return actor_state.apply_gradients(grads=grads), qf_state, value, key

    @classmethod
    @partial(jax.jit, static_argnames=["cls", "gradient_steps", "policy_delay",
                                       "policy_delay_offset", "n_demo", "qfilter", "on_mean"])
    def _bc_train(cls, tau: float, gradient_steps: int, data: Any, policy_delay: int,
                  policy_delay_offset: int, target_policy_noise: float,
                  target_noise_clip: float, qf_state: Any, actor_state: Any, key: jax.Array,
                  *, n_demo: int, bc_weight: jax.Array, qfilter: bool,
                  on_mean: bool = False) -> Any:
        """SBX TD3's ``_train`` (critic, target and delayed actor updates over the batches
        of ``data``), the actor's update with the BC term (``on_mean``: the actor is
        deterministic, its action is its mean)."""
        batch_size = data.observations.shape[0] // gradient_steps
        zero = jnp.array(0.0)
        carry = {"actor_state": actor_state, "qf_state": qf_state, "key": key,
                 "info": {"actor_loss": zero, "qf_loss": zero}}

        def one_update(i: int, carry: dict[str, Any]) -> dict[str, Any]:
            def rows(x: jax.Array) -> jax.Array:
                return jax.lax.dynamic_slice_in_dim(x, i * batch_size, batch_size)

            obs, act = rows(data.observations), rows(data.actions)
            qf, qf_loss, k = cls.update_critic(
                carry["actor_state"], carry["qf_state"], obs, act, rows(data.next_observations),
                rows(data.rewards), rows(data.dones), rows(data.discounts),
                target_policy_noise, target_noise_clip, carry["key"])
            qf, a_state = cls.soft_update(tau, qf, carry["actor_state"])
            a_state, qf, a_loss, k = jax.lax.cond(
                (policy_delay_offset + i) % policy_delay == 0,
                lambda a, q, o, x, kk: cls.update_actor_bc(a, q, o, x, kk, n_demo, bc_weight,
                                                           qfilter),
                lambda a, q, o, x, kk: (a, q, carry["info"]["actor_loss"], kk),
                a_state, qf, obs, act, k)
            return {"actor_state": a_state, "qf_state": qf, "key": k,
                    "info": {"actor_loss": a_loss, "qf_loss": qf_loss}}

        out = jax.lax.fori_loop(0, gradient_steps, one_update, carry)
        return (out["qf_state"], out["actor_state"], out["key"],
                (out["info"]["actor_loss"], out["info"]["qf_loss"]))
