"""SBX's SAC with its stochastic action drawn in one jitted call.

SBX's ``SACPolicy._predict`` draws a new noise key (``reset_noise``: one jitted
``jax.random.split``) and then samples the action (a second jitted call): two dispatches
and two waits for every environment step. :class:`SACPolicy` here does the split and the
sample in one jitted function: the same key stream and, bit for bit, the same actions
(tests/agents/test_engines.py), about 0.4 ms less per step on this machine's CPU.
:class:`SAC` is SBX's SAC whose ``MlpPolicy`` is that policy; everything else is SBX's.
"""

from __future__ import annotations

from typing import Any, ClassVar

import jax
import numpy as np
import sbx
from sbx.sac.policies import SACPolicy as _SBXSACPolicy


@jax.jit
def _split_and_sample(actor_state: Any, observation: Any, key: jax.Array) -> Any:
    """SBX's ``reset_noise`` then ``sample_action``, in one call: (key, noise key, action)."""
    key, noise_key = jax.random.split(key, 2)
    dist = actor_state.apply_fn(actor_state.params, observation)
    return key, noise_key, dist.sample(seed=noise_key)


class SACPolicy(_SBXSACPolicy):
    """SBX's ``SACPolicy`` whose stochastic ``_predict`` is :func:`_split_and_sample`."""

    def _predict(self, observation: np.ndarray,  # type: ignore[override]
                 deterministic: bool = False) -> Any:
        if deterministic or self.use_sde:
            return super()._predict(observation, deterministic=deterministic)
        self.key, self.noise_key, action = _split_and_sample(self.actor_state, observation,
                                                              self.key)
        return action


class SAC(sbx.SAC):
    """SBX's SAC with :class:`SACPolicy` as its ``MlpPolicy``."""

    policy_aliases: ClassVar[dict[str, type]] = {**sbx.SAC.policy_aliases,  # type: ignore[misc]
                                                 "MlpPolicy": SACPolicy}
