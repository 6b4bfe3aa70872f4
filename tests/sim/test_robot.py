"""The FR3 model: MuJoCo and Pinocchio agree; the servos hold still under gravity."""

from __future__ import annotations

import mujoco
import numpy as np
import pinocchio as pin
import pytest

from fittsbench.config.scenario import IKSpec, RobotSpec
from fittsbench.plugin import hand_down_rotation
from fittsbench.sim.ik import DampedLeastSquaresIK, Kinematics, solve_start
from fittsbench.sim.robot import build_robot


def test_mujoco_and_pinocchio_tcp_agree_on_random_configurations() -> None:
    robot = build_robot(RobotSpec())
    assert robot.nq == 7 and robot.model.opt.timestep == 0.002
    data = robot.new_data()
    kin = Kinematics(robot)
    rng = np.random.default_rng(0)
    worst = 0.0
    for _ in range(200):
        q = rng.uniform(robot.q_lower, robot.q_upper)
        data.qpos[:] = q
        mujoco.mj_kinematics(robot.model, data)
        worst = max(worst, float(np.abs(robot.mujoco_tcp(data) - kin.tcp(q)).max()))
    assert worst < 1e-9


def test_jacobian_matches_finite_differences() -> None:
    robot = build_robot(RobotSpec())
    kin = Kinematics(robot)
    q = robot.home_q.copy()
    J = kin.jacobian(q)[:3]
    eps = 1e-7
    fd = np.column_stack(
        [(kin.tcp(q + eps * e) - kin.tcp(q - eps * e)) / (2 * eps) for e in np.eye(7)]
    )
    assert np.abs(J - fd).max() < 1e-6


def test_the_jacobian_call_places_the_tcp_exactly_as_forward_kinematics() -> None:
    """The QP arbiter's batched form takes its targets' TCP from the Jacobian call
    (arbiters.qp_arbitration.QPArbitrationBatch.target_tcp), the trial from ``tcp``: the same
    placement bit for bit; ``tcp_into`` writes ``tcp``'s value."""
    robot = build_robot(RobotSpec())
    by_jacobian, by_fk = Kinematics(robot), Kinematics(robot)
    rng = np.random.default_rng(5)
    out = np.zeros(3)
    for _ in range(500):
        q = rng.uniform(robot.q_lower, robot.q_upper)
        by_jacobian.jacobian(q)
        placement = by_jacobian.last_pose().homogeneous
        tcp = by_fk.tcp(q)
        assert placement[:3, 3].tobytes() == tcp.tobytes()
        assert placement.tobytes() == by_fk.last_pose().homogeneous.tobytes()
        by_fk.tcp_into(q + 0.0, out)
        assert out.tobytes() == tcp.tobytes()


def test_gravity_compensated_servos_hold_at_rest() -> None:
    robot = build_robot(RobotSpec())
    data = robot.new_data()
    q0 = robot.home_q
    data.qpos[:] = q0
    data.ctrl[:] = q0
    mujoco.mj_forward(robot.model, data)
    tcp0 = robot.mujoco_tcp(data).copy()
    for _ in range(1000):  # 2 s
        mujoco.mj_step(robot.model, data)
    assert np.linalg.norm(robot.mujoco_tcp(data) - tcp0) < 1e-3


def test_ik_tracks_a_moving_reference_in_the_ring_plane() -> None:
    robot = build_robot(RobotSpec())
    kin = Kinematics(robot)
    spec = IKSpec()
    origin = np.array([0.5059, 0.0, 0.4346])
    start = solve_start(kin, spec, origin, robot.home_q, hand_down_rotation())
    assert start.error_m < 1e-9
    ik = DampedLeastSquaresIK(kin, spec)
    ik.reset(start.q, hand_down_rotation())
    worst = 0.0
    prev_residual = float("nan")
    for i in range(500):
        t = i * 0.002
        target = origin + np.array([0.0, 0.1 * np.sin(2 * t), 0.1 * (1 - np.cos(2 * t))])
        q = ik.solve(target).q
        worst = max(worst, float(np.linalg.norm(kin.tcp(q) - target)))  # the true residual
        if i > 0:
            assert ik.last_residual_m == pytest.approx(prev_residual, abs=1e-12)
        prev_residual = float(np.linalg.norm(kin.tcp(q) - target))
    # One warm-started update per 2 ms step keeps the TCP within a micrometre of the reference.
    assert worst < 1e-6
    R = kin.tcp_pose(ik.q).rotation
    assert np.linalg.norm(pin.log3(R @ hand_down_rotation().T)) < 0.05


def test_compiled_ik_update_matches_a_numpy_reference() -> None:
    """The numba kernel against the textbook formula written with NumPy."""
    from fittsbench.sim.kernels import dls_update

    rng = np.random.default_rng(1)
    for _ in range(50):
        J = rng.normal(size=(6, 7))
        err = rng.normal(size=3) * 0.01
        R_des = pin.exp3(rng.normal(size=3))
        R = pin.exp3(rng.normal(size=3) * 0.1) @ R_des
        q, rest = rng.normal(size=7), rng.normal(size=7)
        w_o, lam2, gain = 0.5, 1e-6, 0.05
        W = np.diag([1, 1, 1, w_o, w_o, w_o])
        Jw = W @ J
        e = W @ np.concatenate([err, pin.log3(R_des @ R.T)])
        p = gain * (rest - q)
        expected = q + p + Jw.T @ np.linalg.solve(Jw @ Jw.T + lam2 * np.eye(6), e - Jw @ p)
        lo, hi = q - 10, q + 10
        got = dls_update(J, *err, R_des, R, q, rest, lo, hi, w_o, lam2, gain)
        assert np.abs(got - expected).max() < 1e-9
        # Limits clip.
        clipped = dls_update(J, *err, R_des, R, q, rest, q - 1e-9, q + 1e-9, w_o, lam2, gain)
        assert np.all(np.abs(clipped - q) <= 1e-9 + 1e-15)
