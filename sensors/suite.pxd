# C types for the compiled build of suite.py (Cython's augmenting .pxd; see fmus/packaging/compile.py).
cimport cython
from libc cimport math

from ..ocean.current cimport gauss_markov_step, normal, normals


cpdef double bias_step(double bias, double walk, double tau, double T, double eps) except? -1.0


cdef class _Clock:
    cdef public double period, start
    cdef public long k

    cpdef bint due(self, double t, double step)


cdef class SensorSuite:
    cdef public object params, step, imu_period, clocks, random, gyro_bias, accel_bias, heading_error, values
    cdef public object flags, pending, velocity_ned, schedule

    @cython.locals(T=double, white=double, eps=list, walk=double, tau=double, noise=double, i=Py_ssize_t,
                   u=double, vv=double, w=double, ned=tuple, a=list, body=double)
    cpdef _imu(self, tuple state, J)
