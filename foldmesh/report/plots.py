"""Quality histograms as PNG images (matplotlib, Agg: no display needed)."""

from __future__ import annotations

import io

import numpy as np

from foldmesh.report.facts import METRICS

__all__ = ["quality_histograms", "volume_bars", "misfit_histograms", "material_colors", "surface_colors",
           "MATERIAL_PALETTE", "SURFACE_PALETTE"]

COLORS = ("#1f77b4", "#d62728", "#2ca02c", "#9467bd")
#: Materials, in id order: neighbours in the list differ in hue and lightness (no red: the worst elements are red).
MATERIAL_PALETTE = ("#1f77b4", "#ff7f0e", "#2ca02c", "#9467bd", "#e6c229", "#8c564b", "#17becf", "#e377c2",
                    "#7f7f7f", "#bcbd22", "#393b79", "#ad494a")
#: Surfaces, in marker order.
SURFACE_PALETTE = ("#1b9e77", "#d95f02", "#7570b3", "#e7298a", "#66a61e", "#e6ab02", "#a6761d", "#666666",
                   "#1f78b4", "#b2df8a", "#fb9a99", "#cab2d6")


def material_colors(ids) -> dict[int, str]:
    """Material id -> colour, by rank of the id (the same ids give the same colours in every view and table)."""
    return {int(m): MATERIAL_PALETTE[k % len(MATERIAL_PALETTE)] for k, m in enumerate(sorted(set(map(int, ids))))}


def surface_colors(markers) -> dict[int, str]:
    """Facet marker -> colour, by rank of the marker."""
    return {int(m): SURFACE_PALETTE[k % len(SURFACE_PALETTE)] for k, m in enumerate(sorted(set(map(int, markers))))}


def _figure(width=5.2, height=3.2):
    from matplotlib.figure import Figure

    # A bare Figure (no pyplot): no backend, no global state, nothing to close.
    return Figure(figsize=(width, height), dpi=110, layout="constrained")


def _png(fig) -> bytes:
    buf = io.BytesIO()
    fig.savefig(buf, format="png")
    return buf.getvalue()


def quality_histograms(facts: dict[str, dict]) -> dict[str, bytes]:
    """One PNG per quality metric, every mesh's histogram (as a share of its tets) overlaid.

    Parameters
    ----------
    facts : dict
        Mesh label -> :func:`foldmesh.report.facts.mesh_facts` result; the
        meshes must share bin edges to be compared.

    Returns
    -------
    dict
        Metric key -> PNG bytes.
    """
    out = {}
    for metric, (label, _, worse_up) in METRICS.items():
        fig = _figure()
        ax = fig.add_subplot()
        for color, (name, f) in zip(COLORS, facts.items()):
            h = f["quality"][metric]["histogram"]
            counts = np.asarray(h["counts"], dtype=float)
            share = 100.0 * counts / max(counts.sum(), 1.0)
            ax.stairs(share, h["edges"], label=f"{name} ({f['counts']['tets']} tets)", color=color, linewidth=1.6)
        ax.set_xlabel(label + (", last bin: worse tail" if worse_up else ""))
        ax.set_ylabel("tetrahedra (%)")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
        out[metric] = _png(fig)
    return out


def volume_bars(names: list[str], volumes: dict[str, list[float]]) -> bytes:
    """Grouped bars of per-material volumes, one group per material, one bar per mesh."""
    fig = _figure(5.2, 3.0)
    ax = fig.add_subplot()
    x = np.arange(len(names))
    width = 0.8 / max(len(volumes), 1)
    for k, (color, (mesh, vals)) in enumerate(zip(COLORS, volumes.items())):
        ax.bar(x + (k - 0.5 * (len(volumes) - 1)) * width, vals, width, label=mesh, color=color)
    ax.set_xticks(x, names, rotation=20, fontsize=8)
    ax.set_ylabel("volume (m³)")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3, axis="y")
    return _png(fig)


def misfit_histograms(misfits: dict[str, dict[int, dict]], names: dict[int, str], colors: dict[int, str]) -> bytes:
    """The distance of the input points to their meshed surface: one panel per mesh, one curve per surface.

    Parameters
    ----------
    misfits : dict
        Mesh label -> :func:`foldmesh.report.misfit.surface_misfit` result.
    names, colors : dict
        Facet marker -> surface name / colour.
    """
    fig = _figure(5.6 * len(misfits), 3.4)
    axes = fig.subplots(1, len(misfits), squeeze=False)[0]
    for ax, (label, misfit) in zip(axes, misfits.items()):
        for marker, f in misfit.items():
            counts = np.asarray(f["histogram"]["counts"], dtype=float)
            ax.stairs(100.0 * counts / max(counts.sum(), 1.0), f["histogram"]["edges"], color=colors.get(marker),
                      linewidth=1.5, label=f"{names.get(marker, marker)} (rms {f['rms']:.3g} m)")
        ax.set_xlabel("distance of an input point to its meshed surface (m), last bin: larger")
        ax.set_ylabel("input points (%)")
        ax.set_title(label, fontsize=9)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    return _png(fig)
