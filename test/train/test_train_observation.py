"""The training env's observation: layout and scales as in the metadata; equal to
observation_from_state (the reference the policy node is checked against)."""
import mujoco
import numpy as np
import torch

from ascento_core.observation import ACTOR_TERMS, term_slices
from ascento_train.env import PRIVILEGED_TERMS, AscentoStairEnv, observation_from_state

from conftest import small_config


def noise_free(**extra):
    return small_config(randomization={"observation_noise_level": 0.0, "delay_probability": 0.0,
                                       "push_max_speed_m_s": 0.0}, **extra)


def test_layout_and_scales_match_the_metadata():
    env = AscentoStairEnv(noise_free())
    meta = env.contract.to_dict()
    assert [t["name"] for t in meta["observation_terms"]] == [t.name for t in ACTOR_TERMS]
    assert [t["scale"] for t in meta["observation_terms"]] == [t.scale for t in ACTOR_TERMS]
    obs = env.get_observations()
    assert obs["policy"].shape == (8, meta["observation_size"]) == (8, 27)
    assert obs["critic"].shape == (8, 27 + sum(t[1] for t in PRIVILEGED_TERMS)) == (8, 226)
    assert sum(t[1] for t in PRIVILEGED_TERMS if t[0] == "terrain_heights") == 187
    # The critic's first 27 values are the noise-free actor observation.
    np.testing.assert_allclose(obs["critic"][:, :27], obs["policy"], atol=1e-6)
    # Scales: joint velocities scaled by 0.05, height command unscaled, stair mode 0/1.
    s = term_slices()
    policy = obs["policy"].numpy()
    np.testing.assert_allclose(policy[:, s["height_command"]][:, 0], env.height_command, atol=1e-6)
    assert set(np.unique(policy[:, s["stair_mode"]])) <= {0.0, 1.0}
    meta_actions = meta["actions"]
    assert [a["kind"] for a in meta_actions] == ["position"] * 4 + ["velocity"] * 2


def test_env_observation_equals_observation_from_state():
    env = AscentoStairEnv(noise_free())
    rng = np.random.default_rng(0)
    for _ in range(3):
        before = env.physics.qpos[:, env.joints.qpos].copy()  # one control period ago
        env.step(torch.from_numpy(rng.normal(0, 0.3, (8, 6)).astype(np.float32)))
    obs = env.get_observations()["policy"].numpy()
    for i in range(8):
        model = env.physics.models[i]
        data = mujoco.MjData(model)
        mujoco.mj_setState(model, data, env.physics._state[i], mujoco.mjtState.mjSTATE_FULLPHYSICS)
        mujoco.mj_forward(model, data)
        ref = observation_from_state(model, data, goal_xy=env.goal_xy[i], goal_yaw=env.goal_yaw[i],
                                     height_command_m=env.height_command[i],
                                     stair_mode=env.stair_mode[i], last_action=env.last_action[i],
                                     previous_joint_positions=before[i])
        np.testing.assert_allclose(obs[i], ref, atol=1e-5)
    assert np.abs(obs[:, term_slices()["joint_velocities"]]).max() > 0.01, "velocities all zero"


def test_noise_is_uniform_and_actor_only():
    env = AscentoStairEnv(small_config(randomization={"delay_probability": 0.0}))
    obs = env.get_observations()
    diff = (obs["policy"] - obs["critic"][:, :27]).numpy()
    s = term_slices()
    for term in ACTOR_TERMS:
        bound = term.noise * term.scale + 1e-6
        assert np.abs(diff[:, s[term.name]]).max() <= bound
        if term.noise == 0.0:
            assert np.abs(diff[:, s[term.name]]).max() < 1e-6


def test_no_bool_and_no_privileged_ablations():
    env = AscentoStairEnv(noise_free(ablation={"no_bool": True, "no_privileged": True}))
    obs = env.get_observations()
    assert obs["critic"].shape == (8, 27)
    assert (obs["policy"][:, term_slices()["stair_mode"]] == 0).all()
    stairs_env = AscentoStairEnv(noise_free())
    on_stairs = stairs_env.tiles.stairs[stairs_env.tile_ids]
    assert on_stairs.any()
    np.testing.assert_array_equal(stairs_env.stair_mode, on_stairs.astype(float))


def test_stair_mode_on_other_terrains_fraction_sets_it_on_non_stairs_tiles_in_training_only():
    cfg = noise_free(task={"stair_mode_on_other_terrains_fraction": 0.5},
                     ppo={"num_envs": 400})
    env = AscentoStairEnv(cfg)
    on_stairs = env.tiles.stairs[env.tile_ids]
    assert (env.stair_mode[on_stairs] == 1.0).all()
    share = env.stair_mode[~on_stairs].mean()
    assert 0.35 < share < 0.65, share
    evaluation = AscentoStairEnv(cfg, training=False)
    np.testing.assert_array_equal(evaluation.stair_mode,
                                  evaluation.tiles.stairs[evaluation.tile_ids].astype(float))


def test_env_observation_over_steps_equals_a_plain_loop():
    """Regression: the env once set prev_joint_pos to the current positions before building the
    observation, so every joint velocity the actor saw in training was 0 while the robot (and
    observation_from_state) report the real position change. Step the env and a plain MjData loop
    from the same model and state with the same actions and compare the observations."""
    from ascento_core.robot import load_robot

    robot = load_robot()
    env = AscentoStairEnv(noise_free())
    i = 0
    model = env.physics.models[i]
    data = mujoco.MjData(model)
    mujoco.mj_setState(model, data, env.physics._state[i], mujoco.mjtState.mjSTATE_FULLPHYSICS)
    mujoco.mj_forward(model, data)
    joints = [model.joint(n).qposadr[0] for n in robot.joint_names]
    s = term_slices()
    stair = float(env.get_observations()["policy"].numpy()[i, s["stair_mode"]][0])
    rng = np.random.default_rng(3)
    last, previous = np.zeros(6), data.qpos[joints].copy()
    moved = 0.0
    for _ in range(5):
        actions = rng.uniform(-0.5, 0.5, size=(env.num_envs, 6))
        obs_td = env.step(torch.as_tensor(actions, dtype=torch.float32))[0]
        clipped, ctrl = env.decode_actions(actions)
        data.ctrl[:] = ctrl[i]
        previous = data.qpos[joints].copy()
        for _ in range(env.decimation):
            mujoco.mj_step(model, data)
        last = clipped[i]
        reference = observation_from_state(model, data, goal_xy=env.goal_xy[i], goal_yaw=env.goal_yaw[i],
                                           height_command_m=env.height_command[i], stair_mode=stair,
                                           last_action=last, previous_joint_positions=previous)
        observed = obs_td["policy"].numpy()[i]
        for term in ("joint_positions", "joint_velocities", "last_action"):
            np.testing.assert_allclose(observed[s[term]], reference[s[term]], atol=1e-4, err_msg=term)
        # The env reads the IMU terms from the state, observation_from_state (like the sim node)
        # from MuJoCo's sensors, which are computed before the last substep's integration: a
        # 2 ms lag, small unless the base tumbles (orientation also enters the goal terms).
        for term in ("projected_gravity", "goal_direction", "heading_error"):
            np.testing.assert_allclose(observed[s[term]], reference[s[term]], atol=5e-3, err_msg=term)
        moved = max(moved, float(np.abs(observed[s["joint_velocities"]]).max()))
    assert moved > 0.05, "joint velocities stayed zero: the finite difference is not observed"
