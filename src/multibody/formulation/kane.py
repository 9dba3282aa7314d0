"""Kane's equations as a straight-line program: composite sums over increment trees.

Kane's method (what ``KanesMethod.kanes_equations`` computes) is, for bodies
``b`` with mass-centre partial velocities ``V_b`` (3 x n_u), angular partial
velocities ``W_b``, accelerations ``a_b`` and ``alpha_b`` at ``u' = 0``::

    M = sum_b  m_b V_b^T V_b + W_b^T I_b W_b
    f = sum_loads V_p^T F_p + W_A^T T_A
        - sum_b  V_b^T m_b a_b + W_b^T (I_b alpha_b + omega_b x I_b omega_b)

SymPy expands every ``V_b^T V_b`` symbolically through chains of direction
cosine matrices (O(n^3) terms for a chain, then undone by CSE). Here the
same sums are evaluated in a *program* of small expressions:

- every vector is taken in inertial (N) components, ``R_F c_F`` summed over
  the frames ``F`` SymPy stores it in, with ``R_F`` the rotation of ``F``
  built recursively along the orientation tree (one 3 x 3 product per frame);
- a velocity ``v_X`` that SymPy built from another one ``v_Y`` (``v2pt_theory``,
  joints, automatic velocities: ``v_X = v_Y + w x r``) is stored as its
  *increment* ``v_X - v_Y``, so the velocities form a tree whose partial
  velocities ``P_X = P_Y + D_X`` and accelerations ``a_X = a_Y + d/dt D_X``
  cost O(1) per node;
- a frame's angular velocity set relative to another frame (joints, relative
  angles) is the increment over that frame's, and a point's ``omega_F x r``
  over a point fixed in such a frame ``F`` is kept as a *transfer* (the
  frame's node and ``r``) rather than in the increment, which would hold
  every speed before ``F`` (:mod:`~multibody.formulation.articulated` takes
  it as Featherstone's transfer ``-[r]x``; the dense path adds its partials);
- over a tree, ``sum_b m_b P_b^T P_b = sum_a mu_a (Q_a^T D_a + D_a^T Q_a +
  D_a^T D_a)`` with ``Q_a`` the parent's partials and ``mu_a`` the mass of
  the bodies below ``a`` (rotations: the composite inertia ``J_a``), and the
  forcing is ``sum_a D_a^T G_a`` with ``G_a`` the net force below ``a``: the
  composite-rigid-body sums, here derived from the velocities themselves.

The sums are the same sums Kane's method forms, regrouped, so ``M`` and
``f`` equal SymPy's up to rounding. The trees only ever make things faster:
a velocity with no usable parent is its own root, and is still right.
"""

from __future__ import annotations

import sys
from dataclasses import dataclass, field

import numpy as np
import sympy as sm
import sympy.physics.mechanics as me
from sympy.core.function import AppliedUndef

from ..dag import gc_paused
from ..errors import ModelError
from .description import Description, NotOriented, Unsupported, load_name
from .program import ZERO3, Program, add3, cross3, dot3, matvec3, scale3, total

__all__ = ["Formed", "finished", "form_program"]

_ONE, _ZERO = sm.Integer(1), sm.Integer(0)
_IDENTITY = ((_ONE, _ZERO, _ZERO), (_ZERO, _ONE, _ZERO), (_ZERO, _ZERO, _ONE))


@dataclass
class Formed:
    """The program and its outputs, in the model's own symbols."""

    kinematics: list
    mass_matrix: list | None   # rows; None: the identity (the articulated path's f is u')
    forcing: list
    program: list = field(default_factory=list)


def _size(pieces: dict) -> int:
    """Number of terms in a vector's components: the measure of its cost."""
    n = 0
    for comps in pieces.values():
        for c in comps:
            if c != 0:
                n += len(c.args) if c.is_Add else 1
    return n


def _ang_vel(frame, N):
    """``frame.ang_vel_in(N)``, read directly where it was set in N.

    SymPy searches the whole frame graph first (O(n) per call, O(n^2) over
    a chain of frames all oriented in N); the direct entry is what that
    search returns when there is one.
    """
    direct = getattr(frame, "_ang_vel_dict", {}).get(N)
    return direct if direct is not None else frame.ang_vel_in(N)


def _pieces(vector) -> dict:
    """``{frame: (c0, c1, c2)}``: a SymPy Vector as SymPy stores it."""
    if vector == 0 or not isinstance(vector, me.Vector):
        if isinstance(vector, me.Vector) or vector == 0:
            return {}
        raise TypeError(f"{vector!r} is not a sympy.physics.vector.Vector")
    out = {}
    for matrix, frame in vector.args:
        rep = getattr(matrix, "_rep", None)
        # The DomainMatrix's own list: SymPy's per-entry __getitem__ made
        # this O(n^2) walk over a chain's velocities the forming's bulk.
        comps = tuple(rep.to_list_flat()) if rep is not None and rep.domain.is_EXRAW \
            else tuple(matrix)
        if any(c != 0 for c in comps):
            out[frame] = comps
    return out


class _Node:
    """One vector of a tree: its increment over the parent and its numbers."""

    __slots__ = ("_dtotal", "_total", "_value", "children", "cols", "delta", "force", "index",
                 "inertia", "mass", "owner", "parent", "prefix", "transfer")

    def __init__(self, parent, delta: dict, owner, index: int):
        self.parent = parent
        self.delta = delta          # {frame: original components} of v - v_parent
        self.owner = owner          # the point or frame it was first found on
        self.index = index
        self.cols: dict = {}        # speed index -> 3 atoms: d delta / d u_r
        # A point's increment over a point fixed in a frame F whose angular velocity
        # SymPy builds from the frames before (joints, relative angles): its
        # ``omega_F x r`` part, kept as ``(F's node, F, r's F components, r in N)``
        # (Featherstone's rigid-body transfer: ``a = a_parent + alpha_F x r + ...``)
        # instead of in ``delta``, which would hold every speed before F. ``cols``
        # then hold the partials of ``delta`` and, with whole-vector partials
        # (``prefix``, the dense path), those of the transfer too.
        self.transfer: list = []
        self.prefix: dict = {}      # speed index -> 3 atoms: partials of the whole vector
        # The 3-vectors made on first use (value, total, its derivative).
        self._value: tuple | None = None
        self._total: tuple | None = None
        self._dtotal: tuple | None = None
        self.mass: list = []        # masses of bodies whose vector this is
        self.force: list = []       # 3-vectors applied here (loads, inertia forces)
        self.inertia: list = []     # 3x3 inertias in N of bodies whose frame this is


class _Former:
    def __init__(self, desc: Description, progress, prefixes: bool = True):
        self.d = desc
        # The partials of whole vectors (node.prefix), for assemble's M: the
        # articulated recursion needs only the increments' (O(n^2) over a chain).
        self.prefixes = prefixes
        self._pieces_memo: dict[int, tuple] = {}     # id(vector) -> (vector, pieces, size)
        self.progress = progress
        self.N = desc.frame
        self.prog = Program(desc.prefix + "z")
        self._conv_memo: dict = {}
        self._R: dict = {self.N: _IDENTITY}
        self._frame_parent: dict | None = None
        self._ang_parent: dict | None = None
        self._frame_nodes: dict = {}
        self._trees: dict[str, dict] = {"T": {}, "R": {}}        # key -> node
        self._nodes: dict[str, list[_Node]] = {"T": [], "R": []}
        self._kdot: dict = {}
        self._point_nodes: dict = {}    # point -> node, for points whose velocity is found here
        self._xq_index = {s: i for i, s in enumerate(desc.xq)}
        self.kin = [self.prog.emit(k) for k in desc.kinematics]

    # -- frames ---------------------------------------------------------------------

    def _frame_tree(self) -> dict:
        """Breadth-first parents over the orientation graph from N."""
        if self._frame_parent is None:
            parent = {self.N: None}
            queue = [self.N]
            while queue:
                frame = queue.pop(0)
                for other in getattr(frame, "_dcm_dict", {}):
                    if other not in parent:
                        parent[other] = frame
                        queue.append(other)
            self._frame_parent = parent
        return self._frame_parent

    def R(self, frame) -> tuple:
        """Rows of the rotation taking ``frame`` components to N components."""
        found = self._R.get(frame)
        if found is not None:
            return found
        parents = self._frame_tree()
        if frame not in parents:
            raise NotOriented(
                f"the frame {frame} is not oriented relative to the inertial frame "
                f"{self.N} (orient it from {self.N} or from a frame that is, e.g. "
                f"{frame}.orient_axis({self.N}, q, {self.N}.z))")
        path = [frame]
        while parents[path[-1]] not in self._R:
            path.append(parents[path[-1]])
        for child in reversed(path):
            up = parents[child]
            rp = self._R[up]
            # up.dcm(child): child components -> up components
            c = up._dcm_dict[child]
            _require_rotation(c, up, child)
            c = [[self.conv(x) for x in row] for row in _rows(c)]
            if rp is _IDENTITY:     # oriented in N itself (every link of a chain in N)
                rows = tuple(tuple(self.prog.emit(x) for x in row) for row in c)
            else:
                rows = tuple(tuple(self.prog.emit(sum((rp[i][k] * c[k][j] for k in range(3)),
                                                      _ZERO))
                                   for j in range(3)) for i in range(3))
            self._R[child] = rows
        return self._R[frame]

    def _relative(self, frame) -> bool:
        """Whether ``frame``'s angular velocity in N is SymPy's sum over the frames before."""
        return frame is not self.N and getattr(frame, "_ang_vel_dict", {}).get(self.N) is None

    def frame_node(self, frame) -> _Node:
        """The node of ``frame``'s angular velocity in N; ``ValueError`` where it has none.

        Set in N: that vector (:func:`_ang_vel`). Otherwise (joints, relative
        angles) the increment over the frame it was set relative to, found
        breadth-first from N as SymPy's ``ang_vel_in`` finds its path, but
        O(1) per frame: SymPy sums (and searches) the whole chain on each call.
        """
        found = self._frame_nodes.get(frame)
        if found is not None:
            return found
        if not self._relative(frame):
            node = self.node("R", _ang_vel(frame, self.N), frame)
            self._frame_nodes[frame] = node
            return node
        if self._ang_parent is None:
            parent = {self.N: None}
            queue = [self.N]
            while queue:
                here = queue.pop(0)
                for other in getattr(here, "_ang_vel_dict", {}):
                    if other not in parent:
                        parent[other] = here
                        queue.append(other)
            self._ang_parent = parent
        up = self._ang_parent.get(frame)
        if up is None:
            frame.ang_vel_in(self.N)        # SymPy's error (no path to N)
            raise ValueError(f"{frame} has no angular velocity in {self.N}")
        path = [frame]
        while path[-1] not in self._frame_nodes and self._relative(path[-1]):
            path.append(self._ang_parent[path[-1]])
        base = self.frame_node(path[-1])     # set in N, or found before
        for child in reversed(path[:-1]):
            up = self._ang_parent[child]
            base = _Node(base, _pieces(child._ang_vel_dict[up]), child, len(self._nodes["R"]))
            self._fill_partials(base)
            self._nodes["R"].append(base)
            self._frame_nodes[child] = base
        return base

    # -- symbols --------------------------------------------------------------------

    def conv(self, expr, accelerations: bool = False) -> sm.Expr:
        """``expr`` in the work symbols, ``q'`` replaced by the kinematics.

        With ``accelerations``: ``u'`` is 0 and ``q''`` the rate of the
        kinematics at ``u' = 0``, as Kane's method has them.
        """
        key = (expr, accelerations)
        found = self._conv_memo.get(key)
        if found is not None:
            return found
        d = self.d
        e = sm.sympify(expr)
        early = {}
        for a in e.atoms(sm.Derivative):
            base, order = a.expr, sum(n for _, n in a.variable_count)
            if base in d.coord_index and order == 1:
                continue  # q': the kinematics (d.rule)
            if accelerations and base in d.speed_index and order == 1:
                early[a] = _ZERO
            elif accelerations and base in d.coord_index and order == 2:
                early[a] = self.kdot(d.coord_index[base])
            else:
                raise ModelError(
                    f"the model contains {a}: only the coordinates' rates q' can be "
                    "replaced (by the kinematic equations) in velocities and loads")
        if early:
            e = e.xreplace(early)
        e = e.xreplace(d.rule)
        functions = e.atoms(AppliedUndef)
        if functions:
            e = e.xreplace({f: d.specified_symbol(f) for f in functions})
        self._conv_memo[key] = e
        return e

    def kdot(self, i: int) -> sm.Expr:
        """``d/dt`` of the ``i``-th kinematic equation at ``u' = 0``."""
        if i not in self._kdot:
            self._kdot[i] = self.prog.emit(self.rate(self.d.kinematics[i], "the kinematics"))
        return self._kdot[i]

    def rate(self, expr, what: str) -> sm.Expr:
        """``d expr/dt`` along the motion at ``u' = 0``, ``expr`` in work symbols."""
        d = self.d
        free = expr.free_symbols
        if free & d.specified_work:
            names = ", ".join(sorted(str(d.specified_orig[s]) for s in free & d.specified_work))
            raise ModelError(
                f"{what} depends on the specified input(s) {names}: Kane's method needs "
                "its time derivative, which a specified input does not have (make it a "
                "coordinate, or apply it as a load)")
        out = expr.diff(d.t) if d.t in free else _ZERO
        index = self._xq_index
        for i in sorted(index[s] for s in free if s in index):   # not all q per call: O(n^2)
            out += expr.diff(d.xq[i]) * self.kin[i]
        return out

    # -- vectors ----------------------------------------------------------------------

    def numeric(self, vector, accelerations: bool = False) -> tuple:
        """A vector in N components (no tree), e.g. a force."""
        out = ZERO3
        for frame, comps in _pieces(vector).items():
            c = tuple(self.conv(x, accelerations) for x in comps)
            out = add3(out, matvec3(self.R(frame), c))
        return self.prog.emit3(out)

    def _candidates(self, kind: str, owner):
        """Vectors SymPy may have built this one from: graph neighbours of ``owner``."""
        N = self.N
        if kind == "T":
            for other in getattr(owner, "_pos_dict", {}):
                vel = getattr(other, "_vel_dict", {}).get(N)
                if vel is not None:
                    yield vel, other
        else:
            for other in getattr(owner, "_ang_vel_dict", {}):
                if other is N:
                    continue
                try:
                    yield _ang_vel(other, N), other
                except ValueError:
                    continue

    def _sized_pieces(self, vector) -> tuple[dict, int]:
        """:func:`_pieces` and :func:`_size` of ``vector``, once per vector object."""
        found = self._pieces_memo.get(id(vector))
        if found is None or found[0] is not vector:
            pieces = _pieces(vector)
            found = (vector, pieces, _size(pieces))   # the vector kept: its id stays its own
            self._pieces_memo[id(vector)] = found
        return found[1], found[2]

    def node(self, kind: str, vector, owner) -> _Node:
        pieces, size = self._sized_pieces(vector)
        key = frozenset(pieces.items())
        tree = self._trees[kind]
        found = tree.get(key)
        if found is not None:
            return found
        best, best_size = None, size
        if size > 1:
            for other, other_owner in self._candidates(kind, owner):
                other_pieces, other_size = self._sized_pieces(other)
                if other_size == 0 or other_size >= size:
                    continue
                delta = {}
                for frame in set(pieces) | set(other_pieces):
                    x = pieces.get(frame, ZERO3)
                    y = other_pieces.get(frame, ZERO3)
                    if x == y:
                        continue
                    diff = tuple(a - b for a, b in zip(x, y))
                    if any(c != 0 for c in diff):
                        delta[frame] = diff
                delta_size = _size(delta)
                if delta_size < best_size:
                    best, best_size = (other, other_owner, delta), delta_size
        transfer: list = []
        if best is None:
            parent, delta = None, pieces
        else:
            parent = self.node(kind, best[0], best[1])
            delta = best[2]
            if kind == "T":
                delta, transfer = self._split_transfer(owner, best[1], delta)
        node = _Node(parent, delta, owner, len(self._nodes[kind]))
        node.transfer = transfer
        self._fill_partials(node)
        tree[key] = node
        self._nodes[kind].append(node)
        return node

    def _split_transfer(self, point, other, delta: dict) -> tuple[dict, list]:
        """``delta = v_point - v_other`` as its own part and ``omega_F x r`` transfers.

        ``v2pt_theory`` (or a hand-written ``v_other + omega x r``) with ``r``
        the position of ``point`` from ``other`` written in frames ``F`` whose
        angular velocity SymPy sums over the frames before: SymPy's own
        ``omega_F x r`` taken out of ``delta`` leaves the speeds of the link
        itself (none for a rigid link). Kept only where that leaves less.
        """
        r = getattr(point, "_pos_dict", {}).get(other)
        if r is None:
            return delta, []
        relative = [(frame, c) for frame, c in _pieces(r).items() if self._relative(frame)]
        if not relative:
            return delta, []
        moved = me.Vector(0)
        for frame, c in relative:
            moved += _ang_vel(frame, self.N).cross(me.Vector([(sm.Matrix(c), frame)]))
        guess = _pieces(moved)
        own = {}
        for frame in set(delta) | set(guess):
            x, y = delta.get(frame, ZERO3), guess.get(frame, ZERO3)
            diff = tuple(a - b for a, b in zip(x, y))
            if any(c != 0 for c in diff):
                own[frame] = diff
        if _size(own) >= _size(delta):
            return delta, []
        return own, [self._transfer(frame, c) for frame, c in relative]

    def _converted(self, node: _Node) -> list:
        return [(frame, tuple(self.conv(c) for c in comps)) for frame, comps in node.delta.items()]

    def _fill_partials(self, node: _Node) -> None:
        speeds = self.d.xu
        index = self.d.xu_index
        cols: dict = {}
        for frame, c in self._converted(node):
            free = set().union(*(x.free_symbols for x in c))
            used = sorted(index[s] for s in free if s in index)
            if not used:
                continue
            rot = self.R(frame)
            for r in used:
                dc = tuple(_linear_diff(x, speeds[r]) for x in c)
                cols[r] = add3(cols.get(r, ZERO3), matvec3(rot, dc))
        if self.prefixes:
            # The dense path's partials are the whole increment's: omega_F x r's too.
            for fnode, _, _, r_n in node.transfer:
                for r, w in fnode.prefix.items():
                    cols[r] = add3(cols.get(r, ZERO3), cross3(w, r_n))
        node.cols = {r: self.prog.emit3(v) for r, v in sorted(cols.items())}
        if not self.prefixes:
            return
        prefix = dict(node.parent.prefix) if node.parent is not None else {}
        for r, col in node.cols.items():
            prefix[r] = self.prog.emit3(add3(prefix[r], col)) if r in prefix else col
        node.prefix = prefix

    def value(self, node: _Node) -> tuple:
        """The increment's value (with the speeds), N components."""
        if node._value is None:
            out = ZERO3
            for frame, c in self._converted(node):
                out = add3(out, matvec3(self.R(frame), c))
            for fnode, _, _, r_n in node.transfer:
                out = add3(out, cross3(self.total(fnode), r_n))
            node._value = self.prog.emit3(out)
        return node._value

    def total(self, node: _Node) -> tuple:
        if node._total is None:
            own = self.value(node)
            node._total = own if node.parent is None else self.prog.emit3(
                add3(self.total(node.parent), own))
        return node._total

    def point_node(self, point) -> _Node:
        """The node of ``point``'s velocity in N; ``ValueError`` where it has none.

        A velocity set in N (``set_vel``, ``v2pt_theory``, joints) is taken as
        it is. A point with none is found as SymPy's ``Point.vel`` finds it
        (the time derivative of its position from the nearest point whose
        velocity is known), but stored as the increment over that point: SymPy
        builds each point's whole velocity (a chain's ``i``-th point sums ``i``
        terms, O(n^2) over the chain), here each costs O(1).
        """
        N = self.N
        vel = getattr(point, "_vel_dict", {}).get(N)
        if vel is not None:
            return self.node("T", vel, point)
        found = self._point_nodes.get(point)
        if found is not None:
            return found
        # Breadth-first over the positions to a point whose velocity is known.
        came_from = {point: None}
        queue = [point]
        target = None
        oriented = self._frame_tree()
        while queue and target is None:
            here = queue.pop(0)
            for other, position in getattr(here, "_pos_dict", {}).items():
                if other in came_from or any(f not in oriented for f in _pieces(position)):
                    continue        # as SymPy's Point.vel: a position it cannot express
                came_from[other] = here
                if N in getattr(other, "_vel_dict", {}) or other in self._point_nodes:
                    target = other
                    break
                queue.append(other)
        if target is None:
            return self.node("T", point.vel(N), point)      # SymPy's error, or its answer
        parent = self.point_node(target)
        here, prev = came_from[target], target
        while here is not None:
            delta, transfer = self._position_rate(here._pos_dict[prev])
            node = _Node(parent, delta, here, len(self._nodes["T"]))
            node.transfer = transfer
            self._fill_partials(node)
            self._nodes["T"].append(node)
            self._point_nodes[here] = parent = node
            here, prev = came_from[here], here
        return parent

    def _transfer(self, frame, c) -> tuple:
        """A :attr:`_Node.transfer` entry: ``omega_frame x r``, ``r`` of components ``c``."""
        r_n = self.prog.emit3(matvec3(self.R(frame), tuple(self.conv(x) for x in c)))
        return (self.frame_node(frame), frame, c, r_n)

    def _position_rate(self, r) -> tuple[dict, list]:
        """``d r/dt`` in N (SymPy's ``r.dt(N)``) with no search of the frame graph.

        Pieces, and for the pieces in frames whose angular velocity is the sum
        over the frames before (:meth:`_relative`), their ``omega x r`` as
        transfers (:attr:`_Node.transfer`): the pieces keep their ``dc/dt``.
        """
        t = me.dynamicsymbols._t
        out: dict = {}
        transfer = []
        for frame, c in _pieces(r).items():
            rate = [x.diff(t) for x in c]
            if self._relative(frame):
                transfer.append(self._transfer(frame, c))
            elif frame is not self.N:
                w = [_ZERO] * 3
                for g, wg in _pieces(_ang_vel(frame, self.N)).items():
                    if g is not frame:
                        to_frame = frame._dcm_dict.get(g)
                        if to_frame is None:            # not adjacent: SymPy's express
                            wg = tuple(me.Vector([(sm.Matrix(wg), g)]).to_matrix(frame))
                        else:                           # g components -> frame's
                            wg = matvec3(_rows(to_frame), wg)
                    w = [a + b for a, b in zip(w, wg)]
                rate = [a + b for a, b in zip(rate, cross3(tuple(w), c))]
            if any(x != 0 for x in rate):
                out[frame] = tuple(out.get(frame, ZERO3)[i] + rate[i] for i in range(3))
        return out, transfer

    def omega(self, frame) -> tuple:
        """Angular velocity of ``frame`` in N, N components."""
        if frame is self.N:
            return ZERO3
        try:
            node = self.frame_node(frame)
        except ValueError as error:
            raise ModelError(f"the frame {frame} has no angular velocity in {self.N}: "
                             f"{error}") from None
        return self.total(node)

    def dtotal(self, node: _Node, what: str) -> tuple:
        """``d/dt`` in N of the whole vector at ``u' = 0``: the transport theorem per frame."""
        start = node
        if node._dtotal is None:
            chain = []
            while node is not None and node._dtotal is None:
                chain.append(node)
                node = node.parent
            for n in reversed(chain):
                out = ZERO3
                for frame, c in self._converted(n):
                    rot = self.R(frame)
                    rate = tuple(self.rate(x, what) for x in c)
                    out = add3(out, matvec3(rot, rate))
                    if frame is not self.N:
                        piece = self.prog.emit3(matvec3(rot, c))
                        out = add3(out, cross3(self.omega(frame), piece))
                for fnode, frame, c, r_n in n.transfer:
                    # d/dt (omega x r) = alpha x r + omega x (R dc/dt + omega x r)
                    omega = self.total(fnode)
                    rate = tuple(self.rate(self.conv(x), what) for x in c)
                    r_dot = add3(matvec3(self.R(frame), rate), cross3(omega, r_n))
                    out = add3(out, cross3(self.dtotal(fnode, f"the angular velocity of {frame}"),
                                           r_n))
                    out = add3(out, cross3(omega, self.prog.emit3(r_dot)))
                own = self.prog.emit3(out)
                n._dtotal = own if n.parent is None else self.prog.emit3(
                    add3(n.parent._dtotal, own))
        assert start._dtotal is not None      # start is the chain's first
        return start._dtotal

    # -- bodies and loads -----------------------------------------------------------------

    def inertia_in_n(self, body) -> tuple[tuple, object]:
        """The central inertia in N components, and the frame it is constant in."""
        out = [[_ZERO] * 3 for _ in range(3)]
        frames = set()
        for coef, v1, v2 in body.central_inertia.args:
            (m1, f1), = v1.args
            (m2, f2), = v2.args
            c = self.conv(coef)
            if self.d.is_dynamic(c):
                raise Unsupported(f"the central inertia of {body.name} changes with time "
                                  "in its frame")
            frames |= {f1, f2}
            r1, r2 = self.R(f1), self.R(f2)
            a, b = list(m1).index(1), list(m2).index(1)
            for i in range(3):
                for j in range(3):
                    out[i][j] += c * r1[i][a] * r2[j][b]
        if len(frames) > 1:
            raise Unsupported(f"the central inertia of {body.name} is written in several "
                              f"frames ({', '.join(sorted(map(str, frames)))})")
        inertia = tuple(tuple(self.prog.emit(out[i][j]) for j in range(3)) for i in range(3))
        return inertia, (frames.pop() if frames else body.frame)

    def body(self, body) -> None:
        N, d = self.N, self.d
        name = getattr(body, "name", repr(body))
        is_rigid = isinstance(body, me.RigidBody)
        point = body.masscenter
        mass = self.conv(body.mass)
        if d.is_dynamic(mass):
            raise Unsupported(f"the mass of {name} changes with time")
        try:
            tnode = self.point_node(point)
        except ValueError:
            raise ModelError(
                f"body {name}: its mass centre {point} has no velocity in {N} (set it "
                f"with {point}.set_vel({N}, ...) or v2pt_theory, or locate it from a "
                "point whose velocity is defined)") from None
        acc_set = getattr(point, "_acc_dict", {}).get(N)
        if acc_set is not None:
            acc = self.numeric(acc_set, accelerations=True)
        else:
            acc = self.dtotal(tnode, f"the velocity of {point}")
        tnode.mass.append(mass)
        if mass != 0:
            tnode.force.append(scale3(-mass, acc))
        if not is_rigid:
            return
        frame = body.frame
        try:
            # (set in N: checked here, its node made after the inertia, in the order
            # of the programs before joints' frames were read as increments)
            relative = self._relative(frame)
            rnode = self.frame_node(frame) if relative else _ang_vel(frame, N)
        except ValueError:
            raise ModelError(
                f"body {name}: its frame {frame} has no angular velocity in {N} "
                f"(orient {frame} relative to {N} or a frame that is)") from None
        inertia, fixed_in = self.inertia_in_n(body)
        if not relative:
            rnode = self.frame_node(frame)
        alpha_set = getattr(frame, "_ang_acc_dict", {}).get(N)
        if alpha_set is not None:
            alpha = self.numeric(alpha_set, accelerations=True)
        else:
            alpha = self.dtotal(rnode, f"the angular velocity of {frame}")
        omega = self.total(rnode)
        i_omega = self.prog.emit3(matvec3(inertia, omega))
        torque = add3(matvec3(inertia, alpha), cross3(omega, i_omega))
        if fixed_in is not frame:
            # Kane's (d I/dt in the body frame) . omega: I is constant in
            # another frame F, so its rate in the body frame B is
            # s x I - I x s with s = omega_F - omega_B.
            s = self.prog.emit3(add3(self.omega(fixed_in), scale3(-1, omega)))
            i_s_w = matvec3(inertia, cross3(s, omega))
            torque = add3(torque, add3(cross3(s, i_omega), scale3(-1, i_s_w)))
        rnode.inertia.append(inertia)
        rnode.force.append(scale3(-1, torque))

    def load(self, index: int, load) -> None:
        N = self.N
        where, vector = load
        what = load_name(index, where)
        if isinstance(where, me.ReferenceFrame):
            try:
                node = self.frame_node(where)
            except ValueError:
                raise ModelError(f"{what}: the frame {where} has no angular velocity in "
                                 f"{N}") from None
        else:
            try:
                node = self.point_node(where)
            except ValueError:
                raise ModelError(
                    f"{what}: the point {where} has no velocity in {N} (set it with "
                    f"{where}.set_vel({N}, ...) or v2pt_theory)") from None
        try:
            node.force.append(self.numeric(vector))
        except (ModelError, NotOriented) as error:
            raise type(error)(f"{what}: {error}") from None

    # -- assembly --------------------------------------------------------------------

    def assemble(self):
        d, prog = self.d, self.prog
        n_u = len(d.xu)
        lower: dict = {}
        forcing: list[list] = [[] for _ in range(n_u)]
        for kind in ("T", "R"):
            nodes = self._nodes[kind]
            # children after parents in creation order: sum from the leaves up
            sums_m: list = [None] * len(nodes)
            sums_f: list = [None] * len(nodes)
            sums_i: list = [None] * len(nodes)
            children: list[list[int]] = [[] for _ in nodes]
            for n in nodes:
                if n.parent is not None:
                    children[n.parent.index].append(n.index)
            for n in reversed(nodes):
                k = n.index
                f3 = ZERO3
                for v in n.force:
                    f3 = add3(f3, v)
                for c in children[k]:
                    f3 = add3(f3, sums_f[c])
                sums_f[k] = prog.emit3(f3)
                if kind == "T":
                    m = sm.Add(*n.mass, *(sums_m[c] for c in children[k]))
                    sums_m[k] = prog.emit(m)
                else:
                    j = [[_ZERO] * 3 for _ in range(3)]
                    for inertia in n.inertia + [sums_i[c] for c in children[k]]:
                        for a in range(3):
                            for b in range(3):
                                j[a][b] += inertia[a][b]
                    sums_i[k] = tuple(tuple(prog.emit(j[a][b]) for b in range(3))
                                      for a in range(3))
            for n in nodes:
                k = n.index
                cols = n.cols
                if not cols:
                    continue
                for r, col in cols.items():
                    if sums_f[k] != ZERO3:
                        forcing[r].append(dot3(col, sums_f[k]))
                q = n.parent.prefix if n.parent is not None else {}
                if kind == "T":
                    mu = sums_m[k]
                    if mu == 0:
                        continue
                    y = {r: scale3(mu, col) for r, col in cols.items()}
                else:
                    j = sums_i[k]
                    if all(x == 0 for row in j for x in row):
                        continue
                    y = {r: prog.emit3(matvec3(j, col)) for r, col in cols.items()}
                pairs = set()
                for s in cols:
                    for r in set(q) | set(cols):
                        pairs.add((max(r, s), min(r, s)))
                for a, b in pairs:
                    terms = []
                    if a in q and b in y:
                        terms.append(dot3(q[a], y[b]))
                    if b in q and a in y:
                        terms.append(dot3(y[a], q[b]))
                    if a in cols and b in y:
                        terms.append(dot3(cols[a], y[b]))
                    if terms:
                        lower.setdefault((a, b), []).extend(terms)
        mass = [[None] * n_u for _ in range(n_u)]
        for a in range(n_u):
            for b in range(a + 1):
                e = sm.Add(*lower.get((a, b), ()))
                mass[a][b] = mass[b][a] = e
        f = [sm.Add(*terms) for terms in forcing]
        if d.n_dep:
            mass, f = self._reduce(mass, f)
        return mass, f

    def _reduce(self, mass, f):
        """Kane's rows for dependent speeds: ``M_ind + A^T M_dep`` and the constraints."""
        d, prog = self.d, self.prog
        assert d.ars is not None and d.k_dnh is not None and d.f_dnh is not None  # n_dep > 0
        o, m = len(d.xu), d.n_dep
        p = o - m
        ars = [[prog.emit(self.conv(d.ars[i, j])) for j in range(p)] for i in range(m)]
        rows, forcing = [], []
        for i in range(p):
            rows.append([mass[i][j] + sm.Add(*[ars[k][i] * mass[p + k][j] for k in range(m)])
                         for j in range(o)])
            forcing.append(f[i] + sm.Add(*[ars[k][i] * f[p + k] for k in range(m)]))
        for i in range(m):
            rows.append([self.conv(d.k_dnh[i, j]) for j in range(o)])
            forcing.append(-self.conv(d.f_dnh[i]))
        return rows, forcing


def _linear_diff(expr, s) -> sm.Expr:
    """``d expr / d s``: read off where ``expr`` is linear in ``s`` (a velocity in a
    speed), SymPy's ``diff`` elsewhere (a third of the forming's time)."""
    if expr is s:
        return _ONE
    if s not in expr.free_symbols:
        return _ZERO
    if expr.is_Add:
        return total([_linear_diff(a, s) for a in expr.args])
    if expr.is_Mul:
        args = expr.args
        hits = [i for i, a in enumerate(args) if s in a.free_symbols]
        if len(hits) == 1 and args[hits[0]] is s:
            return sm.Mul(*args[:hits[0]], *args[hits[0] + 1:])
    return expr.diff(s)


def _rows(matrix) -> tuple:
    """A 3 x 3 SymPy matrix as three rows of entries (no per-entry indexing)."""
    rep = getattr(matrix, "_rep", None)
    flat = rep.to_list_flat() if rep is not None and rep.domain.is_EXRAW else list(matrix)
    return (tuple(flat[0:3]), tuple(flat[3:6]), tuple(flat[6:9]))


#: Orientation matrices already checked, up to the names of what is in them
#: (every link of a chain has the same one, of its own angle).
_ROTATION_CHECKED: dict = {}


def _require_rotation(dcm: sm.Matrix, up, child) -> None:
    """``dcm`` is orthogonal whatever its coordinates are, or :class:`Unsupported`.

    This path takes a vector's components to N through the DCMs and dots
    them there; SymPy dots within a frame. The two agree where every DCM is
    a rotation: not a quaternion's off |q| = 1 (nor its derivatives on it),
    nor an ``orient_explicit`` matrix that is one only on a constraint.
    Checked at random values of everything in it (a non-rotation passes that
    by chance with probability zero).
    """
    values = sorted(dcm.atoms(AppliedUndef) | dcm.free_symbols, key=str)
    if not values:
        return
    # The same matrix of other symbols (a chain's next link) is the same check:
    # everything in it renamed at once, in the order the sample below takes.
    key = sm.ImmutableMatrix(dcm).xreplace({v: sm.Symbol(f"s{i}") for i, v in enumerate(values)})
    if _ROTATION_CHECKED.get(key):
        return
    rng = np.random.default_rng(12345)
    sample = {v: sm.Float(x) for v, x in zip(values, rng.uniform(-1.5, 1.5, len(values)))}
    try:
        m = np.array(dcm.xreplace(sample).evalf().tolist(), dtype=complex)
    except (TypeError, ValueError):
        return                          # not numeric: leave it to the equality tests
    ok = bool(np.abs(m @ m.T - np.eye(3)).max() < 1e-9)
    _ROTATION_CHECKED[key] = ok
    if not ok:
        raise Unsupported(
            f"the orientation of {child} in {up} is a rotation only for some values of "
            f"its coordinates (as a quaternion's, for |q| = 1), where multibody's own "
            "forming would need one for all")


@gc_paused      # the forming makes objects, no cycles: GC was 40% of it at 1000 links
def form_program(desc: Description, progress=None) -> Formed:
    """Form ``M`` and ``f`` of ``desc`` as a program (work symbols turned back).

    Raises
    ------
    ModelError
        For a body or load the kinematics cannot reach.
    Unsupported
        For what this path does not do (the caller falls back to SymPy).
    """
    limit = sys.getrecursionlimit()
    sys.setrecursionlimit(max(limit, 20000))
    try:
        former = _Former(desc, progress)
        for body in desc.bodies:
            former.body(body)
            if progress is not None:
                progress.update()
        for i, load in enumerate(desc.loads):
            former.load(i, load)
            if progress is not None:
                progress.update()
        mass, forcing = former.assemble()
    finally:
        sys.setrecursionlimit(limit)
    return finished(desc, former, mass, forcing)


def finished(desc: Description, former: _Former, mass, forcing) -> Formed:
    """The :class:`Formed` of ``mass`` and ``forcing``: only the program they use, turned back."""
    back = desc.back
    # Only what the outputs use: values computed on the way (an inertia that
    # never meets a partial velocity) would otherwise bring in constants that
    # the equations do not contain.
    needed = set()
    for e in [*former.kin, *[x for row in mass or () for x in row], *forcing]:
        needed |= e.free_symbols
    live = []
    for symbol, expr in reversed(former.prog.assignments):
        if symbol in needed:
            live.append((symbol, expr))
            needed |= expr.free_symbols
    live.reverse()
    program = [(s, e.xreplace(back)) for s, e in live]
    return Formed(kinematics=[k.xreplace(back) for k in former.kin],
                  mass_matrix=None if mass is None else [[e.xreplace(back) for e in row]
                                                         for row in mass],
                  forcing=[e.xreplace(back) for e in forcing], program=program)
