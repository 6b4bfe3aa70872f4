"""The arm as the page draws it: the MuJoCo model's links projected onto the ring plane.

The trial loop hands each control step's joint positions to :meth:`ArmView.capture` (the
``on_step`` hook of :func:`fittsbench.sim.trial.run_trial`); when the live operator publishes
a display frame it asks :meth:`ArmView.points` for the chain base, link origins and TCP, each
an orthogonal projection onto the ring plane in the ring's own offsets [m] (the coordinates the
displayed point has). Forward kinematics of the model takes a few microseconds per frame.
"""

from __future__ import annotations

from typing import Any

import mujoco
import numpy as np


class ArmView:
    """Forward kinematics of the scenario's arm for the page's drawing.

    Args:
        env: the session's trial environment (its robot model, ring plane and TCP site).
    """

    def __init__(self, env: Any) -> None:
        model = env.robot.model
        self.model = model
        self.data = mujoco.MjData(model)
        names = [mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, i) for i in range(model.nbody)]
        self.bodies = [i for i, n in enumerate(names) if n and ("link" in n or n == "hand")]
        site = env.scenario.robot.tcp_site
        self.site = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, site)
        ring = env.rings[0]
        self.basis, self.origin = ring.basis, ring.origin
        self.q: np.ndarray | None = None

    def capture(self, t_s: float, qpos: np.ndarray) -> None:
        """The trial loop's joint positions after a step (kept by reference: read at once)."""
        self.q = qpos

    def points(self) -> list[list[float]]:
        """The chain's points in the ring plane [m]: the links' origins, then the TCP."""
        q = self.q
        if q is None:
            return []
        data = self.data
        n = min(len(q), self.model.nq)
        data.qpos[:n] = q[:n]
        mujoco.mj_kinematics(self.model, data)
        pts = [data.xpos[b] for b in self.bodies]
        if self.site >= 0:
            pts.append(data.site_xpos[self.site])
        plane = (np.asarray(pts) - self.origin) @ self.basis
        return np.round(plane, 4).tolist()
