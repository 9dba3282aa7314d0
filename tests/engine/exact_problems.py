"""The exact-answer problems of ``benchmarks/problems.py``, loaded for the tests."""

import importlib.util
import sys
from pathlib import Path

_PATH = Path(__file__).resolve().parents[2] / "benchmarks" / "problems.py"
_NAME = "multibody_benchmark_problems"
if _NAME not in sys.modules:
    _spec = importlib.util.spec_from_file_location(_NAME, _PATH)
    _module = importlib.util.module_from_spec(_spec)
    sys.modules[_NAME] = _module  # dataclasses look their module up there
    _spec.loader.exec_module(_module)
problems = sys.modules[_NAME]
