# C types for the compiled build of current.py (Cython's augmenting .pxd; see fmus/packaging/compile.py).
cimport cython
from libc cimport math


cpdef double normal(object g) except? -1.0


@cython.locals(x2pi=double, g2rad=double, draws=list)
cpdef list normals(object g, Py_ssize_t n)


@cython.locals(decay=double)
cpdef double gauss_markov_step(double x, double mean, double std, double tau, double h, double eps) except? -1.0


cdef class GaussMarkovCurrent:
    cdef public object params, random
    cdef public double speed, direction


@cython.locals(north=double, east=double, down=double)
cdef int write_step(GaussMarkovCurrent current, double t, double h, double *inputs, double *outputs,
                    long long *integer_inputs, long long *integer_outputs) except -1
