"""ascento_core.robot (xml parse, no MuJoCo) agrees with MuJoCo's compile of the same file."""
import mujoco
import numpy as np
import pytest

from ascento_core.paths import robot_model_path
from ascento_core.robot import RobotModelError, load_robot, parse_robot_model

JOINT_ORDER = ("left_hip", "left_knee", "right_hip", "right_knee", "left_wheel", "right_wheel")


@pytest.fixture(scope="module")
def compiled():
    return mujoco.MjModel.from_xml_path(str(robot_model_path()))


def test_joint_order_is_the_actuator_order(compiled):
    robot = load_robot()
    assert robot.joint_names == JOINT_ORDER
    names = tuple(mujoco.mj_id2name(compiled, mujoco.mjtObj.mjOBJ_ACTUATOR, i) for i in range(compiled.nu))
    assert names == JOINT_ORDER
    for i, name in enumerate(JOINT_ORDER):
        joint_id = compiled.actuator_trnid[i, 0]
        assert mujoco.mj_id2name(compiled, mujoco.mjtObj.mjOBJ_JOINT, joint_id) == name


def test_gains_limits_and_default_pose_match_mujoco(compiled):
    robot = load_robot()
    kp = compiled.actuator_gainprm[:, 0]
    # position actuator: gain kp, bias (0, -kp, -kv); velocity actuator: gain kv, bias (0, 0, -kv)
    for i, joint in enumerate(robot.joints):
        if joint.control == "position":
            assert kp[i] == pytest.approx(joint.kp)
            assert compiled.actuator_biasprm[i, 1] == pytest.approx(-joint.kp)
        else:
            assert joint.kp == 0.0
            assert kp[i] == pytest.approx(joint.kd)
        assert compiled.actuator_biasprm[i, 2] == pytest.approx(-joint.kd)
        assert compiled.actuator_forcerange[i, 1] == pytest.approx(joint.torque_limit_nm)
        joint_id = compiled.actuator_trnid[i, 0]
        if joint.range_rad is not None:
            assert tuple(compiled.jnt_range[joint_id]) == pytest.approx(joint.range_rad)
        key = compiled.key("home")
        assert key.qpos[compiled.jnt_qposadr[joint_id]] == pytest.approx(joint.default_position_rad)
    assert robot.default_base_height_m == pytest.approx(compiled.key("home").qpos[2])
    assert robot.physics_timestep_s == pytest.approx(compiled.opt.timestep)


def test_ascento_class_figures():
    """The issue's plausibility bounds for the twin (see docs/robot_model.md)."""
    model = mujoco.MjModel.from_xml_path(str(robot_model_path()))
    assert 10.0 <= model.body_mass.sum() <= 30.0
    wheel = model.geom("left_wheel")
    assert wheel.size[0] == pytest.approx(0.1)
    robot = load_robot()
    assert all(j.torque_limit_nm == 40.0 for j in robot.joints if j.control == "position")
    assert all(j.torque_limit_nm == 10.0 for j in robot.joints if j.control == "velocity")
    lo, hi = robot.height_command_range_m
    assert 0.2 < lo < robot.default_base_height_m < hi < 0.6


def test_home_pose_puts_wheels_on_the_ground_under_the_hips():
    model = mujoco.MjModel.from_xml_path(str(robot_model_path()))
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("home").id)
    mujoco.mj_forward(model, data)
    radius = model.geom("left_wheel").size[0]
    for side in ("left", "right"):
        centre = data.site(f"{side}_wheel_center").xpos
        assert centre[2] - radius == pytest.approx(0.0, abs=2e-3)
        hip = data.body(f"{side}_thigh").xpos
        assert centre[0] == pytest.approx(hip[0], abs=1e-6)


def test_bad_model_fails_naming_what(tmp_path):
    text = robot_model_path().read_text()
    broken = tmp_path / "broken.xml"
    broken.write_text(text.replace('<key name="home"', '<key name="other"'))
    with pytest.raises(RobotModelError, match="keyframe 'home'"):
        parse_robot_model(broken)
    broken.write_text(text.replace('name="motor_speed_limit_rad_s" data="20 20 20 20 30 30"',
                                   'name="motor_speed_limit_rad_s" data="20 20"'))
    with pytest.raises(RobotModelError, match="motor_speed_limit_rad_s"):
        parse_robot_model(broken)
    broken.write_text(text.replace('<position name="left_hip" joint="left_hip"',
                                   '<position name="left_hip" joint="left_knee"'))
    with pytest.raises(RobotModelError, match="left_hip"):
        parse_robot_model(broken)


def test_arrays_follow_joint_order():
    robot = load_robot()
    np.testing.assert_array_equal(robot.is_position_joint, [True] * 4 + [False] * 2)
    assert robot.position_joint_names == JOINT_ORDER[:4]
    assert robot.index("right_wheel") == 5
    with pytest.raises(RobotModelError, match="unknown joint 'elbow'"):
        robot.index("elbow")
