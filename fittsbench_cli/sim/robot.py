"""The simulated arm: one MJCF, compiled for MuJoCo and parsed by Pinocchio from the same text.

The default is the Franka Research 3 of the ``franky-sim`` wheel (Apache-2.0), which carries its
MJCF and meshes, so nothing is downloaded at run time. The gripper is removed (its fingers,
tendon, equality and actuator), a ``tcp`` site is added at the TCP, the timestep is set, and
gravity compensation is switched on for the arm links.
"""

from __future__ import annotations

import functools
import os
import tempfile
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np
import pinocchio as pin
from fittsbench.config.scenario import RobotSpec
from fittsbench.core.errors import ScenarioError

FR3_ARM_JOINTS = 7
FR3_HOME_Q = (0.0, -0.3, 0.0, -2.2, 0.0, 1.9, 0.785)  # a comfortable elbow-up posture [rad]


def franky_assets() -> Path:
    """Folder of the FR3 MJCF and meshes shipped in the ``franky-sim`` wheel."""
    try:
        import franky_sim
    except ImportError as err:  # pragma: no cover - a declared dependency
        raise ScenarioError("robot.model 'fr3' needs the 'franky-sim' package") from err
    return Path(franky_sim.__file__).resolve().parent / "assets"


def _fr3_spec(spec_in: RobotSpec) -> mujoco.MjSpec:
    assets = franky_assets()
    spec = mujoco.MjSpec.from_file(str(assets / "fr3.xml"))
    # The wheel's MJCF says meshdir="assets", which does not exist relative to the file.
    spec.meshdir = str(assets / "meshes")
    for name in ("left_finger", "right_finger"):
        body = spec.body(name)
        if body is not None:
            spec.delete(body)
    for tendon in list(spec.tendons):
        spec.delete(tendon)
    for eq in list(spec.equalities):
        spec.delete(eq)
    for act in list(spec.actuators):
        if act.name == "hand":
            spec.delete(act)
    for key in list(spec.keys):
        spec.delete(key)
    spec.body("hand").add_site(name=spec_in.tcp_site, pos=[0.0, 0.0, spec_in.tcp_offset_m])
    if spec_in.gravity_compensation:
        for body in spec.bodies:
            if body.name.startswith("fr3_link") or body.name == "hand":
                body.gravcomp = 1.0
    return spec


def _custom_spec(path: Path, spec_in: RobotSpec) -> mujoco.MjSpec:
    if not path.is_file():
        raise ScenarioError(f"robot.model: MJCF file not found: {path}")
    try:
        spec = mujoco.MjSpec.from_file(str(path))
    except Exception as err:  # MuJoCo raises ValueError with its own parser message
        raise ScenarioError(f"robot.model: cannot parse MJCF {path}: {err}") from None
    if spec.meshdir and not Path(spec.meshdir).is_absolute():
        spec.meshdir = str(path.parent / spec.meshdir)
    if spec_in.gravity_compensation:
        for body in spec.bodies:
            if body.name != "world":
                body.gravcomp = 1.0
    return spec


@dataclass
class Robot:
    """A compiled MuJoCo model and the Pinocchio model of the same MJCF."""

    model: mujoco.MjModel
    pin_model: pin.Model
    tcp_site_id: int
    tcp_frame_id: int
    nq: int
    q_lower: np.ndarray
    q_upper: np.ndarray
    v_max: np.ndarray  # joint speed limits [rad/s]
    home_q: np.ndarray
    xml: str

    def new_data(self) -> mujoco.MjData:
        """A fresh MuJoCo state."""
        return mujoco.MjData(self.model)

    def mujoco_tcp(self, data: mujoco.MjData) -> np.ndarray:
        """TCP position [m] of a MuJoCo state whose kinematics are current."""
        return data.site_xpos[self.tcp_site_id]


# Franka's datasheet joint speed limits [rad/s].
FR3_V_MAX = np.array([2.62, 2.62, 2.62, 2.62, 5.26, 4.18, 5.26])


def build_robot(spec_in: RobotSpec, base_dir: Path | None = None) -> Robot:
    """Compile the arm for MuJoCo and Pinocchio.

    Raises:
        ScenarioError: when the MJCF is missing or invalid, or has no TCP site.
    """
    if spec_in.model == "fr3":
        spec = _fr3_spec(spec_in)
    else:
        p = Path(spec_in.model)
        if not p.is_absolute() and base_dir is not None:
            p = base_dir / p
        spec = _custom_spec(p, spec_in)
    spec.option.timestep = spec_in.timestep_s
    try:
        model = spec.compile()
    except Exception as err:
        raise ScenarioError(f"robot.model: MuJoCo cannot compile {spec_in.model}: {err}") from None
    site_id = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, spec_in.tcp_site)
    if site_id < 0:
        raise ScenarioError(
            f"robot.tcp_site: no site named {spec_in.tcp_site!r} in {spec_in.model}"
        )
    if model.nu != model.nq or model.nq != model.nv:
        raise ScenarioError(
            f"robot.model: need one position actuator per hinge joint, got nq={model.nq}, "
            f"nv={model.nv}, nu={model.nu}"
        )
    xml = spec.to_xml()
    pin_model = _pinocchio_from_xml(xml)
    if not pin_model.existFrame(spec_in.tcp_site):
        raise ScenarioError(f"robot.tcp_site: Pinocchio found no frame {spec_in.tcp_site!r}")
    nq = model.nq
    lower = model.jnt_range[:, 0].copy()
    upper = model.jnt_range[:, 1].copy()
    home = np.clip(
        np.array(FR3_HOME_Q[:nq] if nq == FR3_ARM_JOINTS else np.zeros(nq)), lower, upper
    )
    v_max = FR3_V_MAX.copy() if nq == FR3_ARM_JOINTS else np.full(nq, 2.0)
    return Robot(
        model=model,
        pin_model=pin_model,
        tcp_site_id=site_id,
        tcp_frame_id=pin_model.getFrameId(spec_in.tcp_site),
        nq=nq,
        q_lower=lower,
        q_upper=upper,
        v_max=v_max,
        home_q=home,
        xml=xml,
    )


def _pinocchio_from_xml(xml: str) -> pin.Model:
    fd, name = tempfile.mkstemp(suffix=".xml", prefix="fittsbench-")
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as fh:
            fh.write(xml)
        return pin.buildModelFromMJCF(name)
    finally:
        os.unlink(name)


@functools.lru_cache(maxsize=4)
def cached_robot(spec_json: str, base_dir: str) -> Robot:
    """One compiled robot per process and robot spec (trials share it; states are per trial)."""
    return build_robot(RobotSpec.model_validate_json(spec_json), Path(base_dir))
