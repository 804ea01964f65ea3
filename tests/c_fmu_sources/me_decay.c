/* Exponential decay as an FMI 2.0 Model Exchange FMU without event indicators, for the master's fixed-step solver
 * in its C loop (tests/cosim/test_model_exchange.py).
 *
 * State x: x' = -a x, x(0) = 1 (RK4 multiplies x by 1 + z + z^2/2 + z^3/6 + z^4/24, z = -a dt, per step).
 * Time event at t_mark (none when t_mark < 0): x is halved, mark_time and mark_x record the time and x before.
 * fmi2CompletedIntegratorStep counts the solver's steps in `steps`, asks for a step event every `event_every`
 * steps (0: never) and to terminate at the `max_steps`-th (0: never); `events` counts fmi2EnterEventMode.
 * fmi2GetDerivatives fails from t = fail_at on. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"
#include "me_common.h"

enum { VR_X, VR_DER_X, VR_A, VR_T_MARK, VR_MARK_TIME, VR_MARK_X, VR_FAIL_AT, N_REALS,
       VR_EVERY = N_REALS, VR_MAX_STEPS, VR_STEPS, VR_EVENTS, N_VARIABLES };

typedef struct {
    double r[N_REALS];
    int i[N_VARIABLES - N_REALS];
    int marked;
    double time;
} Decay;

#define INTEGER(d, vr) ((d)->i[(vr) - N_REALS])

fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid, fmi2String resources,
                              const fmi2CallbackFunctions *functions, fmi2Boolean visible, fmi2Boolean logging)
{
    Decay *d;
    (void)name, (void)guid, (void)resources, (void)functions, (void)visible, (void)logging;
    if (type != fmi2ModelExchange || (d = calloc(1, sizeof *d)) == NULL) {
        return NULL;
    }
    d->r[VR_X] = 1.0;
    d->r[VR_A] = 1.0;
    d->r[VR_T_MARK] = -1.0;
    d->r[VR_FAIL_AT] = 1e300;
    return d;
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean tolDef, fmi2Real tol, fmi2Real t0, fmi2Boolean stopDef,
                               fmi2Real t1)
{
    (void)tolDef, (void)tol, (void)stopDef, (void)t1;
    ((Decay *)c)->time = t0;
    return fmi2OK;
}

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Real v[])
{
    Decay *d = (Decay *)c;
    d->r[VR_DER_X] = -d->r[VR_A] * d->r[VR_X];
    for (size_t k = 0; k < n; k++) {
        if (vr[k] >= N_REALS) {
            return fmi2Error;
        }
        v[k] = d->r[vr[k]];
    }
    return fmi2OK;
}
fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Real v[])
{
    for (size_t k = 0; k < n; k++) {
        if (vr[k] >= N_REALS) {
            return fmi2Error;
        }
        ((Decay *)c)->r[vr[k]] = v[k];
    }
    return fmi2OK;
}
fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Integer v[])
{
    for (size_t k = 0; k < n; k++) {
        if (vr[k] < N_REALS || vr[k] >= N_VARIABLES) {
            return fmi2Error;
        }
        v[k] = INTEGER((Decay *)c, vr[k]);
    }
    return fmi2OK;
}
fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer v[])
{
    for (size_t k = 0; k < n; k++) {
        if (vr[k] != VR_EVERY && vr[k] != VR_MAX_STEPS) {
            return fmi2Error;
        }
        INTEGER((Decay *)c, vr[k]) = v[k];
    }
    return fmi2OK;
}

fmi2Status fmi2EnterEventMode(fmi2Component c)
{
    INTEGER((Decay *)c, VR_EVENTS)++;
    return fmi2OK;
}

fmi2Status fmi2NewDiscreteStates(fmi2Component c, fmi2EventInfo *info)
{
    Decay *d = (Decay *)c;
    memset(info, 0, sizeof *info);
    if (!d->marked && d->r[VR_T_MARK] >= 0.0 && d->time >= d->r[VR_T_MARK]) {
        d->marked = 1;
        d->r[VR_MARK_TIME] = d->time;
        d->r[VR_MARK_X] = d->r[VR_X];
        d->r[VR_X] *= 0.5;
        info->valuesOfContinuousStatesChanged = fmi2True;
    }
    info->nextEventTimeDefined = !d->marked && d->r[VR_T_MARK] >= 0.0;
    info->nextEventTime = d->r[VR_T_MARK];
    return fmi2OK;
}

fmi2Status fmi2CompletedIntegratorStep(fmi2Component c, fmi2Boolean noSetPrior, fmi2Boolean *event,
                                       fmi2Boolean *terminate)
{
    Decay *d = (Decay *)c;
    int steps = ++INTEGER(d, VR_STEPS), every = INTEGER(d, VR_EVERY), most = INTEGER(d, VR_MAX_STEPS);
    (void)noSetPrior;
    *event = every > 0 && steps % every == 0;
    *terminate = most > 0 && steps >= most;
    return fmi2OK;
}
fmi2Status fmi2SetTime(fmi2Component c, fmi2Real t) { ((Decay *)c)->time = t; return fmi2OK; }
fmi2Status fmi2SetContinuousStates(fmi2Component c, const fmi2Real x[], size_t nx)
{
    if (nx != 1) {
        return fmi2Error;
    }
    ((Decay *)c)->r[VR_X] = x[0];
    return fmi2OK;
}
fmi2Status fmi2GetDerivatives(fmi2Component c, fmi2Real dx[], size_t nx)
{
    Decay *d = (Decay *)c;
    if (nx != 1 || d->time >= d->r[VR_FAIL_AT]) {
        return fmi2Error;
    }
    dx[0] = -d->r[VR_A] * d->r[VR_X];
    return fmi2OK;
}
fmi2Status fmi2GetEventIndicators(fmi2Component c, fmi2Real z[], size_t nz)
{
    (void)c, (void)z;
    return nz ? fmi2Error : fmi2OK;
}
fmi2Status fmi2GetContinuousStates(fmi2Component c, fmi2Real x[], size_t nx)
{
    if (nx != 1) {
        return fmi2Error;
    }
    x[0] = ((Decay *)c)->r[VR_X];
    return fmi2OK;
}
