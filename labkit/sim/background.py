"""The clearance monitor beside the control loop, in a second process.

The executor hands the monitor each plan step's control steps when the step ends, and
nothing reads the measures before the run ends (:mod:`labkit.sim.executor`). So
:class:`Measuring` sends every batch to a worker process, which keeps the run's
:class:`~labkit.sim.clearance.ClearanceMonitor` and measures the batch while the next
plan step simulates; the results come back in order. They are the numbers of the same
monitor in-process, bit for bit: one monitor, the same batches, in the same order.

A batch is raw: the joint angles, PyBullet's finger angles and the object states of its
steps; the worker makes the poses (:func:`measure`), so the control loop only copies
numbers. The worker is a fresh interpreter (``python -c`` importing this module, one per
Python process, started when a run begins), so it never runs the user's script or
notebook again; it is kept for the next run, stopped after :data:`IDLE` seconds with no
run open (a notebook kernel does not hold its memory for nothing), and it ends when its
parent does. With one core, with ``background=False``,
where no process can be started (a sandbox), or when the worker fails or dies, the
executor's own monitor measures every batch here, from the first, with the same numbers.
"""
from __future__ import annotations

import atexit
import fcntl
import itertools
import os
import pickle
import struct
import subprocess
import sys
import threading
from collections import deque
from concurrent.futures import Future

import numpy as np

from labkit.robot.jaco import jaco
from labkit.sim.clearance import ClearanceMonitor
from labkit.sim.urdf import link_poses
from labkit.sim.world import pose_matrices

HAND = "jaco_link_6"
#: Seconds to wait for the worker's answer before it counts as stuck (it is then stopped and
#: this process measures the run): some hundred times a plan step's batch on a slow machine.
PATIENCE = 300.0
#: Seconds the worker is kept with no run open, for the next run (it holds some 70-100 MB).
IDLE = 60.0
_HEADER = struct.Struct("<Q")   # each message: its length, then its pickle


def measure(monitor, arm, q, fingers, states, held, grip, support) -> tuple:
    """``(measures, ee)`` of N control steps: ``q`` (N, 6), ``fingers`` (N, 3) rad, ``states``
    (N, objects, 7) positions and quaternions; ``held``, ``grip``, ``support`` (N each) as in
    :meth:`~labkit.sim.clearance.ClearanceMonitor.measure_steps`; ``ee`` (N, 3) the hand's position."""
    links = link_poses(arm, q, fingers, monitor.links)
    states = np.asarray(states, dtype=float)
    objects = pose_matrices(states[..., :3], states[..., 3:]).reshape(states.shape[:2] + (4, 4))
    measures = monitor.measure_steps(links, objects, held, grip, support)
    return measures, links[:, monitor.links.index(HAND), :3, 3]


def _send(stream, message) -> None:
    data = pickle.dumps(message, protocol=pickle.HIGHEST_PROTOCOL)
    stream.write(_HEADER.pack(len(data)) + data)
    stream.flush()


def _receive(stream):
    header = stream.read(_HEADER.size)
    if len(header) < _HEADER.size:
        raise EOFError
    size, = _HEADER.unpack(header)
    data = stream.read(size)
    if len(data) < size:
        raise EOFError
    return pickle.loads(data)


# ----------------------------------------------------------------------------- the worker's side
def serve(fd: int) -> None:
    """The worker's loop: requests on stdin, replies on file descriptor ``fd`` (its stdout was
    pointed at stderr before anything was imported, so a library's print cannot garble them).

    ``("open", run, parts, objects, base)`` makes a run's monitor; ``("measure", run, batch)``
    replies ``("ok", (measures, ee))``; ``("close", run)`` replies ``("ok", minima)``; a
    failure replies ``("failed", text)``.
    """
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)   # Ctrl-C stops the parent; the worker ends with its stdin
    requests, replies, runs = sys.stdin.buffer, os.fdopen(fd, "wb"), {}
    while True:
        try:
            message = _receive(requests)
        except EOFError:
            return
        kind, run = message[0], message[1]
        try:
            if kind == "open":
                parts, objects, base = message[2:]
                runs[run] = (ClearanceMonitor(parts, objects, base=base), jaco(base=base))
                continue
            if kind == "measure":
                monitor, arm = runs[run]
                value = measure(monitor, arm, *message[2])
            else:
                value = runs.pop(run)[0].minima()
            reply = ("ok", value)
        except Exception as exc:   # the parent measures this run itself, and says what failed
            runs.pop(run, None)
            reply = ("failed", f"{type(exc).__name__}: {exc}")
        _send(replies, reply)


# ----------------------------------------------------------------------------- the executor's side
class WorkerGone(RuntimeError):
    """The worker process failed or ended (the executor then measures the run itself)."""


class _Worker:
    """The worker process and its replies: one Future per request that has one, in order."""

    def __init__(self):
        import labkit

        code = ("import os, sys; fd = os.dup(1); os.dup2(2, 1); "
                "from labkit.sim.background import serve; serve(fd)")
        # this labkit first, and not the working directory (-P): the worker imports what the parent did
        home = os.path.dirname(os.path.dirname(os.path.abspath(labkit.__file__)))
        env = dict(os.environ, PYTHONPATH=os.pathsep.join(filter(None, [home, os.environ.get("PYTHONPATH")])))
        self.process = subprocess.Popen([sys.executable, "-P", "-c", code], stdin=subprocess.PIPE,
                                        stdout=subprocess.PIPE, close_fds=True, env=env)
        for pipe in (self.process.stdin, self.process.stdout):   # a plan step's batch fits in at once
            try:
                fcntl.fcntl(pipe.fileno(), fcntl.F_SETPIPE_SZ, 1 << 20)
            except (AttributeError, OSError):
                pass
        self._lock, self._waiting, self.alive = threading.Lock(), deque(), True
        self.runs, self._idle = set(), None   # the runs open in it; the timer that stops it when idle
        threading.Thread(target=self._read, name="labkit-monitor-replies", daemon=True).start()

    def request(self, message, reply: bool = True) -> Future | None:
        future = Future() if reply else None
        with self._lock:
            if not self.alive:
                raise WorkerGone("the clearance monitor's worker process has ended")
            if reply:
                self._waiting.append(future)
            try:
                _send(self.process.stdin, message)
            except (OSError, ValueError) as exc:
                self._end(f"the clearance monitor's worker process is gone ({exc})")
                raise WorkerGone(str(exc)) from None
        return future

    def _read(self) -> None:
        stream = self.process.stdout
        while True:
            try:
                status, value = _receive(stream)
            except Exception as exc:   # the pipe closed (the worker ended), or a garbled reply
                with self._lock:
                    self._end(f"the clearance monitor's worker process ended ({type(exc).__name__})")
                return
            with self._lock:
                future = self._waiting.popleft()
            if status == "ok":
                future.set_result(value)
            else:
                future.set_exception(WorkerGone(value))

    def _end(self, why: str) -> None:
        """(Lock held.) No more requests; every one waiting fails."""
        self.alive = False
        while self._waiting:
            self._waiting.popleft().set_exception(WorkerGone(why))

    def stop(self) -> None:
        try:
            self.process.stdin.close()
            self.process.wait(timeout=5)
        except (OSError, subprocess.TimeoutExpired):
            self.process.kill()

    def kill(self) -> None:
        """Stop a stuck worker (every request waiting fails, the runs are measured in their process)."""
        self.process.kill()
        self.process.wait()


_WORKER = None
_WORKER_LOCK = threading.RLock()
_RUN_IDS = itertools.count()


def _worker() -> _Worker:
    """The worker, started on first use (again after one ended)."""
    global _WORKER
    with _WORKER_LOCK:
        if _WORKER is None or not _WORKER.alive:
            _WORKER = _Worker()
            atexit.register(_WORKER.stop)
        return _WORKER


def _open(run: int, spec: tuple) -> _Worker:
    """Open ``run`` in the worker (started if there is none): under the lock the idle stop
    takes, so that it cannot stop the worker between the two."""
    with _WORKER_LOCK:
        worker = _worker()
        worker.request(("open", run) + spec, reply=False)
        worker.runs.add(run)
        if worker._idle is not None:
            worker._idle.cancel()
            worker._idle = None
        return worker


def _release(worker: _Worker, run: int | None = None) -> None:
    """``run`` is over (or none began); with no run open, the worker is stopped after :data:`IDLE` s."""
    with _WORKER_LOCK:
        worker.runs.discard(run)
        if not worker.runs and worker.alive and worker._idle is None:
            worker._idle = threading.Timer(IDLE, _stop_idle, (worker,))
            worker._idle.daemon = True
            worker._idle.start()


def _stop_idle(worker: _Worker) -> None:
    with _WORKER_LOCK:
        if worker.runs or worker._idle is not threading.current_thread():   # a run opened meanwhile
            return   # (or this timer was cancelled too late, and another one stands)
        worker._idle = None
        with worker._lock:
            worker._end(f"the clearance monitor's worker was stopped after {IDLE:g} s with no run")
        worker.stop()


class Measuring:
    """One run's batches, measured by the worker process when there is one, else by ``monitor``
    (the executor's own, fresh: it measures every batch from the first when it takes over).

    ``submit(batch)`` hands over a batch (the arguments of :func:`measure` after ``arm``);
    ``ready()`` returns the results back so far, in order, as ``(batch index, (measures, ee))``,
    without waiting (after a takeover, every batch again from index 0); ``finish()`` waits
    for the rest and returns them with the run minima
    (:meth:`~labkit.sim.clearance.ClearanceMonitor.minima`); ``close()`` ends the run in the
    worker without waiting (after an exception). ``failure`` says why the worker was left, if it was.
    """

    def __init__(self, monitor, arm, parts, objects: dict, base, background: bool = True):
        self.monitor, self.arm, self.failure = monitor, arm, None
        self._batches, self._pending, self._done = [], deque(), 0
        self._worker, self._run = None, next(_RUN_IDS)   # the worker once the run is open in it
        self._spec = (list(parts), dict(objects), np.asarray(base, float))
        self._wanted = background and (os.cpu_count() or 1) > 1   # the run opens in it at the first batch
        if self._wanted:
            try:   # started now, so that it is ready by the first batch
                _release(_worker())
            except OSError as exc:   # no processes here: measure in this one
                self._wanted, self.failure = False, f"no worker process ({exc})"

    @property
    def background(self) -> bool:
        """True while the worker process measures this run (False once this process took over)."""
        return self._worker is not None

    def submit(self, batch: tuple) -> None:
        self._batches.append(batch)
        if self._wanted:   # the run's first batch: open the run in the worker
            self._wanted = False
            try:
                self._worker = _open(self._run, self._spec)
            except OSError as exc:   # no processes here: measure in this one
                self.failure = f"no worker process ({exc})"
            except WorkerGone as exc:
                self.failure = str(exc)
        if self._worker is not None:
            try:
                self._pending.append(self._worker.request(("measure", self._run, batch)))
                return
            except WorkerGone as exc:
                self._take_over(exc)
                return
        self._pending.append(measure(self.monitor, self.arm, *batch))

    def _take_over(self, why) -> None:
        """The worker is gone: this process's monitor measures every batch so far, from the first."""
        if self._worker is not None:
            _release(self._worker, self._run)   # (a worker that only failed this run serves the next)
        self._worker, self.failure = None, str(why)
        self._pending = deque(measure(self.monitor, self.arm, *batch) for batch in self._batches)
        self._done = 0

    def ready(self, wait: bool = False) -> list:
        out = []
        while self._pending:
            item = self._pending[0]
            if self._worker is not None:
                if not wait and not item.done():
                    break
                try:
                    item = item.result(timeout=PATIENCE)
                except WorkerGone as exc:
                    self._take_over(exc)
                    return out + self.ready(wait)
                except TimeoutError:
                    self._worker.kill()
                    self._take_over(f"the clearance monitor's worker gave no answer for {PATIENCE:g} s")
                    return out + self.ready(wait)
            out.append((self._done, item))
            self._pending.popleft()
            self._done += 1
        return out

    def finish(self) -> tuple:
        out = self.ready(wait=True)
        if self._worker is not None:
            try:
                minima = self._worker.request(("close", self._run)).result(timeout=PATIENCE)
                _release(self._worker, self._run)
                self._worker = None
                return out, minima
            except (WorkerGone, TimeoutError) as exc:
                if isinstance(exc, TimeoutError):
                    self._worker.kill()
                self._take_over(str(exc) or f"the clearance monitor's worker gave no answer for {PATIENCE:g} s")
                out = self.ready(wait=True)
        return out, self.monitor.minima()

    def close(self) -> None:
        if self._worker is not None:
            try:
                self._worker.request(("close", self._run))
            except WorkerGone:
                pass
            _release(self._worker, self._run)
            self._worker = None
