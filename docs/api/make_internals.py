"""Write docs/api/internals.rst: every module's docstring and the names it exports.

Run by hand when modules are added (``python docs/api/make_internals.py``); a test checks
that the page lists every module. Names documented on the public pages are left out here.
"""

import importlib
import pkgutil
import sys
from pathlib import Path
from types import ModuleType

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parents[1] / "src"))

import multibody  # noqa: E402

PUBLIC = ["multibody", "multibody.results", "multibody.outputs",
          "multibody.plot", "multibody.analysis", "multibody.viz", "multibody.viz.seed_scene",
          "multibody.ensemble", "multibody.optimize", "multibody.opty", "multibody.opty.utils",
          "multibody.models", "multibody.models.problems", "multibody.contact",
          "multibody.codegen.ode_function_generators", "multibody.codegen.ode_function",
          "multibody.errors", "multibody.atomic"]


def public_objects() -> set[int]:
    seen = {id(getattr(importlib.import_module(name), attr))
            for name in PUBLIC for attr in getattr(importlib.import_module(name), "__all__", [])}
    from multibody import integrators
    seen |= {id(integrators.IntegrationStats), id(integrators.RunControl),
             id(integrators.StiffnessWarning)}
    for name in ("multidof_holonomic", "mass_spring_damper", "n_link_pendulum_on_cart",
                 "chain_3d", "four_bar", "whipple_bicycle", "contact_models", "resting_ball",
                 "sliding_block"):
        module = sys.modules[f"multibody.models.{name}"]
        seen |= {id(getattr(module, attr)) for attr in module.__all__}
    return seen


def page() -> str:
    """The page's reStructuredText."""
    public = public_objects()
    out = ["Internals: the packages that do the work", "=" * 40, "",
           "What each package and module owns, from its docstring (the guide",
           ":doc:`../guides/how-it-works` is the map), and the names it exports to the others.",
           "These are not the public API: their names may change. The public names are on the",
           "other pages of this reference and are not repeated here.", ""]
    for info in pkgutil.walk_packages(multibody.__path__, "multibody."):
        name = info.name
        if any(part.startswith("_") for part in name.split(".")[1:]):
            continue
        importlib.import_module(name)
        module = sys.modules[name]          # not the function a package binds to that name
        parent, _, last = name.rpartition(".")
        shadowed = not isinstance(getattr(importlib.import_module(parent), last, module),
                                  ModuleType)      # e.g. models.four_bar, the function
        title = f"``{name}``"
        out += [title, "-" * len(title), "", f".. automodule:: {name}"]
        # the names defined here (a re-export is documented where it is defined)
        names = [n for n in getattr(module, "__all__", [])
                 if id(getattr(module, n)) not in public
                 and getattr(getattr(module, n), "__module__", name) == name]
        if name in PUBLIC or shadowed:
            out += ["   :no-members:", "   :no-index:"]
        elif names:
            out += [f"   :members: {', '.join(names)}"]
        else:
            out += ["   :no-members:"]
        out.append("")
    return "\n".join(out)


def main() -> None:
    (HERE / "internals.rst").write_text(page())


if __name__ == "__main__":
    main()
