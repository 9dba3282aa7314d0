"""The accelerations of a tree-structured model in O(n): the articulated-body recursion.

:mod:`multibody.formulation.kane` stores every velocity as an *increment*
over the velocity SymPy built it from, so the mass centres' velocities form
one tree and the frames' angular velocities another, each node with the
partial velocities of its increment (``cols``) and, after the bodies and
loads are read, its masses, inertias and the forces known at ``u' = 0``
(loads, ``-m a`` and ``-(I alpha + omega x I omega)`` at ``u' = 0``). With
``a_X`` the part of a node's acceleration that the ``u'`` make,

    a_X = a_parent(X) + C_X u'_X,

and Kane's equation of a speed ``r`` is ``sum_X C_X[r] . G_X = 0`` over the
nodes ``X`` whose increment holds ``r``, with ``G_X`` the net force
(known minus inertial) of the subtree below ``X``: Newton–Euler's
recursion, read off the velocities. Nodes that share speeds (a body's
mass centre and its frame, the points of one link) are taken together as
one *group*; where the groups form a tree with few speeds each, the
articulated-body algorithm (Featherstone's, with the group's 3-vectors in
place of spatial vectors) solves for ``u'`` in O(n):

- leaves to root: the group's articulated inertia ``I`` (masses and
  inertias, plus what the children pass up) and bias ``Z``; ``U = I C``,
  ``D = C^T U``; the parent receives ``I - U D^-1 U^T`` and ``Z - U D^-1 C^T Z``;
- root to leaves: ``u' = D^-1 (C^T Z - U^T a_parent)``, then the group's ``a``.

It is the same Kane's equations as the dense path (the same sums, solved by
elimination in tree order instead of with ``M``), so the results agree to
rounding. :func:`form_articulated` returns them as a program with
``M = 1`` and ``f = u'``; it raises :class:`Unsupported` where the recursion
does not apply (constraints, groups that are not a tree or hold more than
:data:`MAX_GROUP_SPEEDS` speeds: a chain with relative joint angles, whose
velocities SymPy writes with every angle before), and the caller forms the
dense ``M`` and ``f`` instead.
"""

from __future__ import annotations

import sys

import sympy as sm

from ..dag import gc_paused
from .description import Description, Unsupported
from .kane import Formed, _Former, finished
from .program import mul, total

__all__ = ["MAX_GROUP_SPEEDS", "form_articulated"]

#: A group with more speeds than this is dense-solved at O(k^3): the dense
#: path is then the better one.
MAX_GROUP_SPEEDS = 6

_ZERO = sm.Integer(0)


class _Group:
    __slots__ = ("C", "D", "I", "X", "Z", "acc", "members", "parent", "row", "speeds", "w")

    def __init__(self):
        self.members: list = []     # (kind, node), 3 rows each
        self.speeds: list[int] = []
        self.parent: _Group | None = None
        self.row: list = []         # per member: row offset of its parent in parent group, or None
        self.C: list = []           # 3m x k effective partials (within-group chains summed)
        self.I: list = []           # 3m x 3m articulated inertia
        self.Z: list = []           # 3m bias force
        self.D: list = []
        self.X: list = []           # k x 3m: D^-1 U^T
        self.w: list = []           # k: D^-1 C^T Z
        self.acc: list = []


def _groups(former: _Former) -> list[_Group]:
    """Nodes joined by the speeds they share, with their tree of parents (see module doc)."""
    items: dict = {}                # union-find over ("n", kind, index) and ("s", r)

    def find(x):
        root = x
        while items.setdefault(root, root) != root:
            root = items[root]
        while items[x] != root:
            items[x], x = root, items[x]
        return root

    def union(a, b):
        ra, rb = find(a), find(b)
        if ra != rb:
            items[ra] = rb
    fixed: set = set()
    for kind in ("T", "R"):
        for node in former._nodes[kind]:
            key = ("n", kind, node.index)
            if node.cols:
                for r in node.cols:
                    union(key, ("s", r))
            elif node.parent is None or ("n", kind, node.parent.index) in fixed:
                fixed.add(key)      # never moves: its forces do no work
            else:
                union(key, ("n", kind, node.parent.index))
    groups: dict = {}
    member_of: dict = {}
    for kind in ("T", "R"):
        for node in former._nodes[kind]:
            key = ("n", kind, node.index)
            if key in fixed:
                continue
            group = groups.setdefault(find(key), _Group())
            member_of[key] = (group, len(group.members))
            group.members.append((kind, node))
    for r in range(len(former.d.xu)):
        root = find(("s", r))
        if root not in groups:
            raise Unsupported(f"the speed {former.d.u[r]} is in no velocity")
        groups[root].speeds.append(r)
    out = list(groups.values())
    for group in out:
        if len(group.speeds) > MAX_GROUP_SPEEDS:
            names = ", ".join(str(former.d.u[r]) for r in group.speeds[:8])
            raise Unsupported(
                f"{len(group.speeds)} speeds ({names}{', ...' if len(group.speeds) > 8 else ''})"
                " share their velocities, more than "
                f"the {MAX_GROUP_SPEEDS} of a joint")
        parents = set()
        group.row = []
        for kind, node in group.members:
            up = node.parent
            # Within the group: follow the chain to the first node outside it.
            while up is not None and ("n", kind, up.index) in member_of \
                    and member_of[("n", kind, up.index)][0] is group:
                up = up.parent
            if up is None or ("n", kind, up.index) in fixed:
                group.row.append(None)
                continue
            parent, position = member_of[("n", kind, up.index)]
            parents.add(id(parent))
            group.parent = parent
            group.row.append(3 * position)
        if len(parents) > 1:
            raise Unsupported("a body's velocity is built from the velocities of two "
                              "different bodies (a closed loop)")
    # The groups' parents must be a tree (no cycles).
    depth: dict = {}
    for group in out:
        seen: list[_Group] = []
        g: _Group | None = group
        while g is not None and id(g) not in depth:
            if any(s is g for s in seen):
                raise Unsupported("the velocities' groups form a loop")
            seen.append(g)
            g = g.parent
        base = -1 if g is None else depth[id(g)]
        for s in reversed(seen):
            base += 1
            depth[id(s)] = base
    out.sort(key=lambda g: depth[id(g)])
    return out


def _effective_cols(group: _Group) -> list:
    """Per member, the 3 x k partials of ``a - a_parent_outside``: its chain's cols summed."""
    index = {r: j for j, r in enumerate(group.speeds)}
    inside = {id(node) for _, node in group.members}
    k = len(group.speeds)
    rows = []
    for _, node in group.members:
        c = [[_ZERO] * k for _ in range(3)]
        n = node
        while n is not None and id(n) in inside:
            for r, col in n.cols.items():
                for i in range(3):
                    c[i][index[r]] += col[i]
            n = n.parent
        rows.extend(c)
    return rows


def _solve(prog, d, b):
    """``d^-1 b`` for a small symmetric positive-definite ``d`` (k x k), ``b`` k x m.

    Gaussian elimination without pivoting (``d`` is a Kane mass matrix of the
    group: positive definite), every entry emitted.
    """
    k = len(d)
    a = [list(row) for row in d]
    x = [list(row) for row in b]
    m = len(x[0]) if x else 0
    for j in range(k):
        inv = prog.emit(1 / a[j][j])
        for i in range(j + 1, k):
            if a[i][j] == 0:
                continue
            f = prog.emit(mul(a[i][j], inv))
            for c in range(j + 1, k):
                a[i][c] = prog.emit(total((a[i][c], -mul(f, a[j][c]))))
            for c in range(m):
                x[i][c] = prog.emit(total((x[i][c], -mul(f, x[j][c]))))
    for j in reversed(range(k)):
        inv = prog.emit(1 / a[j][j])
        for c in range(m):
            s = total([x[j][c], *(-mul(a[j][i], x[i][c]) for i in range(j + 1, k))])
            x[j][c] = prog.emit(mul(s, inv))
    return x


def _articulated(former: _Former, groups: list[_Group]) -> list:
    prog = former.prog
    emit = prog.emit
    for g in groups:
        d = 3 * len(g.members)
        g.I = [[_ZERO] * d for _ in range(d)]
        g.Z = [_ZERO] * d
        for j, (kind, node) in enumerate(g.members):
            o = 3 * j
            if kind == "T":
                mu = total(node.mass)
                for i in range(3):
                    g.I[o + i][o + i] = mu
            else:
                for inertia in node.inertia:
                    for a in range(3):
                        for b in range(3):
                            g.I[o + a][o + b] += inertia[a][b]
            for v in node.force:
                for i in range(3):
                    g.Z[o + i] += v[i]
        g.C = [[emit(c) for c in row] for row in _effective_cols(g)]
    # Leaves to root: articulated inertias and biases, passed up.
    for g in reversed(groups):
        d, k = len(g.I), len(g.speeds)
        I = [[emit(x) for x in row] for row in g.I]
        Z = [emit(x) for x in g.Z]
        C = g.C
        U = [[emit(total([mul(I[i][m], C[m][j]) for m in range(d)]))
              for j in range(k)] for i in range(d)]
        D = [[emit(total([mul(C[m][a], U[m][b]) for m in range(d)]))
              for b in range(k)] for a in range(k)]
        for a in range(k):          # symmetric: the same symbol both sides
            for b in range(a):
                D[b][a] = D[a][b]
            if D[a][a] == 0:
                # No inertia along it: the dense path's check names the speed.
                raise Unsupported(f"the speed {former.d.u[g.speeds[a]]} moves no mass")
        y = [emit(total([mul(C[m][a], Z[m]) for m in range(d)]))
             for a in range(k)]
        rhs = [[y[a]] + [U[i][a] for i in range(d)] for a in range(k)]
        sol = _solve(prog, D, rhs)
        g.w = [sol[a][0] for a in range(k)]
        g.X = [sol[a][1:] for a in range(k)]
        g.I, g.Z = I, Z
        parent = g.parent
        if parent is None:
            continue
        rows = [g.row[i // 3] for i in range(d)]
        live = [i for i in range(d) if rows[i] is not None]
        ia: dict = {}
        for i in live:
            za = total([Z[i], *(-mul(U[i][a], g.w[a]) for a in range(k))])
            parent.Z[rows[i] + i % 3] = total((parent.Z[rows[i] + i % 3], emit(za)))
            for j in live:
                if j < i:
                    ia[i, j] = ia[j, i]         # symmetric
                else:
                    ia[i, j] = emit(total([I[i][j], *(-mul(U[i][a], g.X[a][j])
                                                      for a in range(k))]))
                row = parent.I[rows[i] + i % 3]
                row[rows[j] + j % 3] = total((row[rows[j] + j % 3], ia[i, j]))
    # Root to leaves: the speeds' accelerations, then the groups' accelerations.
    udot = [None] * len(former.d.xu)
    for g in groups:
        d, k = len(g.I), len(g.speeds)
        base = []
        for i in range(d):
            pi = g.row[i // 3]
            base.append(_ZERO if pi is None or g.parent is None else g.parent.acc[pi + i % 3])
        speeds = [emit(total([g.w[a], *(-mul(g.X[a][i], base[i]) for i in range(d))]))
                  for a in range(k)]
        for a, r in enumerate(g.speeds):
            udot[r] = speeds[a]
        g.acc = [emit(total([base[i], *(mul(g.C[i][a], speeds[a]) for a in range(k))]))
                 for i in range(d)]
    return udot


@gc_paused      # the forming makes objects, no cycles: GC was 40% of it at 1000 links
def form_articulated(desc: Description, progress=None) -> Formed:
    """``u'`` of ``desc`` in O(n) as a program: ``M = 1`` (``mass_matrix`` None), ``f = u'``.

    Raises
    ------
    Unsupported
        Where the recursion does not apply (the caller forms ``M`` and ``f``).
    ModelError
        For a body or load the kinematics cannot reach.

    Examples
    --------
    >>> from multibody.formulation.description import describe
    >>> from multibody.models.n_link_pendulum_on_cart import derive
    >>> formed = form_articulated(describe(derive(2).system))
    >>> formed.mass_matrix is None, len(formed.forcing)      # M = 1, f = [u0', u1', u2']
    (True, 3)
    """
    kane = desc.kane
    if desc.n_dep or (kane is not None and (len(getattr(kane, "_f_h", None) or ())
                                            or len(getattr(kane, "_k_nh", None) or ()))):
        raise Unsupported("it has constraints")
    limit = sys.getrecursionlimit()
    sys.setrecursionlimit(max(limit, 20000))
    try:
        former = _Former(desc, progress, prefixes=False)
        for body in desc.bodies:
            former.body(body)
            if progress is not None:
                progress.update()
        for i, load in enumerate(desc.loads):
            former.load(i, load)
            if progress is not None:
                progress.update()
        udot = _articulated(former, _groups(former))
    finally:
        sys.setrecursionlimit(limit)
    return finished(desc, former, None, udot)       # M = 1: never n^2 entries of it
