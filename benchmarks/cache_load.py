"""What a warm start spends on the cache: the key and the checked load.

In fresh processes with a warm cache (the seed model): the package's source
digest (once per process), the first cache key, a warm ``CEngine`` (key,
checked entry, load through ``/proc/self/fd``, key check), and the whole warm
start (``System(...)`` + first ``integrate()``, as ``benchmarks/run.py``
measures it). CPU time (``process_time``) is shown beside wall time: on a
shared machine the wall time is mostly waiting.

Run: ``python benchmarks/cache_load.py [runs]``; prints a markdown table.
"""

from __future__ import annotations

import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile

PROBE = r"""
import json, time, types
clock = lambda: (time.perf_counter(), time.process_time())
def since(start):
    now = clock()
    return [now[0] - start[0], now[1] - start[1]]
from multibody import System
from multibody.codegen import fingerprint
from multibody.codegen.c_engine import CEngine
from multibody.codegen.compile import find_compiler
from multibody.models.multidof_holonomic import derive, multidof_holonomic
model = derive()
seed = multidof_holonomic(model)
config = dict(constants=dict(seed.constants), specifieds=dict(seed.specifieds),
              initial_conditions=dict(seed.initial_conditions), times=seed.times)
compiler = find_compiler()
out = {}
if hasattr(fingerprint, "package_digest"):  # (older versions hashed a few files in the key)
    start = clock(); fingerprint.package_digest(); out["package digest"] = since(start)
ns = types.SimpleNamespace(equations=seed.equations, expressions={}, compiler=compiler)
start = clock(); CEngine._fingerprint(ns); out["model key"] = since(start)
start = clock(); CEngine(seed.equations, {}); out["warm CEngine"] = since(start)
start = clock(); sys_ = System(model.kane, **config); sys_.integrate()
out["System + integrate"] = since(start)
print(json.dumps(out))
"""


def main(runs: int = 5) -> None:
    cache = tempfile.mkdtemp(prefix="mb-bench-cache-")
    env = dict(os.environ, MULTIBODY_CACHE_DIR=cache)
    try:
        subprocess.run([sys.executable, "-c", PROBE], env=env, check=True,
                       capture_output=True)  # cold: builds the entry
        samples = [json.loads(subprocess.run([sys.executable, "-c", PROBE], env=env,
                                             check=True, capture_output=True,
                                             text=True).stdout.splitlines()[-1])
                   for _ in range(runs)]
    finally:
        shutil.rmtree(cache, ignore_errors=True)
    print(f"| warm start, fresh process (median of {runs}) | wall | CPU |")
    print("|---|---|---|")
    for stage in samples[-1]:
        wall = statistics.median(s[stage][0] for s in samples) * 1e3
        cpu = statistics.median(s[stage][1] for s in samples) * 1e3
        print(f"| {stage} | {wall:.2f} ms | {cpu:.2f} ms |")


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 5)
