"""Cross-check of the closed-form chain dynamics against Pinocchio (an independent library:
CRBA for M, RNEA for h and g, frame kinematics for the end-effector)."""

from __future__ import annotations

import numpy as np
import pytest

from flexbase_env.config import ModelConfig, from_dict, load_model_config, to_dict
from flexbase_env.model import FlexBaseModel

pin = pytest.importorskip("pinocchio")


def pinocchio_chain(cfg, payload: float, gravity=(0.0, 0.0), payload_inertia: float = 0.0):
    """Planar chain of five RZ joints built from the config, payload as a mass at the tip with
    rotational inertia ``payload_inertia`` about it (z)."""
    model = pin.Model()
    parent, placement = 0, pin.SE3.Identity()
    for i, lk in enumerate(cfg.links):
        jid = model.addJoint(parent, pin.JointModelRZ(), placement, f"joint{i + 1}")
        com = np.array([lk.com_fraction * lk.length, 0.0, 0.0])
        # rotational inertia about the centre of mass; only the z entry matters in the plane
        model.appendBodyToJoint(
            jid, pin.Inertia(lk.mass, com, np.diag([1.0, 1.0, lk.inertia])), pin.SE3.Identity()
        )
        if i == len(cfg.links) - 1:
            model.appendBodyToJoint(
                jid,
                pin.Inertia(
                    payload, np.array([lk.length, 0, 0]), np.diag([0.0, 0.0, payload_inertia])
                ),
                pin.SE3.Identity(),
            )
            model.addFrame(
                pin.Frame(
                    "tip",
                    jid,
                    pin.SE3(np.eye(3), np.array([lk.length, 0, 0])),
                    pin.FrameType.OP_FRAME,
                )
            )
        placement = pin.SE3(np.eye(3), np.array([lk.length, 0.0, 0.0]))
        parent = jid
    model.gravity = pin.Motion(np.array([gravity[0], gravity[1], 0.0, 0, 0, 0]))
    return model, model.createData()


@pytest.mark.parametrize("payload,payload_inertia", [(0.0, 0.0), (1133.98, 0.0), (1133.98, 189.0)])
def test_mass_matrix_and_bias_match_pinocchio(payload, payload_inertia):
    cfg = load_model_config()
    ours = FlexBaseModel(cfg, payload_mass=payload, payload_inertia=payload_inertia)
    pm, pd = pinocchio_chain(cfg, payload, payload_inertia=payload_inertia)
    rng = np.random.default_rng(1)
    for _ in range(20):
        q, qd = rng.uniform(-np.pi, np.pi, 5), rng.uniform(-2, 2, 5)
        M = pin.crba(pm, pd, q)
        M = np.triu(M) + np.triu(M, 1).T
        h = pin.rnea(pm, pd, q, qd, np.zeros(5))
        # relative to the largest entry: both are double-precision evaluations of one quantity
        np.testing.assert_allclose(ours.mass_matrix(q), M, rtol=0, atol=1e-12 * np.abs(M).max())
        np.testing.assert_allclose(
            ours.bias_forces(q, qd), h, rtol=0, atol=1e-12 * max(np.abs(h).max(), 1.0)
        )


def test_gravity_and_tip_match_pinocchio():
    data = to_dict(load_model_config())
    data["gravity"] = [0.0, -9.81]
    data["links"][2]["com_fraction"] = 0.3
    cfg = from_dict(ModelConfig, data, "model")
    ours = FlexBaseModel(cfg, payload_mass=453.59)
    pm, pd = pinocchio_chain(cfg, 453.59, gravity=(0.0, -9.81))
    fid = pm.getFrameId("tip")
    rng = np.random.default_rng(2)
    for _ in range(10):
        q = rng.uniform(-np.pi, np.pi, 5)
        g = pin.computeGeneralizedGravity(pm, pd, q)
        np.testing.assert_allclose(ours.gravity_forces(q), g, rtol=0, atol=1e-10 * np.abs(g).max())
        pin.framesForwardKinematics(pm, pd, q)
        np.testing.assert_allclose(
            ours.ee_position_inertial(q), pd.oMf[fid].translation[:2], atol=1e-12
        )
