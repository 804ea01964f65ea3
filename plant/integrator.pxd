# C types for the compiled build of integrator.py (Cython's augmenting .pxd; see fmus/compile.py).
cimport cython

@cython.locals(dt=double, half=double, sixth=double, xi=double, k=double, a=double, b=double, c=double, d=double)
cpdef tuple rk4(f, x, double h, int n_substeps=*)
