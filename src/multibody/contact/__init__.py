"""Contact between bodies: compliant contacts whose loads join the equations of motion.

The package owns the contact models a System takes in ``sys.contacts``:
:class:`Contact` (:mod:`~multibody.contact.compliant`), a penalty normal force
with Hunt–Crossley damping and regularized Coulomb friction, between a point
and a plane (fixed in the inertial frame or in a body) or between two
spheres; its generalized forces join the right-hand side of ``M u' = f``
before any code is generated. It may import :mod:`multibody.equations`,
:mod:`multibody.errors` and SymPy, never what builds on the equations
(codegen, integrators, the System, the analyses, the catalog): the System
imports it.
"""

from .compliant import Contact, contact_outputs, generalized_forces, with_contacts

__all__ = ["Contact", "contact_outputs", "generalized_forces", "with_contacts"]
