"""Warnings the integrators give."""

__all__ = ["StiffnessWarning"]


class StiffnessWarning(RuntimeWarning):
    """An explicit method's steps were limited by stability: the problem is stiff there.

    It says where and by how much; ``integrate(method='Radau')`` (or the
    default ``'auto'``, which switches by itself) is the method for it.
    """
