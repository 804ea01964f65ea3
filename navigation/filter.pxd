# C types for the compiled build of filter.py (Cython's augmenting .pxd; see fmus/packaging/compile.py).
cimport cython
from libc cimport math

from ..plant.kinematics cimport mat3, rotation
from .kalman cimport predict_integrator

cdef Py_ssize_t GYRO, ACCEL, AHRS, DVL, DEPTH, USBL, USBL_TIME, USBL_STD, DVL_STD
cdef Py_ssize_t IMU_NEW, AHRS_NEW, DVL_NEW, DVL_VALID, DEPTH_NEW, USBL_NEW, USBL_VALID

cdef class NavigationFilter:
    cdef public object params, t, nis, rejected, history, roll, pitch, heading, velocity, position, rates
    cdef public object refused_in_a_row, position_resets, _last_dt

    cpdef step_slots(self, double t, tuple m, new, dt=*)
    cpdef tuple outputs(self)
    cpdef tuple counts(self)

    @cython.locals(phi=double, theta=double, cf=double, sf=double, ct=double, tt=double, wp=double, wq=double,
                   wr=double, rate_roll=double, rate_pitch=double, rate_heading=double, gyro=double, walk=double,
                   a=double, k=double, c=double, p00=double, p01=double, p02=double, p11=double, p12=double,
                   p22=double, b01=double, b02=double, q_e=double)
    cpdef _predict_attitude(self, double dt)

    @cython.locals(phi=double, theta=double, g=double, u=double, v=double, w=double, wp=double, wq=double,
                   wr=double, accel=double, q=double, i=Py_ssize_t)
    cpdef _predict_velocity(self, double dt, tuple m)

    @cython.locals(J=mat3, J1=double[9], vel=double[3], var=double[3], i=Py_ssize_t, j=Py_ssize_t, k=Py_ssize_t,
                   s=double, north=double, east=double, s_psi=double, down=double, cross=double, turn=double[9],
                   scale=double, turning=double, row=list, Q=list, dp=list)
    cpdef tuple _predict_position(self, double dt)


@cython.locals(values=tuple, counts=tuple, i=Py_ssize_t)
cdef int write_step(NavigationFilter nav, double t, double h, double *inputs, double *outputs,
                    long long *integer_inputs, long long *integer_outputs) except -1
