/* A bouncing ball as an FMI 2.0 Model Exchange FMU, for the master's event handling (tests/cosim/test_model_exchange.py).
 *
 * States h (m) and v (m/s): h' = v, v' = -g. Event indicator h: at h = 0 falling, v = -e v (a state event).
 * Time event at t_mark: the outputs mark_time and mark_height record the time and h then. After max_bounces
 * bounces the FMU asks to terminate. Every bounce sets last_bounce to its time and counts in bounces. With
 * chatter = 1 the event iteration of the time event never converges (fmi2NewDiscreteStates always asks for
 * new discrete states). */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"
#include "me_common.h"

enum { VR_H, VR_V, VR_DER_H, VR_DER_V, VR_G, VR_E, VR_T_MARK, VR_LAST, VR_MARK_TIME, VR_MARK_HEIGHT, VR_MAX, VR_BOUNCES,
       VR_CHATTER, N_REALS = VR_MAX };

typedef struct {
    double r[N_REALS];
    int max_bounces, bounces, marked, chatter;
    double time;
} Ball;

fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid, fmi2String resources,
                              const fmi2CallbackFunctions *functions, fmi2Boolean visible, fmi2Boolean logging)
{
    Ball *b;
    (void)name, (void)guid, (void)resources, (void)functions, (void)visible, (void)logging;
    if (type != fmi2ModelExchange || (b = calloc(1, sizeof *b)) == NULL) {
        return NULL;
    }
    b->r[VR_H] = 1.0;
    b->r[VR_G] = 9.81;
    b->r[VR_E] = 0.5;
    b->r[VR_T_MARK] = 0.35;
    b->max_bounces = 1000;
    return b;
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean tolDef, fmi2Real tol, fmi2Real t0, fmi2Boolean stopDef,
                               fmi2Real t1)
{
    (void)tolDef, (void)tol, (void)stopDef, (void)t1;
    ((Ball *)c)->time = t0;
    return fmi2OK;
}

static void derivatives(Ball *b)
{
    b->r[VR_DER_H] = b->r[VR_V];
    b->r[VR_DER_V] = -b->r[VR_G];
}

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Real v[])
{
    Ball *b = (Ball *)c;
    derivatives(b);
    for (size_t i = 0; i < n; i++) {
        if (vr[i] >= N_REALS) {
            return fmi2Error;
        }
        v[i] = b->r[vr[i]];
    }
    return fmi2OK;
}
fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Real v[])
{
    for (size_t i = 0; i < n; i++) {
        if (vr[i] >= N_REALS) {
            return fmi2Error;
        }
        ((Ball *)c)->r[vr[i]] = v[i];
    }
    return fmi2OK;
}
fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Integer v[])
{
    for (size_t i = 0; i < n; i++) {
        if (vr[i] != VR_MAX && vr[i] != VR_BOUNCES && vr[i] != VR_CHATTER) {
            return fmi2Error;
        }
        v[i] = vr[i] == VR_MAX ? ((Ball *)c)->max_bounces
               : vr[i] == VR_BOUNCES ? ((Ball *)c)->bounces : ((Ball *)c)->chatter;
    }
    return fmi2OK;
}
fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer v[])
{
    for (size_t i = 0; i < n; i++) {
        if (vr[i] != VR_MAX && vr[i] != VR_CHATTER) {
            return fmi2Error;
        }
        *(vr[i] == VR_MAX ? &((Ball *)c)->max_bounces : &((Ball *)c)->chatter) = v[i];
    }
    return fmi2OK;
}

fmi2Status fmi2EnterEventMode(fmi2Component c) { (void)c; return fmi2OK; }

fmi2Status fmi2NewDiscreteStates(fmi2Component c, fmi2EventInfo *info)
{
    Ball *b = (Ball *)c;
    memset(info, 0, sizeof *info);
    if (!b->marked && b->time >= b->r[VR_T_MARK]) {
        b->marked = 1;
        b->r[VR_MARK_TIME] = b->time;
        b->r[VR_MARK_HEIGHT] = b->r[VR_H];
    }
    if (b->r[VR_H] <= 0.0 && b->r[VR_V] < 0.0) {
        b->r[VR_H] = 0.0;
        b->r[VR_V] = -b->r[VR_E] * b->r[VR_V];
        b->r[VR_LAST] = b->time;
        b->bounces++;
        info->valuesOfContinuousStatesChanged = fmi2True;
        info->terminateSimulation = b->bounces >= b->max_bounces;
    }
    info->newDiscreteStatesNeeded = b->chatter && b->marked;
    info->nextEventTimeDefined = !b->marked;
    info->nextEventTime = b->r[VR_T_MARK];
    return fmi2OK;
}

fmi2Status fmi2CompletedIntegratorStep(fmi2Component c, fmi2Boolean noSetPrior, fmi2Boolean *event,
                                       fmi2Boolean *terminate)
{
    (void)c, (void)noSetPrior;
    *event = fmi2False;
    *terminate = fmi2False;
    return fmi2OK;
}
fmi2Status fmi2SetTime(fmi2Component c, fmi2Real t) { ((Ball *)c)->time = t; return fmi2OK; }
fmi2Status fmi2SetContinuousStates(fmi2Component c, const fmi2Real x[], size_t nx)
{
    if (nx != 2) {
        return fmi2Error;
    }
    ((Ball *)c)->r[VR_H] = x[0];
    ((Ball *)c)->r[VR_V] = x[1];
    return fmi2OK;
}
fmi2Status fmi2GetDerivatives(fmi2Component c, fmi2Real dx[], size_t nx)
{
    Ball *b = (Ball *)c;
    if (nx != 2) {
        return fmi2Error;
    }
    derivatives(b);
    dx[0] = b->r[VR_DER_H];
    dx[1] = b->r[VR_DER_V];
    return fmi2OK;
}
fmi2Status fmi2GetEventIndicators(fmi2Component c, fmi2Real z[], size_t nz)
{
    if (nz != 1) {
        return fmi2Error;
    }
    z[0] = ((Ball *)c)->r[VR_H];
    return fmi2OK;
}
fmi2Status fmi2GetContinuousStates(fmi2Component c, fmi2Real x[], size_t nx)
{
    if (nx != 2) {
        return fmi2Error;
    }
    x[0] = ((Ball *)c)->r[VR_H];
    x[1] = ((Ball *)c)->r[VR_V];
    return fmi2OK;
}
