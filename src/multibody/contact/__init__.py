"""Contact: bodies that meet, bounce, rest and let go, set on a System as ``sys.contacts``.

Owns the contact kinds (:class:`Impact`, rigid and impulsive, in
:mod:`.impact`), their laws in a model's symbols, and the rules that switch
a run between free and resting contact (:mod:`.modes`); the runs themselves
are :mod:`multibody.integrators.hybrid`'s. It may import the equations,
events and errors (SymPy level); never the System, the generated code, the
integrators or anything above them.
"""

from .impact import Impact as Impact
from .impact import checked_contacts as checked_contacts

# A new kind is one line above (``from .compliant import Contact as Contact``: the
# alias re-exports it); __all__ lists the kinds imported.
__all__ = [name for name in ("Impact", "Contact") if name in globals()] + ["checked_contacts"]
