"""The sampled-data closed loop, as one CasADi Function per rollout.

At every sample instant t_k = k h (h = 1 ms by default, the paper's delta of eq. 32):

1. measurement: q_m = quantise(q_k) + n_q, dq_m = dq_k + n_dq (quantisation to a step
   of ``quantisation`` rad and noise are both off by default);
2. controller (:mod:`exo_verify.controllers`, never retyped here):
   e1 = q_m - q_d(t_k), e2 = dq_m - dq_d(t_k), (u, dL/dt) = law.control(e1, e2, L_k, gains);
3. torque (:mod:`.torque`, which also writes the loop line of every report): tau_k =
   M_nom(q_m) u for 3-STA and DIC (eq. 7), or with ``compensation`` tau_k = M_nom(q_m) u +
   C_nom(q_m, dq_m) dq_m + G_nom(q_m).  NTSMC (ref. [12]) is a model-based law: its u is
   derived for e2' = u on the nominal model, so its torque is always the computed torque
   tau_k = M_nom(q_m) (ddq_d(t_k) + u) + C_nom dq_m + G_nom (the paper does not print it;
   this is the standard derivation).  Optional saturation |tau| <= torque_limit (off by default);
4. the integral state is updated at the sample rate: L_{k+1} = L_k + h dL/dt;
   steps 2-4 are one Function, :func:`.controller_step.controller_step_function`, the one the
   generated C controller is made of (:mod:`.controller_c`);
5. the plant with the true parameters p (eq. 1-2) is integrated over [t_k, t_k + h]
   with tau_k held: ddq = M(q; p)^-1 (tau_k - F_ext(t, q, dq) - C(q, dq; p) dq - G(q; p)),
   F_ext of eq. 31 (:mod:`.disturbance`), by a CasADi integrator: ``rk4`` (fixed-step
   Runge-Kutta 4, ``substeps`` steps per sample; the default, code-generated) or
   ``cvodes`` / ``idas`` (adaptive, tolerances ``tol``; the accuracy reference,
   evaluated in CasADi's virtual machine).

The step of one sample is :func:`.step.step_function`.  The whole rollout of N samples is ONE
casadi.Function: :func:`rollout_function` (``mapaccum`` over the step, evaluated in CasADi's
virtual machine for ``cvodes``/``idas``), or for ``rk4`` (:func:`compiled_rollout`) the step
generated to C and run N times by a C loop (:mod:`.rollout_c`, same results), compiled once by
:func:`exo_verify.compile_cache.compile_functions` and cached on disk.  Its
inputs: x0 (3n: q, dq, L), t (1 x N sample times), p (true parameters), gains
(stacked per gain name, n each), cfg (compensation flag, disturbance flag, encoder
step, torque limits (n)), noise (2n x N); outputs: x (3n x N, the state at t_1..t_N)
and tau (n x N, the torque applied from t_0..t_{N-1}).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Optional

import casadi as ca
import numpy as np

from ..controllers import get_law
from ..defaults import DURATION, SAMPLE_PERIOD
from ..errors import InputError
from .scenarios import Scenario
from .step import metrics_step_function, step_function
from .torque import describe_torque

INTEGRATORS = ("rk4", "cvodes", "idas")


@dataclass(frozen=True)
class LoopOptions:
    """Options of the closed loop (defaults: the paper's set-up).

    Attributes
    ----------
    h : float
        Sample period (s); default 1e-3 (1 kHz, the paper's 1 ms).
    integrator : str
        ``rk4`` (default), ``cvodes`` or ``idas``.
    substeps : int
        RK4 steps per sample (default 1; see the README for the accuracy check).
    tol : float
        Relative and absolute tolerance of ``cvodes``/``idas`` (default 1e-10).
    compensation : bool
        3-STA/DIC: add the nominal C_nom dq + G_nom to the torque (default False: tau = M_nom u,
        eq. 7); NTSMC always uses the computed torque (:mod:`.torque`).
    disturbance : bool
        Apply F_ext of eq. 31 (default True).
    torque_limit : float or sequence or None
        Actuator saturation |tau_j| <= limit (N m); None (default) = no limit.
    quantisation : float
        Encoder step (rad); 0 (default) = exact positions.
    noise_std : tuple (sigma_q rad, sigma_dq rad/s)
        Gaussian measurement noise; (0, 0) by default.
    seed : int
        Seed of the measurement noise.
    """

    h: float = SAMPLE_PERIOD
    integrator: str = "rk4"
    substeps: int = 1
    tol: float = 1e-10
    compensation: bool = False
    disturbance: bool = True
    torque_limit: Optional[object] = None
    quantisation: float = 0.0
    noise_std: tuple = (0.0, 0.0)
    seed: int = 0

    def check(self) -> None:
        if self.integrator not in INTEGRATORS:
            raise InputError(f"unknown integrator '{self.integrator}': choose one of {', '.join(INTEGRATORS)}")
        if not (self.h > 0 and math.isfinite(self.h)):
            raise InputError(f"sample period must be positive, got {self.h}")
        if int(self.substeps) != self.substeps or self.substeps < 1:
            raise InputError(f"substeps must be a positive integer, got {self.substeps}")
        if self.quantisation < 0 or not math.isfinite(self.quantisation):
            raise InputError(f"encoder quantisation must be >= 0 rad, got {self.quantisation}")
        if any(s < 0 or not math.isfinite(s) for s in self.noise_std):
            raise InputError(f"noise standard deviations must be >= 0, got {self.noise_std}")
        if self.torque_limit is not None:
            lim = np.atleast_1d(np.asarray(self.torque_limit, dtype=float))
            if np.any(~(lim > 0)):
                raise InputError(f"torque limit must be positive, got {self.torque_limit}")

    def describe(self, controllers) -> str:
        """One line stating every option and the torque law of ``controllers`` (a name or a sequence)."""
        lim = "none" if self.torque_limit is None else f"{self.torque_limit} N m"
        integ = (f"RK4 x{self.substeps} per sample" if self.integrator == "rk4"
                 else f"{self.integrator.upper()} (tol {self.tol:g})")
        return (f"sampled at {1 / self.h:g} Hz, torque held, {integ}; "
                f"{describe_torque(controllers, self.compensation)}; "
                f"disturbance eq. 31 {'on' if self.disturbance else 'off'}; torque limit {lim}; "
                f"encoder quantisation {self.quantisation:g} rad; measurement noise "
                f"sigma_q {self.noise_std[0]:g} rad, sigma_dq {self.noise_std[1]:g} rad/s")


@dataclass
class Rollout:
    """Time series of one closed-loop run.

    Attributes
    ----------
    t : ndarray (N+1,)        sample times t_k = k h (s)
    q, dq : ndarray (N+1, n)  joint positions (rad) and velocities (rad/s) at t_k
    L : ndarray (N+1, n)      integral states (rad/s^2)
    tau : ndarray (N, n)      torque applied on [t_k, t_{k+1}) (N m)
    q_d, dq_d : ndarray (N+1, n) desired positions and velocities at t_k
    controller, scenario : str
    seconds : float           wall time of the rollout evaluation (s)
    """

    t: np.ndarray
    q: np.ndarray
    dq: np.ndarray
    L: np.ndarray
    tau: np.ndarray
    q_d: np.ndarray
    dq_d: np.ndarray
    controller: str
    scenario: str
    seconds: float = 0.0
    extra: dict = field(default_factory=dict)

    @property
    def e(self) -> np.ndarray:
        """Tracking error q - q_d at the samples (rad), shape (N+1, n)."""
        return self.q - self.q_d


def gain_vector(controller: str, gains: dict, n: int) -> np.ndarray:
    """Gains stacked in the order of the law's ``gain_names``, n values each."""
    law = get_law(controller)
    out = []
    for name in law.gain_names:
        v = np.atleast_1d(np.asarray(gains[name], dtype=float))
        if v.size == 1:
            v = np.full(n, v.item())
        if v.size != n:
            raise InputError(f"gain {name}: {v.size} values for a robot with {n} joints")
        out.append(v)
    return np.concatenate(out)


def config_vector(options: LoopOptions, n: int) -> np.ndarray:
    """[compensation, disturbance, encoder step, torque limit (n)] as the rollout's cfg input."""
    lim = np.full(n, np.inf) if options.torque_limit is None else np.broadcast_to(
        np.asarray(options.torque_limit, dtype=float), (n,))
    return np.concatenate([[float(options.compensation), float(options.disturbance), options.quantisation], lim])


def rollout_function(model, scenario: Scenario, controller: str, n_steps: int,
                     options: LoopOptions = LoopOptions(), inline: bool = False) -> ca.Function:
    """The whole rollout of ``n_steps`` samples as one Function (not yet compiled): ``mapaccum``.

    ``rollout(x0, t, p, gains, cfg, noise) -> (x, tau)``; shapes in the module docstring.  The
    compiled ``rk4`` rollout (:func:`compiled_rollout`) runs the same step in a C loop instead
    (:mod:`.rollout_c`); this graph is the reference it is tested against.  ``inline``: see
    :func:`.step.step_function`.
    """
    options.check()
    step = step_function(model, scenario, controller, options, inline)
    acc = step.mapaccum("acc", int(n_steps), [0], [0])
    n, n_p = model.n, len(model.p_nominal)
    x0 = ca.MX.sym("x0", 3 * n)
    t = ca.MX.sym("t", 1, n_steps)
    p = ca.MX.sym("p", n_p)
    g = ca.MX.sym("gains", step.size1_in(3))
    cfg = ca.MX.sym("cfg", step.size1_in(4))
    noise = ca.MX.sym("noise", 2 * n, n_steps)
    N = int(n_steps)
    xs, taus = acc(x0, t, ca.repmat(p, 1, N), ca.repmat(g, 1, N), ca.repmat(cfg, 1, N), noise)
    name = f"rollout_{controller}_{scenario.name.replace('-', '_')}_{N}"
    return ca.Function(name, [x0, t, p, g, cfg, noise], [xs, taus],
                       ["x0", "t", "p", "gains", "cfg", "noise"], ["x", "tau"])


def metrics_rollout_function(model, scenario: Scenario, controller: str, n_steps: int,
                             options: LoopOptions = LoopOptions(), inline: bool = False) -> ca.Function:
    """A rollout that returns only running metrics (for Monte Carlo; no time series): ``fold``.

    ``rollout_metrics(x0, t, p, gains, cfg, noise, band) -> (x_N, sum_e2, max_tau, t_out)``:
    x_N the final state (3n), and over the samples k = 0..N-1 (the caller adds sample N):
    sum_e2 = sum_k e_k^2, max_tau = max_k |tau_k|, t_out = the last t_k with |e_k| > band
    (-1 if none), e_k = q_k - q_d(t_k).  The same definitions as :mod:`.metrics`
    (:func:`.step.metrics_step_function`).  Compiled, the same step runs in a C loop (:mod:`.rollout_c`).
    """
    options.check()
    n = model.n
    mstep = metrics_step_function(model, scenario, controller, options, inline)
    N = int(n_steps)
    fold = mstep.fold(N)
    sx = [ca.MX.sym(mstep.name_in(i), mstep.sparsity_in(i)) for i in range(mstep.n_in())]
    x0, tg, p, g, cfg, noise, bnd = (ca.MX.sym("x0", 3 * n), ca.MX.sym("t", 1, N), ca.MX.sym("p", sx[2].shape[0]),
                                     ca.MX.sym("gains", sx[3].shape[0]), ca.MX.sym("cfg", sx[4].shape[0]),
                                     ca.MX.sym("noise", 2 * n, N), ca.MX.sym("band"))
    xa0 = ca.vertcat(x0, ca.DM.zeros(2 * n), -ca.DM.ones(n))
    out = fold(xa0, tg, ca.repmat(p, 1, N), ca.repmat(g, 1, N), ca.repmat(cfg, 1, N), noise, ca.repmat(bnd, 1, N))
    name = f"rollout_metrics_{controller}_{scenario.name.replace('-', '_')}_{N}"
    return ca.Function(name, [x0, tg, p, g, cfg, noise, bnd],
                       [out[:3 * n], out[3 * n:4 * n], out[4 * n:5 * n], out[5 * n:]],
                       ["x0", "t", "p", "gains", "cfg", "noise", "band"], ["x_N", "sum_e2", "max_tau", "t_out"])


_MEMO: dict = {}


def forget_compiled() -> None:
    """Drop the in-memory rollouts (the disk cache stays): the next build loads from disk."""
    _MEMO.clear()


def compiled_rollout(model, scenario: Scenario, controller: str, n_steps: int,
                     options: LoopOptions = LoopOptions(), kind: str = "series") -> tuple:
    """(rollout Function, build seconds): compiled to C for ``rk4`` (cached in memory and on disk).

    ``kind``: ``series`` (the signature of :func:`rollout_function`) or ``metrics`` (that of
    :func:`metrics_rollout_function`).  For ``rk4`` the step (:func:`.step.step_function` or
    :func:`.step.metrics_step_function`) is generated to C and run by a C loop over the samples,
    the parameters passed once (:func:`.rollout_c.compiled_driver`); the results are those of the
    ``mapaccum``/``fold`` graphs.

    For ``cvodes``/``idas`` the Function is returned uncompiled (CasADi's SUNDIALS
    interfaces are not code-generated); it is evaluated in CasADi's virtual machine.
    """
    key = (id(model), scenario.name, controller, int(n_steps), options.integrator, options.substeps,
           options.tol, options.h, kind)
    if key in _MEMO and _MEMO[key][0] is model:   # the stored reference keeps id(model) unique
        return _MEMO[key][1], 0.0
    t0 = time.perf_counter()
    options.check()
    if options.integrator == "rk4":
        from .rollout_c import compiled_driver

        N, tag = int(n_steps), f"{controller}_{scenario.name.replace('-', '_')}"
        name = f"rollout_{tag}_{N}" if kind == "series" else f"rollout_metrics_{tag}_{N}"
        make = step_function if kind == "series" else metrics_step_function
        f = compiled_driver(make(model, scenario, controller, options, name=f"{name}_step"), kind, name, model.n, N)
    else:
        make = rollout_function if kind == "series" else metrics_rollout_function
        f = make(model, scenario, controller, n_steps, options)
    _MEMO[key] = (model, f)
    return f, time.perf_counter() - t0


def _noise(options: LoopOptions, n: int, n_steps: int) -> np.ndarray:
    sq, sdq = options.noise_std
    if sq == 0 and sdq == 0:
        return np.zeros((2 * n, n_steps))
    rng = np.random.default_rng(options.seed)
    return np.vstack([sq * rng.standard_normal((n, n_steps)), sdq * rng.standard_normal((n, n_steps))])


MAX_DURATION = 600.0  # s: 600,000 samples at 1 kHz, about 100 MB of time series


def n_steps_for(duration: float, h: float) -> int:
    """Number of samples of a run of ``duration`` s (InputError unless 0 < duration <= MAX_DURATION)."""
    if not (duration > 0 and math.isfinite(duration)):
        raise InputError(f"--duration must be a positive number of seconds, got {duration}")
    if duration > MAX_DURATION:
        raise InputError(f"--duration {duration!r} s: at most {MAX_DURATION:g} s per run "
                         f"({MAX_DURATION / h:.0f} samples); split longer studies into several runs")
    return max(1, int(round(duration / h)))


def simulate(model, scenario: Scenario, controller: str, gains: dict, p_true=None,
             duration: float = DURATION, options: LoopOptions = LoopOptions(), x0=None) -> Rollout:
    """Run one closed-loop rollout.

    Parameters
    ----------
    model : exo_verify.symbolic_model.Model
    scenario : Scenario
    controller : str   ``3sta``, ``dic`` or ``ntsmc``
    gains : dict       gain name -> per-joint values (n,) or a scalar
    p_true : ndarray (n_p,), optional   true plant parameters (default: nominal = exact model)
    duration : float   simulated time (s)
    options : LoopOptions
    x0 : ndarray (3n,), optional   initial (q, dq, L) (default: the scenario's q0, dq0 and L = 0)
    """
    options.check()
    n = model.n
    N = n_steps_for(duration, options.h)
    f, build = compiled_rollout(model, scenario, controller, N, options)
    p = model.p_nominal if p_true is None else np.asarray(p_true, dtype=float)
    t = np.arange(N + 1) * options.h
    x0 = np.concatenate([scenario.q0, scenario.dq0, np.zeros(n)]) if x0 is None else np.asarray(x0, float)
    args = rollout_args(model, scenario, controller, gains, N, options)
    inputs = (x0, t[:-1].reshape(1, -1), p, args["gains"], args["cfg"], args["noise"])
    t0 = time.perf_counter()
    if options.integrator == "rk4":   # compiled: NumPy buffers straight into the C loop
        from ..compile_cache import call_numpy

        xs, taus = call_numpy(f, *inputs)
    else:
        xs, taus = f(*inputs)
    seconds = time.perf_counter() - t0
    X = np.hstack([x0.reshape(-1, 1), np.asarray(xs)]).T
    q_d, dq_d, _ = scenario.evaluate(t)
    return Rollout(t, X[:, :n], X[:, n:2 * n], X[:, 2 * n:], np.asarray(taus).T, q_d, dq_d,
                   controller, scenario.name, seconds, {"build_seconds": build})


def rollout_args(model, scenario, controller, gains, n_steps, options) -> dict:
    """The numeric inputs of the rollout Function except x0, t and p."""
    n = model.n
    return {"gains": gain_vector(controller, gains, n), "cfg": config_vector(options, n),
            "noise": _noise(options, n, n_steps)}
