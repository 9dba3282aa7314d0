"""The same sweep on a Dask cluster: chunks of runs as tasks, the model sent by value.

The compiled library goes to the workers as bytes with its content hash
(:class:`~multibody.codegen.c_engine.ModelBinary`; a ``ctypes`` handle does not
pickle), scattered once; each worker puts it in its own cache and loads it
once. The runs are cut into tasks of a fraction of a second to a second of
work (Dask costs about 1 ms per task; one run per task would double the
cost), measured by a pilot run here. Results are gathered as the tasks
finish; a task whose worker dies is run again by Dask (``retries``), so a lost
worker costs only its chunk.
"""

from __future__ import annotations

import time

from ..progress import progress_bar
from .local import Outcome, store_batch

__all__ = ["connect", "run_dask", "TASK_SECONDS", "CONNECT_TIMEOUT"]

#: The work one task should hold, in seconds.
TASK_SECONDS = 0.3

#: Seconds a scheduler's address has to answer as one (``sweep(connect_timeout=)``).
CONNECT_TIMEOUT = 10.0


def connect(client, timeout: float = CONNECT_TIMEOUT):
    """``(client, cluster_to_close)`` from what the user gave; errors before any run.

    ``"local"`` starts a ``LocalCluster`` on the loopback interface (two
    worker processes, one thread each, no dashboard), speaking TLS with a
    key and certificate made for it alone; a string is a scheduler's
    address; a ``dask.distributed.Client`` is used as it is.
    """
    try:
        from dask.distributed import Client, LocalCluster
    except ImportError as error:
        raise ImportError("a sweep on a Dask cluster needs dask.distributed: "
                          "pip install 'multibody[dask]'") from error
    if isinstance(client, str) and client == "local":
        cluster = LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                               host="127.0.0.1", dashboard_address=None,
                               security=_private_security(),
                               # its HTTP server (health, metrics) too: loopback, any free port
                               scheduler_kwargs={"dashboard_address": "127.0.0.1:0"})
        try:
            return Client(cluster), cluster
        except BaseException:
            cluster.close()                   # never leave the started processes behind
            raise
    if isinstance(client, str):
        return _client_of(client, timeout), None
    if not isinstance(client, Client):
        raise TypeError(f"client must be a dask.distributed.Client, a scheduler address or "
                        f"'local', not {client!r}")
    if client.status != "running":
        raise ConnectionError(f"the Dask client is {client.status}, not running: its "
                              "scheduler cannot be reached")
    try:
        client.scheduler_info()
    except (OSError, TimeoutError) as error:
        raise ConnectionError(f"the Dask scheduler cannot be reached: {error}") from error
    return client, None


def _client_of(address: str, timeout: float):
    """A ``Client`` of the scheduler at ``address``, or ConnectionError within ``timeout`` s.

    ``Client(address, timeout=)`` bounds the TCP connection but not Dask's
    handshake that follows: a server that accepts and never answers (or an
    HTTP server, waiting for a request line) held it for ever. So the
    handshake and an ``identity`` request are first made here under one
    deadline, in a thread of their own (an event loop may be running in
    this one, as in a notebook), and the client gets the time that is left.
    """
    from concurrent.futures import ThreadPoolExecutor
    from concurrent.futures import TimeoutError as FutureTimeout

    from dask.distributed import Client

    start = time.monotonic()

    def refused(why: str) -> ConnectionError:
        return ConnectionError(f"no Dask scheduler answers at {address} within the "
                               f"connection deadline of {timeout:g} s: {why}")
    pool = ThreadPoolExecutor(1, thread_name_prefix="multibody-connect")
    try:
        kind = pool.submit(_identity, address, timeout).result(timeout + 5)
    except (TimeoutError, FutureTimeout):
        raise refused("no answer in Dask's protocol came in time (a server that never "
                      "answers, or one that speaks another protocol, such as HTTP)") from None
    except _NotDask as error:
        raise refused(f"what it sent is not Dask's protocol ({error})") from error
    except OSError as error:
        raise refused(str(error)) from error
    except Exception as error:                   # a malformed address, TLS not set up, ...
        raise refused(f"{type(error).__name__}: {error}") from error
    finally:
        pool.shutdown(wait=False)
    if kind != "Scheduler":
        raise ConnectionError(f"{address} is a {kind}, not a Dask scheduler: give the "
                              "scheduler's address")
    left = max(1.0, timeout - (time.monotonic() - start))
    try:
        return Client(address, timeout=left)
    except (OSError, TimeoutError) as error:
        raise refused(str(error)) from error


class _NotDask(Exception):
    """A server answered, but not in Dask's protocol."""


def _identity(address: str, timeout: float) -> str:
    """The ``type`` a Dask server at ``address`` says it is, all within ``timeout`` s."""
    import asyncio

    from distributed.comm import connect as open_comm
    from distributed.security import Security

    security = None
    try:   # the credentials Client(address) would use: a configured loader's, or the config's
        from distributed.client import _maybe_call_security_loader

        security = _maybe_call_security_loader(address)
    except ImportError:
        pass
    args = (security or Security()).get_connection_args("client")

    async def ask():
        try:
            comm = await open_comm(address, timeout=timeout, **args)
        except (OSError, TimeoutError, ValueError, TypeError):
            raise
        except Exception as error:           # its first bytes taken for Dask's frames
            raise _NotDask(f"{type(error).__name__}: {error}") from error
        try:
            await comm.write({"op": "identity", "reply": True})
            reply = await comm.read()
        except (OSError, TimeoutError):
            raise
        except Exception as error:
            raise _NotDask(f"{type(error).__name__}: {error}") from error
        finally:
            comm.abort()
        return reply.get("type", "server of another kind") if isinstance(reply, dict) \
            else "server of another kind"
    return asyncio.run(asyncio.wait_for(ask(), timeout))


def _private_security():
    """TLS for every connection of a local cluster, with keys no other process has.

    Loopback is open to every user of the machine: without this, another
    user could connect to the scheduler or a worker and run code as this
    one. ``Security.temporary()`` makes a self-signed certificate and key
    in memory (handed to the worker processes through their pipes, not
    their command lines) and requires it of both ends.
    """
    from distributed.security import Security

    try:
        import cryptography  # noqa: F401  (what Security.temporary makes its keys with)
    except ImportError as error:
        raise ImportError("client='local' secures its cluster with TLS, which needs the "
                          "cryptography package: pip install 'multibody[dask]'") from error
    return Security.temporary()


def _task(binary, times, x0s, ps, r, options, final_only) -> dict:
    from ..integrators.c_run import run_batch

    return run_batch(binary.library(), binary.dims, times, x0s, ps, r, options, final_only)


def chunk_size(per_run: float, runs: int, threads: int) -> int:
    """Runs per task: about :data:`TASK_SECONDS` of work, and work for every thread."""
    size = max(1, int(TASK_SECONDS / max(per_run, 1e-6)))
    return max(1, min(size, -(-runs // max(1, 2 * threads))))


def run_dask(client, binary, times, x0s, ps, r, options, outcome: Outcome,
             per_run: float, progress) -> None:
    """Run every row of ``x0s``/``ps`` on ``client``'s cluster into ``outcome``."""
    from dask.distributed import as_completed

    runs = len(x0s)
    threads = max(1, sum(w.get("nthreads", 1)
                         for w in client.scheduler_info()["workers"].values()))
    size = chunk_size(per_run, runs, threads)
    model = client.scatter(binary, broadcast=True)
    futures = {}
    for start in range(0, runs, size):
        part = slice(start, min(runs, start + size))
        future = client.submit(_task, model, times, x0s[part], ps[part], r, options,
                               outcome.final_only, retries=3, pure=False)
        futures[future] = part
    with progress_bar(runs, "sweep", unit="run", show=progress) as bar:
        try:
            for future in as_completed(futures):
                part = futures[future]
                store_batch(outcome, part, future.result(), options)
                bar.update(part.stop - part.start)
        except KeyboardInterrupt:
            outcome.interrupted = True
            for future, part in futures.items():    # keep what finished, cancel the rest
                if future.status == "finished" and outcome.code[part.start] == -1:
                    store_batch(outcome, part, future.result(), options)
            client.cancel([f for f in futures if f.status != "finished"])


def pilot(run_one) -> float:
    """Seconds one run takes here, to size the tasks."""
    start = time.perf_counter()
    run_one()
    return time.perf_counter() - start

