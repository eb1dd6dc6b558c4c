"""The tasks of a batch: every model file, times every sweep combination, times every realization.

A :class:`Task` names a model file and what to change in it (``[mesh]``
options, a :class:`~foldmesh.model.Realization`); it is small and plain, so
it travels to a Dask worker that reads the model file itself
(:func:`task_model`).  Task names are folder names under the batch's output
root: the model's name, then ``_<key>-<value>`` per swept key, then
``_r<k>`` for realization k.
"""

from __future__ import annotations

import itertools
import re
from dataclasses import dataclass, field, fields, replace
from pathlib import Path

from foldmesh.errors import FoldmeshError, InputError
from foldmesh.model import MeshOptions, Model, Realization, load_model

__all__ = ["Task", "parse_sweep", "plan_tasks", "task_model"]

#: ``[mesh]`` keys a sweep may vary.
SWEEP_KEYS = tuple(f.name for f in fields(MeshOptions))


@dataclass(frozen=True)
class Task:
    """One model run of a batch.

    Attributes
    ----------
    name : str
        Folder name under the output root (unique in the batch).
    model_file : Path
    mesh : tuple of (key, value)
        ``[mesh]`` options replacing the model file's.
    realization : Realization, optional
    group : str
        The name shared by all realizations of one model and sweep combination (their spread is reported together).
    error : str, optional
        Set when the task could not even be planned (its model file does not load): it is reported, not run.
    """

    name: str
    model_file: Path
    mesh: tuple[tuple[str, object], ...] = ()
    realization: Realization | None = None
    group: str = ""
    error: str | None = field(default=None, compare=False)


def parse_sweep(text: str) -> tuple[str, list]:
    """``"mesh.refine_length=100,70,50"`` -> ``("refine_length", [100, 70, 50])``.

    Values are read as TOML would: integers, floats, ``true``/``false``, else
    strings; the model's own validation checks them per task.

    Raises
    ------
    InputError
        Not ``mesh.KEY=V1,V2,...`` or an unknown key; the message lists the keys.
    """
    match = re.fullmatch(r"\s*(?:mesh\.)?([A-Za-z_]+)\s*=\s*(.+)", text)
    if not match or match.group(1) not in SWEEP_KEYS:
        raise InputError(f"--sweep {text!r}: give mesh.KEY=V1,V2,... with KEY one of {list(SWEEP_KEYS)}, "
                         "e.g. --sweep mesh.refine_length=100,70,50")
    values = [_value(v.strip()) for v in match.group(2).split(",") if v.strip()]
    if not values:
        raise InputError(f"--sweep {text!r}: no values after '='")
    return match.group(1), values


def _value(text: str):
    if text.lower() in ("true", "false"):
        return text.lower() == "true"
    for kind in (int, float):
        try:
            return kind(text)
        except ValueError:
            pass
    return text


def _label(value) -> str:
    text = f"{value:g}" if isinstance(value, float) else str(value).lower() if isinstance(value, bool) else str(value)
    return re.sub(r"[^A-Za-z0-9.+-]", "_", text)


def plan_tasks(model_files, *, sweeps=(), realizations: int = 0, seed: int = 0) -> list[Task]:
    """Every task of a batch, in order: model files x sweep combinations x realizations.

    Parameters
    ----------
    model_files : sequence of path
    sweeps : sequence of (key, values)
        From :func:`parse_sweep`; several sweeps combine as a product.
    realizations : int
        0: each model as it is; N > 0: realizations 0..N-1 of each (drawn with ``seed``).
    seed : int

    Raises
    ------
    InputError
        Two tasks would share a folder (two models with one name), a swept
        value the model refuses, or realizations of a model without any
        ``depth_sigma`` surface.  A model file that does not load is not an
        error here: its task carries the message and is reported as failed.
    """
    if realizations < 0:
        raise InputError(f"--realizations {realizations}: must be 0 (none) or more")
    combos = list(itertools.product(*[[(key, v) for v in values] for key, values in sweeps]))
    tasks: list[Task] = []
    for path in map(Path, model_files):
        try:
            model = load_model(path)
        except FoldmeshError as exc:
            tasks.append(Task(path.stem, path, group=path.stem, error=str(exc)))
            continue
        if realizations and not any(s.depth_sigma is not None for s in model.surfaces):
            raise InputError(f"{path}: --realizations needs a [[surface]] with depth_sigma and correlation_length "
                             "(model units) to perturb; add them to the uncertain surfaces")
        for combo in combos:
            group = model.name + "".join(f"_{key}-{_label(v)}" for key, v in combo)
            try:
                replace(model.mesh, **dict(combo))
            except FoldmeshError as exc:
                raise InputError(f"--sweep for {path}: {exc}") from None
            draws = [Realization(seed, k) for k in range(realizations)] or [None]
            tasks += [Task(group + (f"_r{r.index}" if r else ""), path, combo, r, group) for r in draws]
    seen: dict[str, Path] = {}
    for task in (t for t in tasks if not t.error):  # a task that failed to load writes no folder
        if task.name in seen:
            raise InputError(f"two tasks would write {task.name!r}: {seen[task.name]} and {task.model_file} have "
                             "the same [model] name; give each model its own name")
        seen[task.name] = task.model_file
    return tasks


def task_model(task: Task) -> Model:
    """The model a task meshes: its file, with the task's ``[mesh]`` options and realization."""
    model = load_model(task.model_file)
    if task.mesh:
        model = replace(model, mesh=replace(model.mesh, **dict(task.mesh)))
    if task.realization is not None:
        model = replace(model, realization=task.realization)
    return model
