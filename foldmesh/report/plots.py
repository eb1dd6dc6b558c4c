"""Quality histograms as PNG images (matplotlib, Agg: no display needed)."""

from __future__ import annotations

import io

import numpy as np

from foldmesh.report.facts import METRICS

__all__ = ["quality_histograms", "volume_bars"]

COLORS = ("#1f77b4", "#d62728", "#2ca02c", "#9467bd")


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
        ax.set_xlabel(label + (" (last bin: worse tail)" if worse_up else ""))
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
    ax.set_ylabel("volume")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3, axis="y")
    return _png(fig)
