"""Contact: bodies that meet, bounce, rest and let go, set on a System as ``sys.contacts``.

Owns the contact kinds (:class:`Impact`, rigid and impulsive, in
:mod:`.impact`), their laws in a model's symbols, and the rules that switch
a run between free and resting contact (:mod:`.modes`); the runs themselves
are :mod:`multibody.integrators.hybrid`'s. It may import the equations,
events and errors (SymPy level); never the System, the generated code, the
integrators or anything above them.
"""

from .impact import Impact, checked_contacts

# Each kind one import line above; __all__ lists those imported.
__all__ = [name for name in ("Impact", "Contact") if name in globals()] + ["checked_contacts"]
