"""Task maps x = f(q) with Jacobian J = df/dq, and the torque direction W = J^-1.

A task object exposes `dim`, and `evaluate(q, dq)` filling `x`, `x_dot` (= J dq) and `W`
(n x n, the (damped) inverse of the stacked square Jacobian) in place.
"""
from __future__ import annotations

import numpy as np


class JointSpaceTask:
    """f(q) = q, J = I, W = I: the joint-space special case (Remark 2 of the paper)."""

    def __init__(self, n_joints: int):
        self.dim = n_joints
        self.x = np.zeros(n_joints)
        self.x_dot = np.zeros(n_joints)
        self.W = np.eye(n_joints)
        self.is_identity = True
        self.damping = 0.0

    def evaluate(self, q: np.ndarray, dq: np.ndarray) -> None:
        """x = q, x_dot = dq (W stays I)."""
        self.x[:] = q
        self.x_dot[:] = dq
