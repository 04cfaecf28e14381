"""Pinocchio's answers on a tree between any two links: what tests/test_trees.py and tests/test_cli_trees.py
check screw's chains against (an independent oracle: Pinocchio reads the URDF itself)."""

from __future__ import annotations

import functools

import numpy as np
import pytest
from conftest import erd

pin = pytest.importorskip("pinocchio")

SOLO = "solo_description/robots/solo12.urdf"
ANYMAL = "anymal_b_simple_description/robots/anymal.urdf"


@functools.cache
def pin_model(rel):
    model = pin.buildModelFromUrdf(erd(rel))
    return model, model.createData()


def _put(model, qp, name, value):
    jm = model.joints[model.getJointId(name)]
    if jm.nq == 1:
        qp[jm.idx_q] = value
    else:  # continuous joints: (cos, sin)
        qp[jm.idx_q : jm.idx_q + 2] = (np.cos(value), np.sin(value))


def pin_q(model, chain, q, names=None):
    """Pinocchio's configuration for our variables (Pinocchio reads mimic joints as free joints)."""
    qp = pin.neutral(model)
    for name, value in zip(names or chain.joint_names, q, strict=True):
        _put(model, qp, name, value)
    for j in chain.joints:
        if j.mimic is not None:
            _put(model, qp, j.name, j.multiplier * q[j.variable] + j.offset)
    return qp


def pin_columns(model, chain, J):
    """Pinocchio's velocity columns summed into our variables, each physical joint's with its multiplier."""
    out = np.zeros((6, chain.n))
    for j in chain.joints:
        out[:, j.variable] += j.multiplier * J[:, model.joints[model.getJointId(j.name)].idx_v]
    return out


def _hat(p):
    return np.array([[0, -p[2], p[1]], [p[2], 0, -p[0]], [-p[1], p[0], 0]])


def reference(model, data, qp, base, tip):
    """``(g_AB, J^s, J^b, J^hybrid)`` from Pinocchio's frame placements and WORLD Jacobians (columns: idx_v)."""
    pin.computeJointJacobians(model, data, qp)
    pin.updateFramePlacements(model, data)
    a, b = model.getFrameId(base), model.getFrameId(tip)
    assert a < model.nframes and b < model.nframes
    oMa, oMb = data.oMf[a], data.oMf[b]
    g = oMa.inverse() * oMb
    Jw = pin.getFrameJacobian(model, data, b, pin.WORLD) - pin.getFrameJacobian(model, data, a, pin.WORLD)
    Js = oMa.inverse().action @ Jw
    Jb = g.inverse().action @ Js
    shift = np.eye(6)
    shift[:3, 3:] = -_hat(g.translation)
    return g.homogeneous, Js, Jb, shift @ Js
