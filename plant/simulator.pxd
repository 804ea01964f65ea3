# C types for the compiled build of simulator.py (Cython's augmenting .pxd; see fmus/compile.py).
from libc cimport math

from .dynamics cimport Vehicle, generalized_force, state_derivative
from .integrator cimport rk4
from .thrusters cimport saturate


cdef class PlantSimulator:
    cdef public Vehicle vehicle
    cdef public int n_substeps
    cdef public double T_thruster
    cdef public tuple state, F_applied

