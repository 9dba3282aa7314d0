"""The vendored DOP853 coefficients equal SciPy's, and building needs no scipy.integrate."""

import os
import subprocess
import sys

import numpy as np

from multibody.integrators import _dop853_data as vendored


def test_vendored_dop853_table_equals_scipys():
    from scipy.integrate._ivp import dop853_coefficients as scipy_table

    n = scipy_table.N_STAGES
    assert n == vendored.N_STAGES
    pairs = [(vendored.C, scipy_table.C[:16]), (vendored.A, scipy_table.A[:16, :16]),
             (vendored.B, scipy_table.A[n, :n]), (vendored.E3, scipy_table.E3[:n]),
             (vendored.E5, scipy_table.E5[:n]), (vendored.D, scipy_table.D[:, :16])]
    for ours, theirs in pairs:
        np.testing.assert_array_equal(np.array(ours), theirs)  # bit for bit


IMPORTS = """
import sys
from multibody.models import multidof_holonomic
s = multidof_holonomic()
s.backend = 'c'
s.integrate()
print('scipy.integrate' in sys.modules)
"""


def test_c_engine_run_does_not_import_scipy_integrate():
    done = subprocess.run([sys.executable, "-c", IMPORTS], env=dict(os.environ),
                          capture_output=True, text=True, check=True)
    assert done.stdout.strip() == "False"
