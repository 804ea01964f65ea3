/*
 * The C host of fmu_host.c running an FMU's Model Exchange interface with an RK4 of its own (see
 * QAUV_HOST_ME there; FMI 3.0 with QAUV_HOST_FMI3 defined): a host with no Python that integrates the
 * plant itself.
 */
#define QAUV_HOST_ME
#include "fmu_host.c"
