"""Refinement: the success classifier keeps learning from the agent's own frames during RL.

The paper's system trains the classifier on demonstrations once (``refine: off``). A policy
then finds states the classifier has never seen and, where it wrongly calls them successes,
exploits them. Refinement, beyond the paper, updates the classifier during RL:

* ``vice`` (Fu et al. 2018, VICE; Singh et al. 2019, VICE-RAQ): every ``refine_every``
  environment steps, a few updates on balanced batches whose positives are the
  demonstrations' success frames and whose negatives are frames the policy visited
  recently (half of them; the other half the demonstrations' failure frames). Mixup and
  label smoothing are available (:class:`RefineSettings`) and off, by measurement. No
  simulator oracle is used.
* ``query``: every ``refine_every`` steps, the visited frames with the highest P (the best
  frame of each episode) go to a :class:`Labeller`, up to ``queries`` labels per run; the
  labelled frames join the demonstrations and the classifier is fine-tuned on both.

Only the *success tail* learns (the modules after the trunk that the success logit reads:
:meth:`CNNClassifier.success_tail`); the trunk stays as trained on the demonstrations. So
every visited frame is kept as its trunk output (512 float16 values, 1 KiB, instead of a
75 KiB frame), and after each round the rewards of the whole replay buffer are recomputed
exactly from those, in a fraction of a second per 10k transitions.
"""

from visreward.refine.classifier import OnlineClassifier
from visreward.refine.labellers import LABELLERS, Labeller, OracleLabeller
from visreward.refine.modes import REFINE_MODES, RefineSettings, check_refine_mode

__all__ = [
    "LABELLERS",
    "REFINE_MODES",
    "Labeller",
    "OnlineClassifier",
    "OracleLabeller",
    "RefineSettings",
    "check_refine_mode",
]
