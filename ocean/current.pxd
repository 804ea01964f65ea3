# C types for the compiled build of current.py (Cython's augmenting .pxd; see fmus/packaging/compile.py).
cimport cython


@cython.locals(decay=double)
cpdef double gauss_markov_step(double x, double mean, double std, double tau, double h, double eps) except? -1.0
