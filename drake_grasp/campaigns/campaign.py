"""The one campaign runner: every demo, reproduce and benchmark runs its trials through ``run_campaign``.

A campaign is a list of specs (anything with an integer ``trial`` index) and a task, a picklable top-level
function (a ``functools.partial`` of one) that turns one spec into an ``Output``: its record and the files it
made. A task derives all its randomness from what the spec and its bound arguments say (trained-grasp:
``default_rng([seed, trial])``), so a record is the same whoever runs it: in this process (``workers=1``),
in a local pool of spawned processes, or in Ray actors. Each worker process is long-lived, so per-process
caches (``trial_rig``) build a diagram once and reuse it across that worker's trials.

Records are appended to ``DIR/trials.jsonl`` in completion order, one flushed line per trial, after the
trial's files; ``resume`` keeps them and runs only the missing trials. A task that raises gives an ``error``
record (the caller's ``failed`` builds it) with its traceback in ``DIR/errors.log``, and the campaign goes
on; so does a local worker process that dies outright (a segfault, SIGKILL): its trial is an ``error`` naming
the signal, and a fresh worker takes its place. Ctrl-C stops the workers and keeps the file; workers whose
parent dies stop too (their pipe closes).
"""

from __future__ import annotations

import importlib.util
import json
import multiprocessing
import os
import signal
import sys
import traceback
from collections.abc import Callable, Iterator, Mapping, Sequence
from contextlib import closing, contextmanager
from dataclasses import dataclass, field
from multiprocessing.connection import Connection, wait
from pathlib import Path
from typing import Any, Protocol

import numpy as np

from drake_grasp.errors import UserError
from drake_grasp.io import atomic_write_text, write_png
from drake_grasp.progress import progress

BACKENDS = ("local", "ray")
RECORDS = "trials.jsonl"
ERRORS = "errors.log"
# A worker runs one trial on one CPU, so the libraries' own thread pools get one thread each (unless the user
# sets them): K workers times each library's K threads would fight over K cores.
ONE_THREAD = {name: "1" for name in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS",
                                     "OPENCV_FOR_THREADS_NUM")}


class Spec(Protocol):
    @property
    def trial(self) -> int: ...


@dataclass
class Output:
    """What a task returns: its record, and files (paths relative to the campaign folder: text, or an image
    array written as PNG) that the runner writes where the campaign runs, whichever machine made them."""

    record: dict[str, Any]
    files: dict[str, str | np.ndarray] = field(default_factory=dict)


@dataclass
class _Finished:
    trial: int
    output: Output | None
    error: tuple[str, str] | None = None  # (one-line reason, traceback)


Task = Callable[[Any], Output]
Failed = Callable[[Any, str], dict[str, Any]]  # (spec, one-line reason) -> the trial's `error` record


def run_campaign(task: Task, specs: Sequence[Spec], out: Path, failed: Failed, *, workers: int = 1,
                 backend: str = "local", resume: bool = False, expect: Mapping[str, Any] | None = None,
                 desc: str = "trials") -> list[dict[str, Any]]:
    """Run ``task`` on every spec not yet recorded; returns the records in ``specs`` order.

    ``expect``: fields every kept record must have (e.g. the seed), so that ``resume`` never mixes runs.
    """
    if workers < 1:
        raise UserError(f"--workers must be at least 1 (got {workers})")
    if backend not in BACKENDS:
        raise UserError(f"--backend {backend}: unknown (choose from {', '.join(BACKENDS)})")
    out.mkdir(parents=True, exist_ok=True)
    log = out / RECORDS
    done = load_records(log, specs, expect, repair=True) if resume else {}
    todo = [spec for spec in specs if spec.trial not in done]
    runs = _local(task, todo, workers) if backend == "local" else _ray(task, todo, workers)
    if not resume:
        log.write_text("")
        (out / ERRORS).unlink(missing_ok=True)
    by_trial = {spec.trial: spec for spec in specs}
    bar = progress(runs, total=len(specs), initial=len(done), desc=desc, unit="trial")
    try:
        with log.open("a") as stream, closing(runs), bar:
            for finished in bar:
                spec = by_trial[finished.trial]
                if finished.error is None:
                    _write_files(out, finished.output.files)
                    record = finished.output.record
                else:
                    reason, trace = finished.error
                    record = failed(spec, reason)
                    with (out / ERRORS).open("a") as errors:
                        errors.write(f"trial {spec.trial}: {reason}\n{trace}\n")
                stream.write(json.dumps(record) + "\n")
                stream.flush()
                done[spec.trial] = record
                bar.set_postfix({"successes": _count(done, "success"), "errors": _count(done, "error")},
                                refresh=False)
    except KeyboardInterrupt:
        print(f"interrupted: {len(done)} of {len(specs)} trials recorded in {log}; "
              "the same command with --resume runs the rest", file=sys.stderr)
        raise
    return [done[spec.trial] for spec in specs]


def load_records(log: Path, specs: Sequence[Spec], expect: Mapping[str, Any] | None = None,
                 repair: bool = False) -> dict[int, dict[str, Any]]:
    """The records in ``log`` of the given specs, by trial (a later line for the same trial wins).

    A last line without its newline is what a killed run leaves: kept if it parses, else dropped (and, with
    ``repair``, cut from the file so that appending goes on cleanly). Any other bad line is a user error.
    """
    if not log.is_file():
        return {}
    text = log.read_text()
    lines = text.split("\n")
    tail = lines.pop()  # "" when the file ends with a newline
    records = []
    for number, line in enumerate(lines, start=1):
        if line.strip():
            record = _record(line)
            if record is None:
                raise UserError(f"{log}: line {number} is not a trial record (delete it or run without --resume)")
            records.append(record)
    if tail.strip():
        record = _record(tail)
        if record is not None:
            records.append(record)
        if repair:
            if record is None:
                atomic_write_text(log, text[: len(text) - len(tail)])
            else:
                with log.open("a") as stream:
                    stream.write("\n")
    wanted = {spec.trial for spec in specs}
    kept = {int(r["trial"]): r for r in records if int(r["trial"]) in wanted}
    for trial, record in kept.items():
        for key, value in (expect or {}).items():
            if record.get(key) != value:
                raise UserError(f"{log}: trial {trial} was run with {key} {record.get(key)!r}, not {value!r} "
                                f"(keep to {key} {record.get(key)!r} or use another --out)")
    return kept


def _record(line: str) -> dict[str, Any] | None:
    """The trial record on one line, or None when the line is not one (JSON with an integer ``trial``)."""
    try:
        record = json.loads(line)
    except json.JSONDecodeError:
        return None
    return record if isinstance(record, dict) and isinstance(record.get("trial"), int) else None


def _count(records: Mapping[int, dict[str, Any]], outcome: str) -> int:
    return sum(1 for r in records.values() if r.get("outcome") == outcome)


def _write_files(out: Path, files: Mapping[str, str | np.ndarray]) -> None:
    for name, content in files.items():
        if isinstance(content, str):
            atomic_write_text(out / name, content)
        else:
            write_png(out / name, content)


def _attempt(task: Task, spec: Spec) -> _Finished:
    """Run one trial where the worker is; an exception becomes the trial's error, not the campaign's."""
    try:
        return _Finished(spec.trial, task(spec))
    except Exception as e:  # noqa: BLE001 - whatever one trial raises is that trial's error
        reason = f"{type(e).__name__}: {e}".splitlines()[0]
        return _Finished(spec.trial, None, (reason, traceback.format_exc()))


# ------------------------------------------------------------------------------------------- backends
def _local(task: Task, specs: Sequence[Spec], workers: int) -> Iterator[_Finished]:
    """In this process (one worker) or a pool of spawned processes (Drake's objects do not survive fork)."""
    if workers == 1 or len(specs) <= 1:
        for spec in specs:
            yield _attempt(task, spec)
        return
    yield from _pool(task, specs, min(workers, len(specs)))


def _serve(task: Task, connection: Connection) -> None:
    """A pool worker: run the specs the parent sends, one at a time, until it sends None or goes away."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the parent's to handle
    while True:
        try:
            spec = connection.recv()
        except (EOFError, OSError):  # the parent died: nothing to report to
            return
        if spec is None:
            return
        connection.send(_attempt(task, spec))


def _pool(task: Task, specs: Sequence[Spec], workers: int) -> Iterator[_Finished]:
    """``workers`` long-lived spawned processes, each given the next spec when it reports one done. A worker
    that dies (a segfault, SIGKILL, the out-of-memory killer) costs only the trial it was running, recorded as
    an error naming how it died; a fresh worker takes its place."""
    context = multiprocessing.get_context("spawn")
    queue = list(specs)
    busy: dict[Connection, tuple[multiprocessing.process.BaseProcess, Spec]] = {}

    def give(connection: Connection, process: multiprocessing.process.BaseProcess) -> None:
        """Hand the worker the next spec, or retire it when there is none left."""
        if queue:
            spec = queue.pop(0)
            connection.send(spec)
            busy[connection] = (process, spec)
        else:
            connection.send(None)
            process.join(timeout=5.0)
            connection.close()

    def start() -> None:
        """A new worker, given the next spec (none when there is none left)."""
        if not queue:
            return
        parent, child = context.Pipe()
        process = context.Process(target=_serve, args=(task, child), daemon=True)
        with _environment(_thread_limits()):
            process.start()
        child.close()
        give(parent, process)

    try:
        for _ in range(workers):
            start()
        while busy:
            for connection in wait(list(busy)):
                process, spec = busy.pop(connection)
                try:
                    finished = connection.recv()
                except (EOFError, OSError):  # the worker died mid-trial
                    process.join(timeout=5.0)
                    connection.close()
                    yield _Finished(spec.trial, None, (_death(process.exitcode), ""))
                    start()
                    continue
                yield finished
                give(connection, process)
    finally:  # Ctrl-C or the consumer closing early: stop the workers still running
        for connection, (process, _) in busy.items():
            process.terminate()
            process.join(timeout=5.0)
            connection.close()


def _death(exitcode: int | None) -> str:
    """How a worker process died, from its exit code (negative: the signal that killed it)."""
    if exitcode is not None and exitcode < 0:
        try:
            name = signal.Signals(-exitcode).name
        except ValueError:
            name = f"signal {-exitcode}"
        return f"WorkerDied: the worker process running this trial was killed by {name}"
    return f"WorkerDied: the worker process running this trial exited (exit code {exitcode})"


def _thread_limits() -> dict[str, str]:
    return {name: value for name, value in ONE_THREAD.items() if name not in os.environ}


@contextmanager
def _environment(values: Mapping[str, str]) -> Iterator[None]:
    """``os.environ`` with ``values`` added, for the processes started meanwhile."""
    os.environ.update(values)
    try:
        yield
    finally:
        for name in values:
            del os.environ[name]


class _RayWorker:
    """One Ray actor: a long-lived process running trials one after another."""

    def __init__(self, task: Task):
        self.task = task

    def run(self, spec: Spec) -> _Finished:
        return _attempt(self.task, spec)


def _ray(task: Task, specs: Sequence[Spec], workers: int) -> Iterator[_Finished]:
    """``workers`` actors on the Ray cluster at RAY_ADDRESS (or the one started on this machine with
    ``ray start --head``), else on a local Ray instance started for the campaign."""
    if importlib.util.find_spec("ray") is None:
        raise UserError("--backend ray needs Ray: pip install 'drake_grasp[ray]'")
    return _ray_runs(task, specs, workers)


def _ray_runs(task: Task, specs: Sequence[Spec], workers: int) -> Iterator[_Finished]:
    """Each actor given the next spec when it reports one done; an actor that dies (its process killed, its
    node lost) costs only the trial it ran, recorded as an error, and a fresh actor takes its place."""
    import ray
    from ray.exceptions import RayActorError

    if not specs:
        return
    owned = not ray.is_initialized()
    if owned:
        ray.init()
    actors = []
    try:
        cpus = ray.cluster_resources().get("CPU", 0)
        if cpus < workers:
            raise UserError(f"--workers {workers}: the Ray cluster has {cpus:g} CPUs")
        actor = ray.remote(num_cpus=1, runtime_env={"env_vars": _thread_limits()})(_RayWorker)
        queue, pending = list(specs), {}

        def give(worker) -> None:
            if queue:
                spec = queue.pop(0)
                pending[worker.run.remote(spec)] = (worker, spec)

        for _ in range(min(workers, len(specs))):
            actors.append(actor.remote(task))
            give(actors[-1])
        while pending:
            (ref,), _ = ray.wait(list(pending), num_returns=1)
            worker, spec = pending.pop(ref)
            try:
                finished = ray.get(ref)
            except RayActorError as e:
                reason = str(e).strip().splitlines()[0] if str(e).strip() else type(e).__name__
                finished = _Finished(spec.trial, None, (f"WorkerDied: the Ray actor running this trial died "
                                                        f"({reason})", ""))
                worker = actor.remote(task)
                actors.append(worker)
            yield finished
            give(worker)
    finally:
        for worker in actors:
            ray.kill(worker)
        if owned:
            ray.shutdown()
