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
    """

    laws: list[ImpactLaw]
    equations: EquationsOfMotion
    rest_height: float
    speed_tolerance: float
    gap_tolerance: float
    _held: dict = field(default_factory=dict, repr=False)

    @property
    def n_speeds(self) -> int:
        return len(self.equations.speeds)

    # -- symbols --------------------------------------------------------------------

    def quantities(self) -> list[sm.Expr]:
        """What :meth:`resolve` evaluates, per contact: gap, v_n, J, bias, bounce, plastic, v_t."""
        out: list[sm.Expr] = []
        u = sm.Matrix(self.equations.speeds)
        for law in self.laws:
            slip = sm.S.Zero
            if law.tangents is not None:
                vt = law.tangents * u
                slip = sm.sqrt((vt.T * vt)[0])
            out += [law.gap, law.normal_speed, *law.jacobian, law.bias, *law.bounce,
                    *law.plastic, slip]
        return out

    def _split(self, values: np.ndarray) -> list[dict]:
        n, parts, at = self.n_speeds, [], 0
        for _ in self.laws:
            gap, vn = values[at], values[at + 1]
            J = values[at + 2:at + 2 + n]
            bias = values[at + 2 + n]
            bounce = values[at + 3 + n:at + 4 + 2 * n]
            plastic = values[at + 4 + 2 * n:at + 5 + 3 * n]
            parts.append({"gap": gap, "vn": vn, "J": J, "bias": bias, "bounce": bounce,
                          "plastic": plastic, "slip": values[at + 5 + 3 * n]})
            at += 6 + 3 * n
        return parts

    def held_forcing(self, held: frozenset) -> tuple[sm.Matrix, dict]:
        """The forcing with the held contacts' forces ``Rᵀ λ``, and each contact's ``λ``.

        A held contact is its normal row; a sticking one (``k`` in ``held``,
        with friction) adds its tangent rows, a sliding one (``-(k + 1)``)
        does not. Returns ``{k: (λ_n, [λ_t, ...])}`` too.
        """
        if held not in self._held:
            M, F = _expanded(self.equations)
            rows: list = []
            bias: list = []
            where: dict[int, list[int]] = {}
            for k in sorted(held_indices(held)):
                law = self.laws[k]
                where[k] = [len(rows)]
                rows.append(law.jacobian)
                bias.append(law.bias)
                if k in held and law.tangents is not None:
                    assert law.tangent_bias is not None
                    for i in range(law.tangents.rows):
                        where[k].append(len(rows))
                        rows.append(law.tangents[i, :])
                        bias.append(law.tangent_bias[i])
            R = sm.Matrix.vstack(*rows)
            G = impulse_directions(self.equations, M)(R)
            n_u = self.n_speeds
            A = R * M.LUsolve(G)[:n_u, :]
            lam = -A.LUsolve(R * M.LUsolve(F)[:n_u, :] + sm.Matrix(bias))
            forces = {k: (lam[i[0]], [lam[j] for j in i[1:]]) for k, i in where.items()}
            self._held[held] = (sm.Matrix(self.equations.forcing) + G * lam, forces)
        return self._held[held]

    def held_equations(self, held: frozenset) -> EquationsOfMotion:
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
        cone ``|λ_t| = mu λ_n`` ('slip').
        """
        found = []
        forces = self.held_forcing(held)[1] if held else {}
        for k, law in enumerate(self.laws):
            if k in forces:
                normal, tangential = forces[k]
                found.append((Event(normal, direction=-1, terminal=True,
                                    name=f"contact {law.name} release"), "release", k))
                if tangential:
                    cone = law.impact.friction * normal \
                        - sm.sqrt(sum(f**2 for f in tangential))
                    found.append((Event(cone, direction=-1, terminal=True,
                                        name=f"contact {law.name} slip"), "slip", k))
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
