"""Run part of a test as another user (nobody), for the cache's trust checks.

The tests that use it run as root (CI does) and skip otherwise.
"""

import os
import time

OTHER = 65534  # nobody / nogroup


def as_other(function, *args, wait: bool = True) -> int:
    """Run ``function(*args)`` in a forked child as user and group :data:`OTHER`.

    Returns the child's exit status (0: it returned), or with ``wait=False``
    its process id (for :func:`wait_for`).
    """
    pid = os.fork()
    if pid == 0:  # the child: only system calls from here on
        status = 1
        try:
            os.setgroups([])
            os.setgid(OTHER)
            os.setuid(OTHER)
            function(*args)
            status = 0
        except BaseException:
            import traceback

            traceback.print_exc()
        finally:
            os._exit(status)
    if not wait:
        return pid
    return wait_for(pid, 60)


def wait_for(pid: int, timeout: float) -> int:
    """The exit status of child ``pid``; killed and an AssertionError after ``timeout`` s."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        done, status = os.waitpid(pid, os.WNOHANG)
        if done:
            return os.waitstatus_to_exitcode(status)
        time.sleep(0.01)
    os.kill(pid, 9)
    os.waitpid(pid, 0)
    raise AssertionError(f"the other user's process {pid} did not finish in {timeout} s")
