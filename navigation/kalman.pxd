# C types for the compiled build of kalman.py (Cython's augmenting .pxd; see fmus/packaging/compile.py).
cimport cython


@cython.locals(i=Py_ssize_t, j=Py_ssize_t, row=list)
cdef void _flat(list a, Py_ssize_t n, Py_ssize_t m, double *out) except *


@cython.locals(i=Py_ssize_t, j=Py_ssize_t, k=Py_ssize_t, s=double)
cdef void _times(double *a, double *b, double *out, Py_ssize_t n, Py_ssize_t m, Py_ssize_t p, bint transposed) noexcept


@cython.locals(n=Py_ssize_t, m=Py_ssize_t, i=Py_ssize_t, k=Py_ssize_t, s=double, nis=double,
               nu=list, S=list, Pf=double[9], Hf=double[9], HP=double[9], HPHt=double[9])
cpdef tuple innovation(list x, list P, list H, list R, list z, residual=*)


@cython.locals(n=Py_ssize_t, m=Py_ssize_t, i=Py_ssize_t, j=Py_ssize_t, k=Py_ssize_t, s=double, updated=list,
               Pf=double[9], Hf=double[9], Rf=double[9], Sf=double[9], PHt=double[9], K=double[9], A=double[9],
               AP=double[9], KR=double[9], APAt=double[9], KRKt=double[9])
cpdef tuple update(list x, list P, list H, list R, list nu, list S_inv)


@cython.locals(a=double, b=double, d=double, b_new=double)
cpdef list predict_integrator(list P, double c, double q_value, double q_bias)


@cython.locals(a=double, b=double, d=double, nu=double, S=double, k0=double, k1=double)
cpdef tuple update_value(list x, list P, double z, double R, residual=*)
