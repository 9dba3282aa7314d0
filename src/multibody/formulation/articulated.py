"""The accelerations of a tree-structured model in O(n): the articulated-body recursion.

:mod:`multibody.formulation.kane` stores every velocity as an *increment*
over the velocity SymPy built it from, so the mass centres' velocities form
one tree and the frames' angular velocities another, each node with the
partial velocities of its increment (``cols``) and, after the bodies and
loads are read, its masses, inertias and the forces known at ``u' = 0``
(loads, ``-m a`` and ``-(I alpha + omega x I omega)`` at ``u' = 0``). A
point's increment over a point fixed in a frame ``F`` whose angular velocity
is built from the frames before (joints, relative angles) keeps its
``omega_F x r`` apart, as a *transfer*: its partials would hold every speed
before ``F``. With ``a_X`` the part of a node's acceleration that the ``u'``
make,

    a_X = a_parent(X) + sum_F alpha_F x r_F + C_X u'_X,

a linear map of other nodes' accelerations (Featherstone's spatial
transfer, ``-[r]x`` on ``alpha_F``) plus its own partials. Kane's equation
of a speed ``r`` is ``sum_X V_X[r] . G_X = 0``, with ``G_X`` the net force
(known minus inertial) at ``X``. Nodes that share speeds (a body's mass
centre and its frame, the points of one link) are taken together as one
*group*, whose accelerations are ``a = T a_parent + C u'`` in those of its
parent group (``T``: identities and transfers, followed through the group's
own nodes); a node that moves as its parent does (no partials of its own,
no transfer: a joint's attachment point, an intermediate frame) is folded
into it. Where the groups form a tree with few speeds each, the
articulated-body algorithm (Featherstone's, with the group's 3-vectors in
place of spatial vectors) solves for ``u'`` in O(n):

- leaves to root: the group's articulated inertia ``I`` (masses and
  inertias, plus what the children pass up) and bias ``Z``; ``U = I C``,
  ``D = C^T U``; the parent receives ``T^T (I - U D^-1 U^T) T`` and
  ``T^T (Z - U D^-1 C^T Z)``;
- root to leaves: ``u' = D^-1 (C^T Z - U^T T a_parent)``, then the group's
  ``a = T a_parent + C u'``.

It is the same Kane's equations as the dense path (the same sums, solved by
elimination in tree order instead of with ``M``), so the results agree to
rounding. :func:`form_articulated` returns them as a program with
``M = 1`` and ``f = u'``; it raises :class:`Unsupported` where the recursion
does not apply (constraints, groups that are not a tree or hold more than
:data:`MAX_GROUP_SPEEDS` speeds: velocities written so that each holds every
speed before it, e.g. a position in N's components), and the caller forms
the dense ``M`` and ``f`` instead.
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
    __slots__ = ("C", "D", "I", "T", "X", "Z", "acc", "members", "parent", "speeds", "w")

    def __init__(self):
        self.members: list = []     # _Member, 3 rows each
        self.speeds: list[int] = []
        self.parent: _Group | None = None
        self.T: list = []           # 3m x 3m_parent: a = T a_parent + C u'
        self.C: list = []           # 3m x k: the group's own partials
        self.I: list = []           # 3m x 3m articulated inertia
        self.Z: list = []           # 3m bias force
        self.D: list = []
        self.X: list = []           # k x 3m: D^-1 U^T
        self.w: list = []           # k: D^-1 C^T Z
        self.acc: list = []


class _Member:
    """A node that moves on its own, with the nodes that move as it does folded in."""

    __slots__ = ("force", "inertia", "kind", "mass", "node", "transfer")

    def __init__(self, kind: str, node, transfer: list):
        self.kind, self.node, self.transfer = kind, node, transfer
        self.mass: list = list(node.mass)
        self.force: list = list(node.force)
        self.inertia: list = list(node.inertia)


def _minus_skew(r) -> list:
    """``-[r]x``: the rows taking ``alpha`` to ``alpha x r``."""
    return [[_ZERO, r[2], -r[1]], [-r[2], _ZERO, r[0]], [r[1], -r[0], _ZERO]]


def _groups(former: _Former) -> list[_Group]:
    """Nodes joined by the speeds they share, with their tree of parents (see module doc)."""
    prog = former.prog
    # A node with no partials of its own and no live transfer moves as its parent
    # does (same partials, same u'-part of the acceleration): it is folded into
    # the member it resolves to, or never moves (None: its forces do no work).
    resolved: dict = {}
    members: dict = {}              # id(node) -> _Member
    for kind in ("R", "T"):         # T's transfers refer to R nodes
        for node in former._nodes[kind]:
            transfer = []
            for fnode, _, _, r_n in node.transfer:
                target = resolved[id(fnode)]
                if target is not None:
                    transfer.append((target, r_n))
            if node.cols or transfer:
                resolved[id(node)] = node
                members[id(node)] = _Member(kind, node, transfer)
            else:
                up = node.parent
                resolved[id(node)] = None if up is None else resolved[id(up)]
                target = resolved[id(node)]
                if target is not None:
                    m = members[id(target)]
                    m.mass += node.mass
                    m.force += node.force
                    m.inertia += node.inertia
    items: dict = {}                # union-find over id(member) and ("s", r)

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
    for key, m in members.items():
        if m.node.cols:
            for r in m.node.cols:
                union(key, ("s", r))
        else:
            # Moved only by frames' rotations: with the latest of them (a link's own).
            union(key, id(max((f for f, _ in m.transfer), key=lambda f: f.index)))
    groups: dict = {}
    member_of: dict = {}
    for key, m in members.items():
        group = groups.setdefault(find(key), _Group())
        member_of[key] = (group, len(group.members))
        group.members.append(m)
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
        _relations(prog, group, member_of, resolved)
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


def _relations(prog, group: _Group, member_of: dict, resolved: dict) -> None:
    """The group's ``T`` and ``C``: its members' accelerations from the parent group's.

    A member's acceleration (its ``u'`` part) is its parent's plus its own
    partials times ``u'``, plus ``alpha_F x r`` for each transfer: followed
    through the group's own members to members of other groups, which must
    all be of one group (the parent).
    """
    index = {r: j for j, r in enumerate(group.speeds)}
    k = len(group.speeds)
    memo: dict = {}

    def expr(m: _Member):
        """``({id(source member): 3x3 rows}, 3 x k rows)``."""
        found = memo.get(id(m))
        if found is not None:
            return found
        blocks: dict = {}
        c = [[_ZERO] * k for _ in range(3)]

        def add(source, coef):
            """``coef`` (3x3 rows, or None: identity) times ``source``'s acceleration."""
            if member_of[id(source)][0] is group:
                sb, sc = expr(members_by_id[id(source)])
            else:
                sb, sc = {id(source): _EYE}, None
            for key, rows in sb.items():
                term = rows if coef is None else _matmul(prog, coef, rows)
                old = blocks.get(key)
                blocks[key] = term if old is None else [
                    [total((old[i][j], term[i][j])) for j in range(3)] for i in range(3)]
            if sc is not None:
                term = sc if coef is None else _matmul(prog, coef, sc)
                for i in range(3):
                    for j in range(k):
                        c[i][j] = total((c[i][j], term[i][j]))
        up = m.node.parent
        target = None if up is None else resolved[id(up)]
        if target is not None:
            add(target, None)
        for r, col in m.node.cols.items():
            for i in range(3):
                c[i][index[r]] = total((c[i][index[r]], col[i]))
        for fnode, r_n in m.transfer:
            add(fnode, _minus_skew(r_n))
        memo[id(m)] = found = (blocks, c)
        return found
    members_by_id = {id(m.node): m for m in group.members}
    parents: set = set()
    T_blocks = []
    C = []
    for m in group.members:
        blocks, c = expr(m)
        T_blocks.append(blocks)
        C.extend(c)
        for key in blocks:
            parents.add(id(member_of[key][0]))
    if len(parents) > 1:
        raise Unsupported("a body's velocity is built from the velocities of two "
                          "different bodies (a closed loop)")
    group.C = [[prog.emit(x) for x in row] for row in C]
    if not parents:
        group.T = []
        return
    parent = member_of[next(key for blocks in T_blocks for key in blocks)][0]
    group.parent = parent
    dp = 3 * len(parent.members)
    T = [[_ZERO] * dp for _ in range(3 * len(group.members))]
    for i, blocks in enumerate(T_blocks):
        for key, rows in blocks.items():
            o = 3 * member_of[key][1]
            for a in range(3):
                for b in range(3):
                    T[3 * i + a][o + b] = prog.emit(rows[a][b])
    group.T = T


_ONE = sm.Integer(1)
_EYE = [[_ONE, _ZERO, _ZERO], [_ZERO, _ONE, _ZERO], [_ZERO, _ZERO, _ONE]]


def _matmul(prog, a, b) -> list:
    """``a @ b`` (3 x 3 times 3 x m), every entry emitted."""
    m = len(b[0]) if b else 0
    return [[prog.emit(total([mul(a[i][e], b[e][j]) for e in range(3)])) for j in range(m)]
            for i in range(3)]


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
        for j, m in enumerate(g.members):
            o = 3 * j
            if m.kind == "T":
                mu = total(m.mass)
                for i in range(3):
                    g.I[o + i][o + i] = mu
            else:
                for inertia in m.inertia:
                    for a in range(3):
                        for b in range(3):
                            g.I[o + a][o + b] += inertia[a][b]
            for v in m.force:
                for i in range(3):
                    g.Z[o + i] += v[i]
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
        T = g.T
        dp = len(T[0])
        live = [i for i in range(d) if any(x != 0 for x in T[i])]
        cols = [b for b in range(dp) if any(T[i][b] != 0 for i in live)]
        ia: dict = {}
        for i in live:
            for j in live:
                if j < i:
                    ia[i, j] = ia[j, i]         # symmetric
                else:
                    ia[i, j] = emit(total([I[i][j], *(-mul(U[i][a], g.X[a][j])
                                                      for a in range(k))]))
        za = {i: emit(total([Z[i], *(-mul(U[i][a], g.w[a]) for a in range(k))])) for i in live}
        # The parent's share: T^T (I - U D^-1 U^T) T and T^T (Z - U D^-1 C^T Z).
        w = {(i, b): emit(total([mul(ia[i, j], T[j][b]) for j in live]))
             for i in live for b in cols}
        for a in cols:
            parent.Z[a] = total((parent.Z[a], emit(total([mul(T[i][a], za[i]) for i in live]))))
            for b in cols:
                if b < a:
                    continue
                x = emit(total([mul(T[i][a], w[i, b]) for i in live]))
                parent.I[a][b] = total((parent.I[a][b], x))
                if b != a:
                    parent.I[b][a] = total((parent.I[b][a], x))
    # Root to leaves: the speeds' accelerations, then the groups' accelerations.
    udot = [None] * len(former.d.xu)
    for g in groups:
        d, k = len(g.I), len(g.speeds)
        if g.parent is None:
            base = [_ZERO] * d
        else:
            pa = g.parent.acc
            base = [emit(total([mul(t, pa[b]) for b, t in enumerate(row)])) for row in g.T]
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
