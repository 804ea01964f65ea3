# C types for the compiled build of tracker.py (Cython's augmenting .pxd; see fmus/packaging/compile.py).
cimport cython
from libc cimport math

from ..plant.dynamics cimport Vehicle, generalized_force, n, n_current, vec6
from ..plant.kinematics cimport euler_rate_map, mat3, rotation, vec3
from ..plant.thrusters cimport dot4, mat4, saturate, vec4
from . cimport lag, law, observer, path_offset, pose_filter
from .trajectories cimport Trajectory

cdef vec4 _ZERO4
cdef double _ON_SPHERE
cdef tuple _NO_ESTIMATE


@cython.final
cdef class Sample:
    cdef readonly tuple outputs
    cdef readonly vec4 virtual, filters, dF, thrust, command
    cdef readonly double c, sway, offset_rate
    cdef readonly tuple estimate, estimate_rate, pose


@cython.final
cdef class Tracker:
    cdef public object gains, previous, psi_ref, sway
    cdef public Trajectory trajectory
    cdef public Vehicle vehicle
    cdef public tuple filters, estimate, thrust, pose
    cdef public vec4 xi
    cdef public double offset
    cdef double _h
    cdef double _sg, _delta, _k_phi, _k_p, _sigma, _T_lag, _g_lag, _lag_decay, _T_v, _sway_gain, _T_v_sat
    cdef double _sway_gain_sat, _T_offset
    cdef vec3 _K1, _K2
    cdef vec4 _Ks, _K_xi, _kappa, _filter_gain, _xi_decay
    cdef mat4 _B_xi
    cdef bint _arctan, _filters_on, _antiwindup, _backward, _observer
    cdef vec3 _L
    cdef vec6 _L_eta, _pose_gain

    @cython.locals(x=double, y_=double, z=double, phi=double, theta=double, psi=double, u=double, v=double,
                   w=double, p=double, q=double, r=double, sg=double, delta=double, vehicle=Vehicle,
                   xd=double, yd=double, zd=double, xd_dot=double, yd_dot=double, zd_dot=double,
                   cf=double, sf=double, ct=double, st=double, J=mat3, z1=vec3, drift=vec3,
                   u_d=double, r_d=double, w_d=double, p_d=double, virtual=vec4, filters=vec4, rates=vec4, used=vec4,
                   z2=vec3, p_e=double, Fbar=vec4, xi=vec4, F_c=vec4, F=vec4, dF=vec4, c=double, psi_ref=double,
                   nu=vec6, forces=vec6, model=vec6, estimate=tuple, rate=tuple, thrust=vec4, command=vec4, v_drift=double,
                   pose=tuple, xl=double, yl=double, xl_dot=double, yl_dot=double, turn=double,
                   offset_rate=double, estimates=tuple)
    cpdef Sample sample(self, double t, y, reference=*)

    @cython.locals(a1=double, a2=double, a3=double, a4=double, h=double, f=vec4,
                   ku=double, kr=double, kw=double, kp=double)
    cdef (vec4, vec4) _filter(self, vec4 virtual)

    @cython.locals(eta=vec6, previous=tuple, p=tuple, h=double)
    cdef tuple _pose(self, y)

    @cython.locals(v=vec4, f=vec4, a=vec4)
    cpdef advance(self, Sample sample, double h)

    cdef _set_step(self, double h)

    @cython.locals(xi=vec4, K=vec4, sigma=double, xi_sq=double, g=double, rates=vec4, inside=vec4, inside_sq=double,
                   scale=double, on=vec4, outward=double)
    cdef vec4 _xi_step(self, vec4 dF, double c, double h)


@cython.locals(sample=Sample, values=tuple, i=Py_ssize_t)
cdef int write_step(Tracker tracker, double t, double h, double *inputs, double *outputs, long long *integer_inputs,
                    long long *integer_outputs) except -1


cdef tuple _euler_step(tuple x, tuple rate, double h)


cdef bint _is_zero(vec4 a) noexcept


cdef vec4 _decays(vec4 rates, double h) noexcept


cdef vec4 _relaxed(vec4 x, vec4 target_rate, vec4 rates, vec4 decay)


cdef double _relax(double x, double d, double a, double e) except? -1


cpdef double _unwrapped_heading(double x_dot, double y_dot, previous)
