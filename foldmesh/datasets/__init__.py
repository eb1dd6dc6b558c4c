"""Seeded generators of demo models and test shapes, with their analytic truth.

``demos`` holds the layered, faulted and well models behind ``foldmesh demo``;
``folds`` the upright, recumbent and isoclinal folds; ``strata`` horizons for
the stratigraphic column (a data gap, an angular unconformity, an onlap).
"""

from foldmesh.datasets.demos import (
    DEMOS,
    Fault,
    Horizon,
    Truth,
    demo_model,
    dying_fault_model,
    fault_offset_model,
    fracture_well_model,
    layered_model,
    write_model,
)
from foldmesh.datasets.folds import (
    Fold,
    FoldTruth,
    isoclinal_fold,
    recumbent_fold,
    recumbent_fold_model,
    upright_fold,
)
from foldmesh.datasets.strata import StrataTruth, gap_model, onlap_model, unconformity_model

__all__ = [
    "DEMOS", "Fault", "Horizon", "Truth", "demo_model", "dying_fault_model", "fault_offset_model",
    "fracture_well_model", "layered_model", "write_model",
    "Fold", "FoldTruth", "isoclinal_fold", "recumbent_fold", "recumbent_fold_model", "upright_fold",
    "StrataTruth", "gap_model", "onlap_model", "unconformity_model",
]
