"""Stage 3: map the points of a surface to 2D parameter coordinates.

``pca`` projects onto the best-fit plane; ``isomap`` unfolds a folded
surface along its geodesics (:mod:`foldmesh.unfold.isomap`).  Both are
reached through :func:`parameterize`; :func:`map_measures` tells whether a
map folds over.
"""

from foldmesh.unfold.injectivity import map_measures
from foldmesh.unfold.isomap import Unfolding, isomap, landmark_mds
from foldmesh.unfold.pca import parameterize, pca_frame, planarity, projection_folds

__all__ = ["parameterize", "pca_frame", "planarity", "projection_folds", "isomap", "landmark_mds", "Unfolding",
           "map_measures"]
