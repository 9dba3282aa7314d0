"""What the singular-mass-matrix check costs System(...): best of 5 per model.

    python benchmarks/mass_matrix_check.py [--bicycle]

``multibody.mass_matrix.singular_unknowns`` runs once in every ``System(...)``:
a structural look at ``M`` (free), then, below ``NUMERIC_NODES`` expression
nodes, ``M`` at two random states. Prints a markdown table (the models'
forming is not timed). ``--bicycle`` adds the Whipple bicycle (16 s to derive).
"""

import sys
import time

from multibody.mass_matrix import NUMERIC_NODES, _nodes_within, singular_unknowns
from multibody.models import (
    chain_3d,
    four_bar,
    mass_spring_damper,
    multidof_holonomic,
    n_link_pendulum_on_cart,
    whipple_bicycle,
)

models = [("mass-spring-damper", mass_spring_damper), ("seed", multidof_holonomic),
          ("four-bar", four_bar), ("3-link pendulum on a cart",
                                   lambda: n_link_pendulum_on_cart(3)),
          ("10-link pendulum on a cart", lambda: n_link_pendulum_on_cart(10)),
          ("32-link pendulum on a cart", lambda: n_link_pendulum_on_cart(32)),
          ("3D chain, 20 links", lambda: chain_3d(20))]
if "--bicycle" in sys.argv:
    models.append(("Whipple bicycle", whipple_bicycle))

print(f"| model | states | numeric check (<= {NUMERIC_NODES} nodes) | time, best of 5 |")
print("| --- | --- | --- | --- |")
for name, make in models:
    eom = make().equations
    best = float("inf")
    for _ in range(5):
        start = time.perf_counter()
        found = singular_unknowns(eom)
        best = min(best, time.perf_counter() - start)
    assert found == ([], True), (name, found)
    numeric = _nodes_within([e for _, e in eom.program] + list(eom.mass_matrix), NUMERIC_NODES)
    print(f"| {name} | {len(eom.states)} | {'yes' if numeric else 'no'} | "
          f"{best * 1e3:.1f} ms |")
