"""The numba flags of sheardiff's ``@njit`` kernels: one set for everything, one exception.

``cache=True`` keeps compiled kernels on disk so that a second process (a test run,
a Dask worker, the CLI) does not pay the compile time again. ``fastmath`` stays off:
contact times and collision rules must be reproducible bit for bit from (params, seed).
``nogil=True`` releases the GIL inside a kernel (it changes no arithmetic), so that a run's
samplers can work in a second thread while the engine's kernel runs (``Simulation.run``).

:data:`REDUCTION_FLAGS` lets LLVM reorder the additions of a sum (``reassoc``, ``nsz``), so that
it can vectorise it. It is used only for the analysis' accumulation of sums over particles (the
multi-tau correlator), never by the engine: there it changes a sum by a few units in its last
place, the same on one machine, and it cannot feed back into a trajectory.
"""
JIT_FLAGS = dict(cache=True, fastmath=False, error_model="numpy", nogil=True)
REDUCTION_FLAGS = dict(cache=True, fastmath={"reassoc", "nsz"}, error_model="numpy", nogil=True)
