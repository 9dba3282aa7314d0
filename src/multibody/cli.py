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

    multibody run my_model.py --out results --method RK45 --rtol 1e-8

See what the compiled-model cache holds, or empty it::

    multibody cache info
    multibody cache clear

Find the controls that drive a model best: a file whose ``build_problem()``
returns an optimal control problem (``System.optimal_control``)::

    multibody optimize my_problem.py --out optimal --nodes 201

Sweep a model file's constants or initial states (results as netCDF)::

    multibody sweep my_model.py --set k=40:80:9 --set c=5,10,20 --out study

Every error is one line on stderr (``--traceback`` shows Python's traceback
too) and a non-zero exit status. ``python -m multibody`` is the same command.
"""

from __future__ import annotations

import argparse
import importlib.util
import inspect
import sys as _sys
import time
import traceback
from pathlib import Path

import numpy as np

from . import __version__
from .equations import symbol_name
from .errors import IntegrationError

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


OPTIMIZE_FILE_HELP = """\
A problem file is a Python file that defines a function (by default
build_problem) returning a multibody.optimize.OptimalControlProblem, the
value of System.optimal_control(...). With --nodes or --method the function is
called with nodes= or method= (so it must take them); without, with nothing:

    from multibody.models.problems import pendulum_swing_up as build_problem
    from multibody.models.problems import scene as build_scene

If the file also defines build_guess(problem), the solver starts from what
it returns for the problem built (anything problem.solve(guess) takes: a
vector of problem.n_variables values, a Trajectory of the model, or a dict
{symbol: values at the nodes}); else from a straight line between the ends.
opty's random start for the swing-up, say:

    import numpy as np

    def build_guess(problem):
        return np.random.default_rng(0).normal(size=problem.n_variables)

`multibody optimize FILE` solves it (IPOPT) and writes optimal.csv (time, the
states and the controls at the nodes), optimization.png (states, controls,
constraint violations, objective per iteration) and resimulated.png (the found
controls re-integrated, over the found states) to --out. If the file also
defines build_scene(result), returning a multibody.viz.Scene of the motion,
motion.html is written too (one self-contained page that works offline); a
scene of result.played_system() (the system playing the found controls) makes
it a live page, whose sliders re-simulate the motion with the found controls.
A problem the solver does not solve is reported (exit status 1) after its
files are written.
"""


def _force_option(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--force", action="store_true",
                        help="write into an --out folder that holds files multibody did not "
                             "write (those of the outputs' names are replaced)")


def _integration_options(parser: argparse.ArgumentParser) -> None:
    from .integrators import METHODS

    group = parser.add_argument_group("integration (default: the System's own)")
    group.add_argument("--method", choices=list(METHODS), help="integration method")
    group.add_argument("--rtol", type=float, help="relative tolerance")
    group.add_argument("--atol", type=float, help="absolute tolerance")


def _collocation_methods() -> tuple[str, ...]:
    from .optimize.collocation import SCHEMES

    return tuple(SCHEMES)


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="multibody",
        description="Simulate and plot sympy.physics.mechanics models.",
        epilog="Run 'multibody COMMAND --help' for a command's options.")
    parser.add_argument("--version", action="version", version=f"multibody {__version__}")
    parser.add_argument("--traceback", action="store_true",
                        help="on an error, show Python's traceback as well")
    commands = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    demo = commands.add_parser(
        "demo", help="run the seed system (block, compound and simple pendulum), or the "
                     "bicycle benchmark",
        description="seed (the default): derive the seed system with Kane's method, "
                    "integrate it over 20 s and write its plots (PNG), trajectory (CSV) and "
                    "3D animation (HTML, and MP4 where a browser is available). bicycle: the "
                    "Carvallo-Whipple bicycle with the benchmark parameters: its eigenvalues "
                    "against speed, the weave and capsize speeds, simulations at 5 m/s "
                    "(stable) and 3 m/s (the weave grows) and an animation.")
    demo.add_argument("name", nargs="?", default="seed",
                      choices=("seed", "bicycle", "optimize", "contact"),
                      help="which demo (default: seed); optimize: opty's pendulum swing-up "
                           "solved, its figures and optimal motion; contact: a bouncing "
                           "ball's impacts against their closed form, Newton's cradle, "
                           "and their pages")
    demo.add_argument("--out", type=Path, default=None,
                      help="folder for the outputs (default: ./multibody-demo, "
                           "./bicycle-demo, ./optimize-demo or ./contact-demo)")
    demo.add_argument("--no-video", dest="video", action="store_false",
                      help="do not write animation.mp4 (written where a browser is available)")
    _force_option(demo)
    _integration_options(demo)
    run = commands.add_parser(
        "run", help="run your own model file", description=MODEL_FILE_HELP,
        formatter_class=argparse.RawDescriptionHelpFormatter)
    run.add_argument("model", type=Path, help="Python file defining the model function")
    run.add_argument("--function", default="build_system",
                     help="name of the function returning the System (default: build_system)")
    run.add_argument("--out", type=Path, default=Path("multibody-run"),
                     help="folder for the outputs (default: ./multibody-run)")
    _force_option(run)
    run.add_argument("--video", action="store_true",
                     help="with build_scene: also write animation.mp4 (needs a browser)")
    run.add_argument("--angles", metavar="NAMES", type=_names,
                     help="the coordinates coordinates.png draws as angles, in degrees: "
                          "comma-separated names, or 'none' (default: those inside sin, "
                          "cos or tan in the equations)")
    _integration_options(run)
    sweep = commands.add_parser(
        "sweep", help="run a model file for many values of its constants or initial states",
        description="Integrate the model once per combination (--grid, the default) or per "
                    "position (--zip) of the values given with --set, and write the results "
                    "(sweep.nc, netCDF) and the final states against the first parameter "
                    "(sweep.png). A failed run is a status in the results, not an error.")
    sweep.add_argument("model", type=Path, help="Python file defining the model function")
    sweep.add_argument("--set", action="append", required=True, metavar="NAME=VALUES",
                       help="a constant or state and its values: start:stop:count or a,b,c")
    layout = sweep.add_mutually_exclusive_group()
    layout.add_argument("--grid", dest="grid", action="store_true", default=True,
                        help="every combination (default)")
    layout.add_argument("--zip", dest="grid", action="store_false",
                        help="the i-th value of each together (equal counts)")
    sweep.add_argument("--function", default="build_system",
                       help="name of the function returning the System (default: build_system)")
    sweep.add_argument("--out", type=Path, default=Path("multibody-sweep"),
                       help="folder for the outputs (default: ./multibody-sweep)")
    _force_option(sweep)
    sweep.add_argument("--scheduler", metavar="ADDRESS",
                       help="a Dask scheduler to run on (tcp://host:port), or 'local'")
    sweep.add_argument("--final", action="store_true",
                       help="keep only each run's final state")
    _integration_options(sweep)
    optimize = commands.add_parser(
        "optimize", help="solve a problem file's optimal control problem",
        description=OPTIMIZE_FILE_HELP, formatter_class=argparse.RawDescriptionHelpFormatter)
    optimize.add_argument("model", type=Path, help="Python file defining the problem function")
    optimize.add_argument("--function", default="build_problem",
                          help="name of the function returning the problem (default: "
                               "build_problem)")
    optimize.add_argument("--out", type=Path, default=Path("multibody-optimize"),
                          help="folder for the outputs (default: ./multibody-optimize)")
    _force_option(optimize)
    optimize.add_argument("--nodes", type=int, help="collocation nodes (at least 2), "
                                                        "passed to the function as nodes=")
    optimize.add_argument("--method", choices=_collocation_methods(),
                          help="collocation method, passed to the function as method=")
    cache = commands.add_parser(
        "cache", help="the compiled-model cache: what it holds, or empty it",
        description="Compiled models are kept in $MULTIBODY_CACHE_DIR (default "
                    "~/.cache/multibody), at most $MULTIBODY_CACHE_SIZE bytes (default 1G; "
                    "least recently used models are removed first).")
    cache.add_argument("action", choices=["info", "clear"])
    return parser


class CommandError(Exception):
    """A mistake the command reports in one line (exit status 1)."""


def _load_module(path: Path):
    """A model file, imported as a module.

    The file's folder is put first on ``sys.path``, so the file can import a
    module beside it.
    """
    if not path.is_file():
        raise CommandError(f"no model file at {path}")
    folder = str(path.resolve().parent)
    _MODEL_FOLDER[0] = folder
    if folder not in _sys.path:
        _sys.path.insert(0, folder)
    # Registered under its own name (dataclasses and pickle look modules up),
    # prefixed so that a file called json.py cannot shadow the real one.
    name = f"multibody_model_{path.stem}"
    spec = importlib.util.spec_from_file_location(name, path)
    if spec is None or spec.loader is None:       # not a .py file: Python cannot import it
        raise CommandError(f"{path} is not a Python file (a model file ends in .py)")
    module = importlib.util.module_from_spec(spec)
    _sys.modules[name] = module
    spec.loader.exec_module(module)
    return module


def _load_model(path: Path, function: str):
    """The configured System of a model file, and its build_scene function if any."""
    from .system import System

    module = _load_module(path)
    build = getattr(module, function, None)
    if not callable(build):
        raise CommandError(f"{path} defines no function {function}() "
                           "(see 'multibody run --help')")
    system = build()
    if not isinstance(system, System):
        raise CommandError(f"{function}() in {path} returned {type(system).__name__}, "
                           "not a multibody.System")
    build_scene = getattr(module, "build_scene", None)
    return system, (build_scene if callable(build_scene) else None)


#: Written into every --out folder: what multibody wrote there, it may write again.
OUT_MARKER = ".multibody-output"


def _check_out(out: Path, force: bool = False) -> None:
    """Make ``out`` ready for the outputs, refusing a folder of other files without --force.

    An empty folder, or one multibody wrote (it holds :data:`OUT_MARKER`),
    is written into (the second saying so): ``make demo`` twice in a row
    just works. Any other folder may hold the user's own files under the
    names the outputs have (trajectory.csv): refused, unless ``force``.
    """
    if out.exists() and not out.is_dir():
        raise CommandError(f"--out {out} is a file, not a folder: give a folder for the outputs")
    try:
        entries = {entry.name for entry in out.iterdir()} if out.is_dir() else set()
    except OSError as error:
        raise CommandError(f"cannot read the output folder {out}: {error.strerror}") from None
    if OUT_MARKER in entries:
        print(f"replacing the outputs multibody wrote in {out}")
    elif entries and not force:
        raise CommandError(f"--out {out} holds files multibody did not write: choose another "
                           "folder, empty it, or pass --force to write into it (files of the "
                           "outputs' names are replaced; no other is touched)")
    elif entries:
        print(f"writing into {out}, which holds other files (--force)")
    try:
        out.mkdir(parents=True, exist_ok=True)
        (out / OUT_MARKER).write_text(
            "multibody's outputs are written in this folder; it writes here again without "
            "asking (remove this file and it will ask for --force).\n")
    except OSError as error:
        raise CommandError(f"cannot create the output folder {out}: {error.strerror}") from None


def _names(text: str) -> list[str]:
    """``--angles q2,q3`` -> ['q2', 'q3']; ``none`` -> [] (no coordinate is an angle)."""
    if text.strip().lower() == "none":
        return []
    names = [name.strip() for name in text.split(",")]
    if not all(names):
        raise argparse.ArgumentTypeError(f"{text!r}: give names separated by commas, or none")
    return names


def _keep_partial(system, error, out: Path) -> None:
    """Write the trajectory up to a failure (nothing computed is lost) and say where."""
    if error.times is None or not len(error.times):
        return
    from .results import Trajectory

    path = out / "trajectory-until-failure.csv"
    Trajectory(np.asarray(error.times), np.asarray(error.states),
               tuple(system.states)).to_csv(path)
    message = (f"{error.args[0]} (the {len(error.times)} output times before it are in "
               f"{path})")
    error.args = (message,)


def _simulate(system, build_scene, out: Path, setup_seconds: float, options: dict,
              video: bool = False, angles=None) -> int:
    """Integrate, write plots, CSV and (if there is a scene) the page; the exit status.

    A scene that fails costs only the page: the trajectory and the plots are
    written first, and the scene's error is reported after them.
    """
    from .plot import save_plots

    known = [symbol_name(q) for q in system.coordinates]
    unknown = [name for name in angles or () if name not in known]
    if unknown:                        # before any work
        raise CommandError(f"--angles: {', '.join(unknown)} is not a coordinate (the "
                           f"coordinates are: {', '.join(known)})")
    start = time.perf_counter()
    try:
        states = system.integrate(**options)
    except IntegrationError as error:
        _keep_partial(system, error, out)
        raise
    first_seconds = time.perf_counter() - start
    # The first call also generated and compiled the code (or loaded it from the
    # cache): the loop's own time (results.stats) tells the two apart.
    stats = system.results.stats
    integrate_seconds = stats.wall_time if stats is not None else first_seconds
    csv = out / "trajectory.csv"          # the numbers first: a plot that fails costs no data
    system.results.to_csv(csv)
    written = [*save_plots(system, out, angles=angles), csv]
    scene_error, notes = None, []
    if build_scene is not None:
        try:
            scene = build_scene(system)
            written.append(scene.save_html(out / "animation.html", axes_arrow_length=1.0))
        except Exception as error:  # reported below, after what was written
            scene_error = error
        else:
            if video:
                from .viz.video import VideoUnavailable

                try:
                    written.append(scene.save_video(out / "animation.mp4",
                                                    axes_arrow_length=1.0))
                except VideoUnavailable as error:
                    notes.append(f"  no animation.mp4: {error}")
    times = system.times
    print(f"integrated {len(system.states)} states over {times[0]:g}..{times[-1]:g} s "
          f"at {len(times)} times")
    print(f"  setup {setup_seconds:.3f} s; compile (code generation and compiling, or "
          f"the cache's library loaded) {(first_seconds - integrate_seconds) * 1e3:.1f} ms; "
          f"integrate {integrate_seconds * 1e3:.2f} ms")
    if stats is not None:
        print(f"  integrator: {stats}")
    print("  final state:")
    for symbol, value in zip(system.states, states[-1]):
        print(f"    {symbol_name(symbol):>8} = {value: .6f}")
    for path in written:
        print(f"  wrote {path}")
    for note in notes:
        print(note)
    if scene_error is not None:
        print(f"multibody: no animation: build_scene failed: {_one_line(scene_error)}",
              file=_sys.stderr)
        return 1
    return 0


def _one_line(error: BaseException) -> str:
    """``Type: message`` in one line, with where in a model file it happened."""
    if isinstance(error, SyntaxError) and error.filename:
        return (f"{error.filename}, line {error.lineno}: SyntaxError: {error.msg}")
    message = " ".join(str(error).split()) or "(no message)"
    where = ""
    frames = traceback.extract_tb(error.__traceback__)
    # The line of the user's own code (the model file, or a module beside it):
    # not one inside NumPy or SymPy, where the error surfaced.
    model_frames = [f for f in frames
                    if _MODEL_FOLDER[0] and not f.filename.startswith("<")   # <frozen os>
                    and str(Path(f.filename).resolve()).startswith(_MODEL_FOLDER[0] + "/")]
    if model_frames and not type(error).__module__.startswith("multibody"):
        frame = model_frames[-1]
        where = f"{frame.filename}, line {frame.lineno}, in {frame.name}: "
    return f"{where}{type(error).__name__}: {message}"


#: The folder of the model file being run, where a traceback's user lines are.
_MODEL_FOLDER: list[str] = [""]


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``multibody`` command; returns the exit status."""
    args = _parser().parse_args(argv)
    try:
        return _run(args)
    except KeyboardInterrupt:
        print("multibody: interrupted", file=_sys.stderr)
        return 130
    except Exception as error:
        # One line that says what is wrong; a traceback would bury it (unless asked).
        if args.traceback:
            traceback.print_exc()
        message = str(error) if isinstance(error, CommandError) else _one_line(error)
        print(f"multibody: {message}", file=_sys.stderr)
        return 1


def _run(args) -> int:
    if args.command == "cache":
        return _cache(args.action)
    if args.command == "sweep":
        return _sweep(args)
    if args.command == "optimize":
        return _optimize(args)
    start = time.perf_counter()
    if args.command == "demo":
        args.out = args.out or Path({"seed": "multibody-demo", "bicycle": "bicycle-demo",
                                     "optimize": "optimize-demo",
                                     "contact": "contact-demo"}[args.name])
    if args.command == "run" and not args.model.is_file():   # before --out is made
        raise CommandError(f"no model file at {args.model}")
    _check_out(args.out, args.force)
    if args.command == "demo" and args.name == "bicycle":
        from .demos import bicycle_demo

        bicycle_demo(args.out)
        return 0
    if args.command == "demo" and args.name == "optimize":
        from .demos import optimize_demo

        return 0 if optimize_demo(args.out).success else 1
    if args.command == "demo" and args.name == "contact":
        from .demos import contact_demo

        contact_demo(args.out)
        return 0
    options = {name: getattr(args, name) for name in ("method", "rtol", "atol")
               if getattr(args, name) is not None}
    if args.command == "demo":
        from .models.multidof_holonomic import derive, multidof_holonomic
        from .viz.seed_scene import scene

        model = derive()
        system = multidof_holonomic(model)
        build_scene = lambda system: scene(model, system)
    else:
        system, build_scene = _load_model(args.model, args.function)
    return _simulate(system, build_scene, args.out, time.perf_counter() - start, options,
                     args.video, getattr(args, "angles", None))


def _optimize(args) -> int:
    """Solve a problem file's problem and write its files; 1 if the solver did not solve it."""
    from .optimize import OptimalControlProblem
    from .optimize.files import save_outputs

    if args.nodes is not None and args.nodes < 2:
        raise CommandError(f"--nodes {args.nodes}: give at least 2 nodes (both ends are nodes)")
    if not args.model.is_file():                             # before --out is made
        raise CommandError(f"no model file at {args.model}")
    _check_out(args.out, args.force)                         # before any work
    module = _load_module(args.model)
    build = getattr(module, args.function, None)
    if not callable(build):
        raise CommandError(f"{args.model} defines no function {args.function}() "
                           "(see 'multibody optimize --help')")
    options = {name: getattr(args, name) for name in ("nodes", "method")
               if getattr(args, name) is not None}
    try:
        inspect.signature(build).bind(**options)
    except TypeError:
        given = ", ".join(f"--{name}" for name in options)
        raise CommandError(f"{args.function}() in {args.model} does not take "
                           f"{', '.join(f'{n}=' for n in options)}, which {given} "
                           "passes to it") from None
    except ValueError:                           # a builtin without a signature: try it
        pass
    start = time.perf_counter()
    problem = build(**options)
    if not isinstance(problem, OptimalControlProblem):
        raise CommandError(f"{args.function}() in {args.model} returned "
                           f"{type(problem).__name__}, not an optimal control problem "
                           "(System.optimal_control(...))")
    guess, guessed = _guess(module, args.model, problem)
    setup = time.perf_counter() - start
    start = time.perf_counter()
    result = problem.solve(guess)
    seconds = time.perf_counter() - start
    build_scene = getattr(module, "build_scene", None)
    scene_error = None
    scene = None
    if callable(build_scene):
        try:
            scene = build_scene(result)
        except Exception as error:  # reported below, after what was written
            scene_error = error
    written = save_outputs(result, args.out, scene)
    print(f"{problem!r}")
    print(f"  from {guessed}")
    print(f"  setup (description to compiled problem) {setup:.2f} s; solve {seconds:.2f} s, "
          f"{result.iterations} iterations")
    print(f"  objective {result.objective:.10g}; duration {result.duration:g} s; largest "
          f"constraint violation {result.max_violation:.1e}")
    print("  final state:")
    for symbol, value in zip(problem.states, result.states[-1]):
        print(f"    {symbol_name(symbol):>8} = {value: .6f}")
    for path in written:
        print(f"  wrote {path}")
    status = 0
    if scene_error is not None:
        print(f"multibody: no motion.html: build_scene failed: {_one_line(scene_error)}",
              file=_sys.stderr)
        status = 1
    if not result.success:
        print(f"multibody: not solved: {result.message}", file=_sys.stderr)
        status = 1
    return status


def _guess(module, path: Path, problem) -> tuple:
    """The problem file's guess (``build_guess(problem)``) checked, and how to say where
    the solver starts; ``(None, ...)`` without one."""
    build_guess = getattr(module, "build_guess", None)
    if build_guess is None:
        return None, "the default guess (a straight line between the ends)"
    if not callable(build_guess):
        raise CommandError(f"build_guess in {path} is a {type(build_guess).__name__}, not a "
                           "function: define build_guess(problem), returning the solver's "
                           "starting point for the problem built")
    try:
        inspect.signature(build_guess).bind(problem)
    except TypeError:
        raise CommandError(f"build_guess() in {path} must take one argument, the problem "
                           "built (to size its guess by problem.n_variables or "
                           "problem.nodes)") from None
    except ValueError:                           # a builtin without a signature: try it
        pass
    guess = build_guess(problem)
    problem.guess_from(guess)     # checked now: a bad guess is said before any solving
    return guess, f"build_guess() in {path.name}"


def _sweep(args) -> int:
    from .ensemble.files import parse_values, plot_final_states, save_netcdf

    parameters = {}
    for item in args.set:
        name, _, values = item.partition("=")
        if not name or not values:
            raise CommandError(f"--set {item!r}: give NAME=VALUES, e.g. --set k=40:80:9")
        if name.strip() in parameters:
            raise CommandError(f"--set {name.strip()} is given twice: give its values once")
        try:
            parameters[name.strip()] = parse_values(values.strip())
        except ValueError as error:
            raise CommandError(f"--set {name}: {error}") from None
    if not args.model.is_file():                             # before --out is made
        raise CommandError(f"no model file at {args.model}")
    _check_out(args.out, args.force)
    system, _ = _load_model(args.model, args.function)
    options = {name: getattr(args, name) for name in ("method", "rtol", "atol")
               if getattr(args, name) is not None}
    start = time.perf_counter()
    dataset = system.sweep(parameters, grid=args.grid, client=args.scheduler,
                           output="final" if args.final else "full", **options)
    seconds = time.perf_counter() - start
    status = dataset["status"].values
    failed = int(sum(s != "ok" for s in status))
    written = [save_netcdf(dataset, args.out / "sweep.nc"),
               plot_final_states(dataset, args.out / "sweep.png")]
    print(f"swept {', '.join(parameters)}: {len(status)} runs in {seconds:.2f} s, "
          f"{len(status) - failed} ok, {failed} failed")
    for message in sorted({s for s in status if s != "ok"})[:5]:
        print(f"  failed: {message}")
    for path in written:
        print(f"  wrote {path}")
    return 0 if not dataset.attrs.get("interrupted") else 130


def _cache(action: str) -> int:
    from .codegen.cache import cache_info, clear_cache

    if action == "clear":
        entries, freed = clear_cache()
        print(f"removed {entries} compiled model(s), {freed / 2**20:.1f} MiB")
        return 0
    info = cache_info()
    limit = "none" if info["limit"] is None else f"{info['limit'] / 2**20:.0f} MiB"
    print(f"cache folder: {info['root']}")
    print(f"compiled models: {info['entries']}, {info['bytes'] / 2**20:.1f} MiB "
          f"(cap {limit}, $MULTIBODY_CACHE_SIZE)")
    if info["last_used"] is not None:
        print("last used: " + time.strftime("%Y-%m-%d %H:%M:%S",
                                            time.localtime(info["last_used"])))
    return 0


if __name__ == "__main__":
    _sys.exit(main())
