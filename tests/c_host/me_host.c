/*
 * The C host of fmu_host.c running an FMI 2.0 FMU's Model Exchange interface with an RK4 of its own
 * (see QAUV_HOST_ME there): a host with no Python that integrates the plant itself.
 */
#define QAUV_HOST_ME
#include "fmu_host.c"
