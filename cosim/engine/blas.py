"""The BLAS thread pool of the package's processes: one thread.

numpy's OpenBLAS (or MKL, or an OpenMP build) starts a pool of threads at
import that spin for about a tenth of a second of CPU before they sleep. The
package's own linear algebra is on matrices of 12 x 12 at most, and its
helper processes (result.csv's writer, the figure worker) do none, so the pool
only takes CPU from the master and the other processes. One thread also lets a
helper fork with a single thread. Standard library only: imported before
numpy is.
"""
import os

#: The environment variables that size the BLAS pool of the BLAS builds numpy ships with, each set to one thread.
ONE_THREAD = {"OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}


def one_thread_env() -> dict[str, str]:
    """This process's environment with ONE_THREAD, for a helper process that runs numpy.

    Returns
    -------
    dict
    """
    return {**os.environ, **ONE_THREAD}
