"""Parameter identification: constants and initial states fitted to measured motion.

Single shooting on the compiled integrator: SciPy's ``least_squares``
integrates a copy of the system with each trial set of unknowns (constants
and, where asked, initial states) and compares the states or outputs at the
data's times with the measurements (missing samples, NaN, left out).
Standard errors come from the Jacobian at the solution, ``(JᵀJ)⁻¹ σ²`` with
``σ² = Σ r² / (m - n)``. Every input is checked before any integration.
"""

from __future__ import annotations

import copy
import math
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import sympy as sm
from scipy.optimize import least_squares

from ..equations import symbol_name
from ..results import Trajectory
from .problem import OptimizeInputError

__all__ = ["identify", "IdentificationResult"]

#: How much more a continuity defect of multiple shooting weighs than a data residual.
DEFECT_WEIGHT = 1.0


@dataclass
class IdentificationResult:
    """What :func:`identify` found.

    Parameters
    ----------
    constants, initial_conditions : dict
        The unknown constants and initial states found, ``{symbol: value}``.
    standard_errors : dict
        ``{symbol: standard error}`` of every unknown, from ``(JᵀJ)⁻¹ σ²``
        (``inf`` for one the data do not determine).
    covariance : numpy.ndarray
        ``(JᵀJ)⁻¹ σ²``, in the order of ``unknowns``.
    unknowns : list
        The unknown symbols, in the order of ``covariance``.
    residuals : dict
        ``{name: model - data}`` over the data's times, NaN where a sample
        is missing (weighted residuals divide these by the weights).
    sigma : float
        The residuals' root mean square, ``sqrt(Σ r² / (m - n))``.
    success : bool
        ``least_squares``' verdict.
    message : str
        Its status in words.
    iterations : int
        Its iterations (Jacobian evaluations).
    evaluations : int
        The integrations it ran (finite differences included).
    wall_time : float
        The seconds the fit took.
    trajectory : multibody.results.Trajectory, optional
        The motion with the unknowns found, at the data's times.

    Examples
    --------
    See :func:`identify`, which makes one; the fields are attributes:

    >>> import numpy as np, sympy as sm
    >>> c = sm.Symbol('c')
    >>> fit = IdentificationResult({c: 0.4}, {}, {c: 0.01}, np.array([[1e-4]]), [c],
    ...                            {'x': np.zeros(3)}, 0.0, True, 'converged', 3, 9, 0.1)
    >>> fit.values
    {c: 0.4}
    """

    constants: dict
    initial_conditions: dict
    standard_errors: dict
    covariance: np.ndarray
    unknowns: list
    residuals: dict
    sigma: float
    success: bool
    message: str
    iterations: int
    evaluations: int
    wall_time: float
    trajectory: Trajectory | None = field(default=None, repr=False)

    @property
    def values(self) -> dict:
        """Every unknown found, constants and initial states: ``{symbol: value}``.

        Examples
        --------
        >>> import numpy as np, sympy as sm, sympy.physics.mechanics as me
        >>> c, x = sm.Symbol('c'), me.dynamicsymbols('x')
        >>> fit = IdentificationResult({c: 0.4}, {x: 1.0}, {c: 0.01, x: 0.02}, np.eye(2),
        ...                            [c, x], {}, 0.0, True, 'converged', 3, 9, 0.1)
        >>> fit.values
        {c: 0.4, x(t): 1.0}
        """
        return {**self.constants, **self.initial_conditions}


def _resolve(key: Any, table: Mapping[str, Any], what: str) -> Any:
    """The symbol ``key`` (a symbol or its name) names in ``table`` (name -> symbol)."""
    name = key if isinstance(key, str) else symbol_name(key) if isinstance(key, sm.Basic) else None
    if name is None or name not in table or (not isinstance(key, str) and table[name] != key):
        raise OptimizeInputError(f"{key!r} is not {what}; they are {', '.join(table)}")
    return table[name]


def _unknowns(system: Any, unknowns: Mapping) -> tuple[list, list, np.ndarray, np.ndarray]:
    """The unknown symbols, which are states, and their bounds."""
    if not isinstance(unknowns, Mapping) or not unknowns:
        raise OptimizeInputError("unknowns must be a non-empty dict {constant or state: (lo, hi)}")
    table = {symbol_name(s): s for s in system.constants_symbols}
    table.update({symbol_name(s): s for s in system.states})
    symbols, is_state, lo, hi = [], [], [], []
    for key, bound in unknowns.items():
        symbol = _resolve(key, table, "a constant or state of the system")
        if symbol in symbols:
            raise OptimizeInputError(f"unknown {symbol_name(symbol)} is given twice")
        if not (isinstance(bound, (tuple, list)) and len(bound) == 2):
            raise OptimizeInputError(
                f"the bounds of {symbol_name(symbol)} must be (lo, hi), not {bound!r}")
        low = -math.inf if bound[0] is None else float(bound[0])
        high = math.inf if bound[1] is None else float(bound[1])
        if not low < high or math.isnan(low) or math.isnan(high):
            raise OptimizeInputError(
                f"the bounds of {symbol_name(symbol)} are ({low:g}, {high:g}): need lo < hi")
        symbols.append(symbol)
        is_state.append(symbol in system.states)
        lo.append(low)
        hi.append(high)
    return symbols, is_state, np.array(lo), np.array(hi)


def _times(times: Any) -> np.ndarray:
    t = np.asarray(times, dtype=float)
    if t.ndim != 1 or t.size < 2:
        raise OptimizeInputError(f"times must be 1-D with 2 or more values, not shape {t.shape}")
    if not np.all(np.isfinite(t)):
        raise OptimizeInputError(f"times must be finite; times[{int(np.argmin(np.isfinite(t)))}] "
                                 f"is {t[np.argmin(np.isfinite(t))]}")
    steps = np.diff(t)
    if np.any(steps <= 0):
        i = int(np.argmax(steps <= 0))
        raise OptimizeInputError(f"times must be strictly increasing; times[{i + 1}] = "
                                 f"{t[i + 1]:g} follows times[{i}] = {t[i]:g}")
    return t


def _data(system: Any, data: Any, n_times: int) -> tuple[list[str], np.ndarray]:
    """The measured signals' names and their samples, times x signals."""
    names = [symbol_name(s) for s in system.states]
    if isinstance(data, (np.ndarray, list, tuple)):
        array = np.asarray(data, dtype=float)
        if array.shape != (n_times, len(names)):
            raise OptimizeInputError(
                f"data as an array must be times x states, ({n_times}, {len(names)}) for "
                f"states {', '.join(names)}; it is {array.shape}")
        columns = list(names)
    else:
        if hasattr(data, "columns") and hasattr(data, "to_numpy"):   # a pandas DataFrame
            data = {column: data[column].to_numpy() for column in data.columns}
        if not isinstance(data, Mapping) or not data:
            raise OptimizeInputError(
                "data must be a dict {state or output: samples}, a DataFrame or a times x "
                f"states array, not {type(data).__name__}")
        table = dict(zip(names, system.states))
        outputs = set(system.outputs)
        columns, rows = [], []
        for key, values in data.items():
            if isinstance(key, str) and key in outputs:
                column = key
            else:
                column = symbol_name(_resolve(key, table, "a state or output of the system "
                                              f"(outputs: {', '.join(outputs) or 'none'})"))
            samples = np.asarray(values, dtype=float)
            if samples.shape != (n_times,):
                raise OptimizeInputError(f"data[{column!r}] has shape {samples.shape}; it "
                                         f"needs one sample per time, ({n_times},)")
            if column in columns:
                raise OptimizeInputError(f"data gives {column} twice")
            columns.append(column)
            rows.append(samples)
        array = np.column_stack(rows)
    for j, column in enumerate(columns):
        if not np.any(np.isfinite(array[:, j])):
            raise OptimizeInputError(f"data[{column!r}] has no finite sample (all NaN)")
        if np.any(np.isinf(array[:, j])):
            raise OptimizeInputError(f"data[{column!r}] has an infinite sample; mark a "
                                     "missing one NaN")
    return columns, array


def _guess(system: Any, symbols: list, is_state: list, lo: np.ndarray, hi: np.ndarray,
           guess: Mapping | None) -> np.ndarray:
    """The starting values: given, else the system's own, else mid-bounds (clipped)."""
    table = {symbol_name(s): s for s in symbols}
    given = {} if guess is None else {
        _resolve(key, table, "one of the unknowns"): float(value) for key, value in guess.items()}
    x0 = np.empty(len(symbols))
    for i, (symbol, state) in enumerate(zip(symbols, is_state)):
        if symbol in given:
            value = given[symbol]
            if not lo[i] <= value <= hi[i]:
                raise OptimizeInputError(f"the guess of {symbol_name(symbol)}, {value:g}, is "
                                         f"outside its bounds ({lo[i]:g}, {hi[i]:g})")
        else:
            own = system.initial_conditions if state else system.constants
            value = float(own.get(symbol, 0.0 if state else math.nan))
            if not lo[i] <= value <= hi[i]:   # NaN too: no value of its own
                finite = [b for b in (lo[i], hi[i]) if math.isfinite(b)]
                value = (sum(finite) / len(finite)) if finite else 0.0
        x0[i] = value
    return x0


def _multiple_shooting(system: Any, trial: Any, symbols: list, is_state: list, lo: np.ndarray,
                       hi: np.ndarray, x0: np.ndarray, t: np.ndarray, run_times: np.ndarray,
                       measured: np.ndarray, scale: np.ndarray, columns: list,
                       state_columns: dict, segments: int, signals: Callable,
                       options: Mapping) -> np.ndarray:
    """The unknowns fitted by multiple shooting (a start for single shooting).

    Variables: the unknowns, then the states at the start of segments 1..S-1.
    Residuals: each segment's samples (its last sample is the next one's
    first), then the continuity defects (a segment's end minus the next
    one's start states), weighted :data:`DEFECT_WEIGHT` / (the state's data weight).
    """
    n_x, n_p = len(system.states), len(symbols)
    cuts = np.unique(np.linspace(0, t.size - 1, segments + 1).round().astype(int))
    n_s = cuts.size - 1
    own_ics = dict(system.initial_conditions)
    # Segment starts: the measured states where there is a sample, else the guess's motion.
    for symbol, state, value in zip(symbols, is_state, x0):
        (trial.initial_conditions if state else trial.constants)[symbol] = float(value)
    trial.times = run_times
    _, guessed = signals(run_times.size - t.size)
    z0 = guessed[cuts[1:-1]].copy()
    for j, c in enumerate(columns):
        if c in state_columns:
            samples = measured[cuts[1:-1], j]
            z0[:, state_columns[c]] = np.where(np.isfinite(samples), samples,
                                               z0[:, state_columns[c]])
    defect_weight = np.ones(n_x)
    for j, c in enumerate(columns):
        if c in state_columns:
            defect_weight[state_columns[c]] = DEFECT_WEIGHT / scale[j]
    masks = [np.isfinite(measured[cuts[s]:cuts[s + 1] + (s == n_s - 1)]) for s in range(n_s)]

    def residuals(v: np.ndarray) -> np.ndarray:
        parts, ends = [], []
        for symbol, state, value in zip(symbols, is_state, v[:n_p]):
            if not state:
                trial.constants[symbol] = float(value)
        z = v[n_p:].reshape(n_s - 1, n_x)
        for s in range(n_s):
            seg = t[cuts[s]:cuts[s + 1] + 1]
            if s == 0:
                trial.initial_conditions = own_ics
                for symbol, state, value in zip(symbols, is_state, v[:n_p]):
                    if state:
                        trial.initial_conditions[symbol] = float(value)
                times = run_times[:run_times.size - t.size + seg.size]
            else:
                trial.initial_conditions = dict(zip(system.states, map(float, z[s - 1])))
                times = seg
            trial.times = times
            model, states = signals(times.size - seg.size)
            rows = slice(0, seg.size - 1 + (s == n_s - 1))
            data = measured[cuts[s]:cuts[s] + seg.size - 1 + (s == n_s - 1)]
            parts.append(((model[rows] - data) / scale)[masks[s]])
            ends.append(states[-1])
        defects = (np.array(ends[:-1]) - z) * defect_weight
        return np.concatenate(parts + [defects.ravel()])

    # Which residual depends on which variable: the finite differences perturb together
    # the segment states that share no residual.
    counts = [int(m.sum()) for m in masks]
    n_rows = sum(counts) + (n_s - 1) * n_x
    sparsity = np.zeros((n_rows, n_p + (n_s - 1) * n_x), dtype=bool)
    sparsity[:, :n_p] = True
    first = np.concatenate([[0], np.cumsum(counts)])
    defect0 = sum(counts)
    for s in range(1, n_s):
        cols = slice(n_p + (s - 1) * n_x, n_p + s * n_x)
        sparsity[first[s]:first[s + 1], cols] = True
        sparsity[defect0 + (s - 1) * n_x:defect0 + s * n_x, cols] = True   # z_s in defect s-1
        if s < n_s - 1:
            sparsity[defect0 + s * n_x:defect0 + (s + 1) * n_x, cols] = True  # end of s
    start = np.concatenate([x0, z0.ravel()])
    fit = least_squares(residuals, start, bounds=(np.r_[lo, np.full(z0.size, -np.inf)],
                                                  np.r_[hi, np.full(z0.size, np.inf)]),
                        jac_sparsity=sparsity, **{"x_scale": "jac", **options})
    trial.initial_conditions = own_ics
    return np.clip(fit.x[:n_p], lo, hi)


def identify(system: Any, unknowns: Mapping, data: Any, times: Any, guess: Mapping | None = None,
             *, weights: Mapping | None = None, start: float | None = None,
             segments: int | None = None, rtol: float | None = None,
             atol: float | None = None, **least_squares_options: Any) -> IdentificationResult:
    """Fit constants (and initial states) of ``system`` to measured motion.

    Parameters
    ----------
    system : multibody.System
        The model, with every other constant, input and initial state set.
        It is not changed: a copy is integrated.
    unknowns : dict
        ``{constant or state: (lo, hi)}`` (symbols or names; None for an
        open end). A state stands for its initial value.
    data : dict, pandas.DataFrame or numpy.ndarray
        ``{state or output: samples over times}``, a DataFrame with such
        columns, or an array ``times x states`` (every state, in order).
        NaN marks a missing sample.
    times : array_like
        The sample times, strictly increasing.
    guess : dict, optional
        Starting values of some unknowns (inside their bounds); the others
        start at the system's value (or mid-bounds if that is outside).
    weights : dict, optional
        ``{signal: scale}`` dividing that signal's residuals (its noise
        level, to compare signals in different units); default 1.
    start : float, optional
        The time the initial states hold at (default ``times[0]``).
    segments : int, optional
        Multiple shooting first, for long or unstable motions a guess sends
        far off: the times cut into this many segments, each integrated from
        states of its own (started from the measured states, else from the
        guess's motion) tied to its neighbours' ends by penalized
        continuity defects; single shooting then finishes from there (and
        gives the standard errors). Systems without constraints only.
    rtol, atol : float, optional
        The integrator's tolerances (default 1e-9).
    **least_squares_options
        Passed to :func:`scipy.optimize.least_squares` (``x_scale``,
        ``diff_step``, ``max_nfev``, ...).

    Returns
    -------
    IdentificationResult
        The unknowns found, their standard errors and covariance, the
        residuals and the fitted motion.

    Raises
    ------
    OptimizeInputError
        For bad input, before any integration: an unknown or a data column
        that is not the system's, bounds with lo >= hi, a guess outside its
        bounds, data of the wrong shape or with no finite sample, times not
        strictly increasing.

    Examples
    --------
    >>> import numpy as np
    >>> from multibody.models import mass_spring_damper
    >>> sys = mass_spring_damper(c=0.4, k=4.0)
    >>> t = np.linspace(0.0, 10.0, 101)
    >>> x = sys.integrate()[::2, 0]           # the system's times are 0, 0.05, ... 10
    >>> fit = identify(sys, {'c': (0.0, 5.0), 'k': (0.1, 20.0)}, {'x': x}, t,
    ...                guess={'c': 1.0, 'k': 2.0})
    >>> fit.success, {str(s): round(v, 6) for s, v in fit.constants.items()}
    (True, {'c': 0.4, 'k': 4.0})
    """
    symbols, is_state, lo, hi = _unknowns(system, unknowns)
    t = _times(times)
    columns, measured = _data(system, data, t.size)
    x0 = _guess(system, symbols, is_state, lo, hi, guess)
    scale = np.ones(len(columns))
    for key, value in (weights or {}).items():
        name = key if isinstance(key, str) else symbol_name(key)
        if name not in columns:
            raise OptimizeInputError(f"weights[{name!r}]: {name} is not in the data "
                                     f"({', '.join(columns)})")
        if not (float(value) > 0 and math.isfinite(float(value))):
            raise OptimizeInputError(f"weights[{name!r}] must be a positive number, not {value!r}")
        scale[columns.index(name)] = float(value)
    t0 = t[0] if start is None else float(start)
    if t0 > t[0]:
        raise OptimizeInputError(f"start = {t0:g} is after the first sample time {t[0]:g}")
    if segments is not None:
        equations = system.equations
        if len(equations.configuration_constraints) or len(equations.velocity_constraints):
            raise OptimizeInputError("segments= (multiple shooting) is for systems without "
                                     "constraints: a segment's free states would violate them")
        if not 2 <= int(segments) <= t.size - 1:
            raise OptimizeInputError(f"segments = {segments} must be from 2 to the number of "
                                     f"times - 1, {t.size - 1}")

    trial = copy.copy(system)      # the user's system keeps its own numbers
    run_times = t if t0 == t[0] else np.concatenate([[t0], t])
    state_columns = {symbol_name(s): i for i, s in enumerate(system.states)}
    mask = np.isfinite(measured)
    observed = measured[mask]
    weight = np.broadcast_to(scale, measured.shape)[mask]

    integrations = [0]

    def signals(skip: int) -> tuple[np.ndarray, np.ndarray]:
        """Integrate ``trial``: the data's signals and the states, after ``skip`` rows."""
        integrations[0] += 1
        states = trial.integrate(rtol=rtol, atol=atol, progress=False)[skip:]
        if any(c not in state_columns for c in columns):
            results = trial.results
            return np.column_stack([
                states[:, state_columns[c]] if c in state_columns
                else np.asarray(results[c])[skip:] for c in columns]), states
        return states[:, [state_columns[c] for c in columns]], states

    def simulate(x: np.ndarray) -> np.ndarray:
        for symbol, state, value in zip(symbols, is_state, x):
            (trial.initial_conditions if state else trial.constants)[symbol] = float(value)
        trial.times = run_times
        return signals(run_times.size - t.size)[0]

    began = time.perf_counter()
    if segments is not None:
        x0 = _multiple_shooting(system, trial, symbols, is_state, lo, hi, x0, t, run_times,
                                measured, scale, columns, state_columns, int(segments),
                                signals, least_squares_options)

    def residuals(x: np.ndarray) -> np.ndarray:
        return (simulate(x)[mask] - observed) / weight

    options = {"x_scale": "jac", **least_squares_options}
    fit = least_squares(residuals, x0, bounds=(lo, hi), **options)
    wall = time.perf_counter() - began

    m, n = observed.size, len(symbols)
    sigma2 = float(2.0 * fit.cost / (m - n)) if m > n else math.nan
    jac = np.asarray(fit.jac)
    covariance = np.linalg.pinv(jac.T @ jac) * sigma2
    rank = np.linalg.matrix_rank(jac)
    errors = np.sqrt(np.abs(np.diag(covariance))) if rank == n else np.full(n, math.inf)
    model = simulate(fit.x)       # leaves trial.results at the solution
    residual = np.where(mask, model - measured, np.nan)
    found = dict(zip(symbols, (float(v) for v in fit.x)))
    return IdentificationResult(
        constants={s: found[s] for s, st in zip(symbols, is_state) if not st},
        initial_conditions={s: found[s] for s, st in zip(symbols, is_state) if st},
        standard_errors=dict(zip(symbols, (float(e) for e in errors))),
        covariance=covariance, unknowns=list(symbols),
        residuals={c: residual[:, j] for j, c in enumerate(columns)},
        sigma=math.sqrt(sigma2) if sigma2 == sigma2 else math.nan,
        success=bool(fit.success), message=str(fit.message), iterations=int(fit.njev or 0),
        evaluations=integrations[0], wall_time=wall, trajectory=trial.results)
