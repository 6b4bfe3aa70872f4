"""Contacts: off where only the arm's own links could touch (under a guard), on where anything
else can be touched; a trial the guard cannot clear is simulated again with contacts on."""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np
import pytest

from fittsbench.config.scenario import RobotSpec, Scenario, parse_scenario
from fittsbench.runner.executor import expand_trials, trial_rng
from fittsbench.sim.kernels import contact_clear
from fittsbench.sim.robot import (
    Robot,
    arm_bodies,
    build_robot,
    collision_pairs,
    only_self_contacts,
)
from fittsbench.sim.trial import TrialEnvironment, TrialResult, run_trial
from tests.conftest import small_scenario_dict

CONTACT_OFF = int(mujoco.mjtDisableBit.mjDSBL_CONTACT)


def _same(a: TrialResult, b: TrialResult) -> bool:
    return (
        a.status == b.status
        and a.steps == b.steps
        and a.reaches == b.reaches
        and all(np.array_equal(a.trajectory[c], b.trajectory[c]) for c in a.trajectory)
    )


def _contacts_on(robot: Robot) -> Robot:
    """The same compiled arm with contacts simulated (what the model did before)."""
    robot.guard = None
    robot.model.opt.disableflags &= ~CONTACT_OFF
    robot.contacts = "on"
    return robot


def test_the_fr3_alone_runs_with_contacts_off_and_a_guard_over_its_own_links() -> None:
    robot = build_robot(RobotSpec())
    model = robot.model
    assert robot.contacts == "guarded"
    assert model.opt.disableflags & CONTACT_OFF
    assert robot.guard is not None and robot.guard.pairs
    arm = arm_bodies(model, int(model.site_bodyid[robot.tcp_site_id]))
    pairs = collision_pairs(model)
    assert pairs == robot.guard.pairs
    assert all(model.geom_bodyid[g] in arm for pair in pairs for g in pair)
    # MuJoCo's own filters: no pair within one body, of parent and child, or excluded.
    for g1, g2 in pairs:
        b1, b2 = model.geom_bodyid[g1], model.geom_bodyid[g2]
        assert b1 != b2 and model.body_parentid[b1] != b2 and model.body_parentid[b2] != b1


def test_the_guards_lever_bound_holds_for_every_pair() -> None:
    """A pair's distance changes by at most ``W[p] . |q - q_c|`` between two postures
    (MuJoCo's own distances, postures spread far around each reference); and where the
    compiled test clears a posture, every distance there is above its threshold."""
    robot = build_robot(RobotSpec())
    guard = robot.guard
    assert guard is not None
    model = guard.model
    data = mujoco.MjData(model)
    fromto = np.zeros(6)

    def distances(q: np.ndarray) -> np.ndarray:
        data.qpos[:] = q
        mujoco.mj_kinematics(model, data)
        return np.array(
            [mujoco.mj_geomDistance(model, data, g1, g2, 10.0, fromto) for g1, g2 in guard.pairs]
        )

    rng = np.random.default_rng(1)
    tight = 0.0
    cleared = refused = 0
    for _ in range(20):
        q_c = rng.uniform(robot.q_lower, robot.q_upper)
        d_c = distances(q_c)
        guard.reset()
        guard.recenter(q_c)
        assert np.all(guard.slack <= d_c - guard.threshold + 1e-12)  # a lower bound at q_c
        for k in range(15):
            q = q_c + rng.normal(0.0, (0.005, 0.02, 0.1)[k % 3], robot.nq)
            d = distances(q)
            change = guard.weights @ np.abs(q - q_c)
            assert np.all(np.abs(d - d_c) <= change + 1e-9)
            tight = max(tight, float(np.max(np.abs(d - d_c) / np.maximum(change, 1e-12))))
            if contact_clear(q, guard.q_c, guard.weights, guard.slack):
                cleared += 1
                assert np.all(d > guard.threshold)
            else:
                refused += 1
    # The bound used, not vacuous: the largest change is over half its bound (0.57 here).
    assert tight > 0.4 and cleared > 50 and refused > 50


def _obstacle_scenario(tmp_path: Path) -> Scenario:
    """The FR3 with a 1 cm sphere in the ring's middle, 6 cm above the ring plane's centre:
    the hand brushes it as the operator crosses the ring."""
    base = parse_scenario(small_scenario_dict())
    xml = build_robot(base.robot, base.resolve(".")).xml
    origin = TrialEnvironment(base).rings[0].origin
    sphere = (
        f'<geom name="obstacle" type="sphere" size="0.01" '
        f'pos="{origin[0]} {origin[1]} {origin[2] + 0.06}"/>'
    )
    (tmp_path / "arm.xml").write_text(xml.replace("<worldbody>", f"<worldbody>{sphere}", 1))
    return parse_scenario(small_scenario_dict(robot={"model": "arm.xml"}), base_dir=tmp_path)


def test_a_model_with_an_obstacle_keeps_its_contacts_and_the_arm_touches_it(
    tmp_path: Path,
) -> None:
    sc = _obstacle_scenario(tmp_path)
    robot = build_robot(sc.robot, tmp_path)
    assert robot.contacts == "on" and robot.guard is None
    assert not robot.model.opt.disableflags & CONTACT_OFF
    env = TrialEnvironment(sc, robot=robot)
    spec = expand_trials(sc)[0]
    touched = run_trial(env, spec, trial_rng(sc, spec))
    assert touched.status.value == "ok"
    # The same trial with contacts off goes through the sphere: another trajectory (an
    # environment's trial loop is made of its model as it stands: a new one after the change).
    robot.model.opt.disableflags |= CONTACT_OFF
    through = run_trial(TrialEnvironment(sc, robot=robot), spec, trial_rng(sc, spec))
    assert not _same(touched, through)


def test_the_guard_catches_a_contact_and_the_trial_is_simulated_with_contacts_on(
    tmp_path: Path,
) -> None:
    """With contacts forced off on the obstacle's model, the guard (whose pairs include the
    sphere) finds the hand too close and the trial is simulated again with contacts on: the
    result is the contacts-on result, byte for byte, and says so."""
    sc = _obstacle_scenario(tmp_path)
    spec = expand_trials(sc)[0]
    reference = _contacts_on(build_robot(sc.robot, tmp_path))
    expected = run_trial(TrialEnvironment(sc, robot=reference), spec, trial_rng(sc, spec))
    robot = build_robot(sc.robot, tmp_path)
    robot.disable_contacts()
    assert robot.contacts == "guarded" and robot.model.opt.disableflags & CONTACT_OFF
    got = run_trial(TrialEnvironment(sc, robot=robot), spec, trial_rng(sc, spec))
    assert "simulated again with contacts on" in got.info.get("contacts", "")
    assert _same(got, expected)
    assert robot.model.opt.disableflags & CONTACT_OFF  # off again for the next trial


@pytest.mark.parametrize("index", [0, 3])
def test_guarded_trials_of_the_bare_arm_equal_contacts_on_byte_for_byte(index: int) -> None:
    sc = parse_scenario(small_scenario_dict(autonomy={"levels": [0.0, 0.8]}))
    spec = expand_trials(sc)[index % len(expand_trials(sc))]
    guarded = TrialEnvironment(sc, robot=build_robot(sc.robot, sc.resolve(".")))
    got = run_trial(guarded, spec, trial_rng(sc, spec))
    assert "contacts" not in got.info
    reference = TrialEnvironment(sc, robot=_contacts_on(build_robot(sc.robot, sc.resolve("."))))
    assert _same(got, run_trial(reference, spec, trial_rng(sc, spec)))


def _chain(floor: str = "", exclude: str = "", joint: str = "hinge") -> mujoco.MjModel:
    """Three spheres on a chain of joints (the middle one of type ``joint``), a tcp site at
    the end, and optionally a floor geom and a contact element."""
    return mujoco.MjModel.from_xml_string(f"""
    <mujoco>
      <worldbody>
        {floor}
        <body name="a" pos="0 0 0.5"><joint type="hinge"/><geom type="sphere" size="0.05"/>
          <body name="b" pos="0.2 0 0"><joint type="{joint}"/><geom type="sphere" size="0.05"/>
            <body name="c" pos="0.2 0 0"><joint type="hinge"/><geom type="sphere" size="0.05"/>
              <site name="tcp"/>
            </body>
          </body>
        </body>
      </worldbody>
      {exclude}
    </mujoco>""")


def test_collision_pairs_follow_mujocos_filters_on_a_small_chain() -> None:
    """A three-link chain with a floor: parent-child pairs are filtered, the floor is an
    obstacle for the moving links, and an excluded pair is left out."""
    model = _chain(
        floor='<geom name="floor" type="plane" size="1 1 0.1"/>',
        exclude='<contact><exclude body1="a" body2="c"/></contact>',
    )
    pairs = collision_pairs(model)
    names = {tuple(sorted(model.body(int(model.geom_bodyid[g])).name for g in p)) for p in pairs}
    assert names == {("a", "world"), ("b", "world"), ("c", "world")}
    assert arm_bodies(model, int(model.body("c").id)) == {1, 2, 3}
    assert not only_self_contacts(model, int(model.site("tcp").id))  # the floor: contacts on


def test_the_guard_computes_again_only_the_pairs_whose_bound_fails() -> None:
    """Each pair keeps its own reference posture: a move of the last joint alone makes only
    the pairs whose bound it breaks (computed here from the weights) be measured again, at
    MuJoCo's own distance there; every other pair keeps its reference and its slack."""
    robot = build_robot(RobotSpec())
    guard = robot.guard
    assert guard is not None
    n = len(guard.pairs)
    guard.reset()
    assert guard.recenter(robot.home_q)
    assert guard.distance_checks == n  # all pairs measured after a reset
    slack0, q_c0 = guard.slack.copy(), guard.q_c.copy()
    q = robot.home_q.copy()
    q[-1] += 0.5
    failing = slack0 - guard.weights @ np.abs(q - robot.home_q) <= 0.0
    assert 0 < failing.sum() < n and not np.any(failing & (guard.weights[:, -1] == 0.0))
    assert not contact_clear(q, guard.q_c, guard.weights, guard.slack)
    assert guard.clear(q)  # measured again: no contact possible there
    assert guard.distance_checks == n + failing.sum()
    assert np.array_equal(guard.q_c[~failing], q_c0[~failing])
    assert np.array_equal(guard.slack[~failing], slack0[~failing])
    assert np.all(guard.q_c[failing] == q)
    data = mujoco.MjData(guard.model)
    data.qpos[:] = q
    mujoco.mj_kinematics(guard.model, data)
    fromto = np.zeros(6)
    for p in np.flatnonzero(failing):
        g1, g2 = guard.pairs[p]
        d = mujoco.mj_geomDistance(guard.model, data, g1, g2, guard.FAR_M, fromto)
        assert guard.slack[p] == d - guard.threshold[p]
    assert contact_clear(q, guard.q_c, guard.weights, guard.slack)


@pytest.mark.parametrize("joint", ["hinge", "slide"])
def test_only_an_arm_of_hinges_runs_with_contacts_off(joint: str) -> None:
    """The guard's lever bound covers hinge joints: a chain whose links can only touch each
    other goes guarded with hinges, and keeps MuJoCo's contacts with a slide joint in it."""
    model = _chain(joint=joint)
    assert collision_pairs(model)  # a and c can touch
    assert only_self_contacts(model, int(model.site("tcp").id)) == (joint == "hinge")
