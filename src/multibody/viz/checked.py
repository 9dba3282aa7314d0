"""Checked attributes of the viewer's objects: a property whose setter checks what it is given
(:class:`Checked`), and the checks that the scene, its frames, shapes, cameras and lights share.

Examples
--------
>>> class Lamp:
...     name = Checked(of_type(str, "name must be a str, not {value!r}"), "The name.")
>>> lamp = Lamp()
>>> lamp.name = 'sun'
>>> lamp.name, Lamp.name.__doc__
('sun', 'The name.')
>>> lamp.name = 3
Traceback (most recent call last):
    ...
TypeError: name must be a str, not 3
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any, Generic, TypeVar, overload

from .errors import VisualizationError

__all__ = ["Checked", "of_type", "non_empty_name", "real_or_nan", "positive"]

T = TypeVar("T")

#: A check: ``check(owner, value)`` returns what to store, or raises for a bad ``value``.
Check = Callable[[Any, Any], T]


class Checked(Generic[T]):
    """A property stored in ``_NAME`` whose setter stores ``check(owner, value)``.

    Parameters
    ----------
    check : callable
        ``check(owner, value)``: the value to store (the value itself, or a
        converted one), or an exception that says what is wrong.
    doc : str
        The property's docstring.
    then : callable, optional
        ``then(owner)`` after a value is stored (e.g. to forget what was
        computed from the old one).

    An alias in the class body (``reference_frame = frame``) is the same
    attribute: the first name given is the one stored.
    """

    def __init__(self, check: Check[T], doc: str,
                 then: Callable[[Any], None] | None = None) -> None:
        self._check = check
        self._then = then
        self._attribute = ""
        self.__doc__ = doc

    def __set_name__(self, owner: type, name: str) -> None:
        if not self._attribute:
            self._attribute = "_" + name

    @overload
    def __get__(self, owner: None, kind: type | None = None) -> Checked[T]: ...

    @overload
    def __get__(self, owner: object, kind: type | None = None) -> T: ...

    def __get__(self, owner: object | None, kind: type | None = None) -> Checked[T] | T:
        if owner is None:
            return self
        value: T = getattr(owner, self._attribute)
        return value

    def __set__(self, owner: object, value: Any) -> None:
        setattr(owner, self._attribute, self._check(owner, value))
        if self._then is not None:
            self._then(owner)


def of_type(kind: type[T], message: str, error: type[Exception] = TypeError) -> Check[T]:
    """A check that the value is a ``kind``: else ``error(message)``, where ``message`` is
    formatted with ``owner`` and ``value`` (``'{owner._what}: ... not {value!r}'``)."""
    def check(owner: Any, value: Any) -> T:
        if not isinstance(value, kind):
            raise error(message.format(owner=owner, value=value))
        return value
    return check


def non_empty_name(kind_message: str, empty_message: str,
                   empty_error: type[Exception]) -> Check[str]:
    """A check that the value is a str (else a TypeError, ``kind_message``) that is not blank
    (else ``empty_error(empty_message)``); the messages are formatted as :func:`of_type`'s."""
    is_str = of_type(str, kind_message)

    def check(owner: Any, value: Any) -> str:
        name: str = is_str(owner, value)
        if not name.strip():
            raise empty_error(empty_message.format(owner=owner, value=value))
        return name
    return check


def real_or_nan(value: Any) -> float:
    """``float(value)``, or NaN where it is not a real number (also for a str, bytes or bool:
    ``float('2')`` and ``float(True)`` would pass)."""
    if isinstance(value, (str, bytes, bool)):
        return math.nan
    try:
        return float(value)
    except (TypeError, ValueError):
        return math.nan


def positive(value: Any, what: str) -> float:
    """``value`` as a positive finite float, or a VisualizationError that shows it."""
    number = real_or_nan(value)
    if not (math.isfinite(number) and number > 0):
        raise VisualizationError(f"{what} must be a positive number, not {value!r}")
    return number
