"""Performance metrics of a rollout, per joint.

All functions take signals sampled on the 1 ms grid t_k = k*h, k = 0..N (arrays of shape
(N+1,) or (N+1, n) with time along axis 0) and return one value per joint.

* RMSE (eq. 32): sqrt(mean_k e_k^2) over the N+1 samples k = 0..N, rad.  (The paper
  writes the sum over t = 0..N*delta divided by N; dividing by the number of samples
  instead changes the value by a factor sqrt((N+1)/N), 1 + 5e-5 for 10 s.)
* Maximum torque: max_k |tau_k|, N m.
* Settling time: the last sample time at which |e| is outside the band |e| <= band
  (default 0.01 rad, about 0.57 deg), i.e. the time after which the error stays inside
  the band; 0 if it never leaves, NaN (reported as "not settled") if it is still
  outside the band at the last sample (a non-finite error counts as outside).  The
  paper does not define its settling time.
* Chattering: mean absolute second difference of the torque,
  mean_k |tau_{k+1} - 2 tau_k + tau_{k-1}| (N m).  For a smooth torque this is about
  h^2 |d^2 tau/dt^2| (micro-N m at 1 kHz); a torque that switches sign with amplitude A
  at every sample gives 4A.  Computed after ``t_from`` (default 0).
* Control energy: sum_k tau_k^2 h, i.e. the integral of tau^2 dt (N^2 m^2 s), with the
  torque held over each sample interval.
"""

from __future__ import annotations

import numpy as np

from ..defaults import SETTLING_BAND

#: Default settling band (rad).
DEFAULT_BAND = SETTLING_BAND

METRIC_NAMES = ("rmse", "max_tau", "settling_time", "chattering", "energy")


def _2d(x) -> np.ndarray:
    a = np.asarray(x, dtype=float)
    return a.reshape(-1, 1) if a.ndim == 1 else a


def rmse(e) -> np.ndarray:
    """RMSE of eq. 32 per joint; ``e`` (N+1,) or (N+1, n) in rad."""
    x = _2d(e)
    return rmse_from_sum(np.sum(x ** 2, axis=0), x.shape[0])


def rmse_from_sum(sum_sq, n_samples: int):
    """RMSE of eq. 32 from the running sum of e_k^2 over ``n_samples`` samples (what a rollout
    that keeps no time series accumulates)."""
    return np.sqrt(sum_sq / n_samples)


def max_abs(x) -> np.ndarray:
    """max_k |x_k| per joint."""
    return np.max(np.abs(_2d(x)), axis=0)


def settling_time(t, e, band: float = DEFAULT_BAND) -> np.ndarray:
    """Last time |e| is outside ``band`` (s), per joint; 0 if never, NaN if not settled at the end."""
    t = np.asarray(t, dtype=float)
    with np.errstate(invalid="ignore"):
        out = ~(np.abs(_2d(e)) <= band)      # a non-finite error (diverged run) counts as outside
    res = np.zeros(out.shape[1])
    for j in range(out.shape[1]):
        idx = np.flatnonzero(out[:, j])
        if idx.size == 0:
            res[j] = 0.0
        elif idx[-1] == len(t) - 1:
            res[j] = np.nan
        else:
            res[j] = t[idx[-1]]
    return res


def chattering(tau, t=None, t_from: float = 0.0) -> np.ndarray:
    """Mean |tau_{k+1} - 2 tau_k + tau_{k-1}| per joint (N m), over samples with t_k >= t_from."""
    x = _2d(tau)
    if t is not None and t_from > 0:
        x = x[np.asarray(t) >= t_from]
    if x.shape[0] < 3:
        return np.full(x.shape[1], np.nan)
    with np.errstate(invalid="ignore", over="ignore"):
        return np.mean(np.abs(np.diff(x, n=2, axis=0)), axis=0)


def energy(tau, h: float) -> np.ndarray:
    """sum_k tau_k^2 h per joint (N^2 m^2 s); the torque is held over [t_k, t_k + h)."""
    return np.sum(_2d(tau) ** 2, axis=0) * h


def all_metrics(t, e, tau, h: float, band: float = DEFAULT_BAND, t_from: float = 0.0) -> dict:
    """Every metric per joint: dict name -> ndarray (n,).

    ``t``, ``e``: (N+1,) and (N+1, n) at the samples k = 0..N; ``tau``: (N, n), the torque
    applied from each sample k = 0..N-1 on.
    """
    tau = _2d(tau)
    return {
        "rmse": rmse(e),
        "max_tau": max_abs(tau),
        "settling_time": settling_time(t, e, band),
        "chattering": chattering(tau, t[: tau.shape[0]], t_from),
        "energy": energy(tau, h),
    }
