# C types for the compiled build of suite.py (Cython's augmenting .pxd; see fmus/packaging/compile.py).
cimport cython


cpdef double bias_step(double bias, double walk, double tau, double T, double eps) except? -1.0


cdef class _Clock:
    cdef public double period, start
    cdef public long k

    cpdef bint due(self, double t, double step)


@cython.locals(x2pi=double, g2rad=double)
cpdef double _normal(object g) except? -1.0
