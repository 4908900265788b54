"""The CPU kernels are pinned before NumPy loads, in the main process and in workers."""

import os
import platform
import subprocess
import sys

import pytest

pytestmark = pytest.mark.skipif(platform.machine().lower() not in ("x86_64", "amd64"),
                                reason="the pins are for x86-64")

PROBE = ("import mini_drlcma, os; from numpy._core._multiarray_umath import __cpu_features__ as f; "
         "print(mini_drlcma.KERNELS_PINNED, f['X86_V4'], f['AVX512_SPR'], "
         "os.environ['OPENBLAS_CORETYPE'])")


def probe(**env):
    clean = {k: v for k, v in os.environ.items() if k not in ("OPENBLAS_CORETYPE",
                                                             "NPY_DISABLE_CPU_FEATURES")}
    done = subprocess.run([sys.executable, "-c", PROBE], env=dict(clean, **env),
                          capture_output=True, text=True, timeout=60)
    assert done.returncode == 0, done.stderr
    return done.stdout.split()


def test_importing_the_package_first_pins_the_avx2_kernels():
    assert probe() == ["True", "False", "False", "Haswell"]


def test_a_kernel_the_user_chose_is_kept_and_reported_as_not_pinned():
    assert probe(OPENBLAS_CORETYPE="Sandybridge") == ["False", "False", "False", "Sandybridge"]


def test_numpy_loaded_first_is_reported_as_not_pinned():
    done = subprocess.run([sys.executable, "-c", "import numpy; " + PROBE],
                          capture_output=True, text=True, timeout=60)
    assert done.stdout.split()[0] == "False"


def test_worker_processes_inherit_the_pins():
    import mini_drlcma  # noqa: F401
    from mini_drlcma.study.experiment import make_pool
    with make_pool(1) as pool:
        seen = pool.submit(os.getenv, "NPY_DISABLE_CPU_FEATURES").result()
    assert seen == mini_drlcma.PINNED_KERNELS["NPY_DISABLE_CPU_FEATURES"]
