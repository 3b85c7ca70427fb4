"""The robot twin on every terrain: compiles, steps stably, collides as a 0.1 m wheel should."""
from __future__ import annotations

import xml.etree.ElementTree as ET

import mujoco
import numpy as np
import pytest

from ascento_core.robot import load_robot
from ascento_core.terrain import CURRICULUM_NUM_LEVELS, KINDS, make_terrain, terrain_for_level
from ascento_core.twin import build_twin, build_twin_spec, terrain_geom_names

ROBOT = load_robot()
WHEEL_RADIUS_M = 0.1
DURATION_S = 1.0


def motors_in_damping(model: mujoco.MjModel) -> None:
    """Every actuator becomes tau = -damping_kd * qvel (the robot's no-command state)."""
    model.actuator_gainprm[:, 0] = 0.0
    model.actuator_biasprm[:, :] = 0.0
    model.actuator_biasprm[:, 2] = -ROBOT.damping_kd


def spawn_on(model: mujoco.MjModel, terrain) -> mujoco.MjData:
    """Default pose at the terrain's spawn point, lifted above the highest ground nearby."""
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("home").id)
    x, y = terrain.info["spawn_xy_m"]
    ring = np.linspace(0.0, 2 * np.pi, 16, endpoint=False)
    ground = terrain.height_at(np.r_[x, x + 0.25 * np.cos(ring)], np.r_[y, y + 0.25 * np.sin(ring)])
    data.qpos[:3] = (x, y, ground.max() + ROBOT.default_base_height_m + 0.005)
    return data


# Every kind at its defaults, and the hardest curriculum cells.
STABILITY_CASES = [(kind, None) for kind in KINDS] + [
    ("stairs", 5), ("stairs", 11), ("slope", 11), ("obstacles", 11), ("pyramid", 11),
    ("rough_pyramid", 11)]


@pytest.mark.parametrize("kind, level", STABILITY_CASES)
def test_twin_on_terrain_steps_stably_in_damping(kind, level):
    terrain = (make_terrain(kind, seed=3) if level is None
               else terrain_for_level(kind, level, CURRICULUM_NUM_LEVELS, seed=3))
    kind = f"{terrain.kind} {terrain.params}"
    model = build_twin(terrain)
    motors_in_damping(model)
    data = spawn_on(model, terrain)
    terrain_geoms = {model.geom(n).id for n in terrain_geom_names(model)}
    touched_terrain = False
    for _ in range(int(DURATION_S / model.opt.timestep)):
        mujoco.mj_step(model, data)
        contacts = data.contact[:data.ncon]
        # No tunnelling into the terrain: penetration stays at the solver's millimetres.
        assert np.all(contacts.dist > -0.02), f"{kind}: penetration {contacts.dist.min():.3f} m"
        touched_terrain |= bool(np.isin(contacts.geom, list(terrain_geoms)).any())
    assert np.all(np.isfinite(data.qpos)) and np.all(np.isfinite(data.qvel))
    assert np.abs(data.qvel).max() < 50.0
    assert not any(w.number for w in data.warning), f"{kind}: MuJoCo warnings"
    assert touched_terrain
    # The collapsed robot lies on the terrain, not below it.
    base_z = data.qpos[2]
    assert base_z > terrain.height_at(data.qpos[0], data.qpos[1]) + 0.05


@pytest.mark.parametrize("kind", ["rough_pyramid", "slope", "obstacles"])
def test_contact_surface_is_height_at(kind):
    # What MuJoCo collides with, not only what its rays see: small spheres dropped at random
    # points first touch the terrain at height_at of the contact point.
    terrain = make_terrain(kind, seed=5, **({"noise_m": 0.05} if kind == "rough_pyramid" else {}))
    spec = build_twin_spec(terrain)
    rng = np.random.default_rng(2)
    drops = rng.uniform(-3.5, 3.5, (24, 2))
    for i, (x, y) in enumerate(drops):
        body = spec.worldbody.add_body(name=f"probe_{i}",
                                       pos=[x, y, float(terrain.height_at(x, y)) + 0.05])
        body.add_freejoint()
        body.add_geom(name=f"probe_{i}", type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[0.002],
                      mass=0.01)  # robot class: collides with the terrain, not with probes
    model = spec.compile()
    data = mujoco.MjData(model)
    probes = {model.geom(f"probe_{i}").id: i for i in range(len(drops))}
    first_touch = {}
    for _ in range(200):
        mujoco.mj_step(model, data)
        for contact in data.contact[:data.ncon]:
            probe = probes.get(int(contact.geom2), probes.get(int(contact.geom1)))
            if probe is not None and probe not in first_touch:
                first_touch[probe] = contact.pos.copy()
        if len(first_touch) == len(drops):
            break
    assert len(first_touch) == len(drops)
    points = np.array(list(first_touch.values()))
    np.testing.assert_allclose(points[:, 2], terrain.height_at(points[:, 0], points[:, 1]),
                               atol=2e-3)


def test_twin_mass_and_default_base_height_match_robot_spec():
    root = ET.parse(ROBOT.model_path).getroot()
    geom_masses = sum(float(g.get("mass", 0.0)) for g in root.find("worldbody").iter("geom"))
    twin = build_twin(make_terrain("obstacles", seed=1))
    bare = mujoco.MjModel.from_xml_path(str(ROBOT.model_path))
    assert mujoco.mj_getTotalmass(twin) == pytest.approx(geom_masses)
    assert mujoco.mj_getTotalmass(twin) == pytest.approx(mujoco.mj_getTotalmass(bare))
    # Home pose on flat ground: base at the spec's default height, both wheels just touching.
    flat = build_twin(make_terrain("flat"))
    data = mujoco.MjData(flat)
    mujoco.mj_resetDataKeyframe(flat, data, flat.key("home").id)
    mujoco.mj_kinematics(flat, data)
    assert data.qpos[2] == pytest.approx(ROBOT.default_base_height_m)
    for side in ("left", "right"):
        assert flat.geom(f"{side}_wheel").size[0] == pytest.approx(WHEEL_RADIUS_M)
        centre_z = data.site(f"{side}_wheel_center").xpos[2]
        assert centre_z - WHEEL_RADIUS_M == pytest.approx(0.0, abs=1e-3)


def test_friction_override_is_the_contact_friction():
    terrain = make_terrain("flat")
    for friction in (0.3, 1.2):  # below and above the robot's own geom friction
        model = build_twin(terrain, friction=friction)
        data = mujoco.MjData(model)
        mujoco.mj_resetDataKeyframe(model, data, model.key("home").id)
        data.qpos[2] -= 0.002  # wheels pressed into the ground: contacts exist
        mujoco.mj_forward(model, data)
        assert data.ncon >= 2
        np.testing.assert_allclose(data.contact.friction[:data.ncon, 0], friction)


def _wheel_rig(step_height_m: float, wheel_speed_rad_s: float):
    """The twin on a step with its base on x/z slides: the legs hold the home pose, no tipping.

    Isolates the wheel-step contact from balancing: the wheels drive forward from 0.3 m before
    the riser at walking speed, starting from rest.
    """
    terrain = make_terrain("step", height_m=step_height_m, step_x_m=0.0)
    spec = build_twin_spec(terrain)
    base = spec.body("base")
    for joint in list(base.joints):
        spec.delete(joint)
    for key in list(spec.keys):
        spec.delete(key)
    base.add_joint(name="rig_x", type=mujoco.mjtJoint.mjJNT_SLIDE, axis=[1, 0, 0])
    base.add_joint(name="rig_z", type=mujoco.mjtJoint.mjJNT_SLIDE, axis=[0, 0, 1])
    model = spec.compile()
    data = mujoco.MjData(model)
    data.joint("rig_x").qpos = -0.3 + WHEEL_RADIUS_M  # wheel front 0.3 m before the riser
    for name, angle in zip(ROBOT.joint_names, ROBOT.default_position_rad):
        data.joint(name).qpos = angle
    target = ROBOT.default_position_rad.copy()
    target[~ROBOT.is_position_joint] = wheel_speed_rad_s
    data.ctrl[:] = target
    return model, data, terrain


def _drive(model, data, duration_s):
    wheel = model.geom("left_wheel").id
    step = model.geom("terrain_box_0").id
    normals, points, centre_z = [], [], []
    for _ in range(int(duration_s / model.opt.timestep)):
        mujoco.mj_step(model, data)
        for contact in data.contact[:data.ncon]:
            if {contact.geom1, contact.geom2} == {wheel, step}:
                normals.append(contact.frame[:3].copy())
                points.append(contact.pos.copy())
        centre_z.append(data.site("left_wheel_center").xpos[2])
    return np.array(normals), np.array(points), np.array(centre_z)


def test_wheel_driven_against_14cm_step_hits_the_face_and_does_not_roll_up():
    model, data, terrain = _wheel_rig(0.14, wheel_speed_rad_s=10.0)  # 1 m/s
    normals, points, centre_z = _drive(model, data, 2.0)
    assert len(normals) > 100, "the wheel never reached the riser"
    # Contact on the vertical face, below the top edge, pushing horizontally.
    assert np.abs(normals[:, 2]).max() < 0.05
    assert points[:, 2].max() < terrain.info["top_height_m"] - 0.02
    np.testing.assert_allclose(points[:, 0], terrain.info["step_x_m"], atol=2e-3)
    # The wheel stays on the ground in front of the riser: the edge is above its axle.
    wheel_x = data.site("left_wheel_center").xpos[0]
    assert wheel_x < terrain.info["step_x_m"] - WHEEL_RADIUS_M + 0.01
    assert centre_z[-1] == pytest.approx(WHEEL_RADIUS_M, abs=0.01)
    assert centre_z.max() < WHEEL_RADIUS_M + 0.06


def test_wheel_meets_a_low_step_on_its_edge_below_the_axle():
    # Contrast: a 5 cm edge lies below the axle, so the first touch pushes the wheel up and back
    # along its radius (normal tilted by asin((r - h) / r) = 30 deg below horizontal).
    model, data, _ = _wheel_rig(0.05, wheel_speed_rad_s=10.0)
    normals, points, _ = _drive(model, data, 0.6)
    assert len(normals) > 0
    assert abs(normals[0, 2]) == pytest.approx(0.5, abs=0.05)
    assert points[0, 2] == pytest.approx(0.05, abs=2e-3)
