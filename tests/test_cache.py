"""numba's on-disk cache across processes: a cache directory set in the parent's environment
(NUMBA_CACHE_DIR, e.g. for a read-only install) is where loky workers look too, so a kernel
compiled by the parent's warm-up is loaded, not compiled again, by every worker; and the rod
kernels' warm-up compiles once, then later processes only load."""

import json
import os
import subprocess
import sys
import textwrap

import pytest

TOY = textwrap.dedent("""
    from numba import njit

    @njit(cache=True)
    def kernel(x):
        return 2.0 * x + 1.0
""")

DRIVER = textwrap.dedent("""
    import json, os, sys
    from joblib import Parallel, delayed

    def in_worker():
        import toy_kernel
        toy_kernel.kernel(1.0)
        st = toy_kernel.kernel.stats
        return {"pid": os.getpid(), "cache_dir": os.environ.get("NUMBA_CACHE_DIR"),
                "hits": sum(st.cache_hits.values()), "misses": sum(st.cache_misses.values())}

    if __name__ == "__main__":
        import toy_kernel
        toy_kernel.kernel(1.0)   # the parent's warm-up: compiles and writes the cache
        parent = sum(toy_kernel.kernel.stats.cache_misses.values())
        workers = Parallel(n_jobs=2, backend="loky")(delayed(in_worker)() for _ in range(4))
        print(json.dumps({"parent_misses": parent, "workers": workers}))
""")


def _env(tmp_path, cache_dir):
    env = dict(os.environ, NUMBA_CACHE_DIR=str(cache_dir))
    env["PYTHONPATH"] = os.pathsep.join([str(tmp_path), env.get("PYTHONPATH", "")])
    return env


def test_loky_workers_load_the_parents_cache_from_numba_cache_dir(tmp_path):
    src = tmp_path / "src"
    src.mkdir()
    (src / "toy_kernel.py").write_text(TOY)
    (src / "driver.py").write_text(DRIVER)
    cache = tmp_path / "numba-cache"
    out = subprocess.run([sys.executable, str(src / "driver.py")], env=_env(src, cache),
                         capture_output=True, text=True, timeout=300, check=True)
    res = json.loads(out.stdout.strip().splitlines()[-1])
    assert res["parent_misses"] == 1
    assert {w["cache_dir"] for w in res["workers"]} == {str(cache)}
    # every worker loaded the parent's compiled code and compiled nothing itself
    assert all(w["misses"] == 0 and w["hits"] == 1 for w in res["workers"])
    assert list(cache.rglob("toy_kernel.kernel-*.nbi")) and list(cache.rglob("*.nbc"))
    # nothing was written next to the source: a read-only install works the same way
    assert not list(src.rglob("*.nbi"))


WARM = textwrap.dedent("""
    import json
    from rodsweep.solve.integrate import warm_up
    w = warm_up(points=[{"method": "linear"}])
    print(json.dumps({"compiled": w.compiled, "loaded": w.loaded, "parts": w.parts,
                      "compile_s": w.compile_s, "seconds": w.seconds}))
""")


@pytest.mark.slow
def test_rod_kernels_compile_once_then_load(tmp_path):
    """A cold cache directory: the first process compiles the statics kernels, the second loads
    them all (the results file records both numbers: warm_up_compiled, warm_up_loaded)."""
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / "numba-cache"))
    runs = [json.loads(subprocess.run([sys.executable, "-c", WARM], env=env, capture_output=True,
                                      text=True, timeout=600, check=True).stdout.splitlines()[-1])
            for _ in range(2)]
    assert runs[0]["parts"] == "statics" and runs[0]["compiled"] > 0 and runs[0]["compile_s"] > 0
    assert runs[1]["compiled"] == 0 and runs[1]["loaded"] > 0
    assert runs[1]["seconds"] < runs[0]["seconds"]
