# C types for the compiled build of tracker.py (Cython's augmenting .pxd; see fmus/compile.py).
cimport cython
from libc cimport math

from ..plant.dynamics cimport Vehicle, n, vec6
from ..plant.kinematics cimport euler_rate_map, mat3, rotation, vec3
from ..plant.thrusters cimport saturate
from . cimport law
from .law cimport vec4


cdef class Tracker:
    cdef public object gains, trajectory, previous, psi_ref
    cdef public Vehicle vehicle
    cdef public tuple filters, xi
    cdef object _h
    cdef double _sg, _delta, _k_phi, _k_p, _sigma
    cdef tuple _K1, _K2, _Ks, _K_xi, _kappa, _B_xi, _filter_gain, _xi_decay
    cdef bint _arctan, _filters_on, _antiwindup, _backward

    @cython.locals(x=double, y_=double, z=double, phi=double, theta=double, psi=double, u=double, v=double,
                   w=double, p=double, q=double, r=double, sg=double, delta=double,
                   xd=double, yd=double, zd=double, xd_dot=double, yd_dot=double, zd_dot=double,
                   cf=double, sf=double, ct=double, st=double, J=mat3, z1=vec3, drift=vec3,
                   u_d=double, r_d=double, w_d=double, p_d=double, virtual=vec4, filters=vec4, rates=vec4, used=vec4,
                   z2=vec3, p_e=double, Fbar=vec4, F_c=vec4, F=vec4, dF=vec4, c=double, psi_ref=double)
    cpdef sample(self, double t, y, reference=*)

    @cython.locals(a1=double, a2=double, a3=double, a4=double, h=double, f=vec4,
                   ku=double, kr=double, kw=double, kp=double)
    cpdef (vec4, vec4) _filter(self, vec4 virtual)

    @cython.locals(v=vec4, f=vec4, a=vec4)
    cpdef advance(self, sample, double h)

    @cython.locals(sigma=double, xi_sq=double, inside_sq=double, scale=double, on=vec4, outward=double)
    cpdef tuple _xi_step(self, vec4 dF, double c, double h)


cpdef double _dot(vec4 a, vec4 b)


@cython.locals(v=double, d=double, a=double, e=double)
cpdef tuple _relaxed(x, target_rate, rates, decay)


cpdef double _unwrapped_heading(double x_dot, double y_dot, previous)
