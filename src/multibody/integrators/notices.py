"""Warnings the integrators give, and what a failure says when the problem looks stiff."""

__all__ = ["StiffnessWarning", "stiff_hint"]


class StiffnessWarning(RuntimeWarning):
    """An explicit method's steps were limited by stability: the problem is stiff there.

    It says where and by how much; ``integrate(method='Radau')`` (or the
    default ``'auto'``, which switches by itself) is the method for it.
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
