"""SymPy's tree walks done on the expression DAG: each distinct node once.

``atoms``, ``free_symbols`` and ``xreplace`` walk an expression as a tree,
so a subexpression shared by many terms is walked once per use. SymPy's
formed equations share a lot: the Whipple bicycle's (CRAMER) have about
2 000 distinct nodes and 1.2 million as a tree, and those three walks took
seconds of a first result. The functions here give the same answers, visiting
each node (by identity) once.

Examples
--------
>>> import sympy as sm
>>> x, y = sm.symbols('x y')
>>> shared = sm.sin(x) + y
>>> exprs = [shared**2, shared * x]
>>> free_symbols(exprs) == {x, y}
True
>>> xreplace_all(exprs, {x: y}) == [e.xreplace({x: y}) for e in exprs]
True
"""

from __future__ import annotations

import functools
import gc
from collections.abc import Callable, Iterable

import sympy as sm

__all__ = ["nodes", "atoms", "free_symbols", "xreplace_all", "gc_paused"]


def gc_paused(function: Callable) -> Callable:
    """``function`` run with Python's cyclic garbage collector paused.

    Building expressions makes many objects and no garbage cycles to speak
    of, but each allocation burst starts a collection that traverses the whole
    heap, SymPy's derivation of the model included: a third of the time from
    ``System(...)`` to a 20-state model's first result. The collector is
    turned back on afterwards (if it was on) and collects as usual.
    """
    @functools.wraps(function)
    def paused(*args, **kwargs):
        if not gc.isenabled():
            return function(*args, **kwargs)
        gc.disable()
        try:
            return function(*args, **kwargs)
        finally:
            gc.enable()
    return paused

_BASIC_FREE = sm.Basic.__dict__["free_symbols"]
_UNION_OF_ARGS: dict[type, bool] = {}


def _union_of_args(cls: type) -> bool:
    """Whether ``cls``'s free symbols are Basic's: the union of its arguments'."""
    known = _UNION_OF_ARGS.get(cls)
    if known is None:
        own = next((k.__dict__["free_symbols"] for k in cls.__mro__
                    if "free_symbols" in k.__dict__), None)
        known = _UNION_OF_ARGS[cls] = own is _BASIC_FREE
    return known


def nodes(exprs: Iterable) -> list:
    """Every distinct node of ``exprs`` (by identity), children before their parents."""
    seen: set[int] = set()
    out: list = []
    for expr in exprs:
        stack = [(sm.sympify(expr), False)]
        while stack:
            node, expanded = stack.pop()
            if expanded:
                out.append(node)       # also keeps it alive: ids stay unique
                continue
            if id(node) in seen:
                continue
            seen.add(id(node))
            stack.append((node, True))
            stack.extend((a, False) for a in node.args if id(a) not in seen)
    return out


def atoms(exprs: Iterable, *types: type) -> set:
    """``set().union(*(e.atoms(*types) for e in exprs))``, each node visited once."""
    return {node for node in nodes(exprs) if isinstance(node, types)}


def free_symbols(exprs: Iterable) -> set:
    """``set().union(*(e.free_symbols for e in exprs))``, each node visited once.

    Nodes that define free symbols their own way (symbols, derivatives,
    integrals, lambdas) are asked for them, and their arguments are not
    walked (an integral's bound variable is not free); the others are the
    union of their arguments', as in :class:`sympy.Basic`, so only the
    answer is gathered: no set per node (that was 40 ms of a warm start on a
    20-state model).
    """
    seen: set[int] = set()
    free: set = set()
    stack = [sm.sympify(e) for e in exprs]
    while stack:
        node = stack.pop()
        if id(node) in seen:
            continue
        seen.add(id(node))      # alive while exprs are: ids stay unique
        if not _union_of_args(type(node)):
            free |= node.free_symbols
        else:
            stack.extend(a for a in node.args if id(a) not in seen)
    return free


@gc_paused
def xreplace_all(exprs: Iterable, rule: dict, renaming: bool = False) -> list:
    """``[e.xreplace(rule) for e in exprs]``, each distinct node rebuilt once.

    Matches top-down as :meth:`sympy.Basic.xreplace` does (a node in
    ``rule`` is replaced whole, its arguments not looked at).

    ``renaming``: ``rule`` maps distinct nodes to distinct symbols (code
    generation's plain symbols). Then a sum or product whose arguments keep
    their kinds is made as it is, in its old order, without SymPy's flatten
    (nothing can combine that did not before): equal to ``xreplace``'s up to
    the order of the terms (most of the time of the bicycle's renaming).
    """
    exprs = [sm.sympify(e) for e in exprs]
    if not rule:
        return exprs
    done: dict[int, sm.Basic] = {}
    keep: list = []
    for expr in exprs:
        stack = [(expr, False)]
        while stack:
            node, expanded = stack.pop()
            key = id(node)
            if key in done:
                continue
            if not expanded:
                if node in rule:
                    done[key] = rule[node]
                    keep.append(node)
                    continue
                stack.append((node, True))
                stack.extend((a, False) for a in node.args if id(a) not in done)
                continue
            args = tuple(done[id(a)] for a in node.args)
            changed = any(new is not old for new, old in zip(args, node.args))
            if not changed:
                done[key] = node
            elif renaming and (node.is_Add or node.is_Mul) and all(
                    type(new) is type(old) or (new.is_Symbol and old in rule)
                    for new, old in zip(args, node.args)):
                done[key] = node.func._from_args(args, node.is_commutative)
            else:
                done[key] = node.func(*args)
            keep.append(node)
    return [done[id(e)] for e in exprs]
