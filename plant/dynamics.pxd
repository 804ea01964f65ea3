# C types for the compiled build of dynamics.py (Cython's augmenting .pxd; see fmus/packaging/compile.py).
cimport cython
from libc cimport math

from .kinematics cimport euler_rate_map, mat3, matTvec, rotation, vec3
from .thrusters cimport dot4, lag_rate, mat4, vec4

ctypedef (double, double, double, double, double, double) vec6


cdef class Vehicle:
    cdef public object params
    cdef public vec6 masses, dampings
    cdef public (vec4, vec4, vec4, vec4, vec4, vec4) B
    cdef public mat4 T
    cdef public double BGzW, beta, F_min, F_max


@cython.locals(u=double, v=double, w=double, p=double, q=double, r=double)
cpdef vec6 n(Vehicle vehicle, double phi, double theta, vec6 nu)


@cython.locals(m1=double, m2=double, m3=double, m4=double, m5=double, m6=double,
               d1=double, d2=double, d3=double, d4=double, d5=double, d6=double, g=double)
cdef vec6 _n(Vehicle vehicle, double cf, double sf, double ct, double st,
             double u, double v, double w, double p, double q, double r)


@cython.locals(u=double, v=double, w=double, p=double, q=double, r=double, uc=double, vc=double, wc=double,
               n1=double, n2=double, n3=double, n4=double, n5=double, n6=double, m1=double, m2=double, m3=double)
cpdef vec6 n_current(Vehicle vehicle, double phi, double theta, mat3 J, vec6 nu, vec3 current)


@cython.locals(row1=vec4, row2=vec4, row3=vec4, row4=vec4, row5=vec4, row6=vec4)
cpdef vec6 generalized_force(Vehicle vehicle, vec4 F)


@cython.locals(state=double[12], dx=double[12], i=int)
cpdef tuple state_derivative(Vehicle vehicle, x, vec6 tau, current=*)


@cython.locals(phi=double, theta=double, psi=double, u=double, v=double, w=double, p=double, q=double, r=double,
               cf=double, sf=double, ct=double, st=double, cp=double, sp=double,
               a11=double, a12=double, a13=double, a21=double, a22=double, a23=double,
               a31=double, a32=double, a33=double, b12=double, b13=double, b22=double, b23=double,
               b32=double, b33=double, n1=double, n2=double, n3=double, n4=double, n5=double, n6=double,
               t1=double, t2=double, t3=double, t4=double, t5=double, t6=double,
               m1=double, m2=double, m3=double, m4=double, m5=double, m6=double,
               row1=vec3, row2=vec3, row3=vec3, c_north=double, c_east=double, c_down=double,
               uc=double, vc=double, wc=double)
cdef void write_state_derivative(Vehicle vehicle, double *x, vec6 tau, object current, double *dx) except *


@cython.locals(state=double[16], dx=double[16], i=int)
cpdef tuple lagged_state_derivative(Vehicle vehicle, x, vec4 F_target, double T, current=*)


cdef void write_derivative(Vehicle vehicle, double *x, vec4 F, double T, object current, double *dx) except *
