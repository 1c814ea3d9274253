"""The pybullet robot on a real world: skills with real contacts, predicates, safety."""

import re
import threading
import time

import numpy as np

import pytest

from mindeye_kit.protocols import Robot
from mindeye_kit.types import PlanStep


def step(skill, **args):
    return PlanStep(skill, args)


def test_is_a_robot_with_the_standard_skills(robot):
    assert isinstance(robot, Robot)
    names = {s.name for s in robot.skills()}
    assert {"locate", "grasp", "place", "move_to", "pour", "toggle", "water", "open_gripper",
            "close_gripper", "go_home"} <= names


def test_grasp_and_place_cup_into_bowl(robot):
    world = robot.world
    robot.reset(0)
    world.setup([("cup", (0.5, 0.12), 0.3), ("bowl", (0.45, -0.15), 0.0)],
                family="put_into", targets=("cup", "bowl"))
    assert world.task_done()[0] is False
    grasped = robot.execute(step("grasp", object="cup"))
    assert grasped.ok, grasped.reason
    assert world.in_gripper(world.find("cup")) and world.position("cup")[2] > 0.1
    placed = robot.execute(step("place", object="cup", target="bowl"))
    assert placed.ok, placed.reason
    ok, reason = world.task_done()
    assert ok, reason


def test_fetch_to_handover(robot):
    world = robot.world
    robot.reset(0)
    world.setup([("apple", (0.45, -0.1), 0.0)], family="fetch", targets=("apple",))
    assert robot.execute(step("grasp", object="the apple")).ok
    assert robot.execute(step("move_to", location="handover")).ok
    ok, reason = world.task_done()
    assert ok, reason


def test_pour_from_kettle_into_cup(robot):
    world = robot.world
    robot.reset(0)
    world.setup([("kettle", (0.5, -0.12), 0.2), ("cup", (0.5, 0.15), 0.0)],
                family="pour", targets=("kettle", "cup"))
    result = robot.execute(step("pour", source="kettle", target="cup"))
    assert result.ok, result.reason
    ok, reason = world.task_done()
    assert ok, reason


def test_reference_pour_plans_succeed_on_random_tables():
    """Issue #8: the bottle slipped out of the gripper, or never got its spout over the
    target, in about two of three pours. Bottles and kettles, 1-5 objects, seeded tables."""
    from mindeye_pybullet.robot import PybulletRobot

    robot = PybulletRobot(seed=0)  # its own world: the other tests' moves change nothing here
    try:
        outcomes = []
        for seed in range(6):
            scenario = robot.reset(seed, family="pour")
            for plan_step in robot.reference_plan(scenario):
                result = robot.execute(plan_step)
                if not result.ok:
                    break
            ok, reason = robot.world.task_done()
            outcomes.append((seed, scenario.targets, ok, reason if ok else result.reason + "; "
                             + reason))
        assert sum(1 for o in outcomes if o[1][0] == "bottle") >= 4  # mostly bottles
        assert all(ok for _, _, ok, _ in outcomes), [o for o in outcomes if not o[2]]
    finally:
        robot.close()


def test_a_grasp_while_holding_another_object_puts_that_one_back_first(robot):
    # a wrong intention left the watering can in the hand; the next attempt fetches the apple
    world = robot.world
    robot.reset(0)
    world.setup([("watering can", (0.46, -0.01), 0.0), ("apple", (0.47, -0.2), 0.0)],
                family="fetch", targets=("apple",))
    assert robot.execute(step("grasp", object="watering can")).ok
    result = robot.execute(step("place", object="apple", target="handover"))
    assert result.ok, result.reason
    assert world.task_done()[0], world.task_done()[1]
    can = world.find("watering can")
    assert not world.in_gripper(can) and world.tilt_deg(can) < 10
    assert world.position("watering can")[2] < 0.01  # standing on the table again


def test_water_and_toggle(robot):
    world = robot.world
    robot.reset(0)
    world.setup([("watering can", (0.45, -0.15), 0.0), ("potted plant", (0.55, 0.15), 0.0),
                 ("light switch", (0.4, 0.3), 0.0)],
                family="water", targets=("watering can", "potted plant"))
    result = robot.execute(step("water", plant="plant"))
    assert result.ok, result.reason
    assert world.task_done()[0], world.task_done()[1]
    assert world.find("watering can").start[0] == pytest.approx(world.position("watering can")[0],
                                                                abs=0.05)
    world.scenario = type(world.scenario)(0, "toggle", world.scenario.objects, ("light switch",), "")
    assert not world.task_done()[0]
    result = robot.execute(step("toggle", object="switch"))
    assert result.ok, result.reason
    assert world.task_done()[0]


def test_locate_reads_the_robot_camera(robot):
    robot.reset(0)
    robot.world.setup([("banana", (0.55, 0.1), 0.0)], family="fetch", targets=("banana",))
    result = robot.execute(step("locate", object="banana"))
    assert result.ok, result.reason
    x, y, z = (float(v) for v in re.search(r"\(([-\d.]+), ([-\d.]+), ([-\d.]+)\)", result.reason).groups())
    assert abs(x - 0.55) < 0.02 and abs(y - 0.1) < 0.02 and 0.0 < z < 0.06
    robot.world.set_head(yaw_deg=90)  # the robot camera does not move with the user's head
    assert robot.execute(step("locate", object="banana")).ok
    robot.world.set_head()


def _motionless(robot, plan_step):
    before_steps = robot.world.steps
    before = robot.world.arm_joints()
    result = robot.execute(plan_step)
    assert robot.world.steps == before_steps
    assert abs(robot.world.arm_joints() - before).max() < 1e-9
    assert not result.ok
    return result.reason


def test_bad_input_fails_without_motion(robot):
    robot.reset(0)
    robot.world.setup([("cup", (0.5, 0.1), 0.0), ("bowl", (0.5, -0.15), 0.0)],
                      family="put_into", targets=("cup", "bowl"))
    assert "unknown object 'teapot'" in _motionless(robot, step("grasp", object="teapot"))
    assert "wrong arguments" in _motionless(robot, step("grasp", obj="cup"))
    assert "wrong arguments" in _motionless(robot, step("place", object="cup"))
    assert "unknown skill" in _motionless(robot, step("dance"))
    assert "cannot be grasped" in _motionless(robot, step("grasp", object="bowl"))
    assert "no spout" in _motionless(robot, step("pour", source="cup", target="bowl"))


def test_target_outside_workspace_is_refused_before_motion(robot):
    robot.reset(0)
    robot.world.setup([("apple", (0.83, 0.0), 0.0), ("cup", (0.3, 0.55), 0.0)],
                      family="fetch", targets=("apple",))
    assert "outside the workspace" in _motionless(robot, step("grasp", object="apple"))
    assert "outside the workspace" in _motionless(robot, step("move_to", location="cup"))
    robot.world.setup([("apple", (0.74, 0.4), 0.0)], family="fetch", targets=("apple",))
    assert "beyond the arm's reach" in _motionless(robot, step("grasp", object="apple"))


def test_reset_for_a_new_trial_clears_the_stop(robot):
    robot.stop()
    assert "emergency stop" in robot.execute(step("go_home")).reason
    robot.reset(1, family="toggle", n_objects=2)
    assert robot.execute(step("go_home")).ok


def test_stop_halts_within_a_control_step_and_latches(robot):
    robot.reset(0)
    world = robot.world
    world.setup([("cup", (0.5, 0.12), 0.0)], family="fetch", targets=("cup",))
    results = []
    started = world.steps
    worker = threading.Thread(target=lambda: results.append(robot.execute(step("grasp", object="cup"))))
    worker.start()
    while world.steps < started + 60:
        time.sleep(0.005)
    robot.stop()
    at_stop = world.steps
    worker.join(5)
    assert results and not results[0].ok and "stopped" in results[0].reason
    assert world.steps - at_stop <= 1
    refused = robot.execute(step("go_home"))
    assert not refused.ok and "emergency stop" in refused.reason
    robot.resume()
    assert robot.execute(step("go_home")).ok


def test_second_plan_while_one_runs_is_refused(robot):
    robot.reset(0)
    robot.world.setup([("cup", (0.5, 0.12), 0.0)], family="fetch", targets=("cup",))
    results = []
    worker = threading.Thread(target=lambda: results.extend(robot.run_plan(
        [step("grasp", object="cup"), step("move_to", location="handover")])))
    worker.start()
    while not robot._step_lock.locked():
        time.sleep(0.002)
    second = robot.run_plan([step("go_home")])
    alone = robot.execute(step("open_gripper"))
    worker.join(20)
    assert not second[0].ok and "busy" in second[0].reason
    assert not alone.ok and "busy" in alone.reason
    assert [r.ok for r in results] == [True, True]


def test_skill_timeout_halts_the_arm():
    """The timeout counts simulated seconds: 0.05 s is 12 physics steps of 1/240 s, whatever
    the machine's load (on wall time a loaded machine timed out a pour the arm would finish)."""
    from mindeye_pybullet.robot import PybulletRobot

    slow = PybulletRobot(skill_timeout_s=0.05)
    try:
        slow.world.setup([("cup", (0.5, 0.12), 0.0)], family="fetch", targets=("cup",))
        before = slow.world.steps
        result = slow.execute(step("grasp", object="cup"))
        assert not result.ok and "timed out" in result.reason
        assert 12 <= slow.world.steps - before <= 13
    finally:
        slow.close()


def test_unsafe_speed_limit_is_refused_as_an_option():
    from mindeye_pybullet.robot import PybulletRobot

    with pytest.raises(Exception, match="max_tcp_speed"):
        PybulletRobot.Options(max_tcp_speed=5.0)


def test_speed_limits_hold_during_a_skill():
    """Joint and hand speeds, measured in the physics every step, stay under the limits, and
    come near them (a limit the arm never approaches tests nothing). Timed by its mean speed,
    a straight-line move's smooth start and stop peaked at 1.5 times it: the hand reached
    0.32 m/s under a 0.2 m/s limit."""
    from mindeye_pybullet.motion import EE_LINK
    from mindeye_pybullet.robot import PybulletRobot

    slow = PybulletRobot(max_joint_speed=0.8, max_tcp_speed=0.2)
    world = slow.world
    peak = {"joint": 0.0, "hand": 0.0}
    original = world.step

    def watched_step():
        original()
        velocities = [world.p.getJointState(world.panda, j)[1] for j in range(7)]
        peak["joint"] = max(peak["joint"], max(abs(v) for v in velocities))
        hand = world.p.getLinkState(world.panda, EE_LINK, computeLinkVelocity=1)[6]
        peak["hand"] = max(peak["hand"], float(np.linalg.norm(hand)))

    world.step = watched_step
    try:
        world.setup([("apple", (0.5, 0.2), 0.0)], family="fetch", targets=("apple",))
        assert slow.execute(step("grasp", object="apple")).ok
        assert slow.execute(step("move_to", location="handover")).ok
        assert 0.05 < peak["joint"] <= 0.8 * 1.05
        assert 0.15 < peak["hand"] <= 0.2, peak
    finally:
        slow.close()


def test_ego_camera_renders_while_the_arm_moves(robot):
    """A render from another thread in the middle of a skill (the TUI and the sim-user do this)
    works and the skill still succeeds. The skill thread pauses at one physics step until the
    frame is rendered, so the render really happens mid-motion, whatever the machine's speed."""
    robot.reset(0)
    world = robot.world
    world.setup([("cup", (0.5, 0.12), 0.0)], family="fetch", targets=("cup",))
    mid_motion, rendered = threading.Event(), threading.Event()
    real_step, steps = world.step, []

    def step_and_wait():
        real_step()
        steps.append(1)
        if len(steps) == 50:
            mid_motion.set()
            assert rendered.wait(60), "the render did not finish"

    world.step = step_and_wait
    results = []
    worker = threading.Thread(target=lambda: results.append(robot.execute(step("grasp", object="cup"))))
    try:
        worker.start()
        assert mid_motion.wait(60), "the grasp never reached its 50th physics step"
        before = world.arm_joints()
        frame = world.ego_frame(1)
        rendered.set()
        assert frame.image.shape == (1080, 1088, 3)
        assert any(label == "cup" for _, label, _ in frame.truth["boxes"])
        worker.join(60)
    finally:
        rendered.set()
        del world.step
    assert results and results[0].ok, results
    assert len(steps) > 50 and np.max(np.abs(world.arm_joints() - before)) > 0.01  # it moved on


def test_plugin_import_stays_light():
    import subprocess
    import sys

    code = ("import sys, mindeye_pybullet; from mindeye_kit.plugins import PluginHost; "
            "PluginHost().names('robot'); assert 'pybullet' not in sys.modules, 'pybullet imported'")
    subprocess.run([sys.executable, "-c", code], check=True)


@pytest.fixture(scope="module")
def narrow():
    """The workspace of the issue: x 0.2..0.45 m and 0.6 m of reach."""
    from mindeye_pybullet.robot import PybulletRobot

    r = PybulletRobot(workspace={"x": (0.2, 0.45), "max_reach": 0.6})
    yield r
    r.close()


def test_named_locations_are_checked_against_the_workspace(narrow):
    narrow.reset(0)
    narrow.world.setup([("cup", (0.35, 0.1), 0.0)], family="fetch", targets=("cup",))
    assert "outside the workspace" in _motionless(narrow, step("move_to", location="handover"))
    assert "outside the workspace" in _motionless(narrow, step("move_to", location=" Handover"))


@pytest.mark.parametrize("where, axis, limits", [
    ((0.15, 0.0), "x", "0.20..0.45"), ((0.3, -0.5), "y", "-0.45..0.45")])
def test_the_low_faces_of_the_box_refuse_before_motion(narrow, where, axis, limits):
    narrow.reset(0)
    narrow.world.setup([("cup", where, 0.0)], family="fetch", targets=("cup",))
    reason = _motionless(narrow, step("grasp", object="cup"))
    assert re.fullmatch(rf"grasp: the cup at \([-0-9., ]+\) m is outside the workspace "
                        rf"\({axis} must be within {re.escape(limits)} m\); refused before any "
                        r"motion", reason), reason


def test_every_spelling_of_an_object_outside_is_refused(narrow):
    narrow.reset(0)
    narrow.world.setup([("cup", (0.55, 0.1), 0.0)], family="fetch", targets=("cup",))
    for name in ("cup", "the cup", "Cup", "cup ", "THE  CUP"):
        assert "outside the workspace" in _motionless(narrow, step("grasp", object=name)), name
    assert "unknown object 'teacup'" in _motionless(narrow, step("grasp", object="teacup"))


def test_a_computed_pose_outside_halts_before_the_arm_goes_there():
    """The cup stands inside, but the lift after the grasp would leave the box (z <= 0.2):
    the arm stops at the grasp instead of lifting out of the workspace."""
    from mindeye_pybullet.robot import PybulletRobot

    low = PybulletRobot(workspace={"z": (-0.01, 0.2)})
    try:
        low.world.setup([("cup", (0.5, 0.1), 0.0)], family="fetch", targets=("cup",))
        result = low.execute(step("grasp", object="cup"))
        assert not result.ok and "hand's next point" in result.reason
        assert "outside the workspace" in result.reason
        assert low.world.position("cup")[2] < 0.02  # never lifted
    finally:
        low.close()



def _pour_kettle_into_cup(robot):
    """A trial: where the kettle and the water ended after pouring into the cup."""
    robot.reset(0)
    robot.world.setup([("kettle", (0.5, -0.12), 0.2), ("cup", (0.5, 0.15), 0.0)],
                      family="pour", targets=("kettle", "cup"))
    poured = robot.execute(step("pour", source="kettle", target="cup"))
    assert poured.ok, poured.reason
    world = robot.world
    kettle = np.concatenate(world.pose("kettle"))
    water = [world.p.getBasePositionAndOrientation(body)[0]
             for body in world.monitors.particles.get("kettle", [])]
    return kettle, np.array(water), world.arm_joints()


@pytest.mark.slow
def test_a_trial_comes_out_the_same_whatever_ran_before_it_in_the_world():
    """An evaluation worker runs many trials in one world (`eval system --workers`): each must
    come out exactly as it does in a fresh world, or one worker's pour succeeds where
    another's fails and two runs of the same seed disagree."""
    from mindeye_pybullet.robot import PybulletRobot

    fresh = PybulletRobot(seed=0)
    try:
        alone = _pour_kettle_into_cup(fresh)
    finally:
        fresh.close()
    used = PybulletRobot(seed=0)
    try:
        used.reset(0)
        used.world.setup([("apple", (0.45, -0.1), 0.0)], family="fetch", targets=("apple",))
        assert used.execute(step("grasp", object="the apple")).ok
        for _ in range(5):  # a trial of any length: not a whole number of monitor periods
            used.world.step()
        after_another = _pour_kettle_into_cup(used)
    finally:
        used.close()
    assert len(alone[1]) > 0, "the pour must have poured water"
    for what, a, b in zip(("kettle", "water", "arm"), alone, after_another):
        assert a.shape == b.shape and np.array_equal(a, b), f"the {what} differs: {a} != {b}"
