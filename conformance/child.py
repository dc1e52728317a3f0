"""Running one step of a conformance run as a child process: with a time limit, its wall time
and its peak memory, whatever it does (crash, hang, exit)."""
from __future__ import annotations

import os
import signal
import subprocess
import tempfile
import time
from contextlib import suppress
from dataclasses import dataclass


@dataclass
class ChildRun:
    """How a child process ended.

    returncode: its exit status, or -N if signal N ended it; timed_out: killed at the time
    limit; seconds: wall time; peak_rss_bytes: the largest resident set of the child or of any
    process it waited for (the C compiler of a build), from wait4's rusage (Linux reports
    ru_maxrss in KiB, and counts in it the resident size of the parent's image the child was
    started from, before its exec: a large parent's size hides a smaller child's peak, so the
    process that calls run should stay small); output: its stdout and stderr, the last 20 000
    characters."""
    returncode: int
    timed_out: bool
    seconds: float
    peak_rss_bytes: int
    output: str

    def ended(self) -> str:
        """How the process ended, in words: '' for exit status 0."""
        if self.timed_out:
            return f"killed after the time limit of {self.seconds:.0f} s"
        if self.returncode < 0:
            try:
                name = signal.Signals(-self.returncode).name
            except ValueError:
                name = f"signal {-self.returncode}"
            return f"died of {name}"
        return f"exit status {self.returncode}" if self.returncode else ""


def run(argv: list, timeout: float, cwd: str = None, env: dict = None) -> ChildRun:
    """Runs argv in a new process group (so that a timeout also kills what it started) and
    waits for it, at most `timeout` seconds; returns a ChildRun.  Raises OSError if argv cannot
    be started."""
    with tempfile.TemporaryFile(mode="w+b") as output:
        started = time.perf_counter()
        process = subprocess.Popen(argv, cwd=cwd, env=env, stdout=output, stderr=subprocess.STDOUT,
                                   stdin=subprocess.DEVNULL, start_new_session=True)
        timed_out = False
        while True:
            # wait4, not Popen.wait: only wait4 gives this child's own rusage (getrusage of
            # RUSAGE_CHILDREN mixes every child, and several run at once with --jobs).
            pid, status, usage = os.wait4(process.pid, os.WNOHANG)
            if pid:
                break
            if time.perf_counter() - started > timeout:
                timed_out = True
                with suppress(ProcessLookupError, PermissionError):
                    os.killpg(process.pid, signal.SIGKILL)
                pid, status, usage = os.wait4(process.pid, 0)
                break
            time.sleep(0.05)
        seconds = time.perf_counter() - started
        process.returncode = os.waitstatus_to_exitcode(status)   # Popen must not reap it again
        with suppress(ProcessLookupError, PermissionError):   # grandchildren left behind by a child that crashed
            os.killpg(process.pid, signal.SIGKILL)
        output.seek(0, os.SEEK_END)
        size = output.tell()
        output.seek(max(0, size - 20000))
        text = output.read().decode(errors="replace")
    return ChildRun(process.returncode, timed_out, seconds, usage.ru_maxrss * 1024, text)

