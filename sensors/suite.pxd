# C types for the compiled build of suite.py (Cython's augmenting .pxd; see fmus/packaging/compile.py).
cimport cython
from libc cimport math

from ..ocean.current cimport gauss_markov_step, normal, normals
from ..plant.kinematics cimport mat3, rotation, wrap

cdef Py_ssize_t GYRO, ACCEL, AHRS, DVL, DEPTH, USBL, USBL_TIME, USBL_STD, DVL_STD, GYRO_BIAS
cdef Py_ssize_t IMU_NEW, AHRS_NEW, DVL_NEW, DVL_VALID, DEPTH_NEW, USBL_NEW, USBL_VALID


cdef (double, double, double, double, double, double) _trig(double phi, double theta, double psi)


cpdef double bias_step(double bias, double walk, double tau, double T, double eps) except? -1.0


cdef class _Clock:
    cdef public double period, start
    cdef public long k

    cpdef bint due(self, double t, double step)


cdef class SensorSuite:
    cdef public object params, clocks, random, heading_error, pending
    cdef public double step, imu_period
    cdef public bint moved
    cdef public _Clock imu_clock, ahrs_clock, dvl_clock, depth_clock, usbl_clock
    cdef double gyro_walk, gyro_tau, gyro_noise, accel_walk, accel_tau, accel_noise, gravity
    cdef double values[22]
    cdef bint flags[7]
    cdef double gyro_bias[3]
    cdef double accel_bias[3]
    cdef double velocity_ned[3]

    cpdef check_step(self, double h)

    @cython.locals(step=double, i=Py_ssize_t, cf=double, sf=double, ct=double, st=double, cp=double, sp=double)
    cpdef take(self, double t, tuple state)

    @cython.locals(T=double, eps=list, i=Py_ssize_t, u=double, vv=double, w=double, ned=double[3], previous=cython.p_double,
                   a=double[3], body=double)
    cpdef _imu(self, tuple state, mat3 J)


@cython.locals(i=Py_ssize_t)
cdef int write_step(SensorSuite suite, double t, double h, double *inputs, double *outputs, long long *integer_inputs,
                    long long *integer_outputs) except -1
