"""The keys users give for symbols: the symbols themselves, their names, and look-alikes.

Every dictionary a :class:`~multibody.System` takes (``constants``,
``initial_conditions``, ``specifieds``) is keyed by the system's symbols.
:func:`resolve_key` accepts a symbol, or its plain name as
:class:`~multibody.results.Trajectory` uses it (``'q1'``, ``'k'``,
``'theta_d'``) when that name is unambiguous, and explains a key that only
looks like one of the system's: a symbol with other assumptions
(``Symbol('m', positive=True)`` for ``Symbol('m')``), a constant ``Symbol('F')``
for the function of time ``F(t)``, or the reverse. :class:`SymbolDict` is the
live dictionary that does this on every write, so a mistake is reported on
the line that makes it.

Examples
--------
>>> import sympy as sm, sympy.physics.mechanics as me
>>> m, k = sm.symbols('m k')
>>> resolve_key('k', (m, k), 'constants')
k
>>> resolve_key(sm.Symbol('m', positive=True), (m, k), 'constants')  # doctest: +ELLIPSIS
Traceback (most recent call last):
...
multibody.errors.UnknownSymbolError: ... this key is Symbol('m', positive=True) (the same name...
"""

from __future__ import annotations

import difflib
import itertools
from collections.abc import Callable, Iterable, Set

import sympy as sm
from sympy.core.function import AppliedUndef

from .equations import symbol_name
from .errors import InputError, UnknownSymbolError

__all__ = ["SymbolDict", "SymbolSet", "resolve_key", "names_of"]

#: How each dictionary calls its keys, for the messages.
_KINDS = {"constants": "constants", "initial_conditions": "states",
          "specifieds": "specified inputs"}


def names_of(symbols: Iterable) -> str:
    """``'a, b, c'``: the plain names of ``symbols``, sorted as SymPy sorts them."""
    return ", ".join(symbol_name(s) for s in sorted(symbols, key=sm.default_sort_key))


def _describe(symbol) -> str:
    if isinstance(symbol, AppliedUndef):
        return f"the function of time {symbol} (made with dynamicsymbols)"
    if isinstance(symbol, sm.Derivative):
        return f"the derivative {symbol}"
    if isinstance(symbol, sm.Symbol):
        return f"the constant {sm.srepr(symbol)}"
    return f"{symbol!r} ({type(symbol).__name__})"


def _look_alike(key, symbol) -> str:
    """Why ``key`` is not ``symbol`` although both have the same name."""
    if type(key) is type(symbol) and isinstance(key, sm.Symbol):
        return (f"the system's {symbol_name(symbol)} is {sm.srepr(symbol)}, this key is "
                f"{sm.srepr(key)} (the same name, other assumptions)")
    if isinstance(symbol, AppliedUndef) and isinstance(key, sm.Symbol):
        return (f"this key is the constant Symbol({symbol_name(key)!r}), but the system's "
                f"{symbol_name(symbol)} is the function of time {symbol} (make it with "
                f"dynamicsymbols({symbol_name(symbol)!r}))")
    if isinstance(symbol, sm.Symbol) and isinstance(key, AppliedUndef):
        return (f"this key is the function of time {key}, but the system's "
                f"{symbol_name(symbol)} is the constant {sm.srepr(symbol)} (make it with "
                f"sympy.symbols({symbol_name(symbol)!r}))")
    return (f"the system's {symbol_name(symbol)} is {_describe(symbol)}, "
            f"this key is {_describe(key)}")


def resolve_key(key, allowed: Iterable, what: str, hint: str = ""):
    """The symbol of ``allowed`` that ``key`` means.

    Parameters
    ----------
    key : sympy.Basic or str
        A symbol, or the plain name of one (``'q1'``, ``'k'``, ``'theta_d'``).
    allowed : iterable
        The system's symbols for this dictionary.
    what : str
        The dictionary's name, for the message: ``'constants'``,
        ``'initial_conditions'`` or ``'specifieds'``.
    hint : str, optional
        Appended to the message of an unknown key.

    Raises
    ------
    UnknownSymbolError
        For a key that is none of ``allowed``, saying what differs when it only
        looks like one (same name, other kind or assumptions), and for a name
        that two of them share.
    """
    if key in allowed:          # a set or a SymbolSet: one hash, no comparisons
        return key
    allowed = tuple(allowed)
    kind = _KINDS.get(what, what)
    if isinstance(key, str):
        named = [s for s in allowed if symbol_name(s) == key or str(s) == key]
        if len(named) == 1:
            return named[0]
        if len(named) > 1:
            raise UnknownSymbolError(
                f"{what} has the key {key!r}, a name that several of this system's {kind} "
                f"have ({', '.join(sm.srepr(s) for s in named)}): use the symbol itself")
        close = difflib.get_close_matches(key, [symbol_name(s) for s in allowed], n=3)
        suggestion = f"; did you mean {' or '.join(map(repr, close))}?" if close else ""
        listing = f" (they are: {names_of(allowed)})" if allowed else " (it has none)"
        raise UnknownSymbolError(
            f"{what} has the key {key!r}, which names none of this system's "
            f"{kind}{listing}{suggestion}{hint}")
    if isinstance(key, sm.Basic):
        name = symbol_name(key)
        same = [s for s in allowed if symbol_name(s) == name]
        if same:
            raise UnknownSymbolError(
                f"{what} has the key {name}, which is not one of this system's {kind}: "
                f"{_look_alike(key, same[0])}. Use the system's symbol, or the name {name!r}")
    listing = f" (they are: {names_of(allowed)})" if allowed else " (it has none)"
    raise UnknownSymbolError(
        f"{what} has the key {key!r}, which is not one of this system's {kind}{listing}{hint}")


_SERIALS = itertools.count()


class SymbolDict(dict):
    """A dict keyed by a system's symbols that also takes their names.

    A key given by name (see :func:`resolve_key`) is stored, and looked up,
    as the symbol. A key that resolves to nothing is kept as it was given, as
    PyDy's dictionaries do, and reported, with what differs, by the check
    that runs before every integration (:meth:`System.integrate`); assigning
    a whole dictionary is checked at once.

    Parameters
    ----------
    resolve : callable
        ``resolve(key) -> symbol``; raises ``UnknownSymbolError`` for a key
        that is not one of the system's.
    data : mapping, optional
        The initial items (copied: the caller's dict is never shared).

    Examples
    --------
    >>> import sympy as sm
    >>> k = sm.Symbol('k')
    >>> d = SymbolDict(lambda key: resolve_key(key, (k,), 'constants'), {'k': 2.0})
    >>> d, d['k'], 'k' in d
    ({k: 2.0}, 2.0, True)
    """

    def __init__(self, resolve: Callable, data=None):
        super().__init__()
        self._resolve = resolve
        #: Changes at every write (and differs between dicts), so a check of the
        #: items can be skipped when none happened: ``(serial, version)``.
        self.serial = next(_SERIALS)
        self.version = 0
        if data is not None:
            self.update(data)

    @property
    def stamp(self) -> tuple[int, int]:
        """Equal only for the same dict with no write in between (never an ``id``: reused)."""
        return self.serial, self.version

    def _key(self, key):
        """The stored key for ``key``: its symbol if it resolves, else ``key`` itself."""
        if dict.__contains__(self, key):
            return key
        try:
            return self._resolve(key)
        except (UnknownSymbolError, InputError, TypeError):
            return key

    def __setitem__(self, key, value):
        self.version += 1
        super().__setitem__(self._key(key), value)

    def __getitem__(self, key):
        try:
            return super().__getitem__(self._key(key))
        except KeyError:
            raise KeyError(key) from None

    def __contains__(self, key) -> bool:
        return dict.__contains__(self, self._key(key))

    def __delitem__(self, key):
        self.version += 1
        try:
            super().__delitem__(self._key(key))
        except KeyError:
            raise KeyError(key) from None

    def get(self, key, default=None):
        """The value of ``key`` (a symbol or its name), else ``default``."""
        return self[key] if key in self else default  # noqa: SIM401 - this is get

    def pop(self, key, *default):
        """Remove ``key`` (a symbol or its name) and return its value, else ``default``."""
        if key in self:
            value = self[key]
            del self[key]
            return value
        if default:
            return default[0]
        raise KeyError(key)

    def setdefault(self, key, default=None):
        """The value of ``key``, set to ``default`` (checked) if it has none."""
        if key not in self:
            self[key] = default
        return self[key]

    def update(self, other=(), /, **named):
        """Set each item of ``other`` (a mapping or pairs), checked as ``self[key] = value``."""
        if named:
            raise InputError("give the keys as symbols or names in a dict, not as keywords")
        items = other.items() if hasattr(other, "items") else other
        for key, value in items:
            self[key] = value

    # (mypy holds an __ior__ of a dict subclass to dict.__or__'s generic overloads,
    # which no signature of an in-place update meets)
    def __ior__(self, other):  # type: ignore[misc]
        self.update(other)
        return self

    def copy(self) -> dict:
        """A plain ``dict`` with the same items."""
        return dict(self)

    def clear(self):
        """Remove every item."""
        self.version += 1
        super().clear()

    def popitem(self):
        """Remove and return the last item, a ``(key, value)`` pair."""
        self.version += 1
        return super().popitem()

    def __reduce__(self):
        # A plain dict when pickled or deep-copied: the checks belong to a System.
        return (dict, (dict(self),))


class SymbolSet(Set):
    """A set of symbols that iterates in one fixed order (SymPy's sort order).

    It compares, subtracts and unites like a ``set`` (PyDy's
    ``constants_symbols`` is one, and code compares it with sets), but its
    order is the same in every process, whatever ``PYTHONHASHSEED`` is, and
    it can be indexed like the sorted list it also is.

    Examples
    --------
    >>> import sympy as sm
    >>> a, b, c = sm.symbols('a b c')
    >>> symbols = SymbolSet([c, a, b])
    >>> symbols, symbols[0], symbols == {a, b, c}, symbols - {b}
    (SymbolSet({a, b, c}), a, True, SymbolSet({a, c}))
    """

    __slots__ = ("_items", "_set")

    def __init__(self, items: Iterable = ()):
        self._set = frozenset(items)
        self._items = tuple(sorted(self._set, key=sm.default_sort_key))

    @classmethod
    def _from_iterable(cls, items):
        return cls(items)

    def __contains__(self, item) -> bool:
        return item in self._set

    def __iter__(self):
        return iter(self._items)

    def __len__(self) -> int:
        return len(self._items)

    def __getitem__(self, index):
        return self._items[index]

    __hash__ = Set._hash

    def __repr__(self) -> str:
        return "SymbolSet({" + ", ".join(map(str, self._items)) + "})"

    # The named methods of a set (the operators come from collections.abc.Set).
    def union(self, *others) -> SymbolSet:
        return SymbolSet(self._set.union(*others))

    def intersection(self, *others) -> SymbolSet:
        return SymbolSet(self._set.intersection(*others))

    def difference(self, *others) -> SymbolSet:
        return SymbolSet(self._set.difference(*others))

    def symmetric_difference(self, other) -> SymbolSet:
        return SymbolSet(self._set.symmetric_difference(other))

    def issubset(self, other) -> bool:
        return self._set.issubset(other)

    def issuperset(self, other) -> bool:
        return self._set.issuperset(other)

    def copy(self) -> SymbolSet:
        return self
