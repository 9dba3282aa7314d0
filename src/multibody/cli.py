"""The ``multibody`` command: run the seed demo or your own model file.

Examples
--------
Run the seed system and write its plots, trajectory and 3D animation::

    multibody demo --out multibody-demo

The bicycle benchmark (Meijaard et al. 2007): eigenvalues against speed, the
weave and capsize speeds, simulations at 5 and 3 m/s, an animation::

    multibody demo bicycle --out bicycle-demo

Run your own model: a Python file that defines ``build_system()`` returning a
configured :class:`multibody.System` (constants, initial conditions, inputs
and times set)::

    multibody run my_model.py --out results
"""

from __future__ import annotations

import argparse
import importlib.util
import sys as _sys
import time
from pathlib import Path

from .equations import symbol_name
from .errors import (ConvergenceError, EquationsNotFormedError, InputError, IntegrationError,
                     MissingConstantError, UnknownSymbolError)
from .viz.errors import ShapeError, VisualizationError

_OUR_ERRORS = (ConvergenceError, EquationsNotFormedError, InputError, IntegrationError,
               MissingConstantError, UnknownSymbolError, ShapeError, VisualizationError)

__all__ = ["main"]

MODEL_FILE_HELP = """\
A model file is a Python file that defines a function (by default
build_system) taking no arguments and returning a configured multibody.System:

    import numpy as np, sympy as sm, sympy.physics.mechanics as me
    from multibody import System

    def build_system():
        x, v = me.dynamicsymbols('x v')
        m, k = sm.symbols('m k')
        N = me.ReferenceFrame('N')
        O = me.Point('O'); O.set_vel(N, 0)
        P = O.locatenew('P', x * N.x); P.set_vel(N, v * N.x)
        kane = me.KanesMethod(N, [x], [v], kd_eqs=[x.diff() - v])
        kane.kanes_equations([me.Particle('mass', P, m)], [(P, -k * x * N.x)])
        return System(kane, constants={m: 1.0, k: 4.0},
                      initial_conditions={x: 1.0},
                      times=np.linspace(0.0, 10.0, 500))

`multibody run FILE` integrates it and writes states.png, coordinates.png and
trajectory.csv to --out. If the file also defines build_scene(system),
returning a multibody.viz.Scene of that system, animation.html is written too
(one self-contained page that works offline).
"""


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="multibody",
        description="Simulate and plot sympy.physics.mechanics models.",
        epilog="Run 'multibody COMMAND --help' for a command's options.")
    commands = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    demo = commands.add_parser(
        "demo", help="run the seed system (block, compound and simple pendulum), or the "
                     "bicycle benchmark",
        description="seed (the default): derive the seed system with Kane's method, "
                    "integrate it over 20 s and write its plots (PNG), trajectory (CSV) and "
                    "3D animation (HTML). bicycle: the Carvallo-Whipple bicycle with the "
                    "benchmark parameters: its eigenvalues against speed, the weave and "
                    "capsize speeds, simulations at 5 m/s (stable) and 3 m/s (the weave "
                    "grows) and an animation.")
    demo.add_argument("name", nargs="?", default="seed", choices=("seed", "bicycle"),
                      help="which demo (default: seed)")
    demo.add_argument("--out", type=Path, default=None,
                      help="folder for the outputs (default: ./multibody-demo, or "
                           "./bicycle-demo)")
    run = commands.add_parser(
        "run", help="run your own model file", description=MODEL_FILE_HELP,
        formatter_class=argparse.RawDescriptionHelpFormatter)
    run.add_argument("model", type=Path, help="Python file defining the model function")
    run.add_argument("--function", default="build_system",
                     help="name of the function returning the System (default: build_system)")
    run.add_argument("--out", type=Path, default=Path("multibody-run"),
                     help="folder for the outputs (default: ./multibody-run)")
    return parser


def _load_model(path: Path, function: str):
    """The configured System of a model file, and its Scene if it defines build_scene."""
    from .system import System

    if not path.is_file():
        raise SystemExit(f"multibody: no model file at {path}")
    # Registered under its own name (dataclasses and pickle look modules up),
    # prefixed so that a file called json.py cannot shadow the real one.
    name = f"multibody_model_{path.stem}"
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    _sys.modules[name] = module
    spec.loader.exec_module(module)
    build = getattr(module, function, None)
    if not callable(build):
        raise SystemExit(f"multibody: {path} defines no function {function}() "
                         "(see 'multibody run --help')")
    system = build()
    if not isinstance(system, System):
        raise SystemExit(f"multibody: {function}() in {path} returned "
                         f"{type(system).__name__}, not a multibody.System")
    build_scene = getattr(module, "build_scene", None)
    return system, (build_scene(system) if callable(build_scene) else None)


def _simulate(system, scene, out: Path, setup_seconds: float) -> None:
    from .plot import save_plots

    start = time.perf_counter()
    states = system.integrate()
    first_seconds = integrate_seconds = time.perf_counter() - start
    if first_seconds < 1.0:
        # Again, to report the integration alone: the first call also generated
        # and compiled the code (or loaded it from the cache). Not for long runs.
        start = time.perf_counter()
        states = system.integrate()
        integrate_seconds = time.perf_counter() - start
    out.mkdir(parents=True, exist_ok=True)
    written = save_plots(system, out)
    csv = out / "trajectory.csv"
    system.results.to_csv(csv)
    written.append(csv)
    if scene is not None:
        written.append(scene.save_html(out / "animation.html", axes_arrow_length=1.0))
    times = system.times
    print(f"integrated {len(system.states)} states over {times[0]:g}..{times[-1]:g} s "
          f"at {len(times)} times")
    print(f"  setup {setup_seconds:.3f} s; first integrate {first_seconds * 1e3:.1f} ms "
          f"(with code generation or cache load); integrate {integrate_seconds * 1e3:.2f} ms")
    print("  final state:")
    for symbol, value in zip(system.states, states[-1]):
        print(f"    {symbol_name(symbol):>8} = {value: .6f}")
    for path in written:
        print(f"  wrote {path}")


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``multibody`` command; returns the exit status."""
    args = _parser().parse_args(argv)
    try:
        return _run(args)
    except _OUR_ERRORS as error:
        # multibody's own errors (bad input, a failed integration) say what is
        # wrong in one line; a traceback would bury that.
        print(f"multibody: {type(error).__name__}: {error}", file=_sys.stderr)
        return 1


def _run(args) -> int:
    start = time.perf_counter()
    if args.command == "demo" and args.name == "bicycle":
        from .demos import bicycle_demo

        bicycle_demo(args.out or Path("bicycle-demo"))
        return 0
    if args.command == "demo":
        args.out = args.out or Path("multibody-demo")
        from .models.multidof_holonomic import derive, multidof_holonomic
        from .viz.seed_scene import scene

        model = derive()
        system = multidof_holonomic(model)
        system_scene = scene(model, system)
    else:
        system, system_scene = _load_model(args.model, args.function)
    _simulate(system, system_scene, args.out, time.perf_counter() - start)
    return 0


if __name__ == "__main__":
    _sys.exit(main())
