"""Demonstrations in the learner: a replay buffer that mixes recorded demonstration
transitions into every gradient step's batch (RLPD's symmetric sampling, Ball et al. 2023).

A run with ``demo_ratio`` R > 0 (off-policy algorithms only) keeps two stores:

* the ordinary online replay buffer (SB3's :class:`ReplayBuffer`, which SBX uses too);
* the demonstrations' transitions, (observation, action, next observation, reward), built
  once from a recorded dataset (:func:`demo_transitions`).

:meth:`DemoReplayBuffer.sample` returns, for **each** batch of ``batch_size`` rows,
``round(R * batch_size)`` demonstration rows first, then online rows. SB3 samples one batch
per gradient step; SBX samples all of a ``train`` call's batches at once and slices them in
order, so the mix is laid out per batch, not across the concatenation.

The demonstrations' rewards are the run's own reward: an oracle run's come from the
recorded oracle measures, a visual run's from the classifier on the recorded frames (and
are rescored after every refinement round, :class:`DemoScorer`). The transitions pickle
with the buffer, so a checkpoint's ``replay_buffer.pkl`` carries them and a resumed run
keeps them.

With ``n_steps`` N > 1 (SB3's key, which SB3 ignores when the buffer class is its caller's,
so :func:`attach_demos` hands the model's over, with its ``gamma``), every row's target is
an N-step return, as SB3's :class:`NStepReplayBuffer` makes them: the online rows' by that
class, the demonstration rows' along their own recorded episode (DDPGfD's n-step
demonstration returns, Vecerik et al. 2017), cut at the episode's last row, where the
time-out bootstraps from its next state.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import torch as th
from gymnasium import spaces
from stable_baselines3.common.buffers import NStepReplayBuffer, ReplayBuffer
from stable_baselines3.common.type_aliases import ReplayBufferSamples

from visreward.errors import ConfigError
from visreward.rewards.base import FrameClassifier, RewardSpec, head_outputs

DEFAULT_DEMO_KINDS = ("expert", "slow-expert")
"""The episode kinds whose transitions a run learns from unless told otherwise."""


@dataclass(frozen=True)
class DemoTransitions:
    """The transitions of a dataset's chosen episodes (N rows).

    Attributes:
        obs, actions, next_obs: (N, S), (N, A), (N, S) float32; ``actions`` as recorded
            (the env's units, not yet scaled to the policy's [-1, 1]).
        frames: (N, H, W, 3) uint8, the frame after each step (what a visual reward scores).
        measures: (N,) the oracle measure after each step (``None`` for recorded episodes).
        episodes: how many episodes they came from.
        dropped_first: episodes whose first step was dropped because the file predates the
            recorded reset observation (see :attr:`visreward.demos.dataset.Episode.reset_state`).
        ends: (N,) bool, True on each episode's last row (its time-out); ``None``: not
            known, and every row is taken as an episode of its own (n-step returns of one step).
    """

    obs: np.ndarray
    actions: np.ndarray
    next_obs: np.ndarray
    frames: np.ndarray
    measures: np.ndarray | None
    episodes: int
    dropped_first: int
    ends: np.ndarray | None = None

    def __len__(self) -> int:
        return len(self.obs)


def select_episodes(ds: Any, kinds: Sequence[str] = DEFAULT_DEMO_KINDS,
                    episodes: int | None = None) -> list[Any]:
    """``ds``'s episodes of ``kinds``, its first ``episodes`` such when given (more than it
    holds, or none of ``kinds``, is refused): the episodes a run learns from."""
    eps = [e for e in ds.episodes if e.kind in kinds]
    if not eps:
        have = sorted({e.kind for e in ds.episodes})
        raise ConfigError(f"the demonstrations hold no episode of kinds {list(kinds)} "
                          f"(they hold {have}); choose others with --demo-kinds")
    if episodes is not None:
        if episodes > len(eps):
            raise ConfigError(f"demo_episodes {episodes}: the demonstrations hold only "
                              f"{len(eps)} episodes of kinds {list(kinds)}")
        eps = eps[:episodes]
    return eps


def demo_transitions(ds: Any, kinds: Sequence[str] = DEFAULT_DEMO_KINDS,
                     episodes: int | None = None) -> DemoTransitions:
    """The transitions of ``ds``'s episodes of ``kinds`` (a :class:`DemoDataset`), of its
    first ``episodes`` such episodes when given (fewer demonstrations than recorded; more
    than it holds is refused).

    Step t's transition is (state before it, its action, the state after it); the state
    before step 0 is the episode's ``reset_state``. An episode without one (a file
    recorded before it was stored) loses its first transition, counted in
    ``dropped_first``. Episodes without states or actions (recorded outside a simulator)
    cannot give transitions: a :class:`ConfigError` says so.
    """
    eps = select_episodes(ds, kinds, episodes)
    obs, acts, nxt, frames, measures = [], [], [], [], []
    dropped = 0
    for e in eps:
        if e.states is None or e.actions is None:
            raise ConfigError(f"a {e.kind!r} episode has no states or actions: demonstration "
                              f"transitions need both (recorded videos hold frames only)")
        states = np.asarray(e.states, np.float32)
        if e.reset_state is None:
            before, first = states[:-1], 1
            dropped += 1
        else:
            before, first = np.concatenate([np.asarray(e.reset_state, np.float32)[None],
                                            states[:-1]]), 0
        obs.append(before)
        acts.append(np.asarray(e.actions, np.float32)[first:])
        nxt.append(states[first:])
        frames.append(e.frames[first:])
        measures.append(None if e.measures is None else np.asarray(e.measures)[first:])
    known = [m for m in measures if m is not None]
    return DemoTransitions(
        obs=np.concatenate(obs), actions=np.concatenate(acts), next_obs=np.concatenate(nxt),
        frames=np.concatenate(frames),
        measures=np.concatenate(known) if len(known) == len(measures) else None,
        episodes=len(eps), dropped_first=dropped,
        ends=np.concatenate([np.arange(len(a)) == len(a) - 1 for a in acts]),
    )


def check_demo_ratio(ratio: Any) -> None:
    """A ratio in [0, 1)."""
    if (not isinstance(ratio, (int, float)) or isinstance(ratio, bool)
            or not 0 <= ratio < 1):
        raise ConfigError(f"demo_ratio must be a number in [0, 1) (the share of each batch "
                          f"drawn from the demonstrations), got {ratio!r}")


def check_demo_batch(ratio: float, batch_size: int) -> None:
    """A ``ratio`` that gives each batch of ``batch_size`` rows at least one demonstration
    row and at least one online row (ratio 0, no demonstrations, always passes).

    A batch holds ``round(ratio * batch_size)`` demonstration rows: 0 of them silently
    trains without the demonstrations (and makes a BC term, ``bc_weight`` > 0, the mean of
    none: NaN); all of them leaves no online row to learn from. Ratios from ``1/B`` to
    ``(B - 1)/B`` work at batch size ``B``."""
    b, r = int(batch_size), float(ratio)
    if not r:
        return
    if b < 2:
        raise ConfigError(f"demo_ratio {r!r} at batch size {b}: a batch of {b} cannot hold "
                          f"both a demonstration and an online row; use a batch_size >= 2")
    n = round(r * b)
    if n == 0:
        raise ConfigError(f"demo_ratio {r!r} at batch size {b} gives round({r * b:g}) "
                          f"= 0 demonstration rows per batch: the run would learn without its "
                          f"demonstrations; at batch size {b} use a demo_ratio of at least "
                          f"1/{b} = {1 / b:.10g} (or 0 for none)")
    if n >= b:
        raise ConfigError(f"demo_ratio {r!r} at batch size {b} gives {n} demonstration "
                          f"rows of {b}, no online row: at batch size {b} use a demo_ratio of "
                          f"at most {b - 1}/{b} = {(b - 1) / b:.10g}")


def check_demo_kinds(kinds: Any) -> None:
    from visreward.demos.dataset import EPISODE_KINDS

    if not isinstance(kinds, (list, tuple)) or not kinds:
        raise ConfigError(f"demo_kinds must be a non-empty list of episode kinds, got {kinds!r}")
    bad = [k for k in kinds if k not in EPISODE_KINDS]
    if bad:
        raise ConfigError(f"demo_kinds {bad} are not episode kinds; allowed: "
                          f"{', '.join(EPISODE_KINDS)}")


def oracle_demo_rewards(tr: DemoTransitions, reward: RewardSpec, task: Any) -> np.ndarray:
    """An oracle reward of the transitions, from their recorded measures and the run's task
    (so a run's ``--threshold`` applies to its demonstrations too)."""
    if tr.measures is None:
        raise ConfigError(f"oracle reward {reward.name!r} needs the demonstrations' oracle "
                          f"measures, which recorded episodes do not have")
    from visreward.rewards.wrappers import oracle_info

    return np.asarray([reward.step_reward(oracle_info(task, m)) for m in tr.measures],
                      np.float32)


class DemoScorer:
    """A visual reward of the demonstration frames under the live classifier.

    A classifier that can embed (a refining run's) is run through its trunk once; each
    :meth:`rewards` then applies the current tail only, as the refinement's relabelling of
    the replay buffer does."""

    def __init__(self, frames: np.ndarray, reward: RewardSpec, classifier: FrameClassifier,
                 scale: float = 1.0) -> None:
        self.reward, self.clf, self.scale = reward, classifier, float(scale)
        embed = getattr(classifier, "embed", None)
        self.emb = None if embed is None else embed(frames)
        self.frames = frames if self.emb is None else None

    def rewards(self) -> np.ndarray:
        if self.emb is not None:
            heads = self.clf.outputs_from_embedding(self.emb)  # type: ignore[attr-defined]
        else:  # the classifier runs its forwards in chunks of its own
            assert self.frames is not None
            heads = head_outputs(self.clf, self.frames)
        r = self.reward.reward_of(heads, self.clf.threshold) * self.scale
        return np.asarray(r, np.float32)


class DemoReplayBuffer(NStepReplayBuffer):
    """SB3's replay buffer plus demonstration transitions, ``demo_ratio`` of every batch.

    Built by the algorithm (``replay_buffer_class=DemoReplayBuffer``, ``replay_buffer_kwargs
    ={"demo_ratio": R, "batch_size": B}``); :meth:`set_demos` then gives it the transitions.
    A sample of ``k * batch_size`` rows is ``k`` batches, each of ``round(R * batch_size)``
    demonstration rows followed by online rows. Demonstration rows never end an episode
    (visreward's episodes only time out, and a time-out bootstraps).

    ``n_steps`` (default 1: SB3's one-step :class:`ReplayBuffer` samples, with no
    ``discounts``) and ``gamma``: N-step returns (the module's docstring), with each row's
    bootstrap discount gamma ** (its steps) in ``discounts``.

    A step taken over by an intervener (``info["intervention"]``, see
    :mod:`visreward.agents.interventions`) is stored with the action taken, not the
    policy's, and is appended to the demonstrations (HIL-SERL). Such a row is also in the
    online buffer, whose rewards a refinement round relabels (from the stored frames'
    embeddings, which the buffer does not hold): each intervention row remembers its online
    slot (``demo_slots``), and :meth:`set_demo_rewards`, called after the relabelling,
    copies the online copy's reward into it. A row whose slot the ring has since
    overwritten keeps the reward it last had.
    """

    def __init__(self, *args: Any, demo_ratio: float = 0.0, batch_size: int = 256,
                 n_steps: int = 1, gamma: float = 0.99, **kwargs: Any) -> None:
        super().__init__(*args, n_steps=int(n_steps), gamma=float(gamma), **kwargs)
        self.demo_ratio = float(demo_ratio)
        self.batch_size = int(batch_size)
        self.demo_obs: np.ndarray | None = None
        self.demo_actions: np.ndarray | None = None
        self.demo_next_obs: np.ndarray | None = None
        self.demo_rewards: np.ndarray | None = None
        self.demo_next = np.zeros(0, np.int64)
        """Per demonstration row: the row after it in its episode, -1 after its last."""
        self.demo_recorded = 0
        self.demo_slots = np.zeros((0, 3), np.int64)
        """Per intervention row: its online (slot, env) and the :attr:`adds` count it was
        written at; slot -1 where unknown (a buffer pickled before slots were kept)."""
        self.adds = 0
        """How many times :meth:`add` has run (tells an overwritten slot)."""

    def __setstate__(self, state: dict[str, Any]) -> None:
        """A buffer pickled before interventions existed holds recorded rows only; one
        pickled before intervention rows kept their online slots cannot rescore them."""
        obs = state.get("demo_obs")
        n = 0 if obs is None else len(obs)
        state.setdefault("demo_recorded", n)
        state.setdefault("n_steps", 1)
        state.setdefault("gamma", 0.99)
        state.setdefault("demo_next", np.full(n, -1, np.int64))
        if "demo_slots" not in state:
            slots = np.full((n - state["demo_recorded"], 3), -1, np.int64)
            state["demo_slots"] = slots
            state["adds"] = int(state["pos"]) + (state["buffer_size"] if state["full"] else 0)
        self.__dict__.update(state)

    @property
    def demo_size(self) -> int:
        return 0 if self.demo_obs is None else len(self.demo_obs)

    @property
    def demo_per_batch(self) -> int:
        return round(self.demo_ratio * self.batch_size)

    def set_demos(self, tr: DemoTransitions, rewards: np.ndarray) -> None:
        """Store ``tr`` with ``rewards`` (N,); actions scaled into the policy's [-1, 1] as
        SB3 stores its own (clipped to the action space first)."""
        space = self.action_space
        assert isinstance(space, spaces.Box)
        obs_shape = self.observations.shape[2:]
        if tr.obs.shape[1:] != obs_shape:
            raise ConfigError(f"the demonstrations' states have shape {tr.obs.shape[1:]}, the "
                              f"run's observations {obs_shape}: are they of another task?")
        if tr.actions.shape[1:] != space.shape:
            raise ConfigError(f"the demonstrations' actions have shape {tr.actions.shape[1:]},"
                              f" the run's action space {space.shape}")
        self.demo_obs = tr.obs.astype(self.observations.dtype)
        self.demo_next_obs = tr.next_obs.astype(self.observations.dtype)
        self.demo_actions = self._scaled(tr.actions)
        rows = np.arange(len(tr), dtype=np.int64)
        self.demo_next = np.full(len(tr), -1, np.int64) if tr.ends is None else \
            np.where(np.asarray(tr.ends, bool), -1, rows + 1)
        self.demo_recorded = len(tr)
        self.demo_rewards = np.zeros(len(tr), np.float32)
        self.demo_slots = np.zeros((0, 3), np.int64)
        self.set_demo_rewards(rewards)

    def _scaled(self, actions: np.ndarray) -> np.ndarray:
        """Env-unit actions clipped to the box and scaled into [-1, 1], as SB3 stores them."""
        space = self.action_space
        assert isinstance(space, spaces.Box)
        low, high = space.low.astype(np.float32), space.high.astype(np.float32)
        a = np.clip(np.asarray(actions, np.float32), low, high)
        return (2.0 * (a - low) / (high - low) - 1.0).astype(self.actions.dtype)

    def set_demo_rewards(self, rewards: np.ndarray) -> None:
        """The recorded demonstrations' rewards (``rewards``, rescored by the caller), and
        the intervention rows' from their online copies (:meth:`sync_intervention_rewards`):
        call it after a relabelling of the online buffer."""
        r = np.asarray(rewards, np.float32).reshape(-1)
        if len(r) != self.demo_recorded or self.demo_rewards is None:
            raise ValueError(f"{len(r)} rewards for {self.demo_recorded} recorded "
                             f"demonstration transitions")
        self.demo_rewards = np.concatenate([r, self.demo_rewards[self.demo_recorded:]])
        self.sync_intervention_rewards()

    def sync_intervention_rewards(self) -> None:
        """Each intervention row's reward from its online copy, where the ring still holds
        it (a row is overwritten ``buffer_size`` adds after it was written)."""
        if self.demo_rewards is None or not len(self.demo_slots):
            return
        slot, env, added = self.demo_slots.T
        live = (slot >= 0) & (self.adds - added <= self.buffer_size)
        rows = self.demo_recorded + np.flatnonzero(live)
        self.demo_rewards[rows] = self.rewards[slot[live], env[live]]

    def add(self, obs: np.ndarray, next_obs: np.ndarray, action: np.ndarray,
            reward: np.ndarray, done: np.ndarray, infos: list[dict[str, Any]]) -> None:
        """SB3's ``add``; the rows an intervener took over carry its action and are
        appended to the demonstrations."""
        taken = [i for i, info in enumerate(infos) if info.get("intervention") is not None]
        if taken and self.demo_obs is not None:
            assert self.demo_actions is not None and self.demo_next_obs is not None
            assert self.demo_rewards is not None
            action = np.array(action, copy=True)
            action[taken] = self._scaled(np.stack([infos[i]["intervention"] for i in taken]))
            rows = np.asarray(taken)
            self.demo_obs = np.concatenate([self.demo_obs, np.asarray(obs)[rows]])
            self.demo_next_obs = np.concatenate([self.demo_next_obs, np.asarray(next_obs)[rows]])
            self.demo_actions = np.concatenate([self.demo_actions, action[rows]])
            self.demo_rewards = np.concatenate(
                [self.demo_rewards, np.asarray(reward, np.float32).reshape(-1)[rows]])
            self.demo_next = np.concatenate([self.demo_next, np.full(len(rows), -1, np.int64)])
            where = np.stack([np.full(len(rows), self.pos), rows,
                              np.full(len(rows), self.adds)], 1)
            self.demo_slots = np.concatenate([self.demo_slots, where.astype(np.int64)])
        super().add(obs, next_obs, action, reward, done, infos)
        self.adds += 1

    def sample(self, batch_size: int, env: Any = None) -> ReplayBufferSamples:
        """``batch_size // self.batch_size`` batches, each of :attr:`demo_per_batch`
        demonstration rows then online rows (a sample of another size: one batch at the
        ratio); a ratio that leaves a side of a batch empty is refused
        (:func:`check_demo_batch`)."""
        if not self.demo_ratio or self.demo_obs is None:
            return super().sample(batch_size, env=env)
        chunks = batch_size // self.batch_size if batch_size % self.batch_size == 0 else 0
        if chunks == 0:  # a sample of another size: one batch at the ratio
            chunks, per = 1, batch_size
        else:
            per = self.batch_size
        check_demo_batch(self.demo_ratio, per)
        nd = round(self.demo_ratio * per)
        online = super().sample(chunks * (per - nd), env=env)
        demo = self._demo_samples(np.random.randint(0, self.demo_size, size=chunks * nd), env)

        def mix(d: th.Tensor | None, o: th.Tensor | None) -> th.Tensor:
            assert d is not None and o is not None
            tail = d.shape[1:]
            return th.cat([d.reshape(chunks, nd, *tail),
                           o.reshape(chunks, per - nd, *tail)], 1).reshape(-1, *tail)

        fields = 5 if self.n_steps == 1 else 6  # one-step samples carry no discounts
        return ReplayBufferSamples(*(mix(d, o) for d, o in zip(demo[:fields], online[:fields],
                                                                strict=True)))

    def _get_samples(self, batch_inds: np.ndarray, env: Any = None) -> ReplayBufferSamples:
        """The online rows: SB3's one-step samples, or its N-step ones."""
        if self.n_steps == 1:
            return ReplayBuffer._get_samples(self, batch_inds, env)
        return super()._get_samples(batch_inds, env)

    def _demo_samples(self, idx: np.ndarray, env: Any) -> ReplayBufferSamples:
        assert self.demo_obs is not None and self.demo_next_obs is not None
        assert self.demo_actions is not None and self.demo_rewards is not None
        last, ret, steps = self._demo_returns(idx)
        data = (
            self._normalize_obs(self.demo_obs[idx], env),
            self.demo_actions[idx],
            self._normalize_obs(self.demo_next_obs[last], env),
            np.zeros((len(idx), 1), dtype=self.dones.dtype),
            self._normalize_reward(ret.reshape(-1, 1), env),
            (self.gamma ** steps).astype(np.float32).reshape(-1, 1),
        )
        return ReplayBufferSamples(*(self.to_torch(np.asarray(d)) for d in data))

    def _demo_returns(self, idx: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Per demonstration row of ``idx``: the last row of its N-step stretch (cut at its
        episode's end), the discounted sum of the stretch's rewards and its length."""
        assert self.demo_rewards is not None
        last = np.asarray(idx, np.int64).copy()
        ret = self.demo_rewards[last].astype(np.float64)
        steps = np.ones(len(last), np.int64)
        for j in range(1, self.n_steps):
            nxt = self.demo_next[last]
            go = nxt >= 0
            last = np.where(go, nxt, last)
            ret += np.where(go, self.gamma**j * self.demo_rewards[last], 0.0)
            steps += go
        return last, ret.astype(np.float32), steps


def buffer_kwargs(ratio: float) -> dict[str, Any]:
    """The constructor arguments that give an off-policy model a :class:`DemoReplayBuffer`."""
    return {"replay_buffer_class": DemoReplayBuffer,
            "replay_buffer_kwargs": {"demo_ratio": float(ratio)}}


def attach_demos(model: Any, tr: DemoTransitions, rewards: np.ndarray) -> None:
    """Give a model built with :func:`buffer_kwargs` its demonstration transitions."""
    rb = model.replay_buffer
    if not isinstance(rb, DemoReplayBuffer):
        raise TypeError(f"the model's replay buffer is a {type(rb).__name__}, not a "
                        f"DemoReplayBuffer (build it with buffer_kwargs)")
    rb.batch_size = int(model.batch_size)
    check_demo_batch(rb.demo_ratio, rb.batch_size)
    # the model's, as its batch size: SB3 hands n_steps and gamma to its own buffer only
    rb.n_steps, rb.gamma = int(model.n_steps), float(model.gamma)
    rb.set_demos(tr, rewards)
