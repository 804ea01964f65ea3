# C types for the compiled build of observer.py (Cython's augmenting .pxd; see fmus/packaging/compile.py).
cimport cython

from ..plant.dynamics cimport Vehicle, vec6
from ..plant.kinematics cimport mat3, matvec, vec3


cpdef tuple initial_estimate(vec6 nu)


@cython.locals(L_nu=double, L_c=double, L_d=double, m1=double, m2=double, m3=double, m4=double, m6=double,
               d1=double, d2=double, d3=double, u=double, v=double, w=double, p=double, r=double,
               e1=double, e2=double, e3=double, e4=double, e6=double, cN=double, cE=double, cD=double)
cpdef tuple estimate_rate(Vehicle vehicle, mat3 J, vec6 forces, vec6 tau, vec6 nu, tuple estimate, vec3 gains)


cpdef vec6 compensated_forces(vec6 forces, tuple estimate)
