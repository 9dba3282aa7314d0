"""
A sweep on a Dask cluster
=========================

The same :meth:`~multibody.System.sweep`, with ``client=`` a
``dask.distributed.Client``, runs on the cluster's workers and returns the
same Dataset. The compiled model goes to the workers by value (its bytes and
content hash), each worker loads it once, and the runs go out in tasks of
about 0.3 s of work. Here the cluster is a small ``LocalCluster`` on this
machine: a scheduler and two workers on 127.0.0.1, speaking TLS with a
temporary certificate (anyone on a machine can reach its loopback, and a Dask
worker runs whatever code a client sends), closed at the end.

The workers here are threads of this process (``processes=False``): this page
runs inside the documentation build, and worker *processes* would import the
script that started them again. In a script of your own, ``client='local'``
starts two worker processes for you (keep the script's work under
``if __name__ == "__main__":``, as for any ``multiprocessing`` program); a
real cluster is ``Client('tls://scheduler:8786', security=...)``.
"""

# %%
# Start the cluster
# -----------------
import matplotlib.pyplot as plt
import numpy as np
from distributed import Client, LocalCluster
from distributed.security import Security

from multibody.models import multidof_holonomic

security = Security.temporary()
cluster = LocalCluster(n_workers=2, threads_per_worker=1, host="127.0.0.1",
                       protocol="tls", security=security, dashboard_address=None,
                       processes=False)
client = Client(cluster, security=security)
print(client)

# %%
# Sweep there, and here
# ---------------------
# 200 spring stiffnesses of the seed system, once on the cluster and once in
# this process's thread pool: the two Datasets hold the same numbers.
sys = multidof_holonomic()
stiffness = np.linspace(20.0, 120.0, 200)
on_dask = sys.sweep({"k": stiffness}, client=client, progress=False)
here = sys.sweep({"k": stiffness}, progress=False)
print(on_dask.attrs["method"], set(on_dask["status"].values))
print(f"largest difference, Dask vs local: "
      f"{float(np.abs(on_dask['q2'] - here['q2']).max()):.1e}")

# %%
# Close the cluster
# -----------------
client.close()
cluster.close()

# %%
# The result: the largest swing of the compound pendulum against the spring
# stiffness (the seed's inputs drive it at 1 Hz).
swing = np.rad2deg(np.abs(on_dask["q2"]).max("time"))
fig, ax = plt.subplots(figsize=(7, 3.2))
ax.plot(stiffness, swing)
ax.set_xlabel("spring stiffness k [N/m]")
ax.set_ylabel("largest |$q_2$| [deg]")
ax.set_title("The seed system, 200 runs on a Dask LocalCluster")
plt.show()
