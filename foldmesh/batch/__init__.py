"""Many models at once on Dask distributed: ``foldmesh batch`` (orchestration; may import the pipeline).

- :mod:`~foldmesh.batch.tasks` — the tasks: model files x ``--sweep`` combinations x ``--realizations``
- :mod:`~foldmesh.batch.run` — each task on a Dask worker (LocalCluster or a running scheduler), ``batch.json``
"""

from foldmesh.batch.run import BATCH_FILE, STATUSES, realization_spread, run_batch, run_task
from foldmesh.batch.tasks import Task, parse_sweep, plan_tasks, task_model

__all__ = ["Task", "parse_sweep", "plan_tasks", "task_model", "run_task", "run_batch", "realization_spread",
           "BATCH_FILE", "STATUSES"]
