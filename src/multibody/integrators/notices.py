"""Warnings the integrators give, and what a failure says when the problem looks stiff."""

import warnings

from ..errors import outside_multibody

__all__ = ["StiffnessWarning", "stiff_hint", "warn_stiff"]


class StiffnessWarning(RuntimeWarning):
    """An explicit method's steps were limited by stability: the problem is stiff there.

    It says where and by how much; ``integrate(method='Radau')`` (or the
    default ``'auto'``, which switches by itself) is the method for it.

    Examples
    --------
    Silence it where an explicit method on a stiff problem is meant:

    >>> import warnings
    >>> with warnings.catch_warnings():
    ...     warnings.simplefilter('ignore', StiffnessWarning)
    """


def stiff_hint(method: str, t: float, h_rho: float, since: bool = True) -> str:
    """The end of a step-limit failure of an explicit ``method`` whose stiffness test fired.

    ``since``: the test fired at ``t`` and held from there; else ``h rho`` was
    estimated at ``t``, where the run failed.

    Examples
    --------
    >>> stiff_hint('RK45', 0.01, 3.3)[:40]
    '; the problem looks stiff from t = 0.01 '
    """
    return (f"; the problem looks stiff {'from' if since else 'at'} t = {t:.6g} "
            f"({method}'s steps are limited by stability, not accuracy: h times the largest "
            f"eigenvalue reached {h_rho:.3g}): "
            "method='Radau' is made for such problems (or the default 'auto', which "
            "switches to it by itself)")


def warn_stiff(method: str, t: float, h_rho: float, steps: int,
               evaluations: int | None = None) -> None:
    """Warn that an explicit ``method`` finished a stiff problem the slow way.

    Its steps were limited by stability from ``t`` on (``h rho`` reached
    ``h_rho``); the warning names the user's line that ran it.
    """
    work = f"{steps} steps" + ("" if evaluations is None else f", {evaluations} evaluations")
    warnings.warn(
        f"multibody: the problem looks stiff from t = {t:.6g} ({method}'s steps are "
        f"limited by stability: h times the largest eigenvalue reached {h_rho:.3g}; "
        f"{work}). integrate(method='Radau') (or the default 'auto', which switches by "
        "itself) is made for such problems.", StiffnessWarning, stacklevel=outside_multibody())
