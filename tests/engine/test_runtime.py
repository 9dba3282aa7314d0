"""The integrators' C loops reach every model library, though codegen never imports them."""

import ast
import os
import subprocess
import sys
from pathlib import Path

import multibody

CODEGEN = Path(multibody.__file__).parent / "codegen"

FRESH = """
from multibody.codegen.c_engine import CEngine
from multibody.models import mass_spring_damper
lib = CEngine(mass_spring_damper().equations, {}).library
print(hasattr(lib, 'mb_integrate'), hasattr(lib, 'mb_integrate_batch'))
"""


def test_an_engine_built_first_thing_has_the_loops():
    """Importing any part of multibody imports the integrators, which hand their loops in."""
    done = subprocess.run([sys.executable, "-c", FRESH], env=dict(os.environ),
                          capture_output=True, text=True, check=True)
    assert done.stdout.split() == ["True", "True"]


def test_codegen_names_no_file_of_the_integrators():
    """Not even by path: the loops' sources come from the runtime handed in."""
    for path in CODEGEN.glob("*.py"):
        strings = [node.value for node in ast.walk(ast.parse(path.read_text()))
                   if isinstance(node, ast.Constant) and isinstance(node.value, str)]
        assert not any(s in ("integrators", "loop.c", "dopri.c") for s in strings), path
