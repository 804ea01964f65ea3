# C types for the compiled build of path_offset.py (Cython's augmenting .pxd; see fmus/packaging/compile.py).
cimport cython
from libc cimport math

from ..plant.thrusters cimport vec4


@cython.locals(speed=double, c=double, s=double, scale=double)
cpdef vec4 offset_reference(double x_d, double y_d, double x_d_dot, double y_d_dot, double d, double turn_rate)


@cython.locals(speed=double, excess=double)
cpdef double offset_rate(double d, double dx, double dy, double x_d_dot, double y_d_dot, double turn_rate,
                         double hand_lag, bint saturated, double T_o4)
