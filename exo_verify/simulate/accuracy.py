"""Sampled-data accuracy of the closed loop: how the steady error scales with the sample period h.

The controller is evaluated at the sample instants t_k = k h and its torque held for h
(:mod:`.loop`, the very same rollout as every other simulation).  For an r-th order sliding mode,
Levant's homogeneity argument (A. Levant, "Homogeneity approach to high-order sliding mode
design", Automatica 41 (2005) 823-830) predicts the steady accuracy |e1| <= mu1 h^r and
|e2| <= mu2 h^(r-1) under sampling.  3-STA and DIC are third-order sliding modes (r = 3): h^3 and
h^2.  The prediction holds for a joint that is in its sliding mode, i.e. whose gain k3 dominates
the derivative of the perturbation it meets (which must itself stay bounded as h -> 0).  A joint
whose gains do not dominate its perturbation has a steady error set by the perturbation, not by
h: its fitted exponent is near 0.  :func:`sampled_accuracy` measures this; it proves nothing.

Definitions (per joint j, per sample period h; all at the sample instants):

* steady |e1| = max |q_j - q_d,j| (rad) and steady |e2| = max |dq_j - dq_d,j| (rad/s) over the
  measurement window t in [settle_after, duration].  It must hold at least one full period P of
  the scenario's desired trajectory (:attr:`Scenario.period`; eq. 31's disturbance repeats with
  the 2 pi s period of ``tracking`` too), so that the maximum covers every phase of the periodic
  motion and is comparable between runs.  Default: duration = 4 P, settle_after = duration - P
  (the last period).  Why 4 and not the minimum 3: with the paper's DIC gains (exact plant,
  compensation) joint 2 is still converging during the second period, so a 3 P run reports it
  "not settled"; in 4 P it is.  A maximum, not an RMS, because the theory bounds sup |e|.
* settled: both maxima are finite and within a factor :data:`SETTLED_FACTOR` (1.5) of the maxima
  over the period before, [settle_after - P, settle_after): the transient is over and the error
  is stationary.  A joint that is not settled at every h is reported and not fitted.  The first
  period (at least) is left to the transient: settle_after >= 2 P, hence duration >= 3 P.
* fit: least squares of log|e| = log C + p log h over the sample periods, per joint and for e1
  and e2 separately; reported with the ratios |e(h_i)| / |e(h_i+1)| between successive periods
  (8 and 4 per halving of h for h^3 and h^2).  A fitted e1 exponent below
  :data:`NO_SCALING_EXPONENT` (0.5) is noted "does not shrink with h: not in its sliding mode".
* integration check: every run is repeated with half the RK4 substeps (for ``cvodes``/``idas``:
  a 100 times looser tolerance); the check reports the largest relative change of the settled
  steady errors and of the fitted exponents.  It is "material" when an exponent moves by more
  than :data:`MATERIAL_EXPONENT_CHANGE` (0.2) or a joint's settled verdict changes.  Why not
  compare the steady values themselves: the maximum of a joint in its sliding mode varies by up
  to about 15 % from one period to the next (the sampled discontinuous loop is sensitive to any
  small change, so its chattering pattern is not exactly periodic; the result reports this
  period-to-period variation), and a change of that size moves a three-point exponent by up to
  about 0.1.  Measured on the default robot (paper gains and a Levant-scaled DIC set, nominal and
  sampled plant, with and without compensation): halving 4 RK4 steps per sample to 2 moved the
  exponents by at most 0.09 and the steady maxima by at most 16 % (joints whose maxima vary that
  much between periods anyway); over the first 0.1 s, before the chattering decorrelates the
  runs, RK4 x4 stays within 4e-11 rad of CVODES (tol 1e-12), RK4 x1 within 1.3e-9 rad.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, replace
from typing import Callable, Optional

import numpy as np

from ..errors import InputError
from .experiments import CONTROLLER_LABEL, check_joint_count, true_plant
from .loop import LoopOptions, simulate
from .scenarios import get_scenario

#: Default sample periods (s): the paper's 1 ms, halved twice.
DEFAULT_PERIODS = (1e-3, 5e-4, 2.5e-4)
#: Default RK4 steps per sample of the accuracy runs (halved by the integration check).
DEFAULT_SUBSTEPS = 4
#: Default duration, in periods of the scenario (transient, settling check, measurement, + 1 spare).
DEFAULT_PERIODS_OF_RUN = 4
#: Stationarity: the window maxima of two successive periods agree within this factor.
SETTLED_FACTOR = 1.5
#: The integration check is material when a fitted exponent moves by more than this.
MATERIAL_EXPONENT_CHANGE = 0.2
#: A fitted e1 exponent below this means the error does not shrink with h.
NO_SCALING_EXPONENT = 0.5
#: The order r of the sliding mode of each controller this measurement applies to.
SLIDING_ORDER = {"3sta": 3, "dic": 3}


@dataclass
class Measurement:
    """Steady errors of one set of runs (one per sample period); arrays of shape (m periods, n joints).

    e1 (rad), e2 (rad/s): maxima over the measurement window; settled: bool; variation:
    |max of |e1| over the period before / e1 - 1|, the period-to-period spread of the maximum.
    """

    e1: np.ndarray
    e2: np.ndarray
    settled: np.ndarray
    variation: np.ndarray


def fit_power_law(h, e) -> dict:
    """Least squares fit of log e = log C + p log h.

    ``h`` (s) and ``e`` (positive) of shape (m,), m >= 2.  Returns ``{"exponent": p, "prefactor": C,
    "rms_log10_residual": r}`` (r = 0 for an exact power law, and always for m = 2).
    """
    lh, le = np.log(np.asarray(h, float)), np.log(np.asarray(e, float))
    A = np.column_stack([lh, np.ones_like(lh)])
    (p, lc), *_ = np.linalg.lstsq(A, le, rcond=None)
    res = (le - A @ np.array([p, lc])) / math.log(10)
    return {"exponent": float(p), "prefactor": float(math.exp(lc)),
            "rms_log10_residual": float(np.sqrt(np.mean(res ** 2)))}


def steady_errors(rollout, settle_after: float, period: float) -> tuple:
    """(e1 max, e2 max, settled, variation) of one rollout, each (n,); definitions: module docstring, Measurement."""
    eps = 1e-9
    t = rollout.t
    e1, e2 = np.abs(rollout.e), np.abs(rollout.dq - rollout.dq_d)
    meas = t >= settle_after - eps
    prev = (t >= settle_after - period - eps) & ~meas
    with np.errstate(invalid="ignore"):
        m1, m2, p1, p2 = e1[meas].max(0), e2[meas].max(0), e1[prev].max(0), e2[prev].max(0)
        ok = np.isfinite(m1 + m2 + p1 + p2) & (m1 > 0) & (m2 > 0)
        for now, before in ((m1, p1), (m2, p2)):
            ok &= (before <= SETTLED_FACTOR * now) & (now <= SETTLED_FACTOR * before)
        variation = np.abs(p1 / m1 - 1)
    return m1, m2, ok, variation


def _ms(h: float) -> str:
    return f"{h * 1e3:g} ms"


def _pct(x) -> str:
    return "n/a" if x is None else f"{100 * x:.2g} %"


def _at(where) -> str:
    return "" if where is None else f" (joint {where['joint']}, h = {_ms(where['h'])})"


def _num(x):
    """A float for JSON (None for NaN and +-inf)."""
    return float(x) if x is not None and math.isfinite(x) else None


@dataclass
class AccuracyResult:
    """Steady accuracy of one gains set at several sample periods.

    Attributes
    ----------
    controller, gains_source, scenario, plant : str (plant: description of the simulated plant)
    periods : ndarray (m,)       sample periods h (s), largest first
    duration, settle_after, period : float (s)   run length, start of the measurement window, scenario period
    loop : str                   the loop options (shown for the first h; the runs differ only in h)
    measurement : Measurement    steady e1 (rad), e2 (rad/s), settled, each (m, n)
    fits : list (n)              per joint {"e1": fit, "e2": fit} (see :func:`fit_power_law`) or None
    integration : dict or None   the integration check (module docstring)
    order : int                  r of the sliding mode: the theory predicts h^r for e1, h^(r-1) for e2
    seconds : float              wall time of all runs (s)
    robot : RobotDescription     the simulated robot (its joint names label the tables and the JSON)
    """

    controller: str
    gains_source: str
    scenario: str
    plant: str
    periods: np.ndarray
    duration: float
    settle_after: float
    period: float
    loop: str
    measurement: Measurement
    fits: list
    integration: Optional[dict]
    order: int
    seconds: float
    robot: object = None

    def ratios(self, which: str) -> np.ndarray:
        """|e(h_i)| / |e(h_i+1)| between successive periods, shape (m - 1, n); ``which`` = e1 or e2."""
        e = getattr(self.measurement, which)
        with np.errstate(invalid="ignore", divide="ignore"):
            return e[:-1] / e[1:]

    def note(self, j: int) -> str:
        """One phrase about joint ``j`` (0-based): not settled, diverged, or no scaling with h."""
        m = self.measurement
        if not np.all(np.isfinite(m.e1[:, j]) & np.isfinite(m.e2[:, j])):
            return "DIVERGED at " + ", ".join(_ms(h) for h, e in zip(self.periods, m.e1[:, j]) if not math.isfinite(e))
        if self.fits[j] is None:
            bad = [_ms(h) for h, ok in zip(self.periods, m.settled[:, j]) if not ok]
            return f"not settled at h = {', '.join(bad)}: not fitted"
        if self.fits[j]["e1"]["exponent"] < NO_SCALING_EXPONENT:
            return "does not shrink with h: not in its sliding mode"
        return ""

    def period_variation(self) -> Optional[float]:
        """Largest period-to-period variation of the steady |e1| over the settled joints and periods (fraction)."""
        m = self.measurement
        return float(m.variation[m.settled].max()) if m.settled.any() else None

    def theory(self) -> str:
        r = self.order
        return (f"Levant (2005), homogeneity, r = {r}: steady |e1| ~ h^{r}, |e2| ~ h^{r - 1} for a joint in its "
                f"sliding mode (ratio {2 ** r:g} and {2 ** (r - 1):g} per halving of h)")

    def _header(self) -> list:
        w0 = self.settle_after - self.period
        out = [f"{CONTROLLER_LABEL[self.controller]} ({self.gains_source}): sampled-data accuracy in scenario "
               f"'{self.scenario}', plant: {self.plant}",
               *([f"  {self.robot.joints_line()}"] if self.robot is not None else []),
               f"  loop (shown for h = {_ms(self.periods[0])}; the runs differ only in h): {self.loop}",
               f"  steady = max at the sample instants over t in [{self.settle_after:.4g}, {self.duration:.4g}] s "
               f"(the scenario's period is {self.period:.4g} s); settled = finite and within a factor "
               f"{SETTLED_FACTOR:g} of the max over [{w0:.4g}, {self.settle_after:.4g}) s",
               f"  theory: {self.theory()}",
               "  fit: least squares of log|e| = log C + p log h; joints not settled at every h are not fitted",
               f"  spread: the steady |e1| of settled joints differs from the period before by up to "
               f"{_pct(self.period_variation())}"]
        ic = self.integration
        if ic is None:
            out.append("  integration check: not run")
        else:
            dp = "n/a" if ic["max_exponent_change"] is None else f"{ic['max_exponent_change']:.2g}"
            out.append(f"  integration check against {ic['against']}: settled steady |e1| changes by at most "
                       f"{_pct(ic['max_rel_change_e1'])}{_at(ic['max_rel_change_e1_at'])}, |e2| by "
                       f"{_pct(ic['max_rel_change_e2'])}{_at(ic['max_rel_change_e2_at'])}, exponents by {dp}"
                       + ("; settled verdicts change" if ic["settled_verdict_changed"] else "")
                       + (": MATERIAL, increase --substeps" if ic["material"] else ": not material"))
        return out

    def _block(self, which: str, unit: str) -> list:
        m = self.measurement
        e = getattr(m, which)
        hdr = "".join(f"{'h=' + _ms(h):>12}" for h in self.periods)
        rat = "ratios".center(6 * (len(self.periods) - 1))
        lines = [f"  steady |{which}| ({unit}; * = not settled)",
                 f"  {'joint':>5}{hdr} | {rat} | {'p':>6} {'C':>9} | note"]
        for j in range(e.shape[1]):
            vals = "".join(f"{e[i, j]:>11.3e}{' ' if m.settled[i, j] else '*'}" for i in range(len(self.periods)))
            rs = " ".join(f"{x:>5.2f}" for x in self.ratios(which)[:, j])
            f = self.fits[j]
            fit = f"{f[which]['exponent']:>6.2f} {f[which]['prefactor']:>9.3g}" if f else f"{'-':>6} {'-':>9}"
            lines.append(f"  {j + 1:>5}{vals} | {rs} | {fit} | {self.note(j) if which == 'e1' else ''}".rstrip())
        return lines

    def _name(self, j: int) -> dict:
        return {} if self.robot is None else {"name": self.robot.joint_names[j]}

    def format_table(self) -> str:
        """The measurement as text: header (loop, plant, definitions, theory, check), then e1 and e2 tables."""
        return "\n".join(self._header() + self._block("e1", "rad") + self._block("e2", "rad/s")
                         + [f"  {len(self.periods)} x {2 if self.integration else 1} runs of {self.duration:.4g} s "
                            f"in {self.seconds:.1f} s"])

    def to_json(self) -> dict:
        """A JSON-ready dict (NaN/inf as None)."""
        m = self.measurement
        per_joint = []
        for j in range(m.e1.shape[1]):
            per_joint.append({"joint": j + 1, **self._name(j), "e1": [_num(x) for x in m.e1[:, j]],
                              "e2": [_num(x) for x in m.e2[:, j]],
                              "settled": [bool(x) for x in m.settled[:, j]],
                              "ratios_e1": [_num(x) for x in self.ratios("e1")[:, j]],
                              "ratios_e2": [_num(x) for x in self.ratios("e2")[:, j]],
                              "fit": self.fits[j], "note": self.note(j)})
        return {"controller": self.controller, "gains": self.gains_source, "scenario": self.scenario,
                "plant": self.plant, "loop": self.loop, "periods": [float(h) for h in self.periods],
                "duration": self.duration,
                "steady": {"definition": "max of |q - q_d| (rad) and |dq - dq_d| (rad/s) at the sample instants "
                                         "over the measurement window",
                           "window": [self.settle_after, self.duration],
                           "settled_check_window": [self.settle_after - self.period, self.settle_after],
                           "settled_factor": SETTLED_FACTOR,
                           "max_period_to_period_variation_e1": self.period_variation()},
                "theory": {"order": self.order, "e1_exponent": self.order, "e2_exponent": self.order - 1,
                           "statement": self.theory()},
                "joints": per_joint, "integration_check": self.integration, "seconds": self.seconds}


def _fits(periods, meas: Measurement) -> list:
    """Per joint ``{"e1": fit, "e2": fit}`` when the joint is settled at every h, else None."""
    out = []
    for j in range(meas.e1.shape[1]):
        if not meas.settled[:, j].all():
            out.append(None)
            continue
        out.append({"e1": fit_power_law(periods, meas.e1[:, j]), "e2": fit_power_law(periods, meas.e2[:, j])})
    return out


def _integration_check(periods, main: Measurement, check: Measurement, label: str) -> dict:
    """Compare the main runs with the check runs (halved substeps or looser tolerance)."""
    both = main.settled & check.settled
    with np.errstate(invalid="ignore", divide="ignore"):
        r1 = np.abs(check.e1 - main.e1) / main.e1
        r2 = np.abs(check.e2 - main.e2) / main.e2
    f_main, f_check = _fits(periods, main), _fits(periods, check)
    dp = [abs(a[k]["exponent"] - b[k]["exponent"]) for a, b in zip(f_main, f_check) if a and b for k in ("e1", "e2")]
    changed = bool(np.any(main.settled != check.settled))
    max_dp = max(dp) if dp else None
    out = {"against": label, "max_exponent_change": max_dp, "settled_verdict_changed": changed}
    for name, r in (("e1", r1), ("e2", r2)):
        r = np.where(both, r, -1.0)
        i, j = np.unravel_index(int(np.argmax(r)), r.shape)
        out[f"max_rel_change_{name}"] = float(r[i, j]) if both.any() else None
        out[f"max_rel_change_{name}_at"] = {"joint": int(j + 1), "h": float(periods[i])} if both.any() else None
    return {**out,
            "material": changed or (max_dp is not None and max_dp > MATERIAL_EXPONENT_CHANGE)}


def _check_options(options: LoopOptions) -> tuple:
    """(options of the check runs, their label): half the RK4 substeps or a 100x looser tolerance."""
    if options.integrator == "rk4":
        if options.substeps < 2:
            raise InputError("--accuracy halves the RK4 substeps to check the integration: use --substeps 2 or more")
        half = options.substeps // 2
        return replace(options, substeps=half), f"RK4 x{half} per sample (half the substeps)"
    loose = options.tol * 100
    return replace(options, tol=loose), f"{options.integrator.upper()} tol {loose:g} (100x looser)"


def _check_arguments(controller, periods, duration, settle_after, period) -> tuple:
    """Validate; returns (periods sorted from the largest, duration, settle_after)."""
    if controller not in SLIDING_ORDER:
        raise InputError(f"--accuracy: {CONTROLLER_LABEL.get(controller, controller)} is not a third-order "
                         f"sliding mode; the accuracy study applies to 3-STA and DIC")
    hs = sorted({float(h) for h in periods}, reverse=True)
    if len(hs) < 2 or any(not (h > 0 and math.isfinite(h)) for h in hs):
        raise InputError(f"--accuracy needs at least two different positive sample periods, got {list(periods)}")
    if duration is None:
        duration = DEFAULT_PERIODS_OF_RUN * period
    if not (duration > 0 and math.isfinite(duration)):
        raise InputError(f"--duration must be a positive number of seconds, got {duration}")
    if settle_after is None:
        settle_after = duration - period
    if duration - settle_after < period - 1e-9 or settle_after < 2 * period - 1e-9:
        raise InputError(f"--accuracy: a run of {duration:g} s measuring from {settle_after:g} s is too short to "
                         f"settle: it needs the measurement window to hold one period of the scenario "
                         f"({period:.4g} s) and starting at least two periods in (one for the transient, one to "
                         f"check that the error has settled), so at least {3 * period:.4g} s "
                         f"(default {DEFAULT_PERIODS_OF_RUN * period:.4g} s)")
    return hs, float(duration), float(settle_after)


def _measure(model, sc, gainset, p, periods, duration, settle_after, options, tick) -> Measurement:
    """One run per sample period (``tick(i)`` after run i); their steady errors."""
    cols = []
    for i, h in enumerate(periods):
        r = simulate(model, sc, gainset.controller, gainset.gains, p, duration, replace(options, h=h))
        cols.append(steady_errors(r, settle_after, sc.period))
        tick(i)
    return Measurement(*(np.array([c[i] for c in cols]) for i in range(4)))


def sampled_accuracy(gainset, scenario: str = "tracking", model=None, periods=DEFAULT_PERIODS,
                     duration: Optional[float] = None, settle_after: Optional[float] = None,
                     options: Optional[LoopOptions] = None, plant: str = "sampled", seed: int = 0,
                     check_integration: bool = True, progress: Optional[Callable] = None) -> AccuracyResult:
    """Measure the steady |e1|, |e2| of ``gainset`` at each sample period and fit their exponents in h.

    Parameters
    ----------
    gainset : GainSet of 3-STA or DIC (NTSMC: InputError, it is not a third-order sliding mode)
    scenario : str
    model : Model, optional (default: the shipped robot)
    periods : sequence of float, sample periods h (s), at least two (default 1, 0.5, 0.25 ms)
    duration : float, s (default 4 periods of the scenario: 25.1 s for ``tracking``)
    settle_after : float, s, start of the measurement window (default duration - one period)
    options : LoopOptions, the loop of every run (its h is replaced; default: 4 RK4 substeps per sample)
    plant : ``sampled`` (one plant of the uncertainty set, ``seed``) or ``nominal`` (the exact model)
    check_integration : bool, repeat every run with half the substeps (see the module docstring)
    progress : callable ``progress(done, total)`` called after each run, optional

    Definitions of "steady", "settled", the fit and the check: the module docstring.
    """
    from ..symbolic_model import build_model

    model = build_model() if model is None else model
    options = options or LoopOptions(substeps=DEFAULT_SUBSTEPS)
    options.check()
    check_joint_count(gainset, model)
    sc = get_scenario(scenario, model.n).on(model.robot)
    hs, duration, settle_after = _check_arguments(gainset.controller, periods, duration, settle_after, sc.period)
    check_opts, check_label = _check_options(options) if check_integration else (None, None)
    p, desc = true_plant(model, plant, seed)
    t0 = time.perf_counter()
    total = len(hs) * (2 if check_integration else 1)
    report = progress or (lambda done, total: None)
    meas = _measure(model, sc, gainset, p, hs, duration, settle_after, options, lambda i: report(i + 1, total))
    check = None
    if check_integration:
        alt = _measure(model, sc, gainset, p, hs, duration, settle_after, check_opts,
                       lambda i: report(len(hs) + i + 1, total))
        check = _integration_check(hs, meas, alt, check_label)
    loop = f"{replace(options, h=hs[0]).describe(gainset.controller)}; {sc.initial_text()}"
    return AccuracyResult(gainset.controller, gainset.source, sc.name, desc, np.array(hs), duration, settle_after,
                          sc.period, loop, meas, _fits(hs, meas), check,
                          SLIDING_ORDER[gainset.controller], time.perf_counter() - t0, model.robot)
