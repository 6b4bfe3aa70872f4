"""Conditions where arbiters can differ: what the robot knows of the goal, autonomy that errs,
teleoperation delays and joint limits that bind.

Each is a scenario key (``autonomy.goal``, ``autonomy.errors``, ``teleoperation``, ``limits``);
with every key at its default none of this runs and a trial is exactly the study's.

* **Goal knowledge** (``autonomy.goal``): ``oracle`` gives the robot's reference the active
  target; ``inferred`` gives it the target most likely under the operator's motion so far,
  with the inference of ``policy_blend`` (:class:`fittsbench.plugin.goal_inference.
  GoalInference`: the same posterior, the same reference toward the predicted goal), computed
  once by the trial and handed to every arbiter as ``u_r``.
* **Imperfect autonomy** (``autonomy.errors``): with a given probability per movement the
  reference first heads for a wrong target for a while, then starts afresh toward its goal
  from where it is; a constant bias and smooth (first-order low-pass) noise can be added. The
  draws come from their own generator keyed by (seed, participant, ring, gamma), not by
  arbiter, so every arbiter meets the same errors (common random numbers). Arbiters that plan
  their own robot command (``policy_blend`` without ``goal_known``) do not use ``u_r`` and so do
  not meet these errors.
* **Delays** (``teleoperation``): the operator's view of the arm's point, and the operator's
  command on its way to the robot, are replayed a whole number of control steps late
  (:mod:`.delays`).
* **Limits** (``limits``): :class:`JointLimiter` clips every arbiter's joint targets to the
  scaled speed limits and the shrunk ranges (:mod:`.limits`).

Each condition is one module holding its per-trial form, which states what it computes, and
its batched form, which the trial loop (:mod:`fittsbench.sim.batch`) runs as rows of its own
arrays, one compiled call per lock step for all the slots (a trial alone is a batch of one):
:mod:`.reference` (goal knowledge and errors: :class:`ConditionedReference`, whose draws and
``activate`` each trial still makes, and :class:`BatchReferences`), :mod:`.delays`
(:class:`DelayLine`, :func:`delay_rows`; the command's line is fused into the batch's device
kernel) and :mod:`.limits` (:class:`JointLimiter`, :func:`limit_slot`, called by the batch's
servo kernel). A batched form does the per-trial form's floating-point operations in the same
order, so a trial's numbers do not depend on the batch (``tests/sim/test_condition_forms.py``
checks each pair bit for bit).

The scenario's condition plug-ins (``conditions:``, :mod:`fittsbench.plugin.condition`, the
shipped ones in :mod:`fittsbench.conditions`) are not fused: :mod:`.plugged` makes them for a
batch and calls their hooks once per lock step for its slots, only for a scenario that names
one.

All positions are ring-plane offsets from the ring origin [m].
"""

from fittsbench.sim.conditions.delays import DelayLine, delay_rows
from fittsbench.sim.conditions.limits import JointLimiter, limit_slot
from fittsbench.sim.conditions.reference import (
    NOISE_BLOCK,
    BatchReferences,
    ConditionedReference,
    errors_rng,
)

__all__ = [
    "NOISE_BLOCK",
    "BatchReferences",
    "ConditionedReference",
    "DelayLine",
    "JointLimiter",
    "delay_rows",
    "errors_rng",
    "limit_slot",
]
