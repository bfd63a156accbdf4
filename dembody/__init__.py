"""dembody: coupled discrete-element (DEM) and multibody (MBS) simulation of bulk-handling machines.

SI units throughout (m, kg, s, N, Pa, J), float64 by default.
"""

import os as _os

# Numba's TBB layer showed a per-launch cost that grew to milliseconds on this project's machines;
# OpenMP (then the workqueue) is preferred unless the user chose a layer.
# Passive waiting: with OpenMP's default spinning, two threads on a two-core machine that another
# process also uses ran each kernel up to 4x slower than one thread; passive waiting kept 1.9x.
_os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")

if "NUMBA_THREADING_LAYER" not in _os.environ:
    import numba as _numba

    _numba.config.THREADING_LAYER_PRIORITY = ["omp", "workqueue", "tbb"]
    _numba.config.THREADING_LAYER = "default"

from dembody._version import __version__  # noqa: E402  (after the threading layer is set)
