"""Test helper: run a catpose command in its own process group and SIGTERM the whole group."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path


def sigterm_group_after(args: list[str], log: Path, lines: int = 3, timeout: float = 120.0) -> tuple[int, str]:
    """Start ``catpose ARGS`` (this interpreter's environment) in a new session, wait until ``log``
    has ``lines`` lines (training has taken steps), send SIGTERM to the whole process group (the
    DataLoader workers included, as ``pkill -f`` or a scheduler would) and wait for the exit.

    Returns:
        (return code, the tail of stderr).
    """
    exe = Path(sys.executable).parent / "catpose"
    proc = subprocess.Popen([str(exe), *args], start_new_session=True,
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline and proc.poll() is None:
        if log.exists() and len(log.read_text().splitlines()) >= lines:
            break
        time.sleep(0.2)
    if proc.poll() is not None:
        return proc.returncode, "exited before the signal: " + proc.stderr.read().decode()[-2000:]
    os.killpg(proc.pid, signal.SIGTERM)
    _, err = proc.communicate(timeout=timeout)
    return proc.returncode, err.decode()[-2000:]
