"""A simulated S1 rig of this Python process's own: its actor processes in a domain of their
own, started with the rig and stopped with it (``close()``, garbage collection, or the
interpreter's exit), leaving no process and no shared memory behind."""

import itertools
import json
import os
import signal
import socket
import subprocess
import sys
import tempfile
import time
import weakref

from . import _native

_count = itertools.count()

#: The actors of a simulated S1 rig, in start order (the simulator first: the drivers and the
#: camera connect to it).
COIN_ACTORS = ("simulator", "gripper-driver", "arm-driver", "camera")


def _free_udp_port():
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _coin_configs():
    """The actors' configurations, as the orchestrator writes a sim S1 rig's: the smart camera
    on a free loopback port, the camera triggering it."""
    smart_camera = f"127.0.0.1:{_free_udp_port()}"
    return {
        "simulator": {"smart_camera": {"bind": smart_camera}},
        "gripper-driver": {},
        "arm-driver": {},
        "camera": {"udp": {"bind": "127.0.0.1:0", "trigger": smart_camera}},
    }


def _stop(procs, prefix, log):
    """Stops `procs` (SIGTERM, then SIGKILL after 10 s), then removes the domain's files."""
    for p in procs:
        if p.poll() is None:
            p.send_signal(signal.SIGTERM)
    for p in procs:
        try:
            p.wait(timeout=10)
        except subprocess.TimeoutExpired:
            p.kill()
            p.wait()
    _native.remove_domain_files(prefix)
    log.close()


class SimRig:
    """A simulated S1 rig: ``rig.domain``, ``rig.rig``; ``rig.links()`` connects a learner."""

    def __init__(self, actors=COIN_ACTORS, configs=None):
        self.domain = f"temper_py{os.getpid()}_{next(_count)}_"
        self.rig = "rig0"
        configs = configs or _coin_configs()
        self._log = tempfile.NamedTemporaryFile(prefix="temper-rig-", suffix=".log", mode="w+b")
        self._procs = []
        # Stops the processes however this object ends (close, GC, interpreter exit).
        self._finalizer = weakref.finalize(self, _stop, self._procs, self.domain, self._log)
        for kind in actors:
            self._procs.append(
                subprocess.Popen(
                    [
                        sys.executable, "-m", "temper._actor", kind,
                        "--domain", self.domain, "--rig", self.rig,
                        "--config", json.dumps(configs[kind]),
                    ],
                    stdin=subprocess.DEVNULL,
                    stdout=self._log,
                    stderr=self._log,
                )
            )

    def pids(self):
        """The rig's actor processes' pids."""
        return [p.pid for p in self._procs]

    def check(self):
        """Raises, with the rig's log, if one of its processes has exited."""
        for p in self._procs:
            if p.poll() is not None:
                raise RuntimeError(
                    f"an actor of rig {self.rig} ({self.domain}) exited with {p.returncode}:\n"
                    + self.log()
                )

    def log(self):
        """What the rig's processes wrote to stderr so far."""
        self._log.flush()
        self._log.seek(0)
        return self._log.read().decode(errors="replace")

    def links(self, connect_s=30.0, reply_s=10.0):
        """A learner's links to the rig (``temper._native.CoinRig``)."""
        start = time.monotonic()
        try:
            return _native.CoinRig(self.domain, self.rig, connect_s=connect_s, reply_s=reply_s)
        except _native.RigFault as e:
            self.check()
            raise RuntimeError(f"{e} (after {time.monotonic() - start:.1f} s)\n{self.log()}") from e

    def close(self):
        """Stops the rig's processes and removes its shared memory."""
        self._finalizer()

    @property
    def closed(self):
        return not self._finalizer.alive

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
