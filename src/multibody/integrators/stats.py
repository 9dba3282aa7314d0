"""What one integration did: its method(s), steps, evaluations and time.

:class:`IntegrationStats` is ``sys.results.stats``. The counts are the
loops' own: the compiled loops count in C (``mb_run``'s counters), the SciPy
path takes the solver objects' ``nfev``, ``njev`` and ``nlu``.
"""

from __future__ import annotations

from dataclasses import MISSING, dataclass, fields

__all__ = ["IntegrationStats"]


@dataclass(frozen=True)
class IntegrationStats:
    """The work of one :meth:`~multibody.System.integrate`.

    Parameters
    ----------
    methods : tuple of str
        The methods that ran, in order: ``('DOP853', 'Radau')`` when
        ``'auto'`` found the problem stiff and switched.
    engine : {'C', 'SciPy'}
        Who stepped them: the compiled loops, or SciPy's solver classes.
    steps : int
        Accepted steps.
    rejected : int or None
        Rejected steps (None on the SciPy path: its solvers do not count them).
    evaluations : int
        Right-hand side evaluations (for the stiff methods without an analytic
        Jacobian, those of its finite differences too).
    jacobians : int
        Jacobian evaluations.
    factorizations : int
        LU decompositions (of the Newton matrices of the implicit methods).
    wall_time : float
        Seconds spent in the integration loop alone (no code generation,
        compiling or cache loading).
    switched_at : float or None
        Where ``'auto'`` went on with Radau.
    stiff_at : float or None
        Where the stiffness test of an explicit method fired (with ``'auto'``,
        the switch; with an explicit method chosen by name, where its
        :class:`~multibody.integrators.StiffnessWarning` says it looks stiff).
    largest_step : float or None
        The largest accepted step (compiled loops).

    Examples
    --------
    >>> from multibody.models import mass_spring_damper
    >>> sys = mass_spring_damper()
    >>> _ = sys.integrate(method='RK45')
    >>> stats = sys.results.stats
    >>> stats.method, stats.evaluations == 2 + 6 * (stats.steps + stats.rejected)
    ('RK45', True)
    """

    methods: tuple
    engine: str
    steps: int
    rejected: int | None
    evaluations: int
    jacobians: int = 0
    factorizations: int = 0
    wall_time: float = 0.0
    switched_at: float | None = None
    stiff_at: float | None = None
    largest_step: float | None = None

    @classmethod
    def _of(cls, **values: object) -> IntegrationStats:
        """These values (every field without a default named), without the frozen
        ``__init__``'s ``object.__setattr__`` per field (a tenth of a run's Python)."""
        stats = object.__new__(cls)
        stats.__dict__.update(_DEFAULTS, **values)
        return stats

    @property
    def method(self) -> str:
        """The methods as one string: ``'DOP853, then Radau'``.

        Examples
        --------
        >>> IntegrationStats(('DOP853', 'Radau'), 'C', 120, 3, 1500, 4, 6, 0.01, 2.5).method
        'DOP853, then Radau'
        """
        return ", then ".join(self.methods)

    def __str__(self) -> str:
        switch = f" (switched at t = {self.switched_at:.6g})" if self.switched_at is not None \
            else ""
        rejected = "" if self.rejected is None else f", {self.rejected} rejected"
        implicit = (f", {self.jacobians} Jacobians, {self.factorizations} LU"
                    if self.jacobians or self.factorizations else "")
        return (f"{self.method}{switch} ({self.engine}): {self.steps} steps{rejected}, "
                f"{self.evaluations} evaluations{implicit}, {self.wall_time * 1e3:.3g} ms")


#: The fields of IntegrationStats that have defaults, with them.
_DEFAULTS = {f.name: f.default for f in fields(IntegrationStats) if f.default is not MISSING}
