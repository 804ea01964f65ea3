# C types for the compiled build of integrator.py (Cython's augmenting .pxd; see fmus/packaging/compile.py).
cimport cython

from . cimport dynamics
from .dynamics cimport Vehicle
from .thrusters cimport vec4


@cython.locals(size=int, dt=double, half=double, sixth=double, i=int,
               y=double[16], k1=double[16], k2=double[16], k3=double[16], k4=double[16])
cdef void rk4(Vehicle vehicle, double *x, vec4 F, double T, object current, double h, int n_substeps=*) except *
