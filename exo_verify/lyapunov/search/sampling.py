"""Sample points of the homogeneous unit cube for the LP search.

Sampling coordinates: x = (sgn(e1)|e1|^(1/3), sgn(z2)|z2|^(1/2), e3) with z2 = e2 (DIC) or
psi (3-STA), on the faces of the homogeneous unit cube max|x_i| = 1 (uniform in x: the
structure near e1 = 0, where |e1|^(1/3) changes fastest, is resolved).  V is even and the
field odd, so the worst-case V-dot satisfies Vdot(-x, -s) = Vdot(x, s): only the closed half
where the switching variable (e1 for DIC, psi for 3-STA) is >= 0 is sampled, with s = +1 --
this covers the other side with s = -1, and on the switching surface both sign values (the
Filippov set is their convex hull, V-dot is affine in s).

Samples only *search*; nothing that is proven rests on them.
"""

from __future__ import annotations

import numpy as np

from ..closed_loop import SWITCHING_INDEX as SWITCHING_COORD

SINGULAR_MIN_X1 = 1e-3      # 3-STA samples keep |x1| >= this (|e1|^(-1/3) = 1/|x1|)


def face_list(controller: str):
    """The half-cube faces sampled: (fixed coordinate j, value +/-1)."""
    sc = SWITCHING_COORD[controller]
    return [(j, v) for j in range(3) for v in (1.0, -1.0) if not (j == sc and v < 0)]


def _axis(n: int, half: bool, shift: float = 0.0) -> np.ndarray:
    if half:
        a = (np.arange(n + 1) + shift) / n
        return np.clip(a, 0.0, 1.0)
    a = (np.arange(-n, n + 1) + shift) / n
    return np.clip(a, -1.0, 1.0)


_GRIDS: dict = {}


def cube_grid(controller: str, n: int, shift: float = 0.0) -> np.ndarray:
    """Grid points (P, 3) in x on the sampled half of the unit-cube faces, n steps per unit
    (computed once per (controller, n, shift) in a process; a fresh copy each call)."""
    key = (controller, int(n), float(shift))
    if key not in _GRIDS:
        _GRIDS[key] = _cube_grid(controller, n, shift)
    return _GRIDS[key].copy()


def _cube_grid(controller: str, n: int, shift: float) -> np.ndarray:
    sc = SWITCHING_COORD[controller]
    pts = []
    for j, v in face_list(controller):
        others = [i for i in range(3) if i != j]
        axes = [_axis(n, i == sc, shift) for i in others]
        A, B = np.meshgrid(*axes, indexing="ij")
        P = np.empty((A.size, 3))
        P[:, j] = v
        P[:, others[0]] = A.ravel()
        P[:, others[1]] = B.ravel()
        pts.append(P)
    return regularise(controller, np.unique(np.vstack(pts), axis=0))


def random_face_points(controller: str, n: int, rng) -> np.ndarray:
    """n random points (n, 3) on the sampled half faces, uniform in x, clustered near x1 = 0
    for a third of them (where |e1|^(1/3) changes fastest)."""
    faces = face_list(controller)
    sc = SWITCHING_COORD[controller]
    P = rng.uniform(-1, 1, size=(n, 3))
    P[:, sc] = np.abs(P[:, sc])
    near = rng.random(n) < 1 / 3
    P[near, 0] = np.sign(P[near, 0]) * np.abs(P[near, 0]) ** 4
    f = rng.integers(0, len(faces), size=n)
    for idx, (j, v) in enumerate(faces):
        P[f == idx, j] = v
    return regularise(controller, P)


def regularise(controller: str, P: np.ndarray) -> np.ndarray:
    if controller == "3sta":
        small = np.abs(P[:, 0]) < SINGULAR_MIN_X1
        P = P.copy()
        P[small, 0] = np.where(P[small, 0] < 0, -SINGULAR_MIN_X1, SINGULAR_MIN_X1)
    return P


def face_states(controller: str, starts: np.ndarray):
    """(states on their faces, index of each one's face coordinate): every start pushed onto the face
    of its largest coordinate; starts on the negative switching face are dropped (that face is the
    positive one's mirror).  Shared by the local refinements (IPOPT's and the stencil's)."""
    sc = SWITCHING_COORD[controller]
    X = np.array(starts, float).reshape(-1, 3)
    face = np.argmax(np.abs(X), axis=1)
    side = np.sign(X[np.arange(X.shape[0]), face])
    side[side == 0] = 1.0
    keep = ~((face == sc) & (side < 0))
    X, face, side = X[keep], face[keep], side[keep]
    X[np.arange(X.shape[0]), face] = side
    return X, face
