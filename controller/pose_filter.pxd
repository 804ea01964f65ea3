# C types for the compiled build of pose_filter.py (Cython's augmenting .pxd; see fmus/packaging/compile.py).
cimport cython
from libc cimport math

from ..plant.dynamics cimport vec6
from ..plant.kinematics cimport euler_rate_map, matvec, rotation, vec3


@cython.locals(cf=double, sf=double, ct=double, st=double, position=vec3, angles=vec3)
cpdef vec6 pose_rate(vec6 eta, vec6 nu)


@cython.locals(r0=vec6, r1=vec6)
cpdef vec6 predicted(vec6 eta_hat, vec6 nu0, vec6 nu1, double h)


cdef vec6 _advanced(vec6 eta, vec6 rate, double h)


cpdef vec6 corrected(vec6 eta_predicted, vec6 eta, vec6 a)
