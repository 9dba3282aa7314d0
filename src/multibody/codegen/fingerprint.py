"""A cheap, process-independent fingerprint of SymPy expressions.

The compiled-code cache is keyed on what the code computes. Printing the
expressions (``srepr``) would do, but it expands shared subexpressions into
a tree: megabytes and seconds for a 32-link pendulum. Here each *distinct*
node of the expression DAG is hashed once, from its class name and its
children's digests (atoms from their ``srepr``), so the cost is linear in the
size of the DAG. Python's ``hash()`` is not used: it changes from process to
process.

Examples
--------
>>> import sympy as sm
>>> x, y = sm.symbols('x y')
>>> expression_digest([sm.sin(x) + y]) == expression_digest([y + sm.sin(x)])
True
>>> expression_digest([x]) == expression_digest([y])
False
"""

from __future__ import annotations

import hashlib
from collections.abc import Iterable

import sympy as sm

__all__ = ["expression_digest"]


def _atom_text(node: sm.Basic) -> bytes:
    # srepr of an atom is short and spells out its class, name/value and
    # assumptions (Symbol('x', real=True) differs from Symbol('x')).
    return sm.srepr(node).encode()


def expression_digest(expressions: Iterable[sm.Basic]) -> str:
    """Hex digest of the structure of ``expressions``, in order.

    Parameters
    ----------
    expressions : iterable of sympy.Basic

    Returns
    -------
    str
        64 hex digits (BLAKE2b-256); equal for structurally equal inputs in
        every process.
    """
    memo: dict[int, bytes] = {}
    keep: list = []  # holds nodes alive so their id()s stay unique
    top = hashlib.blake2b(digest_size=32)
    for expr in expressions:
        expr = sm.sympify(expr)
        stack = [(expr, False)]
        while stack:
            node, expanded = stack.pop()
            key = id(node)
            if key in memo:
                continue
            args = node.args
            if not args:
                memo[key] = hashlib.blake2b(
                    b"A" + type(node).__name__.encode() + b":" + _atom_text(node),
                    digest_size=16).digest()
                keep.append(node)
                continue
            if not expanded:
                stack.append((node, True))
                stack.extend((a, False) for a in args if id(a) not in memo)
                continue
            h = hashlib.blake2b(digest_size=16)
            # An applied undefined function (q1(t)) is its own class: name it.
            h.update(b"N" + type(node).__name__.encode() + b"(")
            for a in args:
                h.update(memo[id(a)])
            memo[key] = h.digest()
            keep.append(node)
        top.update(memo[id(expr)])
        top.update(b";")
    return top.hexdigest()
