"""Contact: bodies that meet, bounce, slide, rest and let go, set on a System as ``sys.contacts``.

Owns the contact kinds and their laws in a model's symbols:
:class:`Impact` (:mod:`.impact`), rigid and impulsive, whose jumps the run
makes where a gap closes, with the rules that switch a run between free and
resting contact (:mod:`.modes`; the runs themselves are
:mod:`multibody.integrators.hybrid`'s); and :class:`Contact`
(:mod:`.compliant`), a penalty normal force with Hunt–Crossley damping and
regularized Coulomb friction whose generalized forces join the right-hand
side of ``M u' = f`` before any code is generated; and a System's contacts
(:mod:`.attach`: the list checked, the equations formed with the compliant
ones). It may import the equations, events, errors and formulation (SymPy
level) and the record of a System's checks (:mod:`multibody.model_numbers`);
never the System, the generated code, the integrators or anything above
them: the System imports it.
"""

from .compliant import Contact, contact_outputs, generalized_forces, with_contacts
from .impact import Impact, as_contact_list, checked_contacts, laws_of

__all__ = ["Contact", "Impact", "as_contact_list", "checked_contacts", "contact_outputs",
           "generalized_forces", "laws_of", "with_contacts"]
