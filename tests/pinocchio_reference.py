"""An independent implementation of the same robot in Pinocchio (test oracle, benchmark reference).

Test-only: Pinocchio (``pip install pin``, the package's ``test`` extra) is not a runtime
dependency.  The tests check M, C, G and inverse dynamics against it, and
``benchmarks/bench_model.py`` uses it as the speed reference.  The DH placement below is
written here on purpose rather than imported from the package: an oracle that shares the
code it checks would not catch a mistake in it.  The robot description is translated joint by joint:
joint i turns about z of DH frame i-1, and the constant placement from joint i to joint
i+1 is ``Rz(offset) Tz(d) Tx(a) Rx(alpha)`` of link i.
"""

from __future__ import annotations

import numpy as np


def _rot_z(t):
    c, s = np.cos(t), np.sin(t)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1.0]])


def _rot_x(t):
    c, s = np.cos(t), np.sin(t)
    return np.array([[1.0, 0, 0], [0, c, -s], [0, s, c]])


def link_placement(link):
    """(R, p) of DH frame i in the frame of joint i (after the joint rotation)."""
    R = _rot_z(link.offset) @ _rot_x(link.alpha)
    p = _rot_z(link.offset) @ np.array([link.a, 0.0, link.d])
    return R, p


def pinocchio_model(robot):
    """A ``pinocchio.Model`` of a :class:`~exo_verify.symbolic_model.robot.RobotDescription`."""
    import pinocchio as pin

    model = pin.Model()
    model.gravity = pin.Motion(np.array(robot.gravity, dtype=float), np.zeros(3))
    parent, placement = 0, pin.SE3.Identity()
    for link in robot.links:
        jid = model.addJoint(parent, pin.JointModelRZ(), placement, link.name)
        R, p = link_placement(link)
        com = R @ np.array(link.com) + p
        inertia = R @ np.array(link.inertia) @ R.T
        model.appendBodyToJoint(jid, pin.Inertia(link.mass, com, inertia), pin.SE3.Identity())
        parent, placement = jid, pin.SE3(R, p)
    return model


class PinocchioReference:
    """M, C, G, inverse and forward dynamics of a robot computed by Pinocchio (numpy in, numpy out)."""

    def __init__(self, robot):
        import pinocchio as pin

        self.pin = pin
        self.model = pinocchio_model(robot)
        self.data = self.model.createData()

    def M(self, q):
        M = self.pin.crba(self.model, self.data, np.asarray(q, float))
        return np.triu(M) + np.triu(M, 1).T

    def C(self, q, dq):
        return self.pin.computeCoriolisMatrix(self.model, self.data, np.asarray(q, float), np.asarray(dq, float)).copy()

    def G(self, q):
        return self.pin.computeGeneralizedGravity(self.model, self.data, np.asarray(q, float)).copy()

    def inverse_dynamics(self, q, dq, ddq):
        return self.pin.rnea(self.model, self.data, *(np.asarray(x, float) for x in (q, dq, ddq))).copy()

    def forward_dynamics(self, q, dq, tau):
        return self.pin.aba(self.model, self.data, *(np.asarray(x, float) for x in (q, dq, tau))).copy()
