"""Stage 3: map the points of a surface to 2D parameter coordinates.

``pca`` projects onto the best-fit plane.  The geodesic (Isomap) unfolding of
folded surfaces plugs in beside it through :func:`parameterize`.
"""

from foldmesh.unfold.pca import parameterize, pca_frame, planarity, projection_folds

__all__ = ["parameterize", "pca_frame", "planarity", "projection_folds"]
