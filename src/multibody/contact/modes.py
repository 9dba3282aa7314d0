"""Which contacts are free and which rest, and what an impact does: the contacts' hybrid modes.

A run with :class:`~multibody.contact.Impact` contacts is a sequence of
smooth segments, each in one *mode*: the set of contacts held (resting).
In a mode, a free contact's gap is watched (an event on ``gap = 0``,
closing), a held one's force ``λ`` is (an event on ``λ = 0``, falling:
the contact would pull, and lets go). A held contact is a constraint
``dv_n/dt = 0`` whose force is ``λ = -(J M⁻¹ Jᵀ)⁻¹ (J M⁻¹ f + bias)``,
added to the equations as ``Jᵀ λ`` (:meth:`ContactModes.held_forcing`).

At an event, :meth:`ContactModes.resolve` settles the contacts one after
another until none acts: a free contact touching and closing gets its
impulse (Newton's law); one whose rebound would be lower than
``rest_height`` (impacts accumulating, as a bouncing ball's do), or that
touches, does not move and is pushed in, rests instead (a plastic impulse,
then held); a held contact that opens, or whose force would pull, is
released. Touching contacts are resolved in sequence, so a row of balls
passes an impact along it (Newton's cradle).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
import sympy as sm

from ..equations import EquationsOfMotion
from ..errors import InputError, IntegrationError
from ..events import Event
from .impact import ImpactLaw, _expanded, impulse_directions

__all__ = ["ContactModes", "ContactRow", "held_indices"]


def held_indices(held: frozenset) -> set[int]:
    """The contacts a mode holds: ``k`` sticking (or frictionless), ``-(k + 1)`` sliding."""
    return {k if k >= 0 else -k - 1 for k in held}

#: Sequential impacts allowed at one time before the run stops (a contact loop that
#: never settles).
MAX_SEQUENCE = 10_000
#: The slip speed a sliding contact's friction direction is regularized by: far below
#: any ContactModes.stick_speed, so it only gives a direction to a slip of exactly 0.
SLIP_REGULARIZATION = 1e-13


@dataclass
class ContactRow:
    """One thing a contact did: ``kind`` is 'impact', 'rest' or 'release'."""

    kind: str
    contact: str
    t: float
    x: np.ndarray
    impulse: float


@dataclass
class ContactModes:
    """The contacts' laws and the rules that switch between modes.

    Parameters
    ----------
    laws : list of ImpactLaw
    equations : EquationsOfMotion
        The equations the engine computes (the forcing is added to).
    rest_height : float
        A rebound that would rise less than this rests instead.
    speed_tolerance : float
        Below this times ``1 + max |u|`` a normal (or slip) speed is zero.
    gap_tolerance : float
        Below this a gap is closed.
    stick_speed : float
        A sliding contact whose slip falls to this sticks (if its friction
        holds it there), its slip then stopped by an impulse.
    """

    laws: list[ImpactLaw]
    equations: EquationsOfMotion
    rest_height: float
    speed_tolerance: float
    gap_tolerance: float
    stick_speed: float = 1e-7
    _held: dict = field(default_factory=dict, repr=False)

    @property
    def n_speeds(self) -> int:
        return len(self.equations.speeds)

    # -- symbols --------------------------------------------------------------------

    def quantities(self) -> list[sm.Expr]:
        """What :meth:`resolve` evaluates, per contact: gap, v_n, J, bias, bounce, plastic,
        v_t, stuck.

        ``stuck`` are the speeds after the impulse that stops the point on the
        plane, normal and tangential speeds both (a sliding contact that
        sticks); without friction, the plastic impact's.
        """
        out: list[sm.Expr] = []
        u = sm.Matrix(self.equations.speeds)
        M = None
        for law in self.laws:
            slip = sm.S.Zero
            stuck = list(law.plastic[:-1])
            if law.tangents is not None:
                vt = law.tangents * u
                slip = sm.sqrt((vt.T * vt)[0])
                if M is None:
                    M, _ = _expanded(self.equations)
                R = law.jacobian.col_join(law.tangents)
                W = M.LUsolve(impulse_directions(self.equations, M)(R))[:self.n_speeds, :]
                stuck = list(u - W * (R * W).LUsolve(R * u))
            out += [law.gap, law.normal_speed, *law.jacobian, law.bias, *law.bounce,
                    *law.plastic, slip, *stuck]
        return out

    def _split(self, values: np.ndarray) -> list[dict]:
        n, parts, at = self.n_speeds, [], 0
        for _ in self.laws:
            gap, vn = values[at], values[at + 1]
            J = values[at + 2:at + 2 + n]
            bias = values[at + 2 + n]
            bounce = values[at + 3 + n:at + 4 + 2 * n]
            plastic = values[at + 4 + 2 * n:at + 5 + 3 * n]
            stuck = values[at + 6 + 3 * n:at + 6 + 4 * n]
            parts.append({"gap": gap, "vn": vn, "J": J, "bias": bias, "bounce": bounce,
                          "plastic": plastic, "slip": values[at + 5 + 3 * n],
                          "stuck": stuck})
            at += 6 + 4 * n
        return parts

    def stick(self, k: int, x: np.ndarray, values: Callable[[np.ndarray], np.ndarray]
              ) -> np.ndarray:
        """``x`` with contact ``k``'s point stopped on its plane (the slip left, removed)."""
        x = np.array(x, dtype=float)
        x[len(self.equations.coordinates):] = self._split(values(x))[k]["stuck"]
        return x

    def held_forcing(self, held: frozenset) -> tuple[sm.Matrix, dict]:
        """The forcing with the held contacts' forces ``G λ``, and each contact's forces.

        A held contact is its normal row; a sticking one (``k`` in ``held``,
        with friction) adds its tangent rows. A sliding one (``-(k + 1)``)
        is its normal row too, and its friction ``-mu λ_n v_t / |v_t|``
        (Coulomb's, against the slip) acts with the normal force: its column
        of ``G`` is the normal's minus ``mu`` times the tangents' along the
        slip, so ``λ_n`` is the normal force that holds with friction.
        Returns ``{k: (λ_n, [friction along each tangent row, ...])}`` too.
        """
        if held not in self._held:
            M, F = _expanded(self.equations)
            impulse = impulse_directions(self.equations, M)
            u = sm.Matrix(self.equations.speeds)
            rows: list = []
            columns: list = []
            bias: list = []
            where: dict[int, list[int]] = {}
            sliding: dict[int, sm.Matrix] = {}        # k -> -mu times the slip's direction
            for k in sorted(held_indices(held)):
                law = self.laws[k]
                where[k] = [len(rows)]
                rows.append(law.jacobian)
                bias.append(law.bias)
                column = impulse(law.jacobian)
                if law.tangents is not None and k in held:
                    assert law.tangent_bias is not None
                    for i in range(law.tangents.rows):
                        where[k].append(len(rows))
                        rows.append(law.tangents[i, :])
                        bias.append(law.tangent_bias[i])
                elif law.tangents is not None and law.impact.friction.is_zero is not True:
                    # A slip of exactly 0 (set sliding from rest) has no direction:
                    # regularized far below the speeds a slip is told apart from 0 at.
                    vt = law.tangents * u
                    away = -law.impact.friction * vt / sm.sqrt(
                        (vt.T * vt)[0] + SLIP_REGULARIZATION**2)
                    sliding[k] = away
                    column = column + impulse(law.tangents) * away
                columns.append(column)
                if law.tangents is not None and k in held:
                    columns += [impulse(law.tangents[i, :]) for i in range(law.tangents.rows)]
            R = sm.Matrix.vstack(*rows)
            G = sm.Matrix.hstack(*columns)
            n_u = self.n_speeds
            A = R * M.LUsolve(G)[:n_u, :]
            lam = -A.LUsolve(R * M.LUsolve(F)[:n_u, :] + sm.Matrix(bias))
            forces = {}
            for k, slots in where.items():
                normal = lam[slots[0]]
                forces[k] = (normal, [normal * a for a in sliding[k]] if k in sliding
                             else [lam[j] for j in slots[1:]])
            self._held[held] = (sm.Matrix(self.equations.forcing) + G * lam, forces)
        return self._held[held]

    def cone(self, held: frozenset, k: int) -> sm.Expr:
        """``mu λ_n - |λ_t|`` of sticking contact ``k`` in mode ``held``: ``< 0``, it slips."""
        normal, tangential = self.held_forcing(held)[1][k]
        return self.laws[k].impact.friction * normal - sm.sqrt(sum(f**2 for f in tangential))

    def held_equations(self, held: frozenset) -> EquationsOfMotion:
        """The equations of mode ``held``: the forcing with the held contacts' forces.

        The same constants as the free equations' (in ``p``), also those the
        held forces cancel, so that every mode's engine takes one ``p``.
        """
        from dataclasses import replace

        if not held:
            return self.equations
        forcing, _ = self.held_forcing(held)
        # The same constants (in p) in every mode, even those the held force cancels.
        return replace(self.equations, forcing=sm.ImmutableMatrix(forcing),
                       extra_constants=tuple(self.equations.constants))

    def events(self, held: frozenset) -> list[tuple[Event, str, int]]:
        """The mode's contact events, each with what it means and its contact.

        A free contact's gap closing ('impact'); a held one's normal force
        falling to 0 ('release'); a sticking one's friction force leaving the
        cone ``|λ_t| = mu λ_n`` ('slip'); a sliding one's slip speed falling
        to ``stick_speed`` where sticking would hold ('stick').
        """
        found = []
        forces = self.held_forcing(held)[1] if held else {}
        for k, law in enumerate(self.laws):
            if k in forces:
                normal, tangential = forces[k]
                found.append((Event(normal, direction=-1, terminal=True,
                                    name=f"contact {law.name} release"), "release", k))
                if tangential and k in held:
                    found.append((Event(self.cone(held, k), direction=-1, terminal=True,
                                        name=f"contact {law.name} slip"), "slip", k))
                elif tangential:
                    # The slip stops where its friction can hold it: watched only while
                    # sticking would hold (else it slides on through 0, reversing).
                    # Above the integration's noise (a slip of the noise's size goes
                    # below the line and up again between the event's samples).
                    assert law.tangents is not None
                    vt = law.tangents * sm.Matrix(self.equations.speeds)
                    slip = sm.sqrt((vt.T * vt)[0])
                    holds = self.cone((held - {-k - 1}) | {k}, k) >= 0
                    line = self.stick_speed
                    watch = sm.Piecewise((slip - line, holds), (slip + line, True))
                    found.append((Event(watch, direction=-1, terminal=True,
                                        name=f"contact {law.name} stick"), "stick", k))
            else:
                found.append((Event(law.gap, direction=-1, terminal=True,
                                    name=f"contact {law.name} impact"), "impact", k))
        return found

    # -- numbers ----------------------------------------------------------------------

    def check_start(self, values: np.ndarray) -> None:
        """No contact starts inside (a gap below ``-gap_tolerance``)."""
        for law, part in zip(self.laws, self._split(values)):
            if part["gap"] < -self.gap_tolerance:
                raise InputError(
                    f"the contact {law.name!r} starts with its gap at {part['gap']:.6g} "
                    f"(gap {law.gap}): the initial conditions put it inside; start it "
                    "touching (gap 0) or apart")

    def resolve(self, held: frozenset, t: float, x: np.ndarray,
                values: Callable[[np.ndarray], np.ndarray],
                acceleration: Callable[[frozenset, np.ndarray], np.ndarray],
                released: frozenset = frozenset()) -> tuple[frozenset, np.ndarray,
                                                             list[ContactRow]]:
        """Apply impulses and switch contacts at ``(t, x)`` until none acts.

        ``values(x)`` are the :meth:`quantities`; ``acceleration(held, x)`` is
        ``u'`` in a mode. ``released`` contacts (let go by their force's
        event) are not held again at this time.
        """
        n_q = len(self.equations.coordinates)
        x = np.array(x, dtype=float)
        rows: list[ContactRow] = []
        let_go = set(released)
        for _ in range(MAX_SEQUENCE):
            parts = self._split(values(x))
            acted = False
            # Below this a normal speed is none: a held contact drifts by the
            # integration's error, relative to the speeds.
            scale = self.speed_tolerance * (1.0 + float(np.max(np.abs(x[n_q:]), initial=0.0)))
            for k, law in enumerate(self.laws):
                part = parts[k]
                vn = part["vn"]
                if k in held_indices(held):
                    if vn > scale:                      # lifted off by an impulse elsewhere
                        held = held - {k, -k - 1}
                        let_go.add(k)
                        rows.append(ContactRow("release", law.name, t, x.copy(), 0.0))
                    elif vn < -scale:                   # pushed in: stopped, stays held
                        rows.append(ContactRow("rest", law.name, t, x.copy(),
                                               float(part["plastic"][-1])))
                        x[n_q:] = part["plastic"][:-1]
                        held = self._hold(k, held - {k, -k - 1}, x, values)
                    elif k in held and part["slip"] > scale:   # set sliding by an impulse
                        rows.append(ContactRow("slip", law.name, t, x.copy(), 0.0))
                        held = (held - {k}) | {-k - 1}
                    else:
                        continue
                    acted = True
                    break
                if part["gap"] > self.gap_tolerance or k in let_go:
                    continue
                if vn < -scale:
                    rebound = part["bounce"][:-1]
                    after = x.copy()
                    after[n_q:] = rebound
                    vn_after = float(part["J"] @ rebound)
                    a = self._normal_acceleration(k, held, after, values, acceleration)
                    rests = a < 0.0 and vn_after**2 <= 2.0 * -a * self.rest_height
                    if rests:
                        rows.append(ContactRow("rest", law.name, t, x.copy(),
                                               float(part["plastic"][-1])))
                        x[n_q:] = part["plastic"][:-1]
                        held = self._hold(k, held, x, values)
                    else:
                        rows.append(ContactRow("impact", law.name, t, x.copy(),
                                               float(part["bounce"][-1])))
                        x = after
                    acted = True
                    break
                if abs(vn) <= scale and \
                        self._normal_acceleration(k, held, x, values, acceleration) < 0.0:
                    # Touching, at rest, and pushed in: it rests from here.
                    rows.append(ContactRow("rest", law.name, t, x.copy(),
                                           float(part["plastic"][-1])))
                    x[n_q:] = part["plastic"][:-1]
                    held = self._hold(k, held, x, values)
                    acted = True
                    break
            if not acted:
                return held, x, rows
        names = sorted({row.contact for row in rows[-20:]})
        raise IntegrationError(
            f"the contacts {', '.join(names)} did not settle after {MAX_SEQUENCE} impulses at "
            "one time", float(t))

    def flight(self, held: frozenset, x: np.ndarray,
               values: Callable[[np.ndarray], np.ndarray],
               acceleration: Callable[[frozenset, np.ndarray], np.ndarray]) -> float:
        """The shortest time a free contact that touches and opens takes to close again.

        ``2 v_n / |a_n|`` of each contact at its surface leaving it (``v_n > 0``)
        against a normal acceleration ``a_n < 0`` (a bounce's parabola); ``inf``
        if none. A segment's steps are kept below it, so that a small bounce is
        not stepped over between the points its events are sampled at.
        """
        shortest = np.inf
        parts = self._split(values(x))
        for k, part in enumerate(parts):
            if k in held_indices(held) or abs(part["gap"]) > self.gap_tolerance \
                    or not part["vn"] > 0.0:
                continue
            a = self._normal_acceleration(k, held, x, values, acceleration)
            if a < 0.0:
                shortest = min(shortest, 2.0 * float(part["vn"]) / -a)
        return float(shortest)

    def _hold(self, k: int, held: frozenset, x: np.ndarray,
              values: Callable[[np.ndarray], np.ndarray]) -> frozenset:
        """``held`` with contact ``k``: sticking if its friction stopped the slip, else sliding."""
        speeds = x[len(self.equations.coordinates):]
        scale = self.speed_tolerance * (1.0 + float(np.max(np.abs(speeds), initial=0.0)))
        if self.laws[k].tangents is None or self._split(values(x))[k]["slip"] <= scale:
            return held | {k}
        return held | {-k - 1}

    def _normal_acceleration(self, k: int, held: frozenset, x: np.ndarray,
                             values: Callable[[np.ndarray], np.ndarray],
                             acceleration: Callable[[frozenset, np.ndarray], np.ndarray]
                             ) -> float:
        """``dv_n/dt`` of contact ``k`` at ``x`` in mode ``held`` (``J u' + bias``)."""
        part = self._split(values(x))[k]       # bias depends on the speeds: at x
        udot = acceleration(held, x)
        a = float(part["J"] @ udot + part["bias"])
        # Rounding is not a push: below this it is none (touching bodies at rest).
        noise = 1e-9 * (float(np.abs(part["J"]) @ np.abs(udot)) + abs(float(part["bias"]))) \
            + 1e-12
        return a if abs(a) > noise else 0.0
