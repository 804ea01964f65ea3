# C types for the compiled build of dynamics.py (Cython's augmenting .pxd; see fmus/compile.py).
cimport cython
from libc cimport math

from .kinematics cimport euler_rate_map, rotation, vec3

ctypedef (double, double, double, double, double, double) vec6


cdef class Vehicle:
    cdef public object params
    cdef public tuple masses, dampings, B, T
    cdef public double BGzW, beta, F_min, F_max


@cython.locals(u=double, v=double, w=double, p=double, q=double, r=double)
cpdef vec6 n(Vehicle vehicle, double phi, double theta, nu)


@cython.locals(m1=double, m2=double, m3=double, m4=double, m5=double, m6=double,
               d1=double, d2=double, d3=double, d4=double, d5=double, d6=double, g=double)
cdef vec6 _n(Vehicle vehicle, double cf, double sf, double ct, double st,
             double u, double v, double w, double p, double q, double r)


@cython.locals(f1=double, f2=double, f3=double, f4=double, b1=double, b2=double, b3=double, b4=double)
cpdef tuple generalized_force(Vehicle vehicle, F)


@cython.locals(phi=double, theta=double, psi=double, u=double, v=double, w=double, p=double, q=double, r=double,
               t1=double, t2=double, t3=double, t4=double, t5=double, t6=double,
               m1=double, m2=double, m3=double, m4=double, m5=double, m6=double,
               row1=vec3, row2=vec3, row3=vec3, c_north=double, c_east=double, c_down=double,
               uc=double, vc=double, wc=double)
cpdef tuple state_derivative(Vehicle vehicle, x, tau, current=*)
