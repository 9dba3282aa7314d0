"""Generated C for the blocks of a problem: values, sparse Jacobian, exact sparse Hessian.

For each :class:`~multibody.optimize.collocation.Block` the derivatives are
taken symbolically (first derivatives of the constraints and the objective,
the second derivatives of ``σ J + Σ λ_i c_i``: the Hessian of the
Lagrangian, lower triangle), their structural nonzeros found once, shared
work found by one pass of common subexpressions, and printed as C with the
printer of :mod:`multibody.codegen.c_printer`. Each function loops over the
block's instances::

    void <name>_eval(int n, const double *V, const double *P, const double *k,
                     double *c, double *J);
    void <name>_jac(int n, ..., double *jac, double *grad);
    void <name>_hess(int n, ..., const double *lam, double sigma, double *hess);

``V`` holds each instance's local variables (row by row), ``P`` its
parameters, ``k`` the model's constants. The library is compiled once and
kept in multibody's cache (:mod:`multibody.codegen.cache`) under a key of
the symbolic blocks and the compiler.

Examples
--------
>>> import sympy as sm
>>> from multibody.optimize.collocation import Block
>>> x, y = sm.symbols('x y', real=True)
>>> block = Block('b', (x, y), (), (x * y,), x ** 2)
>>> derivatives(block).jacobian
[(0, 0), (0, 1)]
"""

from __future__ import annotations

import ctypes
import hashlib
import json
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
import sympy as sm

from ..codegen import cache
from ..codegen.c_printer import ArrayCPrinter, common_subexpressions
from ..codegen.compile import find_compiler
from .collocation import Block

__all__ = ["BlockDerivatives", "derivatives", "Structure", "Sparsity", "sparsity",
           "CompiledBlocks", "compile_blocks", "GENERATOR_VERSION"]

#: Bump when the generated C changes meaning: it is part of the cache key.
GENERATOR_VERSION = "optimize-1"
_P = ctypes.c_void_p


@dataclass(frozen=True)
class BlockDerivatives:
    """A block's symbolic first and second derivatives, with their sparsity.

    ``jacobian`` lists ``(row, column)`` of the constraints' nonzeros,
    ``gradient`` the columns of the objective's, ``hessian`` ``(row, column)``
    (row >= column) of the Lagrangian's; the ``*_exprs`` hold the expressions.
    """

    block: Block
    jacobian: list
    jacobian_exprs: list
    gradient: list
    gradient_exprs: list
    hessian: list
    hessian_exprs: list
    multipliers: tuple
    sigma: sm.Symbol


def derivatives(block: Block) -> BlockDerivatives:
    """The symbolic derivatives of ``block`` with respect to its variables.

    Free constants and a free duration are among ``block.variables``: they
    are differentiated like the states.
    """
    index = {v: j for j, v in enumerate(block.variables)}
    lam = tuple(sm.symbols(f"lambda_0:{len(block.constraints)}", real=True)) \
        if block.constraints else ()
    sigma = sm.Symbol("sigma", real=True)
    jac, jac_exprs = [], []
    hess: dict[tuple[int, int], sm.Expr] = {}

    def second(first: sm.Expr, j: int, weight: sm.Expr) -> None:
        for v in first.free_symbols:
            l = index.get(v)
            if l is None or l > j:
                continue
            d2 = sm.diff(first, v)
            if d2 != 0:
                hess[(j, l)] = hess.get((j, l), sm.S.Zero) + weight * d2

    for i, c in enumerate(block.constraints):
        for j in sorted(index[v] for v in sm.sympify(c).free_symbols if v in index):
            d = sm.diff(c, block.variables[j])
            if d != 0:
                jac.append((i, j))
                jac_exprs.append(d)
                second(d, j, lam[i])
    grad, grad_exprs = [], []
    objective = sm.sympify(block.objective)
    for j in sorted(index[v] for v in objective.free_symbols if v in index):
        d = sm.diff(objective, block.variables[j])
        if d != 0:
            grad.append(j)
            grad_exprs.append(d)
            second(d, j, sigma)
    keys = sorted(hess)
    return BlockDerivatives(block, jac, jac_exprs, grad, grad_exprs, keys,
                            [hess[k] for k in keys], lam, sigma)


def _function(name: str, params: str, per_instance: list[str], targets: list[str],
              exprs: list, names: dict, prefix: str) -> str:
    printer = ArrayCPrinter(dict(names))
    replacements, reduced = common_subexpressions(exprs, prefix) if exprs else ([], [])
    body = []
    for i, (symbol, expr) in enumerate(replacements):
        printer._names[symbol] = f"{prefix}{i}"
        body.append(f"        const double {prefix}{i} = {printer.doprint(expr)};")
    for target, expr in zip(targets, reduced):
        body.append(f"        {target} = {printer.doprint(expr)};")
    return "\n".join([f"void {name}({params})", "{", "    for (int i = 0; i < n; ++i) {",
                      *per_instance, *body, "    }", "}", ""])


def _source(blocks: list[BlockDerivatives], constants: tuple) -> str:
    parts = ["#include <math.h>", ""]
    for d in blocks:
        b = d.block
        nv, npar, nc, nj, ng, nh = (len(b.variables), len(b.parameters), len(b.constraints),
                                    len(d.jacobian), len(d.gradient), len(d.hessian))
        names = {v: f"v[{j}]" for j, v in enumerate(b.variables)}
        names.update({s: f"par[{j}]" for j, s in enumerate(b.parameters)})
        names.update({s: f"k[{j}]" for j, s in enumerate(constants) if s not in names})
        names.update({s: f"lam[{j}]" for j, s in enumerate(d.multipliers)})
        names[d.sigma] = "sigma"
        head = (f"        const double *v = V + (long)i * {nv}; "
                f"const double *par = P + (long)i * {max(npar, 1)}; (void)par;")
        common = "int n, const double *V, const double *P, const double *k"
        parts.append(_function(
            f"{b.name}_eval", common + ", double *c, double *J",
            [head, f"        double *out = c + (long)i * {max(nc, 1)}; (void)out;"],
            [f"out[{i}]" for i in range(nc)] + ["J[i]"],
            [*b.constraints, b.objective], names, "e"))
        parts.append(_function(
            f"{b.name}_jac", common + ", double *jac, double *grad",
            [head, f"        double *out = jac + (long)i * {max(nj, 1)}; (void)out;",
             f"        double *g = grad + (long)i * {max(ng, 1)}; (void)g;"],
            [f"out[{i}]" for i in range(nj)] + [f"g[{i}]" for i in range(ng)],
            [*d.jacobian_exprs, *d.gradient_exprs], names, "e"))
        parts.append(_function(
            f"{b.name}_hess", common + ", const double *lambda, double sigma, double *hess",
            [head, f"        const double *lam = lambda + (long)i * {max(nc, 1)}; (void)lam;",
             f"        double *out = hess + (long)i * {max(nh, 1)}; (void)out;"],
            [f"out[{i}]" for i in range(nh)], d.hessian_exprs, names, "e"))
    return "\n".join(parts)


def _key(blocks: list[Block], constants: tuple, identity: str) -> str:
    digest = hashlib.sha256()
    digest.update(GENERATOR_VERSION.encode())
    digest.update(Path(__file__).read_bytes())
    digest.update(identity.encode())
    digest.update(sm.srepr(tuple(constants)).encode())
    for b in blocks:
        digest.update(sm.srepr((b.name, b.variables, b.parameters, b.constraints,
                                b.objective)).encode())
    return digest.hexdigest()


@dataclass(frozen=True)
class Structure:
    """What the evaluation needs of a block once compiled: its sizes and nonzeros."""

    name: str
    n_variables: int
    n_parameters: int
    n_constraints: int
    jacobian: list
    gradient: list
    hessian: list

    @classmethod
    def of(cls, d: BlockDerivatives) -> Structure:
        """The structure of the derived block ``d``."""
        b = d.block
        return cls(b.name, len(b.variables), len(b.parameters), len(b.constraints),
                   [list(e) for e in d.jacobian], list(d.gradient),
                   [list(e) for e in d.hessian])


@dataclass(frozen=True)
class Sparsity:
    """Where each block's instances sit in the whole program, and its nonzeros there.

    ``rows[name]`` are the constraint rows of block ``name`` (``shapes[name]``:
    instances by constraints), the Jacobian's and the objective gradient's
    nonzeros in global columns, and the Hessian's lower triangle with each
    block entry's place in it (``hessian_inverse``: repeated pairs summed).
    """

    rows: dict[str, slice]
    shapes: dict[str, tuple[int, int]]
    jacobian_rows: np.ndarray
    jacobian_cols: np.ndarray
    gradient_cols: np.ndarray
    hessian_rows: np.ndarray
    hessian_cols: np.ndarray
    hessian_inverse: np.ndarray

    @property
    def n_constraints(self) -> int:
        """Constraint rows of all blocks."""
        return sum(n * nc for n, nc in self.shapes.values())


def sparsity(instances: dict[str, tuple[np.ndarray, np.ndarray]],
             structures: dict[str, Structure], n_variables: int) -> Sparsity:
    """The global sparsity of ``instances`` (``{block: (variable indices, parameters)}``).

    Constraint rows run block after block in the order of ``instances``, and
    within a block instance after instance.
    """
    rows, cols, grad_cols, h_rows, h_cols = [], [], [], [], []
    slices: dict[str, slice] = {}
    shapes: dict[str, tuple[int, int]] = {}
    offset = 0
    for name, (index, _) in instances.items():
        st = structures[name]
        n_inst, nc = index.shape[0], st.n_constraints
        slices[name] = slice(offset, offset + n_inst * nc)
        shapes[name] = (n_inst, nc)
        if st.jacobian:
            local = np.array(st.jacobian, dtype=np.intp)
            rows.append((offset + np.arange(n_inst)[:, None] * nc + local[None, :, 0]).ravel())
            cols.append(index[:, local[:, 1]].ravel())
        if st.gradient:
            grad_cols.append(index[:, np.array(st.gradient, dtype=np.intp)].ravel())
        if st.hessian:
            local = np.array(st.hessian, dtype=np.intp)
            a, b = index[:, local[:, 0]].ravel(), index[:, local[:, 1]].ravel()
            h_rows.append(np.maximum(a, b))
            h_cols.append(np.minimum(a, b))
        offset += n_inst * nc

    def joined(parts: list) -> np.ndarray:
        return np.concatenate(parts) if parts else np.zeros(0, dtype=np.intp)

    pairs = joined(h_rows).astype(np.int64) * n_variables + joined(h_cols)
    unique, inverse = np.unique(pairs, return_inverse=True)
    return Sparsity(slices, shapes, joined(rows), joined(cols), joined(grad_cols),
                    (unique // n_variables).astype(np.intp),
                    (unique % n_variables).astype(np.intp), inverse)


class CompiledBlocks:
    """The compiled library of a problem's blocks, called through :mod:`ctypes`.

    Parameters
    ----------
    structures : dict
        ``{name: Structure}`` of the blocks.
    library : ctypes.CDLL
        Their compiled functions (see :func:`compile_blocks`).
    """

    def __init__(self, structures: dict[str, Structure], library: ctypes.CDLL) -> None:
        self.structures = structures
        self.library = library
        self._fns = {}
        for name in structures:
            ev, jac, hess = (getattr(library, f"{name}_{w}") for w in ("eval", "jac", "hess"))
            ev.argtypes = [ctypes.c_int, _P, _P, _P, _P, _P]
            jac.argtypes = [ctypes.c_int, _P, _P, _P, _P, _P]
            hess.argtypes = [ctypes.c_int, _P, _P, _P, _P, ctypes.c_double, _P]
            for f in (ev, jac, hess):
                f.restype = None
            self._fns[name] = (ev, jac, hess)

    @staticmethod
    def _ptr(a: np.ndarray) -> int:
        return a.__array_interface__["data"][0]

    def evaluate(self, name: str, V: np.ndarray, P: np.ndarray, k: np.ndarray
                 ) -> tuple[np.ndarray, np.ndarray]:
        """Constraint values ``(n, nc)`` and objective terms ``(n,)`` of block ``name``."""
        s = self.structures[name]
        n = V.shape[0]
        c = np.empty((n, max(s.n_constraints, 1)))
        J = np.empty(n)
        self._fns[name][0](n, self._ptr(V), self._ptr(P), self._ptr(k), self._ptr(c),
                           self._ptr(J))
        return c[:, :s.n_constraints], J

    def jacobian(self, name: str, V: np.ndarray, P: np.ndarray, k: np.ndarray
                 ) -> tuple[np.ndarray, np.ndarray]:
        """Jacobian nonzeros ``(n, nnz)`` and objective gradient nonzeros ``(n, ng)``."""
        s = self.structures[name]
        n = V.shape[0]
        jac = np.empty((n, max(len(s.jacobian), 1)))
        grad = np.empty((n, max(len(s.gradient), 1)))
        self._fns[name][1](n, self._ptr(V), self._ptr(P), self._ptr(k), self._ptr(jac),
                           self._ptr(grad))
        return jac[:, :len(s.jacobian)], grad[:, :len(s.gradient)]

    def hessian(self, name: str, V: np.ndarray, P: np.ndarray, k: np.ndarray,
                lam: np.ndarray, sigma: float) -> np.ndarray:
        """Lagrangian Hessian nonzeros ``(n, nnz)`` (lower triangle) of block ``name``."""
        s = self.structures[name]
        n = V.shape[0]
        hess = np.empty((n, max(len(s.hessian), 1)))
        lam = np.ascontiguousarray(lam, dtype=float)
        if lam.size == 0:
            lam = np.zeros(n)
        self._fns[name][2](n, self._ptr(V), self._ptr(P), self._ptr(k), self._ptr(lam),
                           float(sigma), self._ptr(hess))
        return hess[:, :len(s.hessian)]


def _load(path: str) -> ctypes.CDLL:
    return ctypes.CDLL(path)


def compile_blocks(blocks: list[Block], constants: tuple) -> CompiledBlocks:
    """Differentiate, generate C, compile (or take from the cache) and load ``blocks``.

    On a warm cache nothing is differentiated: the sparsity is read from
    the ``structure.json`` kept beside the library.

    Parameters
    ----------
    blocks : list of Block
        The problem's blocks.
    constants : tuple of sympy.Symbol
        The model's constant symbols, in the order of the ``k`` array.

    Raises
    ------
    RuntimeError
        If there is no C compiler (``MULTIBODY_DISABLE_C`` or none installed).
    """
    compiler = find_compiler()
    if compiler is None:
        raise RuntimeError("optimal control needs a C compiler (cc, or $CC / $MULTIBODY_CC); "
                           "none was found or MULTIBODY_DISABLE_C is set")
    key = _key(blocks, constants, compiler.identity())
    built: dict[str, Structure] = {}

    def build(folder: Path) -> None:
        derived = [derivatives(b) for b in blocks]
        source = cache.key_source(key) + _source(derived, constants)
        built.update({d.block.name: Structure.of(d) for d in derived})
        (folder / "structure.json").write_text(
            json.dumps([asdict(s) for s in built.values()]))
        (folder / "problem.c").write_text(source)
        compiler.build(folder / "problem.c", folder / "model.so")

    found = cache.load_library(key, build, loader=_load)
    if found is None:
        raise RuntimeError("the compiled problem could not be loaded")
    if not built:   # from the cache
        texts = cache.read_sources(key) or {}
        if "structure.json" in texts:
            built.update({s["name"]: Structure(**s)
                          for s in json.loads(texts["structure.json"])})
        else:
            built.update({b.name: Structure.of(derivatives(b)) for b in blocks})
    return CompiledBlocks(built, found[1])  # type: ignore[arg-type]
