"""Batched physics behind one interface: the task never touches MuJoCo directly.

``PhysicsBackend`` is what a GPU backend (MuJoCo Warp, MJX) implements later: reset envs to
states, set controls, step N substeps, read batched qpos/qvel/sensors. ``MujocoRolloutBackend``
runs the C engine on CPU threads through ``mujoco.rollout``: one small MjModel per env (a copy of
its curriculum tile's model, so that friction, mass and motor strength are randomized per env),
all models padded to the same size signature so that one rollout call steps the whole batch.
"""
from __future__ import annotations

import abc
import copy
import time
from dataclasses import dataclass

import mujoco
import numpy as np
from mujoco import rollout

from ascento_core.terrain import Terrain
from ascento_core.twin import build_twin_spec

STATE_SPEC = mujoco.mjtState.mjSTATE_FULLPHYSICS
# Every tile model is padded to this many terrain boxes (the obstacle kind uses up to 40).
DEFAULT_PADDED_BOXES = 40


@dataclass(frozen=True)
class SensorLayout:
    """Slices of sensordata added for training (the robot's own sensors come first)."""

    gyro: slice
    quat: slice
    wheel_force: slice  # (left xyz, right xyz) net contact force on each wheel, world frame, N
    body_contacts: slice  # contacts found on base, left thigh, right thigh
    actuator_force: slice  # (6,) Nm, actuator order


class PhysicsBackend(abc.ABC):
    """Batched rigid-body simulation of ``num_envs`` robots, each on its own terrain tile."""

    num_envs: int
    nq: int
    nv: int
    nu: int

    @abc.abstractmethod
    def set_env_model(self, env_ids: np.ndarray, tile_index: int) -> None:
        """Move envs onto a tile (a curriculum cell); resets their randomized parameters."""

    @abc.abstractmethod
    def randomize(self, env_ids: np.ndarray, friction: np.ndarray, added_base_mass_kg: np.ndarray,
                  motor_strength: np.ndarray, pd_gain_scale: np.ndarray) -> None:
        """Per-env physical parameters (each (len(env_ids),))."""

    @abc.abstractmethod
    def set_state(self, env_ids: np.ndarray, qpos: np.ndarray, qvel: np.ndarray) -> None:
        """Reset envs to these states (act and warm start cleared)."""

    @abc.abstractmethod
    def step(self, ctrl: np.ndarray, substeps: int, active: np.ndarray | None = None) -> None:
        """Hold ``ctrl`` (num_envs, nu) for ``substeps`` physics steps; with ``active`` (bool
        mask) only those envs are stepped, the others keep their state."""

    @property
    @abc.abstractmethod
    def qpos(self) -> np.ndarray:
        """(num_envs, nq) after the last step."""

    @property
    @abc.abstractmethod
    def qvel(self) -> np.ndarray:
        """(num_envs, nv)."""

    @property
    @abc.abstractmethod
    def sensordata(self) -> np.ndarray:
        """(num_envs, nsensordata) at the last substep."""

    diverged: np.ndarray  # (num_envs,) bool: the last step blew up (NaN/huge), state is unusable
    # Counters since construction: wall time inside ``step`` (s) and env physics steps taken
    # (envs stepped x substeps), so that a caller can tell its own time from the physics'.
    step_wall_s: float = 0.0
    stepped_env_substeps: int = 0

    @property
    @abc.abstractmethod
    def sensordata_max(self) -> np.ndarray:
        """(num_envs, nsensordata) maximum over the substeps of the last step (contacts)."""


def build_training_spec(terrain: Terrain, padded_boxes: int = DEFAULT_PADDED_BOXES) -> mujoco.MjSpec:
    """The twin on ``terrain`` plus training sensors and padding to a common size signature.

    Added sensors measure; they change no dynamics. Padding geoms collide with nothing.
    """
    spec = build_twin_spec(terrain)
    for side in ("left", "right"):
        # contact sensor: data=force (2), reduce=netforce (3), one slot
        spec.add_sensor(name=f"train_{side}_wheel_contact_force", type=mujoco.mjtSensor.mjSENS_CONTACT,
                        objtype=mujoco.mjtObj.mjOBJ_GEOM, objname=f"{side}_wheel",
                        intprm=[2, 3, 1])
    for geom in ("base_box", "left_thigh", "right_thigh"):
        # contact sensor: data=found (1), no reduction, one slot
        spec.add_sensor(name=f"train_{geom}_contact", type=mujoco.mjtSensor.mjSENS_CONTACT,
                        objtype=mujoco.mjtObj.mjOBJ_GEOM, objname=geom, intprm=[1, 0, 1])
    for actuator in [a.name for a in spec.actuators]:
        spec.add_sensor(name=f"train_{actuator}_actuator_force", type=mujoco.mjtSensor.mjSENS_ACTUATORFRC,
                        objtype=mujoco.mjtObj.mjOBJ_ACTUATOR, objname=actuator)
    if len(terrain.boxes) > padded_boxes:
        raise ValueError(f"terrain '{terrain.kind}' has {len(terrain.boxes)} boxes, more than the "
                         f"{padded_boxes} padding slots")
    for index in range(padded_boxes - len(terrain.boxes)):
        spec.worldbody.add_geom(name=f"pad_box_{index}", type=mujoco.mjtGeom.mjGEOM_BOX,
                                size=[0.01, 0.01, 0.01], pos=[0.0, 0.0, -10.0 - index],
                                contype=0, conaffinity=0, group=5)
    if terrain.heightfield is None:
        spec.add_hfield(name="pad_hfield", nrow=2, ncol=2, size=[0.01, 0.01, 0.01, 0.01],
                        userdata=[0.0, 0.0, 0.0, 0.0])
        spec.worldbody.add_geom(name="pad_hfield", type=mujoco.mjtGeom.mjGEOM_HFIELD,
                                hfieldname="pad_hfield", pos=[0.0, 0.0, -20.0],
                                contype=0, conaffinity=0, group=5)
    return spec


def size_signature(model: mujoco.MjModel) -> tuple:
    return (model.nq, model.nv, model.nu, model.na, model.nbody, model.ngeom, model.nhfield,
            model.nsensordata, model.nsensor)


def sensor_layout(model: mujoco.MjModel) -> SensorLayout:
    def span(first: str, last: str | None = None) -> slice:
        a = model.sensor(first)
        b = model.sensor(last or first)
        return slice(int(a.adr[0]), int(b.adr[0] + b.dim[0]))

    return SensorLayout(
        gyro=span("imu_gyro"), quat=span("imu_quat"),
        wheel_force=span("train_left_wheel_contact_force", "train_right_wheel_contact_force"),
        body_contacts=span("train_base_box_contact", "train_right_thigh_contact"),
        actuator_force=span(f"train_{model.actuator(0).name}_actuator_force",
                            f"train_{model.actuator(model.nu - 1).name}_actuator_force"),
    )


class MujocoRolloutBackend(PhysicsBackend):
    """CPU backend: ``mujoco.rollout`` over per-env models on a persistent thread pool."""

    def __init__(self, tile_models: list[mujoco.MjModel], env_tiles: np.ndarray, threads: int = 2):
        signatures = {size_signature(m) for m in tile_models}
        if len(signatures) != 1:
            raise ValueError(f"tile models differ in size signature: {sorted(signatures)}")
        self.tile_models = tile_models
        self.num_envs = len(env_tiles)
        base = tile_models[0]
        self.nq, self.nv, self.nu = base.nq, base.nv, base.nu
        self.layout = sensor_layout(base)
        self.models = [copy.copy(tile_models[int(t)]) for t in env_tiles]
        self.env_tiles = np.asarray(env_tiles, dtype=np.int64).copy()
        self.datas = [mujoco.MjData(base) for _ in range(max(1, threads))]
        self.nstate = mujoco.mj_stateSize(base, STATE_SPEC)
        data = mujoco.MjData(base)
        mujoco.mj_resetDataKeyframe(base, data, 0)
        mujoco.mj_forward(base, data)
        template = np.zeros(self.nstate)
        mujoco.mj_getState(base, data, template, STATE_SPEC)
        self._state = np.tile(template, (self.num_envs, 1))
        self._sensordata = np.tile(data.sensordata, (self.num_envs, 1))
        self._sensordata_max = self._sensordata.copy()
        # State layout (mjSTATE_FULLPHYSICS): time, qpos, qvel, act, ...
        self._qpos = slice(1, 1 + self.nq)
        self._qvel = slice(1 + self.nq, 1 + self.nq + self.nv)
        self._state_out = None
        self._sensor_out = None
        self.timestep = float(base.opt.timestep)
        self.diverged = np.zeros(self.num_envs, dtype=bool)
        self._base_body = base.body("base").id
        self._base_mass = float(base.body_mass[self._base_body])
        self._base_inertia = base.body_inertia[self._base_body].copy()

    # -- parameters ----------------------------------------------------------------------------
    def set_env_model(self, env_ids, tile_index):
        for i in np.asarray(env_ids, dtype=np.int64):
            if self.env_tiles[i] != tile_index:
                self.models[i] = copy.copy(self.tile_models[tile_index])
                self.env_tiles[i] = tile_index

    def randomize(self, env_ids, friction, added_base_mass_kg, motor_strength, pd_gain_scale):
        tile0 = self.tile_models[0]
        for k, i in enumerate(np.asarray(env_ids, dtype=np.int64)):
            m, ref = self.models[i], self.tile_models[self.env_tiles[i]]
            m.geom_friction[:, 0] = friction[k]
            mass = self._base_mass + added_base_mass_kg[k]
            m.body_mass[self._base_body] = mass
            m.body_inertia[self._base_body] = self._base_inertia * (mass / self._base_mass)
            m.actuator_forcerange[:] = ref.actuator_forcerange * motor_strength[k]
            position = ref.actuator_biastype == mujoco.mjtBias.mjBIAS_AFFINE
            # position actuator: gain = kp, bias = (0, -kp, -kv)
            m.actuator_gainprm[position, 0] = tile0.actuator_gainprm[position, 0] * pd_gain_scale[k]
            m.actuator_biasprm[position, 1] = tile0.actuator_biasprm[position, 1] * pd_gain_scale[k]
            m.actuator_biasprm[position, 2] = tile0.actuator_biasprm[position, 2] * pd_gain_scale[k]

    # -- state ---------------------------------------------------------------------------------
    def set_state(self, env_ids, qpos, qvel):
        env_ids = np.asarray(env_ids, dtype=np.int64)
        self._state[env_ids] = 0.0
        self._state[env_ids, self._qpos] = qpos
        self._state[env_ids, self._qvel] = qvel
        # Sensors are stale until the next step; a forward pass per reset env refreshes them.
        data = self.datas[0]
        for k, i in enumerate(env_ids):
            mujoco.mj_setState(self.models[i], data, self._state[i], STATE_SPEC)
            mujoco.mj_forward(self.models[i], data)
            self._sensordata[i] = data.sensordata
            self._sensordata_max[i] = data.sensordata

    def step(self, ctrl, substeps, active=None):
        t0 = time.perf_counter()
        if active is not None and not np.all(active):
            ids = np.flatnonzero(active)
            self._step_subset(ctrl, substeps, ids)
            self.stepped_env_substeps += int(ids.size) * substeps
        else:
            self._step_all(ctrl, substeps)
            self.stepped_env_substeps += self.num_envs * substeps
        self.step_wall_s += time.perf_counter() - t0

    def _step_all(self, ctrl, substeps):
        ctrl = np.ascontiguousarray(np.broadcast_to(ctrl[:, None, :], (self.num_envs, substeps, self.nu)),
                                    dtype=np.float64)
        if self._state_out is None or self._state_out.shape[1] != substeps:
            self._state_out = np.zeros((self.num_envs, substeps, self.nstate))
            self._sensor_out = np.zeros((self.num_envs, substeps, self._sensordata.shape[1]))
        rollout.rollout(self.models, self.datas, self._state, ctrl, skip_checks=True, nstep=substeps,
                        state=self._state_out, sensordata=self._sensor_out, persistent_pool=True)
        # MuJoCo resets a diverged simulation (NaN/huge qpos, qvel or qacc) to its model defaults
        # with a warning; its clock restarts then, which marks the env for the task to handle.
        expected_time = self._state[:, 0] + substeps * self.timestep
        self._state = self._state_out[:, -1, :].copy()
        self.diverged = ~(self._state[:, 0] > expected_time - 0.5 * self.timestep)
        self._sensordata = self._sensor_out[:, -1, :].copy()
        self._sensordata_max = self._sensor_out.max(axis=1)

    def _step_subset(self, ctrl, substeps, ids):
        self.diverged = np.zeros(self.num_envs, dtype=bool)
        if ids.size == 0:
            return
        sub_ctrl = np.ascontiguousarray(np.broadcast_to(ctrl[ids, None, :], (ids.size, substeps, self.nu)),
                                        dtype=np.float64)
        state_in = np.ascontiguousarray(self._state[ids])
        state_out = np.zeros((ids.size, substeps, self.nstate))
        sensor_out = np.zeros((ids.size, substeps, self._sensordata.shape[1]))
        rollout.rollout([self.models[i] for i in ids], self.datas, state_in, sub_ctrl,
                        skip_checks=True, nstep=substeps, state=state_out, sensordata=sensor_out,
                        persistent_pool=True)
        expected_time = state_in[:, 0] + substeps * self.timestep
        self._state[ids] = state_out[:, -1, :]
        self.diverged[ids] = ~(state_out[:, -1, 0] > expected_time - 0.5 * self.timestep)
        self._sensordata[ids] = sensor_out[:, -1, :]
        self._sensordata_max[ids] = sensor_out.max(axis=1)

    @property
    def qpos(self):
        return self._state[:, self._qpos]

    @property
    def qvel(self):
        return self._state[:, self._qvel]

    @property
    def sensordata(self):
        return self._sensordata

    @property
    def sensordata_max(self):
        return self._sensordata_max
