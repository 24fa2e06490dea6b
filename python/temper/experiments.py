"""Experiments driven from Python: ``temper.submit(experiment)`` starts one (the orchestrator
in a process of its own, its actors as Python processes) and returns a :class:`Handle`:

- ``handle.stream()`` yields every journal record as it is journaled, each exactly once, in
  journal order, until the experiment ends;
- ``handle.cancel()`` stops it as Ctrl-C stops ``temper run``: every process stops, and the
  journal keeps what finished, so ``temper.submit(..., resume=True)`` (or
  ``temper.resume(out)``) goes on from there;
- ``handle.result()`` waits for the end: ``"finished"``, ``"failed"`` (with the reason) or
  ``"cancelled"``;
- as a context manager, the experiment is cancelled at the block's end if it still runs.
"""

import json
import os
import signal
import subprocess
import sys
import tempfile
import time

from .results import Results

#: Exit status of an interrupted ``temper run``.
INTERRUPTED = 130


class Result:
    """How an experiment ended: ``state`` (``"finished"``, ``"failed"``, ``"cancelled"``), the
    orchestrator's ``returncode``, the ``reason`` of a failure, and its results (``read()``)."""

    def __init__(self, state, returncode, out, reason):
        self.state, self.returncode, self.out, self.reason = state, returncode, out, reason

    def read(self):
        """The experiment's results (:func:`temper.read` of its output folder)."""
        return Results(self.out)

    def __repr__(self):
        why = f", reason={self.reason!r}" if self.reason else ""
        return f"Result(state={self.state!r}, out={self.out!r}{why})"


class Handle:
    """A submitted experiment."""

    def __init__(self, experiment, out, resume, temporary=None):
        self.out = os.fspath(out)
        # The experiment's text, written for the orchestrator (it copies it into `out`).
        self._temporary = temporary
        self.log_path = self.out + ".log"
        self._log = open(self.log_path, "ab")
        args = [sys.executable, "-m", "temper._run", os.fspath(experiment), "--out", self.out]
        if resume:
            args.append("--resume")
        self._proc = subprocess.Popen(args, stdin=subprocess.DEVNULL, stdout=self._log,
                                      stderr=self._log)
        self._cancelled = False

    @property
    def pid(self):
        """The orchestrator's pid."""
        return self._proc.pid

    def running(self):
        """True until the orchestrator has exited."""
        return self._proc.poll() is None

    def stream(self, poll_s=0.05):
        """Yields every journal record (a dict) as it is journaled, exactly once and in journal
        order, from the journal's first line (a resumed experiment's earlier records too) until
        the experiment has ended and its journal is read to its end."""
        path = os.path.join(self.out, "journal.jsonl")
        offset, partial = 0, b""
        while True:
            ended = self._proc.poll() is not None
            chunk = b""
            if os.path.exists(path):
                with open(path, "rb") as f:
                    f.seek(offset)
                    chunk = f.read()
                offset += len(chunk)
            data = partial + chunk
            *lines, partial = data.split(b"\n")
            for line in lines:
                yield json.loads(line)
            if ended and not chunk:
                return
            if not chunk:
                time.sleep(poll_s)

    def cancel(self, timeout_s=60):
        """Stops the experiment (SIGINT, as Ctrl-C): every process stops and the journal keeps
        what finished. Returns its :class:`Result`."""
        end = time.monotonic() + timeout_s
        while self.running() and time.monotonic() < end:
            self._cancelled = True
            # Again every half second: an orchestrator still starting takes SIGINT only once
            # its supervisor listens (before, the signal is ignored); later ones are no-ops.
            self._proc.send_signal(signal.SIGINT)
            try:
                self._proc.wait(timeout=0.5)
            except subprocess.TimeoutExpired:
                pass
        return self.result(max(0.0, end - time.monotonic()))

    def result(self, timeout_s=None):
        """Waits for the end; returns the :class:`Result`."""
        rc = self._proc.wait(timeout=timeout_s)
        if self._temporary and os.path.exists(self._temporary):
            os.remove(self._temporary)
        if rc == 0:
            state, reason = "finished", None
        elif rc == INTERRUPTED or self._cancelled:
            state, reason = "cancelled", None
        else:
            state, reason = "failed", self._reason()
        return Result(state, rc, self.out, reason)

    def _reason(self):
        with open(self.log_path, "rb") as f:
            lines = [l for l in f.read().decode(errors="replace").splitlines()
                     if l.startswith("temper: ")]
        return lines[-1][len("temper: "):] if lines else "the orchestrator exited without a reason"

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        if self.running():
            self.cancel()
        self._log.close()

    def __repr__(self):
        state = "running" if self.running() else "ended"
        return f"temper.Handle(out={self.out!r}, {state})"


def submit(experiment, out=None, resume=False):
    """Starts ``experiment`` (an experiment file's path, or its TOML text) with its outputs in
    ``out`` (default: a fresh temporary folder); with ``resume``, goes on from ``out``'s
    journal. Returns at once with its :class:`Handle`."""
    if out is None:
        out = os.path.join(tempfile.mkdtemp(prefix="temper-"), "out")
    out = os.fspath(out)
    path = os.fspath(experiment) if isinstance(experiment, os.PathLike) else experiment
    if isinstance(path, str) and "\n" not in path and os.path.isfile(path):
        return Handle(path, out, resume)
    if not isinstance(experiment, str) or "\n" not in experiment:
        raise TypeError(f"experiment {experiment!r} is neither an experiment file nor TOML text")
    fd, path = tempfile.mkstemp(prefix="temper-experiment-", suffix=".toml")
    with os.fdopen(fd, "w") as f:
        f.write(experiment)
    return Handle(path, out, resume, temporary=path)


def resume(out):
    """Goes on with the experiment of ``out`` (its ``experiment.toml``), from its journal."""
    return submit(os.path.join(os.fspath(out), "experiment.toml"), out=out, resume=True)
