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


def _translation(x, y, z):
    return np.array([x, y, z], dtype=float)


def pinocchio_model_mdh(robot):
    """Modified DH (Craig), written out here independently: joint i sits at
    ``Tz(d_{i-1}) Rx(alpha_{i-1}) Tx(a_{i-1}) Rz(offset_i)`` from joint i-1 and turns about its z;
    link i's frame is ``Tz(d_i)`` from joint i."""
    import pinocchio as pin

    model = pin.Model()
    model.gravity = pin.Motion(np.array(robot.gravity, dtype=float), np.zeros(3))
    parent, d_prev = 0, 0.0
    for i, link in enumerate(robot.links):
        R = _rot_x(link.alpha) @ _rot_z(link.offset)
        p = _translation(0, 0, d_prev) + _rot_x(link.alpha) @ _translation(link.a, 0, 0)
        placement = pin.SE3(R, p) if i else _base(pin, robot) * pin.SE3(R, p)
        jid = model.addJoint(parent, pin.JointModelRZ(), placement, link.name)
        body = pin.SE3(np.eye(3), _translation(0, 0, link.d))
        model.appendBodyToJoint(jid, pin.Inertia(link.mass, np.array(link.com), np.array(link.inertia)), body)
        parent, d_prev = jid, link.d
    _add_drive_terms(model, robot)
    return model


def _base(pin, robot):
    """The robot's base frame (world to frame 0) as an SE3."""
    if robot.base is None:
        return pin.SE3.Identity()
    R, p = robot.base
    return pin.SE3(np.array(R, dtype=float), np.array(p, dtype=float))


def _armature(robot):
    """Reflected motor inertia per joint (kg m^2)."""
    return np.array([getattr(link, "armature", 0.0) for link in robot.links], dtype=float)


def native_armature(pin) -> bool:
    """Whether Pinocchio's algorithms take ``model.armature`` (crba, rnea, aba).  The oldest release
    of the test extra (pin 2.7) has no such field: there :class:`PinocchioReference` adds the terms."""
    return hasattr(pin.Model, "armature")


def _add_drive_terms(model, robot):
    """Reflected motor inertia (Pinocchio's ``model.armature``, where Pinocchio has it)."""
    import pinocchio as pin

    if native_armature(pin):
        model.armature = _armature(robot)


def pinocchio_model(robot):
    """A ``pinocchio.Model`` of a :class:`~exo_verify.symbolic_model.robot.RobotDescription`."""
    import pinocchio as pin

    if robot.convention == "mdh":
        return pinocchio_model_mdh(robot)
    model = pin.Model()
    model.gravity = pin.Motion(np.array(robot.gravity, dtype=float), np.zeros(3))
    parent, placement = 0, _base(pin, robot)
    for link in robot.links:
        jid = model.addJoint(parent, pin.JointModelRZ(), placement, link.name)
        R, p = link_placement(link)
        com = R @ np.array(link.com) + p
        inertia = R @ np.array(link.inertia) @ R.T
        model.appendBodyToJoint(jid, pin.Inertia(link.mass, com, inertia), pin.SE3.Identity())
        parent, placement = jid, pin.SE3(R, p)
    _add_drive_terms(model, robot)
    return model


class PinocchioReference:
    """M, C, G, inverse and forward dynamics of a robot computed by Pinocchio (numpy in, numpy out).

    ``model`` overrides the translation of the description (e.g. ``pinocchio.buildModelFromUrdf``).
    Pinocchio's own algorithms include ``model.armature`` (crba, rnea, aba); friction, which they
    do not model, is added here as the joint torque ``viscous dq + coulomb sign(dq)``.  On a
    Pinocchio without ``model.armature`` the armature is added here too: ``diag(a)`` to crba's M,
    ``a ddq`` to rnea's torque, and the forward dynamics solves ``M ddq = tau - nle`` instead of aba.
    """

    def __init__(self, robot, model=None):
        import pinocchio as pin

        self.pin = pin
        self.model = pinocchio_model(robot) if model is None else model
        if model is not None:
            _add_drive_terms(self.model, robot)
        self.data = self.model.createData()
        #: the armature this class adds itself (zero where Pinocchio's algorithms include it)
        self.armature = np.zeros(self.model.nv) if native_armature(pin) else _armature(robot)
        self.viscous = np.array([link.viscous for link in robot.links], dtype=float)
        self.coulomb = np.array([link.coulomb for link in robot.links], dtype=float)
        self.coulomb_negative = np.array([-link.coulomb if link.coulomb_negative is None else link.coulomb_negative
                                          for link in robot.links], dtype=float)

    def q(self, q):
        """Pinocchio's configuration: continuous joints (nq = 2) are (cos q, sin q)."""
        q = np.asarray(q, float)
        if self.model.nq == self.model.nv:
            return q
        out = np.empty(self.model.nq)
        for joint in self.model.joints[1:]:
            v = q[joint.idx_v]
            if joint.nq == 2:
                out[joint.idx_q:joint.idx_q + 2] = np.cos(v), np.sin(v)
            else:
                out[joint.idx_q] = v
        return out

    def friction(self, dq):
        dq = np.asarray(dq, float)
        return self.viscous * dq + np.where(dq > 0, self.coulomb, np.where(dq < 0, self.coulomb_negative, 0.0))

    def M(self, q):
        M = self.pin.crba(self.model, self.data, self.q(q))
        return np.triu(M) + np.triu(M, 1).T + np.diag(self.armature)

    def C(self, q, dq):
        return self.pin.computeCoriolisMatrix(self.model, self.data, self.q(q), np.asarray(dq, float)).copy()

    def G(self, q):
        return self.pin.computeGeneralizedGravity(self.model, self.data, self.q(q)).copy()

    def inverse_dynamics(self, q, dq, ddq):
        tau = self.pin.rnea(self.model, self.data, self.q(q), *(np.asarray(x, float) for x in (dq, ddq))).copy()
        return tau + self.armature * np.asarray(ddq, float) + self.friction(dq)

    def forward_dynamics(self, q, dq, tau):
        tau = np.asarray(tau, float) - self.friction(dq)
        if not self.armature.any():
            return self.pin.aba(self.model, self.data, self.q(q), np.asarray(dq, float), tau).copy()
        nle = self.pin.nonLinearEffects(self.model, self.data, self.q(q), np.asarray(dq, float))
        return np.linalg.solve(self.M(q), tau - nle)
