"""Imported for its effect, before numpy, by a local pool's fork server: each worker process
runs BLAS and OpenMP on one thread (as Dask's nanny sets for its workers), unless the
environment already says otherwise."""

import os

for _variable in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_variable, "1")
