# C types for the compiled build of filter.py (Cython's augmenting .pxd; see fmus/packaging/compile.py).
cimport cython
from libc cimport math

from ..plant.kinematics cimport mat3, rotation
from . cimport kalman

cdef Py_ssize_t GYRO, ACCEL, AHRS, DVL, DEPTH, USBL, USBL_TIME, USBL_STD, DVL_STD
cdef Py_ssize_t IMU_NEW, AHRS_NEW, DVL_NEW, DVL_VALID, DEPTH_NEW, USBL_NEW, USBL_VALID
cdef Py_ssize_t AHRS_GATE, DVL_GATE, DEPTH_GATE, USBL_GATE
cdef Py_ssize_t ESTIMATE, DEVIATIONS, COVARIANCE, HEADING_VARIANCE, NIS, BIASES, N_OUTPUTS
cdef Py_ssize_t ENTRY_T, ENTRY_DP, ENTRY_Q, ENTRY_HAS_DEPTH, ENTRY_DEPTH, ENTRY_X, ENTRY_P, ENTRY_SIZE

cdef class NavigationFilter:
    cdef public object params
    cdef public bint started
    cdef public double t, _last_dt
    cdef public double tilt_x[4]
    cdef public double tilt_P[8]
    cdef public double heading_x[3]
    cdef public double heading_P[9]
    cdef public double velocity_x[6]
    cdef public double velocity_P[12]
    cdef public double position_x[3]
    cdef public double position_P[9]
    cdef public double rates[3]
    cdef public double nis_values[4]
    cdef public long long rejected_counts[4]
    cdef public long long refused_in_a_row, position_resets
    cdef public double[::1] ring
    cdef public Py_ssize_t ring_capacity, ring_start, ring_count
    cdef double gyro_var, gyro_walk_var, accel_var, accel_walk_var, heading_error_var, heading_error_tau
    cdef double tilt_var, heading_var, depth_var, gravity, velocity_error_time, attitude_error_time
    cdef double gate_1, gate_3, history_time, fix_reset_after

    @cython.locals(ahrs=bint, rp=double, b0=double, heading=double, e0=double, dvl=bint, var_v=double, a0=double,
                   s2=double, zero=double[9])
    cdef void _initialise(self, double t, double *m, long long *new) except *

    @cython.locals(values=double[19], flags=cython.longlong[7], i=Py_ssize_t)
    cpdef step_slots(self, double t, m, new, dt=*)

    @cython.locals(dp=double[3], Q=double[9])
    cdef void _step(self, double t, double *m, long long *new, double dt) except *
    cdef void _rates(self, double *m) noexcept

    @cython.locals(phi=double, theta=double, cf=double, sf=double, ct=double, tt=double, wp=double, wq=double,
                   wr=double, rate_roll=double, rate_pitch=double, rate_heading=double, gyro=double, walk=double,
                   a=double, k=double, c=double, P=cython.p_double, p00=double, p01=double, p02=double,
                   p11=double, p12=double, p22=double, b01=double, b02=double, q_e=double)
    cdef void _predict_attitude(self, double dt) except *

    @cython.locals(phi=double, theta=double, g=double, gravity=double[3], u=double, v=double, w=double,
                   wp=double, wq=double, wr=double, coriolis=double[3], tilt=double[3], walk=double, accel=double,
                   q=double, i=Py_ssize_t)
    cdef void _predict_velocity(self, double dt, double *m) noexcept

    @cython.locals(phi=double, theta=double, psi=double, J=mat3, J1=double[9], vel=double[3], var=double[3],
                   i=Py_ssize_t, j=Py_ssize_t, k=Py_ssize_t, s=double, north=double, east=double, s_psi=double,
                   down=double, cross=double, turn=double[9], scale=double, turning=double)
    cdef void _predict_position(self, double dt, double *dp, double *Q) except *

    cdef bint _gated(self, Py_ssize_t sensor, double nis, Py_ssize_t n) noexcept

    @cython.locals(tilt_x=double[4], tilt_P=double[8], nis=double, H=double[9], R=double[9], z=double[3],
                   nu=double[3], S_inv=double[9])
    cdef void _ahrs(self, double *m) except *

    @cython.locals(R=double, velocity_x=double[6], velocity_P=double[12], nis=double, i=Py_ssize_t)
    cdef void _dvl(self, double *m) except *

    cdef bint _locked_out(self) noexcept

    @cython.locals(H=double[9], R=double[9], zs=double[3], nu=double[3], S_inv=double[9], nis=double)
    cdef void _depth(self, double *x, double *P, double z, bint live) except *

    cdef void _clear_history(self, Py_ssize_t capacity) except *
    cdef Py_ssize_t _entry(self, Py_ssize_t k) noexcept

    @cython.locals(i=Py_ssize_t)
    cdef void _load(self, Py_ssize_t e, Py_ssize_t field, double *target, Py_ssize_t n) noexcept

    @cython.locals(i=Py_ssize_t)
    cdef void _store(self, Py_ssize_t e, Py_ssize_t field, double *source, Py_ssize_t n) noexcept

    @cython.locals(e=Py_ssize_t)
    cdef void _remember(self, double t, double *dp, double *Q, bint has_depth, double depth) except *

    @cython.locals(old=double[::1], start=Py_ssize_t, count=Py_ssize_t, capacity=Py_ssize_t, k=Py_ssize_t,
                   e=Py_ssize_t, i=Py_ssize_t)
    cdef void _grow(self) except *

    @cython.locals(t_ping=double, index=Py_ssize_t, k=Py_ssize_t, e=Py_ssize_t, x=double[3], P=double[9], r=double,
                   R=double[9], H=double[9], z=double[3], nu=double[3], S_inv=double[9], nis=double, dp=double[3],
                   Q=double[9])
    cdef void _fix(self, double *m) except *

    @cython.locals(x=cython.p_double, P=cython.p_double, white=double, d=Py_ssize_t, c=Py_ssize_t, b=Py_ssize_t,
                   i=Py_ssize_t)
    cdef void _write_outputs(self, double *out) except *

    @cython.locals(out=double[41])
    cpdef tuple outputs(self)
    cpdef tuple counts(self)


@cython.locals(i=Py_ssize_t)
cdef void _move(double *x, double *P, double *dp, double *Q) noexcept


@cython.locals(i=Py_ssize_t)
cdef int write_step(NavigationFilter nav, double t, double h, double *inputs, double *outputs,
                    long long *integer_inputs, long long *integer_outputs) except -1
