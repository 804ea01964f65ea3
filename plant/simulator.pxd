# C types for the compiled build of simulator.py (Cython's augmenting .pxd; see fmus/packaging/compile.py).
cimport cython
from libc cimport math

from .dynamics cimport Vehicle
from . cimport dynamics
from . cimport integrator
from .thrusters cimport saturate, vec4


cdef class PlantSimulator:
    cdef public Vehicle vehicle
    cdef public int n_substeps
    cdef public double T_thruster
    cdef public tuple state, F_applied

    @cython.locals(v=Vehicle, F=vec4, T=double, x=double[16], i=int, new_state=tuple)
    cpdef step(self, F_command, double h, double time=*, current=*)

    @cython.locals(n=int, x=double[16], u=double[7], dx=double[16], i=int)
    cpdef tuple rate(self, double time, tuple state, F_command, current=*)

    cpdef double _lag_time_constant(self, double h, double time) except? -1


@cython.locals(s=double)
cpdef _check_state(tuple state, time=*)


@cython.locals(v=Vehicle, F=vec4, T=double, n=int, i=int)
cdef int write_rate(PlantSimulator sim, double time, double *states, double *inputs, double *dx) except -1


@cython.locals(state=tuple, F=tuple, i=int)
cdef int write_step(PlantSimulator sim, double time, double h, double *inputs, double *outputs,
                    long long *integer_inputs, long long *integer_outputs) except -1


cdef object _moving(double north, double east, double down)
