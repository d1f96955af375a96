"""Defaults of exo-verify, in one place.

Every default a user can meet (a command-line option, a keyword argument) is defined here and
imported where it is used, so a default is changed once.  Units: rad, s, rad/s^3.

Strategies (the algorithm behind one step, chosen by a keyword the way cvxpy chooses a solver; the
registry of names is in the module that owns them) take their default from :data:`LP_BACKEND` and
:data:`INTERVAL_KERNEL`.  An environment variable only overrides such a default, and is read in one
place, :func:`strategy_default`:

* ``EXO_VERIFY_CVXPY_LP=1``: the LP backend is "cvxpy" (``lyapunov/search/lp.py: LP_BACKENDS``);
* ``EXO_VERIFY_NUMPY_INTERVALS=1`` (or true, yes): the interval kernel is "numpy"
  (``lyapunov/proof/natural_c.py: INTERVAL_KERNELS``);
* ``EXO_VERIFY_UNSTAGED_MAP=1``: the point strategy of maps and synthesis is "unstaged"
  (``synthesis/point_verdict.py: POINT_STRATEGIES``), the benchmarks' baseline.
"""

from __future__ import annotations

import os

# --- verification ----------------------------------------------------------------------------
#: Candidate families tried by ``--family auto``, smallest first (the first that proves is kept).
FAMILY_ORDER = ("paper", "gf4", "gf5", "gf6", "gf7", "gf8")
#: Families selectable by name but not tried by auto (none today: gf7 and gf8 prove DIC Table 1
#: joints 1, 2, 5, which no family up to gf6 certifies).
FAMILIES_EXTRA = ()
#: Families of the robot-level joint certificates tried by ``exo-verify robot --family auto``, in order:
#: gf6 first (the cheapest that usually proves), then the smaller ones, then gf7 and gf8 (larger LPs and
#: proofs, tried only when the others fail); and the families ``--family`` accepts.
ROBOT_FAMILY_ORDER = ("gf6", "gf5", "gf4", "gf7", "gf8")
ROBOT_FAMILIES = ("auto", "gf4", "gf5", "gf6", "gf7", "gf8")
#: Delta (rad/s^3) outside this range: the exact coefficients of V(e / Delta) leave double precision.
DELTA_RANGE = (1e-4, 1e5)
#: Gains normalised to Delta = 1 outside this range are beyond the LP's and the simulation's numerics.
SUPPORTED_GAIN_RANGE = (1e-6, 1e6)
#: Interval proof budget (work, not time: the same verdict on any machine): boxes examined ...
PROOF_MAX_BOXES = 2_000_000
#: ... and the smallest box side that may still be split, relative to the section (the depth).
PROOF_MIN_WIDTH = 1e-9
#: The side an undecided box of a proof is halved along: "widest", or "smear" (the side along which
#: V and V-dot vary most; fewer boxes).  The proofs of maps and synthesis use "smear" (point_verdict.MAP_PROOF_SPLIT).
PROOF_SPLIT = "widest"
#: Boxes bounded per vectorised batch (no effect on the verdict, only on memory).
PROOF_BATCH = 20000
#: Optional wall-time safety net of one proof, seconds (None: off).
PROOF_TIME_LIMIT = None
#: Largest certifiable Delta: bisection stops at this relative bracket or after this many searches.
LARGEST_DELTA_REL_TOL = 0.05
LARGEST_DELTA_MAX_SEARCHES = 8
#: Delta bracket (proven / refuted ends): relative resolution of both ends ...
BRACKET_REL_TOL = 0.01
#: ... searches of the first bisection (LP + exchange) and proofs of the second ...
BRACKET_MAX_SEARCHES = 16
BRACKET_MAX_PROOFS = 6
#: ... and the box budget of each of those proofs (work, not time).
BRACKET_PROOF_MAX_BOXES = 400_000
#: ... and the lowest Delta, relative to k3, at which a divergence witness is searched.
BRACKET_WITNESS_RANGE = 0.01
#: ... and the options of the searches that locate the proven end (the family ladder and the
#: bisection; ``lyapunov/search/exchange.py: search``): the LP re-solved by HiGHS' dual simplex from
#: the last round's basis (the same optimal margin as Clarabel's LP, from a few simplex iterations a
#: round; docs/verification.md) ...
BRACKET_SEARCH = {"lp": "highs"}
#: ... and of the searches whose coefficients go to the interval proof: Clarabel's interior point
#: (the defaults), whose optimum lies inside the optimal face rather than at a vertex and is proven
#: at a larger Delta (measured: PID-like CSMC D1 0.995 against 0.966 with HiGHS' vertex).
BRACKET_CERTIFICATE_SEARCH = {}

# --- strategies ------------------------------------------------------------------------------
#: The backend of the certificate search's LP (``lyapunov/search/lp.py: LP_BACKENDS``): "direct" (the
#: package's own rows handed to Clarabel in the standard form cvxpy builds) or "cvxpy" (the same LP
#: written in cvxpy, the reference; solutions bit-identical, tested).  ``EXO_VERIFY_CVXPY_LP=1`` overrides.
LP_BACKEND = "direct"
#: The prover's natural interval extension (``lyapunov/proof/natural_c.py: INTERVAL_KERNELS``):
#: "compiled" (the C kernel; numpy when gcc is missing or the build fails) or "numpy" (the reference;
#: ends bit-identical, tested).  ``EXO_VERIFY_NUMPY_INTERVALS=1`` overrides.
INTERVAL_KERNEL = "compiled"
#: How a map point or a synthesis candidate is verified (``synthesis/point_verdict.py:
#: POINT_STRATEGIES``): "staged" (the fast search in stages straight to a "smear" proof, then
#: ``verify_joint`` for what it leaves open) or "unstaged" (the default search and split rule, and
#: ``verify_joint`` per candidate: the baseline).  ``EXO_VERIFY_UNSTAGED_MAP=1`` overrides.
POINT_STRATEGY = "staged"


def strategy_default(strategy: str) -> str:
    """The default name of ``strategy`` ("lp_backend", "interval_kernel" or "point_strategy"): its constant above,
    unless its environment variable is set to one of the values that select the reference strategy
    (any other value leaves the default).  The one place those variables are read."""
    table = {   # strategy -> (its default, the variable that overrides it, the values that do, the choice)
        "lp_backend": (LP_BACKEND, "EXO_VERIFY_CVXPY_LP", ("1",), "cvxpy"),
        "interval_kernel": (INTERVAL_KERNEL, "EXO_VERIFY_NUMPY_INTERVALS", ("1", "true", "yes"), "numpy"),
        "point_strategy": (POINT_STRATEGY, "EXO_VERIFY_UNSTAGED_MAP", ("1",), "unstaged"),
    }
    if strategy not in table:
        raise ValueError(f"unknown strategy {strategy!r}; choose from {', '.join(table)}")
    default, variable, values, chosen = table[strategy]
    return chosen if os.environ.get(variable, "") in values else default


def choose(strategy: str, registry: dict, name=None, what: str = "strategy"):
    """``registry[name]``, the entry of a strategy's registry (None: its default name,
    :func:`strategy_default`); an unknown name raises InputError naming ``what`` and the choices.
    The one lookup of the LP backends, interval kernels and point strategies."""
    from .errors import InputError

    name = strategy_default(strategy) if name is None else name
    try:
        return registry[name]
    except (KeyError, TypeError):
        raise InputError(f"unknown {what} {name!r}; choose from {', '.join(registry)}") from None


# --- simulation ------------------------------------------------------------------------------
#: Sample period of the controller (s): the paper's 1 ms.
SAMPLE_PERIOD = 1e-3
#: Simulated time (s): more than twice the paper's slowest settling time (4.2 s, Table 3)
#: and more than 1.5 periods of eq. 30.
DURATION = 10.0
#: Settling band (rad): settling time = last time |e| is outside it.
SETTLING_BAND = 0.01
