"""OneBlasThread: BLAS limited to one thread while a simulation runs.

locosoil's matrices are small (at most 160 x 160: the walking leg MPC's condensed QP), and on a
2-core machine OpenBLAS's second thread only contends with the simulation's own: measured, the
walking trot on sand ran at 1.03x real time with numpy's default two BLAS threads against 1.64x with
one (its condensing 5 ms against 0.4 ms, scipy's `expm` 2.6 ms against 0.1 ms). The `locosoil`
command sets `OPENBLAS_NUM_THREADS=1` before numpy loads; a script that imports locosoil gets the
same from every runner here (RunStand, RunReach, RunWalk, RunFetch, push recovery, linearization),
which wrap their simulation in this context. `LOCOSOIL_BLAS_THREADS=N` asks for N instead.
A script that drives its own Simulator can use it too:

    with OneBlasThread():
        simulator.AdvanceTo(t)
"""

import contextlib
import importlib
import os

from locosoil.models.errors import ParameterError

_controller = None


def _Threads() -> int:
    text = os.environ.get("LOCOSOIL_BLAS_THREADS", "1")
    try:
        n = int(text)
    except ValueError:
        n = 0
    if n < 1:
        raise ParameterError(f"LOCOSOIL_BLAS_THREADS: {text!r} is not a whole number >= 1")
    return n


@contextlib.contextmanager
def OneBlasThread():
    """While open, every loaded BLAS (numpy's, scipy's) runs LOCOSOIL_BLAS_THREADS (default 1)
    threads; restored on exit. Without threadpoolctl it changes nothing."""
    global _controller
    try:
        from threadpoolctl import ThreadpoolController
    except ImportError:  # pragma: no cover - threadpoolctl is a dependency
        yield
        return
    importlib.import_module("scipy.linalg")  # loads scipy's own BLAS, so that it is limited too

    if _controller is None:
        _controller = ThreadpoolController()
    with _controller.limit(limits=_Threads(), user_api="blas"):
        yield
