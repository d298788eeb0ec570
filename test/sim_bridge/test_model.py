"""Our FR3 MJCF against Franka's published kinematics; MuJoCo against Pinocchio on that file."""

import mujoco
import numpy as np
import pinocchio as pin
import pytest

from sit_controller.models import (
    FLANGE_SITE_NAME,
    FR3_MJCF_PATH,
    HOME_Q,
    JOINT_INERTIA_FLOOR_KG_M2,
    JOINT_NAMES,
    Q_MAX_OFFICIAL_RAD,
    Q_MAX_TIGHT_RAD,
    Q_MIN_OFFICIAL_RAD,
    Q_MIN_TIGHT_RAD,
    TAU_MAX_NM,
)

# Franka's published Craig (modified) DH parameters of the FR3, joints 1..7 then the flange:
# T_i = RotX(alpha_i) TransX(a_i) RotZ(theta_i) TransZ(d_i). An independent source, not our file.
DH_A_M = [0.0, 0.0, 0.0, 0.0825, -0.0825, 0.0, 0.088, 0.0]
DH_D_M = [0.333, 0.0, 0.316, 0.0, 0.384, 0.0, 0.0, 0.107]
DH_ALPHA_RAD = [0.0, -np.pi / 2, np.pi / 2, np.pi / 2, -np.pi / 2, np.pi / 2, np.pi / 2, 0.0]
# Franka's link masses (MuJoCo Menagerie franka_fr3's inertial table), link1..link7.
LINK_MASSES_KG = [2.92747, 2.93554, 2.2449, 2.6156, 2.32712, 1.81704, 0.627143]
TOL = 1e-9


def dh_flange_pose(q_rad):
    """World pose (position, rotation) of the flange from the DH table."""
    pose = np.eye(4)
    for a, d, alpha, theta in zip(DH_A_M, DH_D_M, DH_ALPHA_RAD, [*q_rad, 0.0], strict=True):
        ca, sa, ct, st = np.cos(alpha), np.sin(alpha), np.cos(theta), np.sin(theta)
        pose = pose @ np.array([[ct, -st, 0.0, a],
                                [st * ca, ct * ca, -sa, -d * sa],
                                [st * sa, ct * sa, ca, d * ca],
                                [0.0, 0.0, 0.0, 1.0]])
    return pose[:3, 3], pose[:3, :3]


@pytest.fixture(scope="module")
def mj():
    model = mujoco.MjModel.from_xml_path(str(FR3_MJCF_PATH))
    return model, mujoco.MjData(model), model.site(FLANGE_SITE_NAME).id


@pytest.fixture(scope="module")
def pino():
    model = pin.buildModelFromMJCF(str(FR3_MJCF_PATH))
    return model, model.createData(), model.getFrameId(FLANGE_SITE_NAME)


def random_configurations(count=20):
    rng = np.random.default_rng(1)
    return [rng.uniform(Q_MIN_OFFICIAL_RAD, Q_MAX_OFFICIAL_RAD) for _ in range(count)]


def mj_forward(mj, q_rad):
    model, data, _ = mj
    data.qpos[:] = q_rad
    data.qvel[:] = 0.0
    mujoco.mj_forward(model, data)


def test_forward_kinematics_matches_franka_dh(mj):
    _, data, site = mj
    for q in random_configurations():
        mj_forward(mj, q)
        position_m, rotation = dh_flange_pose(q)
        np.testing.assert_allclose(data.site_xpos[site], position_m, rtol=0, atol=TOL)
        np.testing.assert_allclose(data.site_xmat[site].reshape(3, 3), rotation, rtol=0, atol=TOL)


def test_pinocchio_matches_mujoco_pose_jacobian_gravity(mj, pino):
    model, data, site = mj
    pmodel, pdata, frame = pino
    assert pmodel.nq == pmodel.nv == 7
    assert pmodel.frames[frame].name == FLANGE_SITE_NAME
    jacp, jacr = np.zeros((3, model.nv)), np.zeros((3, model.nv))
    for q in random_configurations():
        mj_forward(mj, q)
        pin.framesForwardKinematics(pmodel, pdata, q)
        np.testing.assert_allclose(pdata.oMf[frame].translation, data.site_xpos[site], atol=1e-10)
        np.testing.assert_allclose(pdata.oMf[frame].rotation, data.site_xmat[site].reshape(3, 3),
                                   atol=1e-10)
        mujoco.mj_jacSite(model, data, jacp, jacr, site)
        jacobian = pin.computeFrameJacobian(pmodel, pdata, q, frame, pin.LOCAL_WORLD_ALIGNED)
        np.testing.assert_allclose(jacobian, np.vstack([jacp, jacr]), atol=1e-10)
        np.testing.assert_allclose(pin.computeGeneralizedGravity(pmodel, pdata, q), data.qfrc_bias,
                                   atol=1e-8)


def test_joint_limits_match_official_tables(mj, pino):
    model, _, _ = mj
    pmodel, _, _ = pino
    assert tuple(model.joint(i).name for i in range(model.njnt)) == JOINT_NAMES
    assert tuple(pmodel.names[1:]) == JOINT_NAMES
    assert np.all(model.jnt_limited == 1)
    np.testing.assert_array_equal(model.jnt_range, np.column_stack([Q_MIN_OFFICIAL_RAD,
                                                                    Q_MAX_OFFICIAL_RAD]))
    np.testing.assert_array_equal(pmodel.lowerPositionLimit, Q_MIN_OFFICIAL_RAD)
    np.testing.assert_array_equal(pmodel.upperPositionLimit, Q_MAX_OFFICIAL_RAD)
    assert np.all(Q_MIN_OFFICIAL_RAD <= Q_MIN_TIGHT_RAD)
    assert np.all(Q_MAX_TIGHT_RAD <= Q_MAX_OFFICIAL_RAD)
    assert np.all((Q_MIN_TIGHT_RAD < HOME_Q) & (HOME_Q < Q_MAX_TIGHT_RAD))


def test_actuators_match_official_torque_limits(mj, pino):
    model, _, _ = mj
    pmodel, _, _ = pino
    assert [model.actuator(i).name for i in range(model.nu)] == [f"{n}_motor" for n in JOINT_NAMES]
    np.testing.assert_array_equal(model.actuator_trnid[:, 0], np.arange(7))
    np.testing.assert_array_equal(model.actuator_gear[:, 0], np.ones(7))
    for limited, limits in ((model.actuator_ctrllimited, model.actuator_ctrlrange),
                            (model.actuator_forcelimited, model.actuator_forcerange)):
        assert np.all(limited == 1)
        np.testing.assert_array_equal(limits, np.column_stack([-TAU_MAX_NM, TAU_MAX_NM]))
    np.testing.assert_array_equal(pmodel.effortLimit, TAU_MAX_NM)


def test_simulation_steps_1_ms_implicitfast_without_contacts(mj):
    model, _, _ = mj
    assert model.opt.timestep == 0.001
    assert model.opt.integrator == mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    assert np.all(model.geom_contype == 0) and np.all(model.geom_conaffinity == 0)


def test_link_masses_match_the_official_table_with_a_massless_payload_body(mj, pino):
    model, _, _ = mj
    pmodel, _, _ = pino
    links = [model.body(f"fr3_link{i}").id for i in range(1, 8)]
    payload = model.body("payload").id
    np.testing.assert_array_equal(model.body_mass[links], LINK_MASSES_KG)
    assert model.body_mass[payload] <= 1e-6 and model.body_parentid[payload] == links[-1]
    # Pinocchio merges the near-zero payload into link7: the controller does not know a payload.
    assert abs(pmodel.inertias[7].mass - LINK_MASSES_KG[-1]) < 2e-6


def test_gravity_compensation_covers_the_links_not_the_payload(mj):
    model, _, _ = mj
    links = [model.body(f"fr3_link{i}").id for i in range(1, 8)]
    np.testing.assert_array_equal(model.body_gravcomp[links], np.ones(7))
    assert model.body_gravcomp[model.body("payload").id] == 0.0


def test_inertia_floor_is_the_model_armature():
    np.testing.assert_allclose(pin.buildModelFromMJCF(str(FR3_MJCF_PATH)).armature, JOINT_INERTIA_FLOOR_KG_M2)


def test_inertia_floor_bounds_the_mass_matrix():
    """The gain bound c_max relies on M(q) >= diag(JOINT_INERTIA_FLOOR_KG_M2) for every q."""
    model = pin.buildModelFromMJCF(str(FR3_MJCF_PATH))
    data = model.createData()
    rng = np.random.default_rng(3)
    for _ in range(200):
        m = pin.crba(model, data, rng.uniform(Q_MIN_OFFICIAL_RAD, Q_MAX_OFFICIAL_RAD))
        m = np.triu(m) + np.triu(m, 1).T
        assert np.linalg.eigvalsh(m - np.diag(JOINT_INERTIA_FLOOR_KG_M2)).min() >= -1e-12


def test_rated_payload_inertias_of_the_admissible_set_are_the_plants_with_its_payload():
    """gain_bounds.rated_payload_inertias (Pinocchio, the rated payload added at the flange) against MuJoCo's
    M(q) of the plant carrying that payload, at every 50th of its postures."""
    from sim_bridge.plant import Fr3Plant
    from sit_controller.core.gain_bounds import INERTIA_POSTURE_SEED, INERTIA_POSTURES, rated_payload_inertias
    from sit_controller.models import RATED_PAYLOAD_KG
    plant = Fr3Plant(payload_mass_kg=RATED_PAYLOAD_KG)
    plant.reset(HOME_Q)
    postures = np.random.default_rng(INERTIA_POSTURE_SEED).uniform(Q_MIN_TIGHT_RAD, Q_MAX_TIGHT_RAD,
                                                                   (INERTIA_POSTURES, 7))
    inertias = rated_payload_inertias()
    full = np.zeros((plant.model.nv, plant.model.nv))
    for k in range(0, INERTIA_POSTURES, 50):
        plant.data.qpos[:7] = postures[k]
        mujoco.mj_forward(plant.model, plant.data)
        mujoco.mj_fullM(plant.model, plant.data, full)
        np.testing.assert_allclose(inertias[k], full[:7, :7], rtol=1e-5, atol=1e-6)
