"""Cross references by a short name, as the docstrings write them for a reader of the code.

A docstring inside ``multibody.analysis.linear`` says :meth:`System.integrate`; Sphinx looks
for ``multibody.analysis.linear.System.integrate`` and ``System.integrate`` only. This
``missing-reference`` handler resolves such a target to the one documented Python object
whose full name ends with it (preferring one in the referring module's package), and leaves
anything ambiguous or undocumented to the nitpicky warning.
"""

from __future__ import annotations

from sphinx.util.nodes import make_refnode

_TYPES = {"meth": {"method", "classmethod", "staticmethod", "property"},
          "attr": {"attribute", "property", "data"},
          "func": {"function", "method"}, "class": {"class", "exception"},
          "exc": {"exception", "class"}, "mod": {"module"}, "data": {"data", "attribute"},
          "obj": None, "const": {"data", "attribute"}}


def _resolve(app, env, node, contnode):
    if node.get("refdomain") != "py" or node.get("reftype") not in _TYPES:
        return None
    target = node["reftarget"].lstrip("~.")
    kinds = _TYPES[node["reftype"]]
    objects = env.get_domain("py").objects
    found = [name for name, obj in objects.items()
             if (name == target or name.endswith("." + target))
             and (kinds is None or obj.objtype in kinds) and not obj.aliased]
    if not found and target.count(".") >= 2:
        # a re-exported name by its defining module's path
        # (multibody.optimize.results.OptimalControlResult.simulate is documented as
        # multibody.optimize.OptimalControlResult.simulate): the same tail, a shorter path
        parts = target.split(".")
        for size in (2, 1):
            tail = ".".join(parts[-size:])
            found = [name for name, obj in objects.items()
                     if name.endswith("." + tail) and not obj.aliased
                     and (kinds is None or obj.objtype in kinds)
                     and target.startswith(name[: -len(tail)].rstrip(".").rpartition(".")[0])]
            if len(found) == 1:
                break
    public = [name for name in found if objects[name].docname != "api/internals"]
    if public and len(public) < len(found):   # the public page of a re-exported name
        found = public
    context = ".".join(filter(None, (node.get("py:module"), node.get("py:class"))))
    mine = [name for name in found if name == f"{context}.{target}"]
    if mine:
        found = mine
    module = node.get("py:module") or ""
    while len(found) > 1 and module:       # nearest to the referring module first
        near = [name for name in found if name.startswith(module + ".")]
        if near:
            found = near
            break
        module = module.rpartition(".")[0]
    if len(found) != 1:
        return None
    obj = objects[found[0]]
    return make_refnode(app.builder, node["refdoc"], obj.docname, obj.node_id, contnode,
                        found[0])


def setup(app):
    app.connect("missing-reference", _resolve)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
