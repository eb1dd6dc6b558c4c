"""Running a batch on Dask distributed: one task per model run, ``OUTROOT/<task>/`` each, ``OUTROOT/batch.json``.

:func:`run_task` is what a Dask worker runs: the same
:func:`foldmesh.pipeline.mesh` and :meth:`~foldmesh.pipeline.MeshResult.write`
as ``foldmesh mesh``, so the folder holds the same files with the same mesh
bytes.  A task whose folder already holds a complete output made from the
same model content (``summary.json`` ``model_hash``, every file it lists
present) is skipped.  :func:`run_batch` starts a ``LocalCluster`` (worker
processes with one thread each) or connects to a running scheduler, submits
every task, and collects one record per task as they finish; an error in one
task is that task's record, never the batch's end.
"""

from __future__ import annotations

import json
import logging
import os
import socket
import time
import uuid
from collections.abc import Callable
from contextlib import contextmanager
from pathlib import Path

import numpy as np

from foldmesh import __version__
from foldmesh.batch.tasks import Task, task_model
from foldmesh.errors import FoldmeshError, InputError
from foldmesh.io.output import write_json
from foldmesh.model import model_hash

__all__ = ["run_task", "run_batch", "realization_spread", "BATCH_FILE", "STATUSES"]

log = logging.getLogger(__name__)

#: The batch's own file under the output root.
BATCH_FILE = "batch.json"
#: A task's status in batch.json.
STATUSES = ("ok", "error", "skipped")
#: Seconds to wait for a scheduler given with ``--scheduler`` to answer.
CONNECT_TIMEOUT = 30.0


def _worker() -> str:
    """The Dask worker running this task (its address), else this host and process."""
    try:
        from distributed import get_worker

        return get_worker().address
    except (ImportError, ValueError):
        return f"{socket.gethostname()}:{os.getpid()}"


def _record(task: Task, status: str, start: float, *, error: str | None = None, summary: dict | None = None,
            worker: str | None = None) -> dict:
    materials = (summary or {}).get("materials", [])
    return {"name": task.name, "model_file": str(task.model_file), "status": status,
            "error": " ".join(error.split()) if error else None, "seconds": round(time.perf_counter() - start, 3),
            "tets": (summary or {}).get("counts", {}).get("tets"), "worker": worker or _worker(),
            "group": task.group, "realization": task.realization.index if task.realization else None,
            "volumes": {m["name"]: m["volume"] for m in materials}}


def _finished(outdir: Path, digest: str) -> dict | None:
    """The summary of a complete earlier output of the same model content in ``outdir``, else ``None``."""
    try:
        summary = json.loads((outdir / "summary.json").read_text())
    except (OSError, ValueError):
        return None
    files = summary.get("files", [])
    if summary.get("model_hash") != digest or not all((outdir / f).is_file() for f in files):
        return None
    return summary


def run_task(task: Task, outroot) -> dict:
    """Mesh one task into ``outroot/<task.name>/`` (or skip it when that is done already); its batch.json record.

    Never raises for a bad model: a :class:`~foldmesh.errors.FoldmeshError` or
    a file system error is the record's one-line ``error``; any other
    exception (a bug) too, prefixed "internal error".
    """
    from foldmesh.pipeline import mesh

    start = time.perf_counter()
    if task.error:
        return _record(task, "error", start, error=task.error)
    try:
        model = task_model(task)
        outdir = Path(outroot) / task.name
        earlier = _finished(outdir, model_hash(model))
        if earlier is not None:
            return _record(task, "skipped", start, summary=earlier)
        result = mesh(model)
        result.write(outdir, formats=model.export)
        return _record(task, "ok", start, summary=result.summary)
    except (FoldmeshError, OSError) as exc:
        return _record(task, "error", start, error=str(exc))
    except Exception as exc:  # noqa: BLE001 - one task's bug is that task's record, the batch goes on
        log.exception("task %s", task.name)
        return _record(task, "error", start, error=f"internal error: {type(exc).__name__}: {exc}")


@contextmanager
def _client(scheduler: str | None, workers: int | None):
    """A Dask client: on the scheduler at ``scheduler``, else on a new LocalCluster of ``workers`` processes."""
    from distributed import Client, LocalCluster

    if scheduler:
        try:
            client = Client(scheduler, timeout=CONNECT_TIMEOUT)
        except (OSError, TimeoutError) as exc:
            raise InputError(f"--scheduler {scheduler}: no Dask scheduler answered within {CONNECT_TIMEOUT:g} s "
                                f"({exc}); start one with `dask scheduler` and give its tcp://host:port") from None
        with client:
            yield client
        return
    count = workers or os.cpu_count() or 1
    # No dashboard; the scheduler's HTTP routes on a free port of 127.0.0.1 (not 8787, which another cluster may hold).
    with LocalCluster(n_workers=count, threads_per_worker=1, processes=True, host="127.0.0.1",
                      dashboard_address=None, scheduler_kwargs={"dashboard_address": "127.0.0.1:0"},
                      silence_logs=logging.ERROR) as cluster, Client(cluster) as client:
        yield client


def run_batch(tasks: list[Task], outroot, *, scheduler: str | None = None, workers: int | None = None,
              progress: Callable[[dict, int, int], None] | None = None, timeout: float | None = None) -> dict:
    """Run every task on Dask, write ``outroot/batch.json``; returns what it holds.

    Parameters
    ----------
    tasks : list of Task
        From :func:`foldmesh.batch.plan_tasks`.
    outroot : path
        Each task writes ``outroot/<task.name>/``; seen from the workers too (a shared file system on a cluster).
    scheduler : str, optional
        ``tcp://host:port`` of a running Dask scheduler; without it a LocalCluster is started for the batch.
    workers : int, optional
        LocalCluster worker processes (one thread each); default: the number of cores.
    progress : callable, optional
        ``progress(record, done, total)`` after each task.
    timeout : float, optional
        Seconds for the whole batch; tasks not finished by then are cancelled and reported as errors.
    """
    from distributed import as_completed

    outroot = Path(outroot)
    outroot.mkdir(parents=True, exist_ok=True)
    start, records = time.perf_counter(), {}

    def done(index: int, record: dict) -> None:
        records[index] = record
        if progress:
            progress(record, len(records), len(tasks))

    for index, task in enumerate(tasks):
        if task.error:
            done(index, run_task(task, outroot))
    pending = [k for k, t in enumerate(tasks) if not t.error]
    with _client(scheduler, workers) as client:
        address = client.scheduler.address
        run_id = uuid.uuid4().hex[:8]
        futures = {client.submit(run_task, tasks[k], str(outroot), key=f"foldmesh-{tasks[k].name}-{run_id}",
                                 pure=False): k for k in pending}
        try:
            for future in as_completed(futures, timeout=timeout):
                done(futures[future], _collect(future, tasks[futures[future]]))
        except TimeoutError:
            client.cancel(list(futures))
            for k in pending:
                if k not in records:
                    done(k, _record(tasks[k], "error", start, error=f"not finished within the batch's {timeout:g} s",
                                    worker="-"))
        worker_count = len(client.scheduler_info().get("workers", {}))
    data = _batch_data(tasks, records, address=address, workers=worker_count, seconds=time.perf_counter() - start)
    temporary = outroot / f".{BATCH_FILE}.{os.getpid()}.tmp"
    write_json(temporary, data)
    os.replace(temporary, outroot / BATCH_FILE)
    return data


def _collect(future, task: Task) -> dict:
    """A finished future's record; a task that Dask itself lost (its worker died) becomes an error record."""
    try:
        return future.result()
    except Exception as exc:  # noqa: BLE001 - KilledWorker, CancelledError, a worker's own failure: the task failed
        return _record(task, "error", time.perf_counter(), error=f"{type(exc).__name__}: {exc} (the Dask worker "
                       "running it failed or was stopped; a worker that ran out of memory is restarted by Dask)",
                       worker="-")


def _batch_data(tasks: list[Task], records: dict, *, address: str, workers: int, seconds: float) -> dict:
    ordered = [records[k] for k in range(len(tasks))]
    return {
        "foldmesh_version": __version__,
        "scheduler": address,
        "workers": workers,
        "seconds": round(seconds, 3),
        "counts": {status: sum(r["status"] == status for r in ordered) for status in STATUSES},
        "tasks": ordered,
        "realizations": realization_spread(ordered, tasks),
    }


def realization_spread(records: list[dict], tasks: list[Task]) -> list[dict]:
    """Per group of realizations: each unit's volume over the realizations that finished (mean, std, min, max).

    ``std`` is the sample standard deviation (n - 1; 0 for one realization).
    """
    seeds = {t.group: t.realization.seed for t in tasks if t.realization is not None}
    out = []
    for group, seed in seeds.items():
        finished = [r for r in records if r["group"] == group and r["status"] in ("ok", "skipped")]
        units = sorted({name for r in finished for name in r["volumes"]})
        rows = []
        for unit in units:
            values = np.array([r["volumes"][unit] for r in finished if unit in r["volumes"]], dtype=float)
            rows.append({"name": unit, "n": int(len(values)), "mean": float(values.mean()),
                         "std": float(values.std(ddof=1)) if len(values) > 1 else 0.0,
                         "min": float(values.min()), "max": float(values.max())})
        out.append({"group": group, "seed": seed, "realizations": len(finished), "units": rows})
    return out
