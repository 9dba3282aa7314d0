"""The expressions of ``mb_eval`` after hoisting: what the C and the JavaScript sources print.

:func:`prepare` splits the flat expressions (kinematics, mass matrix, forcing)
and hoists what depends on the constants only (:mod:`multibody.codegen.hoist`);
:func:`evaluate_targets` says what ``mb_eval`` writes, and with what expression.

Examples
--------
>>> from multibody.models import mass_spring_damper
>>> from multibody.codegen.numpy_engine import NumpyEngine
>>> sys = mass_spring_damper()
>>> prep = prepare(sys.equations, NumpyEngine(sys.equations, {}).plain_expressions())
>>> evaluate_targets(prep)[0]
['kin[0]', 'M[0]', 'f[0]']
"""

from __future__ import annotations

from dataclasses import dataclass, field

import sympy as sm

from ..dag import gc_paused
from ..equations import EquationsOfMotion
from .hoist import hoist_constants

__all__ = ["Prepared", "evaluate_targets", "is_symmetric", "prepare"]


def is_symmetric(mass: list[list[sm.Expr]]) -> bool:
    """Whether the mass matrix is structurally symmetric (cheap: no simplification)."""
    n = len(mass)
    return all(mass[i][j] == mass[j][i] for i in range(n) for j in range(i))


def _split(equations: EquationsOfMotion, flat: list[sm.Expr]):
    n_q = len(equations.coordinates)
    n_m = equations.mass_matrix.shape[0]
    kin = flat[:n_q]
    mass = [flat[n_q + i * n_m:n_q + (i + 1) * n_m] for i in range(n_m)]
    forcing = flat[n_q + n_m * n_m:]
    return kin, mass, forcing


@dataclass
class Prepared:
    """The expressions of ``mb_eval`` after hoisting, shared by both sources.

    ``kin``, ``mass`` (full, square: the upper triangle of a symmetric one
    refers to the lower) and ``forcing`` are the hoisted expressions; the
    ``constants`` ``{k_i: expression}`` are what ``mb_constants`` computes,
    in order (a later one may use an earlier one).

    For equations with a ``program``,
    ``program`` is its varying part ``[(z_i, expression), ...]``, in order:
    ``mb_eval`` computes it first, and ``kin``, ``mass`` and ``forcing``
    refer to the ``z_i``. The program's constant part is in ``constants``.
    """

    kin: list
    mass: list
    forcing: list
    constants: dict
    symmetric: bool
    program: list = field(default_factory=list)
    #: ``M`` is the identity (the articulated-body forming gives ``f = u'``):
    #: the C neither writes nor factors it.
    identity: bool = False
    #: ``evaluation_program()``'s result, once made (``mb_eval`` and the
    #: Jacobians share it).
    evaluation: tuple | None = field(default=None, repr=False, compare=False)


@gc_paused
def prepare(equations: EquationsOfMotion, flat: list[sm.Expr],
            program: list | None = None) -> Prepared:
    """Hoist the constant parts of ``flat`` (see :mod:`multibody.codegen.hoist`).

    Parameters
    ----------
    equations : EquationsOfMotion
    flat : list of sympy.Expr
        :meth:`Engine.plain_expressions`: kinematics, ``M`` row-major, ``f``.
    program : list of (symbol, expression), optional
        :meth:`Engine.plain_program` (the program with the input expressions
        compiled in); default the equations' own
        :meth:`~multibody.equations.EquationsOfMotion.plain_program`.
    """
    eom = equations
    if program is None:
        program = eom.plain_program() if eom.program else []
    n_q, n_m = len(eom.coordinates), eom.mass_matrix.shape[0]
    kin, mass, forcing = _split(eom, flat)
    symmetric = n_m > 0 and is_symmetric(mass)
    # Symmetric: only the lower triangle is computed (all Cholesky reads).
    cells = [(i, j) for i in range(n_m) for j in range(i + 1 if symmetric else n_m)]
    exprs = kin + [mass[i][j] for i, j in cells] + forcing
    plain = eom.plain_symbols
    varying = set(plain["x"]) | set(plain["r"]) | {plain["t"]}
    fixed_program, moving = [], []
    for symbol, expr in program:
        # In order: an assignment varies if it uses anything varying.
        if expr.free_symbols & varying:
            varying.add(symbol)
            moving.append(symbol)
        else:
            fixed_program.append((symbol, expr))
    if program:
        # The program's constant part is the hoisting: SymPy-formed equations
        # need hoist_constants to find it in expanded sums, a program has it
        # as assignments already (and rewriting them all cost more than it saved).
        values = dict(program)
        constants = dict(fixed_program)
        program = [(s, values[s]) for s in moving]
    else:
        exprs, constants = hoist_constants(exprs, varying, prefix="k_")
    full = [[None] * n_m for _ in range(n_m)]
    for (i, j), e in zip(cells, exprs[n_q:n_q + len(cells)]):
        full[i][j] = e
        if symmetric:
            full[j][i] = e
    # Only for a program: its C (program_c) is what leaves M unwritten.
    identity = bool(program or eom.program) and symmetric and all(
        full[i][j] == (1 if i == j else 0) for i in range(n_m) for j in range(i + 1))
    return Prepared(exprs[:n_q], full, exprs[n_q + len(cells):], constants, symmetric,
                    program, identity=identity)


def evaluate_targets(prep: Prepared) -> tuple[list[str], list]:
    """What ``evaluate`` writes: ``kin[i]``, ``M[i*n+j]`` (the lower triangle of a
    symmetric M) and ``f[i]``, and the expression of each (the C, its program form and
    the JavaScript all write these)."""
    n_m = len(prep.mass)
    targets = [f"kin[{i}]" for i in range(len(prep.kin))]
    exprs = list(prep.kin)
    for i in range(n_m):
        for j in range(i + 1 if prep.symmetric else n_m):
            targets.append(f"M[{i * n_m + j}]")
            exprs.append(prep.mass[i][j])
    targets += [f"f[{i}]" for i in range(n_m)]
    exprs += prep.forcing
    return targets, exprs
