"""OneBlasThread: every loaded BLAS at one thread while a simulation runs, restored after; a bad
LOCOSOIL_BLAS_THREADS is bad input (one line naming it)."""

import numpy as np
import pytest
from threadpoolctl import threadpool_info

from locosoil.diagrams.builders.blas_threads import OneBlasThread
from locosoil.models.errors import ParameterError


def _blas_threads():
    return {i["filepath"]: i["num_threads"] for i in threadpool_info() if i["user_api"] == "blas"}


def test_every_blas_runs_one_thread_inside_and_its_own_count_after(monkeypatch):
    import scipy.linalg  # noqa: F401  (its BLAS loaded before the count is taken)

    from threadpoolctl import threadpool_limits

    monkeypatch.delenv("LOCOSOIL_BLAS_THREADS", raising=False)
    with threadpool_limits(limits=2, user_api="blas"):  # two outside, whatever the machine set
        before = _blas_threads()
        with OneBlasThread():
            inside = _blas_threads()
            np.ones((200, 200)) @ np.ones((200, 200))  # BLAS still works
        after = _blas_threads()
    assert set(before.values()) == {2}
    assert len(inside) >= 2 and set(inside.values()) == {1}  # numpy's and scipy's
    assert after == before


def test_the_thread_count_can_be_asked_for(monkeypatch):
    monkeypatch.setenv("LOCOSOIL_BLAS_THREADS", "2")
    with OneBlasThread():
        assert set(_blas_threads().values()) == {2}


@pytest.mark.parametrize("text", ["0", "-1", "two"])
def test_a_bad_thread_count_is_one_line_naming_the_variable(monkeypatch, text):
    monkeypatch.setenv("LOCOSOIL_BLAS_THREADS", text)
    with pytest.raises(ParameterError, match=r"^LOCOSOIL_BLAS_THREADS: .* whole number >= 1$"):
        with OneBlasThread():
            pass
