# C types for the compiled build of law.py (Cython's augmenting .pxd; see fmus/packaging/compile.py).
cimport cython
from libc cimport math

from ..plant.dynamics cimport Vehicle, vec6
from ..plant.kinematics cimport mat3, matTvec, vec3
from ..plant.thrusters cimport dot4, mat4, vec4


@cython.locals(e1=double, e2=double, e3=double, a1=double, a2=double, a3=double)
cpdef (vec3, vec3) hand_position_error(mat3 J, vec3 position_error, vec3 eta1_d_dot, double v, double q,
                                       double sg, double delta)


@cython.locals(k1=double, k2=double, k3=double)
cpdef vec3 virtual_control(vec3 z1, vec3 drift, vec3 K1, bint use_arctan, double sg, double delta)


@cython.locals(row=vec3)
cpdef double roll_rate_demand(double phi, mat3 J2, double q, double r, double k_phi)


@cython.locals(m1=double, m3=double, m4=double, m6=double, surge=double, yaw=double, heave=double, roll=double)
cpdef vec4 decoupled_forces(Vehicle vehicle, vec6 n, double phi, vec3 z1, vec3 z2, double p_e, vec4 rates_f,
                            vec3 K2, double k_p, double sg, double delta)


@cython.locals(t1=vec4, t2=vec4, t3=vec4, t4=vec4)
cpdef vec4 thrust_command(mat4 T, vec4 Fbar, vec4 Ks, vec4 xi)


@cython.locals(row1=vec4, row2=vec4, row3=vec4, row4=vec4, zB_dF=double)
cpdef double antiwindup_coupling(vec4 dF, vec4 z_xi, mat4 B_xi)
