"""The generated code's own sine and cosine (codegen/trig_c.py) against 120-bit references.

Both forms are compiled here by GCC with the project's flags, the scalar one
also by tcc (the quick first library's compiler) where it is installed: the
errors must stay below one unit in the last place everywhere, the vector
lanes must give the scalar numbers bit for bit (the sweeps' promise that a
run is the run integrate() makes), and beyond the reduction's range (and for
infinities and NaN) both must be the C library's own numbers.
"""

from __future__ import annotations

import ctypes
import math
import shutil
import subprocess

import mpmath
import numpy as np
import pytest

from multibody.codegen.compile import DEFAULT_CFLAGS
from multibody.codegen.trig_c import LANES_C, SCALAR_C

HARNESS = """#include <math.h>
#include <string.h>
""" + SCALAR_C + r"""
void scalar(const double *x, double *s, double *c, long n)
{
    for (long i = 0; i < n; ++i) { const double a = x[i]; s[i] = mb_sin(a); c[i] = mb_cos(a); }
}
#if defined(__GNUC__) && !defined(__TINYC__) && !defined(__FAST_MATH__)
#define MB_L 4
typedef double mb_vd __attribute__((vector_size(sizeof(double) * MB_L)));
#define MB_LANE(name) name##_generic
""" + LANES_C + r"""
#undef MB_LANE
/* lanes_<variant>: x's sines and cosines MB_L at a time by that variant */
#define MB_LANES_LOOP(variant) \
void lanes_##variant(const double *x, double *s, double *c, long n) \
{ \
    for (long i = 0; i < n; i += MB_L) { \
        mb_vd a, vs, vc; \
        memcpy(&a, x + i, sizeof a); \
        mb_v_own_sincos_##variant(a, &vs, &vc); \
        memcpy(s + i, &vs, sizeof vs); memcpy(c + i, &vc, sizeof vc); \
    } \
}
MB_LANES_LOOP(generic)
#if defined(__x86_64__) && !defined(__clang__)
#pragma GCC push_options
#pragma GCC target("avx2")
#define MB_LANE(name) name##_avx2
""" + LANES_C + r"""
MB_LANES_LOOP(avx2)
#pragma GCC pop_options
#endif
int has_avx2(void) { return __builtin_cpu_supports("avx2"); }
#endif
"""


def _library(tmp_path, compiler: str, flags) -> ctypes.CDLL:
    source = tmp_path / "trig.c"
    source.write_text(HARNESS)
    out = tmp_path / f"trig_{compiler}.so"
    subprocess.run([compiler, *flags, "-shared", "-fPIC", "-o", str(out), str(source), "-lm"],
                   check=True, capture_output=True)
    lib = ctypes.CDLL(str(out))
    array = np.ctypeslib.ndpointer(dtype=np.float64, flags="C")
    for name in ("scalar", "lanes_generic", "lanes_avx2"):
        if hasattr(lib, name):
            getattr(lib, name).argtypes = [array, array, array, ctypes.c_long]
    return lib


@pytest.fixture(scope="module")
def gcc(tmp_path_factory):
    if shutil.which("gcc") is None:
        pytest.skip("no gcc")
    return _library(tmp_path_factory.mktemp("trig"), "gcc", DEFAULT_CFLAGS)


def _call(function, x):
    s, c = np.empty_like(x), np.empty_like(x)
    function(x, s, c, len(x))
    return s, c


def _ulps(got, x, reference) -> np.ndarray:
    """|got - f(x)| in units of the last place of f(x), f at 120 bits."""
    mpmath.mp.prec = 120
    errors = []
    for g, xi in zip(got, x):
        exact = reference(mpmath.mpf(float(xi)))
        unit = math.ulp(abs(float(exact))) if float(exact) != 0.0 else 5e-324
        errors.append(float(abs(mpmath.mpf(float(g)) - exact)) / unit)
    return np.array(errors)


def _arguments() -> dict[str, np.ndarray]:
    rng = np.random.default_rng(7)
    mpmath.mp.prec = 120
    half_pi = mpmath.pi / 2
    return {
        "|x| <= pi/4": rng.uniform(-np.pi / 4, np.pi / 4, 1200),
        "|x| <= 10": rng.uniform(-10.0, 10.0, 1200),
        "|x| <= 1e3": rng.uniform(-1e3, 1e3, 800),
        "|x| < 2^19 pi/2": rng.uniform(-823549.0, 823549.0, 800),
        # the nearest doubles to multiples of pi/2: the reduction's hardest cases
        "k pi/2": np.array([float(k * half_pi) for k in range(-600, 600)]),
        "k pi/2, big k": np.array([float(int(k) * half_pi)
                                  for k in rng.integers(-520000, 520000, 400)]),
        "tiny": np.concatenate([10.0 ** rng.uniform(-300, -6, 200),
                                -(10.0 ** rng.uniform(-300, -6, 200))]),
    }


@pytest.mark.parametrize("name", list(_arguments()))
def test_below_one_unit_in_the_last_place(gcc, name):
    x = np.ascontiguousarray(_arguments()[name])
    s, c = _call(gcc.scalar, x)
    assert _ulps(s, x, mpmath.sin).max() < 0.8, name      # fdlibm's method: < 0.75 measured
    assert _ulps(c, x, mpmath.cos).max() < 0.8, name


def test_the_lanes_are_the_scalar_numbers_bit_for_bit(gcc):
    x = np.concatenate(list(_arguments().values()))
    # lanes that leave the reduction's range among lanes that do not
    x = np.concatenate([x, [1e6, 0.5, -2.0, 3.0, np.inf, 1.0, np.nan, -1e300, 823549.0,
                            np.nextafter(823549.0, 0.0), -0.0, 0.0]])
    x = np.ascontiguousarray(x[: len(x) // 4 * 4])
    s, c = _call(gcc.scalar, x)
    variants = [gcc.lanes_generic] + ([gcc.lanes_avx2] if gcc.has_avx2() else [])
    for lanes in variants:
        vs, vc = _call(lanes, x)
        np.testing.assert_array_equal(vs.view(np.int64), s.view(np.int64))
        np.testing.assert_array_equal(vc.view(np.int64), c.view(np.int64))


def test_beyond_the_range_the_c_library_answers(gcc):
    x = np.ascontiguousarray([823549.0, -1e6, 3.5e7, 1e300, -1e300, np.inf, -np.inf, np.nan])
    s, c = _call(gcc.scalar, x)
    for xi, si, ci in zip(x[:5], s, c):
        assert si == math.sin(xi) and ci == math.cos(xi), xi
    assert np.all(np.isnan(s[5:])) and np.all(np.isnan(c[5:]))
    s, c = _call(gcc.scalar, np.ascontiguousarray([-0.0, 0.0]))
    assert math.copysign(1.0, s[0]) == -1.0 and math.copysign(1.0, s[1]) == 1.0   # as IEEE's
    assert list(c) == [1.0, 1.0]


def test_fast_math_flags_get_the_c_library(tmp_path):
    # -ffast-math would cancel the reduction's rounding shift: the C library then.
    if shutil.which("gcc") is None:
        pytest.skip("no gcc")
    fast = _library(tmp_path, "gcc", ("-O2", "-ffast-math"))
    x = np.ascontiguousarray(np.linspace(-20.0, 20.0, 401))
    s, c = _call(fast.scalar, x)
    np.testing.assert_allclose(s, np.sin(x), rtol=0, atol=1e-15)
    np.testing.assert_allclose(c, np.cos(x), rtol=0, atol=1e-15)
    assert not hasattr(fast, "lanes_generic")


def test_own_trig_pairs_once_and_is_idempotent(seed_model):
    from multibody.codegen.c_printer import model_source
    from multibody.codegen.numpy_engine import NumpyEngine
    from multibody.codegen.trig_c import own_trig
    from multibody.models import multidof_holonomic

    sys = multidof_holonomic(seed_model)
    source = model_source(sys.equations, NumpyEngine(sys.equations, {}).plain_expressions())
    body = source[source.index("static void mb_eval("):]
    body = body[:body.index("\n}\n")]
    # the seed's sin and cos of q2 and q3 (its inputs are r here): two mb_sincos, no other
    assert body.count("mb_sincos(x[1]") == body.count("mb_sincos(x[2]") == 1
    assert body.count("mb_sincos(") == 2
    assert " sin(" not in body and " cos(" not in body and "mb_sin(" not in body
    assert own_trig(source) == source
    # a pair of a temporary goes after its line, and stays there the second time
    from multibody.codegen.trig_c import EVAL_SIGNATURE
    mine = own_trig(EVAL_SIGNATURE + "\n{\n    const double c0 = x[1]*p[0];\n"
                    "    f[0] = sin(c0)*cos(c0) + asinh(x[0]) + sin(t);\n}\n")
    lines = mine.split("\n")
    assert lines[2] == "    const double c0 = x[1]*p[0];"
    assert lines[3] == "    double mb_s0, mb_c0; mb_sincos(c0, &mb_s0, &mb_c0);"
    assert lines[4] == "    f[0] = mb_s0*mb_c0 + asinh(x[0]) + mb_sin(t);"
    assert own_trig(mine) == mine


def test_the_quick_compiler_gives_the_same_numbers(gcc, tmp_path):
    # The first library (tcc) and the optimized one (GCC -O2) compute mb_sin alike.
    if shutil.which("tcc") is None:
        pytest.skip("no tcc")
    quick = _library(tmp_path, "tcc", ())
    x = np.ascontiguousarray(np.concatenate(list(_arguments().values())))
    for a, b in zip(_call(quick.scalar, x), _call(gcc.scalar, x)):
        np.testing.assert_array_equal(a.view(np.int64), b.view(np.int64))
