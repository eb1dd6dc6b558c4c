"""report.html in headless Chromium with networking disabled: the interactive 3D view is drawn (WebGL), the page's
own legend toggles a material, no external URL is loaded, and every table and plot carries units and a legend."""

from __future__ import annotations

import base64
import html
import io
import json
import re
from html.parser import HTMLParser

import numpy as np
import pytest

from foldmesh.cli import main
from foldmesh.datatypes import TetMesh
from foldmesh.report.interactive import CLIP_LEVELS, material_boundaries, scene_figure
from helpers import chromium

# `compared` (tests/report/conftest.py): the demo through `foldmesh compare`, with its clouds in files.

# Runs after the page loaded: draws view 0, clicks the legend entry of its first material (group titles are
# entries too) the way a user does
# (mousedown / mouseup on the entry), draws again, and writes what it saw into <pre id="probe">.
HARNESS = """<script>
window.addEventListener('load', async () => {
  const probe = document.createElement('pre'); probe.id = 'probe'; document.body.appendChild(probe);
  const pause = (ms) => new Promise(r => setTimeout(r, ms));
  try {
    const gd = document.getElementById('view3d-0');
    await pause(1500);
    const canvas = gd.querySelector('canvas');
    const gl = canvas && (canvas.getContext('webgl2') || canvas.getContext('webgl'));
    const before = await Plotly.toImage(gd, {format: 'png', width: 640, height: 480});
    const entry = [...gd.querySelectorAll('.legend .traces')].find(e => e.textContent.startsWith('material '));
    const target = entry.querySelector('.legendtoggle');
    for (const kind of ['mousedown', 'mouseup']) {
      target.dispatchEvent(new MouseEvent(kind, {bubbles: true, clientX: 5, clientY: 5, buttons: 1}));
    }
    await pause(1500);
    const after = await Plotly.toImage(gd, {format: 'png', width: 640, height: 480});
    const scene = gd._fullLayout.scene;
    probe.textContent = JSON.stringify({
      webgl: !!gl, before, after, visible: gd.data.map(d => d.visible === undefined ? true : d.visible),
      names: gd.data.map(d => d.name), clicked: entry.textContent,
      axes: ['xaxis', 'yaxis', 'zaxis'].map(a => scene[a].title.text),
      sliders: gd._fullLayout.sliders.map(s => s.steps.length),
      views: document.querySelectorAll('.plotly-graph-div').length, blocked: window.blocked,
      resources: performance.getEntriesByType('resource').map(e => e.name)});
  } catch (error) {
    probe.textContent = 'ERROR ' + error + ' ' + error.stack;
  }
});
</script>"""

# In the probed copy: a policy that forbids every origin but the file's own inline content and data: URLs, and
# a listener recording whatever the policy blocks. A page that needs the network cannot work under it.
GUARD = ("<meta http-equiv=\"Content-Security-Policy\" content=\"default-src 'none'; "
         "script-src 'unsafe-inline' 'unsafe-eval'; style-src 'unsafe-inline'; img-src data: blob:; font-src data:; "
         "worker-src blob:; connect-src data: blob:\">"
         "<script>window.blocked = []; document.addEventListener('securitypolicyviolation', "
         "(e) => window.blocked.push(e.blockedURI + ' ' + e.violatedDirective));</script>")

WEBGL = ["--use-angle=swiftshader", "--enable-unsafe-swiftshader", "--ignore-gpu-blocklist", "--enable-webgl"]


def _picture(data_url: str) -> np.ndarray:
    from matplotlib.image import imread

    return imread(io.BytesIO(base64.b64decode(data_url.split(",", 1)[1])), format="png")[..., :3]


def _run_page(page, tmp_path) -> tuple[dict, str]:
    """Open ``page`` (with the guard and the probe) with networking disabled: the probe's findings and the DOM."""
    import subprocess

    probed = tmp_path / "probed.html"
    text = page.read_text(encoding="utf-8")
    probed.write_text(text.replace("<head>", "<head>" + GUARD, 1).replace("</body>", HARNESS + "</body>"),
                      encoding="utf-8")
    flags = ["--headless", "--no-sandbox", "--no-first-run", "--disable-background-networking",
             "--disable-component-update", "--disable-sync", "--disable-quic", "--hide-scrollbars",
             f"--user-data-dir={tmp_path / 'profile'}", "--host-resolver-rules=MAP * ~NOTFOUND",
             "--proxy-server=127.0.0.1:9", "--virtual-time-budget=30000", *WEBGL,
             "--dump-dom"]
    run = subprocess.run([chromium(), *flags, probed.as_uri()], capture_output=True, text=True, timeout=240)
    found = re.search(r'<pre id="probe">(.*?)</pre>', run.stdout, re.DOTALL)
    assert found, run.stderr[-3000:]
    text = html.unescape(found.group(1))
    assert not text.startswith("ERROR"), text
    return json.loads(text), run.stdout


class _Tables(HTMLParser):
    """Every table (caption, header, rows of (text, class)) and every figure (has a caption) of a page."""

    def __init__(self):
        super().__init__()
        self.tables, self.figures, self._cell, self._in_caption, self._figure = [], [], None, False, None

    def handle_starttag(self, tag, attrs):
        attrs = dict(attrs)
        if tag == "table":
            self.tables.append({"caption": "", "header": [], "rows": []})
        elif tag == "caption":
            self._in_caption = True
        elif tag == "tr" and self.tables:
            self.tables[-1]["rows"].append([])
        elif tag in ("td", "th"):
            self._cell = [tag, "", attrs.get("class", "")]
        elif tag == "figure":
            self._figure = {"caption": ""}
        elif tag == "figcaption" and self._figure is not None:
            self._figure["in"] = True

    def handle_endtag(self, tag):
        if tag == "caption":
            self._in_caption = False
        elif tag in ("td", "th") and self._cell:
            kind, text, cls = self._cell
            table = self.tables[-1]
            (table["header"] if kind == "th" else table["rows"][-1]).append((text.strip(), cls))
            self._cell = None
        elif tag == "figcaption" and self._figure is not None:
            self._figure["in"] = False
        elif tag == "figure" and self._figure is not None:
            self.figures.append(self._figure["caption"])
            self._figure = None

    def handle_data(self, data):
        if self._in_caption and self.tables:
            self.tables[-1]["caption"] += data
        elif self._cell is not None:
            self._cell[1] += data
        elif self._figure is not None and self._figure.get("in"):
            self._figure["caption"] += data


def _number(text: str) -> bool:
    return bool(re.fullmatch(r"[-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?|nan|inf", text))


def _check_units_and_legends(dom: str) -> int:
    """Every table has a caption and a unit for each number (in its column header or its row's label);
    every figure has a caption naming its legend or its units. Returns the number of tables."""
    parser = _Tables()
    parser.feed(dom)
    assert len(parser.tables) >= 6  # overview, materials, surfaces, misfit, bounds, quality (+ the verdict)
    for table in parser.tables:
        assert table["caption"].strip(), table["header"]
        header = [h for h, _ in table["header"]]
        for row in table["rows"]:
            if not row:
                continue
            for k, (text, _) in enumerate(row):
                if _number(text) and k > 0:
                    where = header[k] if k < len(header) else ""
                    assert re.search(r"\(.+\)", where) or re.search(r"\(.+\)", row[0][0]), (table["caption"], header,
                                                                                          row)
    assert len(parser.figures) >= 7  # three quality histograms, the misfit, three views (per mesh)
    for caption in parser.figures:
        assert re.search(r"legend|\((m|%|°|–|m²|m³)\)|coloured|by material|by facet marker|in red", caption), caption
    return len(parser.tables)


@pytest.mark.slow
def test_comparison_page_is_interactive_offline_and_labelled(compared, tmp_path):
    out, data, _ = compared
    page = out / "report.html"
    probe, dom = _run_page(page, tmp_path)
    # The 3D views (TetGen, TetWild) exist and are drawn by WebGL, not blank.
    assert probe["webgl"] and probe["views"] == 2
    before, after = _picture(probe["before"]), _picture(probe["after"])
    assert before.shape == (480, 640, 3)
    colour = before.max(axis=2) - before.min(axis=2)
    assert before.std() > 0.05 and (colour > 0.25).mean() > 0.05  # coloured materials fill part of the view
    # The legend click hid exactly the first material; the picture changed where it was drawn.
    first = data["materials"][0]
    assert probe["clicked"].startswith(f"material {first['material_id']}: {first['name']}")
    assert probe["visible"][0] == "legendonly" and all(v is True or v == "legendonly" for v in probe["visible"])
    assert probe["visible"][1:len(data["materials"])] == [True] * (len(data["materials"]) - 1)
    changed = np.abs(after - before).max(axis=2) > 0.1
    assert changed.mean() > 0.01, changed.mean()
    assert probe["axes"] == ["x (m)", "y (m)", "z (m)"]
    assert probe["sliders"] == [len(CLIP_LEVELS)]
    # Traces: materials, surfaces, input clouds, worst elements.
    names = probe["names"]
    assert sum(n.startswith("material ") for n in names) == len(data["materials"])
    assert sum(n.startswith("surface ") for n in names) == len(data["surfaces"])
    assert sum(n.startswith("input points: ") for n in names) == 4 and names[-1].startswith("worst ")
    # Nothing but the file itself was loaded: the page asked for no resource the policy had to block, and
    # every resource it loaded is inline data.
    assert probe["blocked"] == []
    assert all(re.match(r"(data|blob):", u) for u in probe["resources"]), probe["resources"][:10]
    assert not re.search(r'<(script|link|img|iframe)[^>]+(src|href)="(https?:)?//', dom)
    _check_units_and_legends(dom)
    for label in ("Materials side by side", "Surfaces side by side", "Data misfit", "Quality bounds: asked vs met",
                  "decimated for display"):
        assert label in dom, label


@pytest.mark.slow
def test_single_report_has_misfit_bounds_and_the_view(compared, tmp_path):
    out, _, _ = compared
    folder = out / "tetgen"
    assert main(["view", str(folder), "--no-open", "-q"]) == 0
    page = (folder / "report.html").read_text()
    summary = json.loads((folder / "summary.json").read_text())
    assert page.count('class="plotly-graph-div"') == 1 and "view3d-0" in page
    assert page.count("<script") >= 2 and "https://cdn" not in re.sub(r"<script.*?</script>", "", page, flags=re.S)
    # The misfit table holds one row per surface with input data (the four clouds), in metres.
    parser = _Tables()
    parser.feed(page)
    misfit = next(t for t in parser.tables if t["caption"].startswith("Data misfit"))
    rows = {r[0][0]: r for r in misfit["rows"] if r}
    assert set(rows) == {s["name"] for s in summary["model"]["surfaces"]}
    for row in rows.values():
        rms, p99, biggest = (float(c[0]) for c in row[5:8])
        assert 0 < rms <= p99 <= biggest < summary["model"]["mesh"]["refine_length"]
    # Bounds asked vs met, against the summary's own numbers.
    bounds = next(t for t in parser.tables if t["caption"].startswith("Quality bounds"))
    ratio = next(r for r in bounds["rows"] if r and r[0][0].startswith("radius-edge ratio"))
    assert float(ratio[3][0]) == summary["model"]["mesh"]["radius_edge_bound"]
    assert float(ratio[4][0]) == pytest.approx(summary["quality"]["radius_edge_ratio"]["max"], rel=1e-5)
    met = summary["quality"]["radius_edge_ratio"]["max"] <= summary["model"]["mesh"]["radius_edge_bound"]
    assert ratio[6] == ("met" if met else "MISSED", "pass" if met else "fail")
    _check_units_and_legends(page)


def test_material_boundaries_of_two_cubes_of_tets():
    """Two materials sharing a face: each one's boundary is its own four faces, the shared face in both."""
    points = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1], [1, 1, 1]], dtype=float)
    tets = np.array([[0, 1, 2, 3], [1, 2, 3, 4]])
    faces = material_boundaries(tets, np.array([5, 7]))
    assert set(faces) == {5, 7}
    assert {tuple(sorted(f)) for f in faces[5].tolist()} == {(0, 1, 2), (0, 1, 3), (0, 2, 3), (1, 2, 3)}
    assert {tuple(sorted(f)) for f in faces[7].tolist()} == {(1, 2, 3), (1, 2, 4), (1, 3, 4), (2, 3, 4)}
    # One material: the shared face is inside it.
    both = material_boundaries(tets, np.array([5, 5]))[5]
    assert len(both) == 6 and (1, 2, 3) not in {tuple(sorted(f)) for f in both.tolist()}


def test_scene_draws_every_material_and_keeps_the_numbers_of_the_full_mesh():
    rng = np.random.default_rng(3)
    from scipy.spatial import Delaunay

    points = np.vstack([rng.random((300, 3)) * [2000, 1500, 1000] + [5.5e5, 7.8e6, -1000],
                        np.array(np.meshgrid([0, 2000], [0, 1500], [0, 1000])).reshape(3, -1).T
                        + [5.5e5, 7.8e6, -1000]])
    tets = Delaunay(points).simplices
    centroid_z = points[tets, 2].mean(axis=1)
    ids = (centroid_z > -500).astype(np.int64)
    mesh = TetMesh(points, tets, ids, np.zeros((0, 3), np.int64), np.zeros(0, np.int64), np.zeros((0, 2), np.int64))
    fig, shown = scene_figure(mesh, material_names={0: "low", 1: "high"}, surface_names={},
                              material_colors={0: "#1f77b4", 1: "#ff7f0e"}, surface_colors={},
                              min_dihedral=rng.random(len(tets)) * 60)
    materials = [t for t in fig.data if t.name.startswith("material ")]
    assert [t.name for t in materials] == ["material 0: low", "material 1: high"]
    # Drawn relative to the centre (single precision in WebGL), labelled in model coordinates.
    xs = np.concatenate([np.asarray(t.x) for t in materials])
    assert np.abs(xs).max() <= 1000 + 1e-6
    ticks = [float(t) for t in fig.layout.scene.xaxis.ticktext]
    assert all(5.5e5 <= t <= 5.52e5 for t in ticks)
    assert np.allclose(np.asarray(fig.layout.scene.xaxis.tickvals) + 5.51e5, ticks)
    assert shown.triangles_drawn == shown.triangles_full  # small: nothing decimated
    assert len(fig.layout.sliders[0].steps) == len(CLIP_LEVELS)
