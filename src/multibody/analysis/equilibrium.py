"""Equilibria and steady motions: coordinates where the speeds stop changing.

:func:`equilibrium` (``System.equilibrium``) solves for the coordinates
that are not fixed so that every independent speed derivative vanishes,
``u_i' = 0``, with the speeds held at zero (or at values given in ``fixed``:
a steady motion, such as a bicycle rolling upright at 5 m/s) and the
dependent states following from the constraints. It is Gauss-Newton with a
backtracking line search on the compiled, exact Jacobian
(:class:`~multibody.codegen.functions.LinearFunctions`), composed with the
tangent of the constraint manifold; a rank-deficient Jacobian (an ignorable
coordinate, which no acceleration depends on) is handled by least squares,
which leaves such a coordinate where it started.

Specified inputs not fixed are evaluated at every iterate, so a feedback law
(``F = -k_p q``, or a function of the state) holds at the equilibrium found;
its part of the Jacobian, ``d(x')/dr dr/dx``, is taken by central
differences of the inputs (only the Newton steps use it, not the answer).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping

import numpy as np

from ..equations import EquationsOfMotion, symbol_name
from ..errors import ConvergenceError, InputError
from .compiled import AnalysedSystem, constraint_solver, linear_functions
from .points import constants_vector, input_values, inputs_follow_states, parse_point

__all__ = ["equilibrium"]


def equilibrium(system: AnalysedSystem, guess: Mapping | None = None,
                fixed: Mapping | None = None, tol: float = 1e-10,
                max_iterations: int = 100) -> dict:
    """An equilibrium (or steady motion) of ``system``: see :meth:`System.equilibrium`."""
    eom = system.equations
    guess = parse_point(guess, "guess", eom.coordinates)
    fixed = parse_point(fixed, "fixed", eom.states, eom.specifieds)
    both = set(guess) & set(fixed)
    if both:
        raise InputError(f"{', '.join(symbol_name(s) for s in both)} is both fixed and "
                         "guessed: give it in one of them")
    if not (isinstance(tol, (int, float)) and np.isfinite(tol) and tol > 0):
        raise InputError(f"tol must be a positive number, not {tol!r}")
    n_q = len(eom.coordinates)
    index = {s: i for i, s in enumerate(eom.states)}
    held = {index[s] for s in fixed if s in index}
    # Coordinates start from the guess, else the initial conditions; speeds
    # are zero unless fixed.
    x = np.array([fixed.get(s, guess.get(s, system.initial_conditions.get(s, 0.0)))
                  if i < n_q else fixed.get(s, 0.0) for i, s in enumerate(eom.states)])
    p = constants_vector(system, eom.constants)
    t = float(system.times[0]) if len(system.times) else 0.0
    given_inputs = {s: v for s, v in fixed.items() if s not in index}
    feedback = inputs_follow_states(system, given_inputs)
    r = input_values(system, x, t, given_inputs)

    def inputs_at(x: np.ndarray) -> np.ndarray:
        return input_values(system, x, t, given_inputs) if feedback else r
    solver = constraint_solver(system)
    functions = linear_functions(system)
    part = None
    if solver is not None:
        part = solver.partition(t, x, p, r, prefer=[i for i in range(len(x)) if i not in held])
        clash = held & set(part.dependent)
        if clash:
            names = ", ".join(symbol_name(eom.states[i]) for i in sorted(clash))
            raise InputError(
                f"fixed gives {names}, which the constraints determine (dependent "
                "states): fix independent ones instead")
    dependent = set(part.dependent) if part is not None else set()
    free = [i for i in range(n_q) if i not in held and i not in dependent]
    rows = list(part.independent_u) if part is not None else list(range(n_q, len(x)))
    where = "the equilibrium iteration"

    def complete(values: np.ndarray) -> np.ndarray:
        if solver is not None and part is not None:   # both or neither
            return solver.solve(t, values, p, r, part, where)
        return values

    def evaluate(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        evaluated = functions.evaluate(t, x, p, inputs_at(x))
        if evaluated is None:
            raise InputError(
                "the mass matrix is singular at "
                + ", ".join(f"{symbol_name(s)} = {v:.6g}" for s, v in zip(eom.states, x))
                + ": give another guess")
        xdot, jx, jr = evaluated
        if feedback:
            jx = jx + jr @ _input_jacobian(inputs_at, x)
        if not (np.all(np.isfinite(xdot)) and np.all(np.isfinite(jx))):
            raise InputError("the equations are not finite at "
                             + ", ".join(f"{symbol_name(s)} = {v:.6g}"
                                         for s, v in zip(eom.states, x)))
        if solver is not None and part is not None:
            tangent, _ = solver.tangent(t, x, p, r, part)
            columns = [list(part.independent).index(i) for i in free]
            jacobian = (jx[rows] @ tangent)[:, columns]
        else:
            jacobian = jx[np.ix_(rows, free)]
        return xdot[rows], jacobian

    x = complete(x)
    residual, jacobian = evaluate(x)
    norm = _norm(residual)
    for _ in range(max_iterations):
        if norm <= tol or not free:
            break
        step = np.linalg.lstsq(jacobian, -residual, rcond=None)[0]
        for _ in range(40):  # backtracking line search
            trial = x.copy()
            trial[free] += step
            try:
                trial = complete(trial)
                trial_residual, trial_jacobian = evaluate(trial)
            except (ConvergenceError, InputError):
                trial_residual = None
            if trial_residual is not None and _norm(trial_residual) < norm:
                break
            step = step / 2
        else:
            break
        x, residual, jacobian = trial, trial_residual, trial_jacobian
        norm = _norm(residual)
    if norm <= tol:
        _require_steady(eom, functions.evaluate(t, x, p, inputs_at(x)), x, rows, held,
                        _input_jacobian(inputs_at, x) if feedback else None)
        return {s: float(v) for s, v in zip(eom.states, x)}
    worst = int(np.argmax(np.abs(residual)))
    speeds = ", ".join(f"{symbol_name(eom.states[i])}' = {v:.3g}"
                       for i, v in zip(rows, residual))
    reached = ", ".join(f"{symbol_name(eom.states[i])} = {x[i]:.6g}" for i in free)
    raise ConvergenceError(
        f"no equilibrium found from the guess: the speed derivatives are still {speeds} "
        f"(largest: {symbol_name(eom.states[rows[worst]])}', tolerance {tol:g})"
        + (f" at {reached}" if reached else " and no coordinate is free to move")
        + ". Try another guess (with these fixed values and inputs there may be no "
        "equilibrium)", residual=residual,
        state={s: float(v) for s, v in zip(eom.states, x)})


def _require_steady(eom: EquationsOfMotion, evaluated: tuple[np.ndarray, np.ndarray, np.ndarray],
                    x: np.ndarray, rows: list, held: set, dr_dx: np.ndarray | None) -> None:
    """The point found stays put (or, with speeds fixed, in steady motion), or ConvergenceError.

    ``u_i' = 0`` at one instant is not enough: with the speeds at zero the
    coordinates must not move (kinematics other than ``q' = u`` can move
    them), and with a speed fixed at a value the coordinates it moves must be
    ones no acceleration depends on, so that ``u_i'`` stays zero:
    ``d(u_i')/dt = d(u_i')/dx x' = 0``.
    """
    xdot, jx, jr = evaluated
    if dr_dx is not None:
        jx = jx + jr @ dr_dx
    n_q = len(eom.coordinates)
    state = {s: float(v) for s, v in zip(eom.states, x)}
    named = ", ".join(f"{symbol_name(s)} = {v:.6g}" for s, v in state.items())
    moving = [i for i in range(n_q) if abs(xdot[i]) > 1e-8 * (1.0 + np.abs(x).max())]
    if moving and not any(x[i] != 0.0 for i in held if i >= n_q):
        rates = ", ".join(f"{symbol_name(eom.states[i])}' = {xdot[i]:.3g}" for i in moving)
        raise ConvergenceError(
            f"at {named} the speed derivatives vanish but the coordinates still move "
            f"({rates}): with these speeds the kinematic equations do not hold them still, "
            "so this is no equilibrium. Fix the speeds at values where they do",
            residual=xdot[moving], state=state)
    drift = jx[rows] @ xdot
    scale = 1.0 + np.abs(jx[rows]).max(initial=0.0) * np.abs(xdot).max(initial=0.0)
    if np.abs(drift).max(initial=0.0) > 1e-8 * scale:
        worst = int(np.argmax(np.abs(drift)))
        rates = ", ".join(f"{symbol_name(eom.states[i])}' = {xdot[i]:.3g}" for i in moving)
        raise ConvergenceError(
            f"at {named} the speed derivatives vanish only for an instant: "
            f"{symbol_name(eom.states[rows[worst]])}' changes at {drift[worst]:.3g} per second "
            f"as the coordinates move ({rates}), so this is no steady motion. A fixed speed "
            "makes one only through coordinates no acceleration depends on (ignorable ones, "
            "such as a cart's position)", residual=drift, state=state)


def _input_jacobian(inputs_at: Callable[[np.ndarray], np.ndarray], x: np.ndarray) -> np.ndarray:
    """``dr/dx`` by central differences (inputs may be Python functions)."""
    columns = []
    for j in range(len(x)):
        h = 1e-6 * max(1.0, abs(x[j]))
        up, down = x.copy(), x.copy()
        up[j] += h
        down[j] -= h
        columns.append((inputs_at(up) - inputs_at(down)) / (2 * h))
    return np.column_stack(columns) if columns else np.zeros((len(inputs_at(x)), 0))


def _norm(values: np.ndarray) -> float:
    return float(np.max(np.abs(values))) if len(values) else 0.0
