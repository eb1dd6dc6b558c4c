"""The numba kernel cache: a second process finds every kernel cached, and the check says so before compiling."""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap

import pytest

KERNEL = """
    from foldmesh.geometry.jit import njit

    @njit
    def twice(x):
        return 2.0 * x
"""

CHECK = """
    import sys
    from foldmesh.geometry.jit import KERNELS, kernels_cached
    import tiny_kernel
    before = kernels_cached()
    assert tiny_kernel.twice(2.0) == 4.0
    print(len(KERNELS), before, kernels_cached(), sum(tiny_kernel.twice.stats.cache_hits.values()))
"""


def _run(tmp_path, env) -> list[str]:
    out = subprocess.run([sys.executable, "-c", textwrap.dedent(CHECK)], cwd=tmp_path, env=env, capture_output=True,
                         text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    return out.stdout.split()


def test_a_second_process_loads_the_kernel_from_the_cache(tmp_path):
    (tmp_path / "tiny_kernel.py").write_text(textwrap.dedent(KERNEL))
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / "cache"),
           "PYTHONPATH": os.pathsep.join(filter(None, [str(tmp_path), os.environ.get("PYTHONPATH")]))}
    count, before, after, hits = _run(tmp_path, env)
    assert (count, before, after, hits) == ("1", "False", "True", "0")  # compiled in the first process
    assert any(p.suffix == ".nbi" for p in (tmp_path / "cache").rglob("*"))
    count, before, after, hits = _run(tmp_path, env)
    assert (before, after) == ("True", "True") and int(hits) >= 1  # known cached before the call, and loaded
    # numba stamps its cache with the source's hash: a touched file is still cached, an edited one is not.
    stamp = os.stat(tmp_path / "tiny_kernel.py").st_mtime + 10
    os.utime(tmp_path / "tiny_kernel.py", (stamp, stamp))
    assert _run(tmp_path, env)[1] == "True"
    (tmp_path / "tiny_kernel.py").write_text(textwrap.dedent(KERNEL).replace("2.0 * x", "x + x"))
    assert _run(tmp_path, env)[1] == "False"


def test_an_unwritable_package_folder_falls_back_to_a_writable_cache(tmp_path):
    # NUMBA_CACHE_DIR wins when set; without it and with nothing writable, a temporary folder is chosen.
    code = textwrap.dedent("""
        import os, tempfile
        from pathlib import Path
        from foldmesh.geometry import jit
        jit._writable = lambda folder: False
        os.environ.pop("NUMBA_CACHE_DIR", None)
        jit._ensure_cache_folder()
        print(os.environ["NUMBA_CACHE_DIR"].startswith(tempfile.gettempdir()), jit.cache_folder() is not None)
    """)
    env = {k: v for k, v in os.environ.items() if k != "NUMBA_CACHE_DIR"}
    out = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, env=env, capture_output=True, text=True,
                         timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == ["True", "True"]


@pytest.mark.slow
def test_the_warm_up_compiles_every_registered_kernel(tmp_path):
    """After ``python -m foldmesh.geometry.warmup`` (what ./run.sh setup runs) a run compiles nothing: every kernel
    the pipeline registers is in the cache (a kernel only ever inlined into others must not be registered)."""
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / "cache")}
    subprocess.run([sys.executable, "-m", "foldmesh.geometry.warmup"], check=True, env=env, capture_output=True,
                   timeout=600)
    probe = ("import foldmesh.pipeline; from foldmesh.geometry import jit; "
             "print([k.__name__ for k in jit.KERNELS if not jit._cached(k)])")
    out = subprocess.run([sys.executable, "-c", probe], check=True, env=env, capture_output=True, text=True,
                         timeout=300)
    assert out.stdout.strip() == "[]"
