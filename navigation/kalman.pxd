# C types for the compiled build of kalman.py (Cython's augmenting .pxd; see fmus/packaging/compile.py).
cimport cython

from ..plant.kinematics cimport wrap


@cython.locals(i=Py_ssize_t)
cdef void copy(double *source, double *target, Py_ssize_t n) noexcept


@cython.locals(a=double, b=double, c=double, d=double, e=double, f=double, g=double, h=double, i=double, A=double,
               B=double, C=double, det=double)
cdef void inverse(double *S, Py_ssize_t m, double *out) except *


@cython.locals(i=Py_ssize_t, j=Py_ssize_t, k=Py_ssize_t, s=double)
cdef void _times(double *a, double *b, double *out, Py_ssize_t n, Py_ssize_t m, Py_ssize_t p, bint transposed) noexcept


@cython.locals(i=Py_ssize_t, j=Py_ssize_t, k=Py_ssize_t, s=double, nis=double, HP=double[9], S=double[9])
cdef double innovation(double *x, double *P, double *H, double *R, double *z, Py_ssize_t n, Py_ssize_t m,
                       bint angular, double *nu, double *S_inv) except? -1.0


@cython.locals(i=Py_ssize_t, j=Py_ssize_t, k=Py_ssize_t, s=double, PHt=double[9], K=double[9], A=double[9],
               AP=double[9], KR=double[9], APAt=double[9], KRKt=double[9])
cdef void update(double *x, double *P, double *H, double *R, double *nu, double *S_inv, Py_ssize_t n,
                 Py_ssize_t m) noexcept


@cython.locals(o=Py_ssize_t, a=double, b=double, d=double, b_new=double)
cdef void predict_integrator(double *P, Py_ssize_t i, double c, double q_value, double q_bias) noexcept


@cython.locals(o=Py_ssize_t, p=Py_ssize_t, a=double, b=double, d=double, nu=double, S=double, k0=double, k1=double)
cdef double update_value(double *x, double *P, Py_ssize_t i, double z, double R, bint angular, double *x_out,
                         double *P_out) except? -1.0
