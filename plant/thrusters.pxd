# C types for the compiled build of thrusters.py (Cython's augmenting .pxd; see fmus/compile.py).
cimport cython

@cython.locals(f=double)
cpdef tuple saturate(F, double F_min, double F_max)
