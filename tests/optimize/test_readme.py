"""The README's trajectory optimization example runs as printed and says what it shows."""

import re
from pathlib import Path

import numpy as np

README = Path(__file__).resolve().parents[2] / "README.md"


def test_readme_swing_up_runs_and_reaches_the_top():
    blocks = re.findall(r"^```python\n(.*?)^```", README.read_text(), re.S | re.M)
    (block,) = [b for b in blocks if "sys.optimal_control(" in b]
    names: dict = {}
    exec(compile(block, "README.md", "exec"), names)
    result = names["result"]
    assert result.success
    assert result.controls[names["T"]].shape == (101,)
    assert np.abs(result.controls[names["T"]]).max() <= 2 + 1e-8
    assert names["gap"] < 1e-2      # "about 4e-3 here"


def test_readme_identification_recovers_the_seed_constants():
    blocks = re.findall(r"^```python\n(.*?)^```", README.read_text(), re.S | re.M)
    (block,) = [b for b in blocks if "sys.identify(" in b]
    names: dict = {}
    exec(compile(block, "README.md", "exec"), names)
    fit = names["fit"]
    assert fit.success
    found = {str(s): round(v, 3) for s, v in fit.constants.items()}
    assert found == {"k": 60.049, "c": 9.991, "k_T": 9.998}      # as printed, rounded
    errors = {str(s): v for s, v in fit.standard_errors.items()}
    assert 0.030 < errors["k"] < 0.034 and 0.0030 < errors["k_T"] < 0.0034
    assert 0.0095 < fit.sigma < 0.0105
