# C types for the compiled build of thrusters.py (Cython's augmenting .pxd; see fmus/packaging/compile.py).
cimport cython

ctypedef (double, double, double, double) vec4
ctypedef (vec4, vec4, vec4, vec4) mat4


cpdef double lag_rate(double F_target, double F, double T)


@cython.locals(f1=double, f2=double, f3=double, f4=double)
cpdef vec4 saturate(vec4 F, double F_min, double F_max)


cdef double _clipped(double f, double F_min, double F_max) noexcept


cpdef double dot4(vec4 a, vec4 b)
