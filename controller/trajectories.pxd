# C types for the compiled build of trajectories.py (Cython's augmenting .pxd; see fmus/packaging/compile.py).
cimport cython
from libc cimport math

from ..plant.dynamics cimport vec6


cdef class Trajectory:
    cpdef vec6 at(self, double t)


cdef class Helix(Trajectory):
    cdef readonly double radius, omega, z_rate, x0, y0, z0

    @cython.locals(radius=double, omega=double, c=double, s=double)
    cpdef vec6 at(self, double t)


cdef class Line(Trajectory):
    cdef readonly double vx, vy, z_rate, x0, y0, z0

    cpdef vec6 at(self, double t)
