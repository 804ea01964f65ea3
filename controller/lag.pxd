# C types for the compiled build of lag.py (Cython's augmenting .pxd; see fmus/packaging/compile.py).
from ..plant.thrusters cimport vec4


cpdef vec4 command(vec4 thrust, vec4 F_law, double g_lag)


cpdef vec4 predicted_thrust(vec4 thrust, vec4 applied_command, double decay)
