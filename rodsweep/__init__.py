"""rodsweep: parameter sweeps for planar Kirchhoff rods animated by follower forces."""

import os

# rodsweep parallelizes over sweep points; the small dense linear algebra inside a point
# (eigenvalues, null spaces) runs several times slower with multithreaded BLAS on a shared
# machine. Pin BLAS to one thread unless the user chose otherwise (effective when rodsweep is
# imported before numpy).
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

__version__ = "0.1.0"
