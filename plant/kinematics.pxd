# C types for the compiled build of kinematics.py (Cython's augmenting .pxd; see fmus/packaging/compile.py).
from libc cimport math

ctypedef (double, double, double) vec3
ctypedef (vec3, vec3, vec3) mat3

cpdef mat3 rotation(double cf, double sf, double ct, double st, double cp, double sp)
cpdef mat3 euler_rate_map(double cf, double sf, double ct, double tt)
cpdef vec3 matvec(mat3 a, vec3 x)
cpdef vec3 matTvec(mat3 a, vec3 x)
cpdef double wrap(double angle)
