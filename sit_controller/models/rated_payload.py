"""The FR3 model file (Pinocchio) carrying the rated payload, and the postures the admissible set is
bounded over: what gain_bounds (the heaviest mode) and input_bounds (the estimate's range) size against."""
from __future__ import annotations

import functools

import numpy as np

from sit_controller.models import (
    FLANGE_SITE_NAME,
    FR3_MJCF_PATH,
    PAYLOAD_RADIUS_M,
    Q_MAX_TIGHT_RAD,
    Q_MIN_TIGHT_RAD,
    RATED_PAYLOAD_KG,
)

POSTURES = 3000       # postures, uniform in the tight joint limits (seeded), over which the bounds are taken
POSTURE_SEED = 0


def arm_model(payload_kg: float = RATED_PAYLOAD_KG):
    """The model file as a Pinocchio model (armature included) with payload_kg at the flange, a solid sphere of
    PAYLOAD_RADIUS_M centred there (0: the bare arm)."""
    import pinocchio
    model = pinocchio.buildModelFromMJCF(str(FR3_MJCF_PATH))
    if payload_kg:
        flange = model.frames[model.getFrameId(FLANGE_SITE_NAME)]
        sphere_kg_m2 = 0.4 * payload_kg * PAYLOAD_RADIUS_M ** 2 * np.eye(3)
        payload = pinocchio.Inertia(payload_kg, np.zeros(3), sphere_kg_m2)
        model.inertias[flange.parentJoint] = model.inertias[flange.parentJoint] + flange.placement.act(payload)
    return model


@functools.cache
def postures() -> np.ndarray:
    """POSTURES joint positions (rad, shape (POSTURES, 7)) drawn uniformly in [Q_MIN_TIGHT_RAD, Q_MAX_TIGHT_RAD]
    (seed POSTURE_SEED)."""
    shape = (POSTURES, len(Q_MIN_TIGHT_RAD))
    return np.random.default_rng(POSTURE_SEED).uniform(Q_MIN_TIGHT_RAD, Q_MAX_TIGHT_RAD, shape)


@functools.cache
def payload_gravity_max_nm() -> np.ndarray:
    """max_q |g_loaded(q) - g_bare(q)| (Nm, per joint) over postures(): the largest joint torque the rated payload's
    weight asks, which the robot's gravity compensation (configured without it) leaves to the controller."""
    import pinocchio
    loaded, bare = arm_model(), arm_model(0.0)
    loaded_data, bare_data = loaded.createData(), bare.createData()
    torque = np.array([pinocchio.computeGeneralizedGravity(loaded, loaded_data, q)
                       - pinocchio.computeGeneralizedGravity(bare, bare_data, q) for q in postures()])
    return np.max(np.abs(torque), axis=0)


@functools.cache
def coulomb_friction_nm() -> np.ndarray:
    """The model file's joint Coulomb friction (frictionloss, Nm per joint)."""
    return np.array(arm_model(0.0).friction, dtype=float)
