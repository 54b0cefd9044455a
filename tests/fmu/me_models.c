/* Small Model Exchange FMUs written by hand for tests/fmu_me.rs, one model per build:
 * -DMODEL=<n> with FMI 2.0 (-DFMI_VERSION=2) or FMI 3.0 (-DFMI_VERSION=3), -DTOKEN="...".
 * Built with `cc -shared -fPIC` against FMPy's FMI headers. Only Model Exchange is
 * implemented (no doStep: the binary is an ME-only FMU).
 *
 * Every model keeps its Real (Float64) variables in r[] indexed by value reference; the
 * continuous states are r[XS..XS+NX), their derivatives r[DX..DX+NX).
 *
 *  1 Dahlquist   x' = -k x                 vr: 0 k=2, 1 x=1, 2 der(x), 3 y=x,
 *                                          4 k2=2, 5 x_switch=-1: a step event once x < x_switch
 *                                          (CompletedIntegratorStep asks for event mode) sets k = k2
 *  2 oscillator  x'' = -w^2 x + u          vr: 0 w=3, 1 x=1, 2 v=0, 3 der(x), 4 der(v), 5 y=x, 6 u (input)
 *  3 ball        h' = v, v' = -g; at h = 0 with v < 0: v = -e v (indicator h)
 *                                          vr: 0 g=9.81, 1 e=0.7, 2 h=1, 3 v=0, 4 der(h), 5 der(v), 6 y=h
 *  4 stair       no states; a time event every 1 s adds 1 to the Integer counter (vr 0),
 *                terminate at t >= stop_at (Real vr 1, default 1e9)
 *  5 stiff       x' = A x, A = T diag(l1, l2) T^-1, T = [1 1; 1 -1]
 *                                          vr: 0 l1=-1, 1 l2=-1e4, 2 x1=1, 3 x2=0, 4 der(x1), 5 der(x2), 6 y1, 7 y2
 */
#include <math.h>
#include <signal.h>
#include <stdlib.h>
#include <string.h>

#if MODEL == 1
#define NR 6
#define NX 1
#define XS 1
#define DX 2
#define NZ 0
#elif MODEL == 2
#define NR 7
#define NX 2
#define XS 1
#define DX 3
#define NZ 0
#elif MODEL == 3
#define NR 7
#define NX 2
#define XS 2
#define DX 4
#define NZ 1
#elif MODEL == 4
#define NR 2
#define NX 0
#define XS 0
#define DX 0
#define NZ 0
#elif MODEL == 5
#define NR 8
#define NX 2
#define XS 2
#define DX 4
#define NZ 0
#endif

typedef struct {
    double r[NR];
    int counter;
    double time;
    int switched;
} Model;

static void defaults(Model *m) {
    memset(m, 0, sizeof *m);
#if MODEL == 1
    m->r[0] = 2.0; m->r[1] = 1.0; m->r[4] = 2.0; m->r[5] = -1.0;
#elif MODEL == 2
    m->r[0] = 3.0; m->r[1] = 1.0;
#elif MODEL == 3
    m->r[0] = 9.81; m->r[1] = 0.7; m->r[2] = 1.0;
#elif MODEL == 4
    m->r[1] = 1e9;
#elif MODEL == 5
    m->r[0] = -1.0; m->r[1] = -1e4; m->r[2] = 1.0;
#endif
}

/* -DFAULT_AT=t (tests/fmu_me.rs, isolation): the derivatives at time >= t crash (SIGSEGV), or
 * with -DFAULT_SPIN never return. */
static void fault(const Model *m) {
#ifdef FAULT_AT
    if (m->time >= FAULT_AT) {
#ifdef FAULT_SPIN
        for (volatile int i = 0;; i++) {
        }
#else
        raise(SIGSEGV);
#endif
    }
#else
    (void)m;
#endif
}

/* Derivatives and outputs from the states. */
static void update(Model *m) {
    double *r = m->r;
#if MODEL == 1
    r[2] = -r[0] * r[1]; r[3] = r[1];
#elif MODEL == 2
    r[3] = r[2]; r[4] = -r[0] * r[0] * r[1] + r[6]; r[5] = r[1];
#elif MODEL == 3
    r[4] = r[3]; r[5] = -r[0]; r[6] = r[2];
#elif MODEL == 5
    double a = 0.5 * (r[0] + r[1]), b = 0.5 * (r[0] - r[1]);
    r[4] = a * r[2] + b * r[3]; r[5] = b * r[2] + a * r[3]; r[6] = r[2]; r[7] = r[3];
#else
    (void)r;
#endif
}

static void indicators(Model *m, double *z) {
#if MODEL == 3
    z[0] = m->r[2];
#else
    (void)m; (void)z;
#endif
}

/* The discrete update at an event: whether the states changed, the next time event. */
static int event(Model *m, int *values_changed, int *next_defined, double *next, int *terminate) {
    *values_changed = 0; *next_defined = 0; *next = 0.0; *terminate = 0;
#if MODEL == 1
    if (m->r[5] > 0 && m->r[1] < m->r[5] && !m->switched) { m->r[0] = m->r[4]; m->switched = 1; }
#elif MODEL == 3
    if (m->r[2] <= 0.0 && m->r[3] < 0.0) { m->r[2] = 0.0; m->r[3] = -m->r[1] * m->r[3]; *values_changed = 1; }
#elif MODEL == 4
    double k = floor(m->time + 1e-9);
    if (k > m->counter) m->counter = (int)k;
    if (m->time >= m->r[1]) *terminate = 1;
    *next_defined = 1; *next = (double)m->counter + 1.0;
#endif
    update(m);
    return 0;
}

static int step_event(Model *m) {
#if MODEL == 1
    return m->r[5] > 0 && m->r[1] < m->r[5] && !m->switched;
#else
    (void)m;
    return 0;
#endif
}

typedef struct {
    Model m;
} Inst;

static Inst *new_inst(void) {
    Inst *i = (Inst *)calloc(1, sizeof(Inst));
    if (i) { defaults(&i->m); update(&i->m); }
    return i;
}

static int get_real(Model *m, unsigned vr, double *v) {
    if (vr >= NR) return 0;
    update(m);
    *v = m->r[vr];
    return 1;
}

static int set_real(Model *m, unsigned vr, double v) {
    if (vr >= NR) return 0;
    m->r[vr] = v;
    update(m);
    return 1;
}

#if FMI_VERSION == 2
#include "fmi2Functions.h"

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }
fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean on, size_t n, const fmi2String cat[]) {
    (void)c; (void)on; (void)n; (void)cat; return fmi2OK;
}
fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid, fmi2String res,
                              const fmi2CallbackFunctions *cb, fmi2Boolean vis, fmi2Boolean log) {
    (void)name; (void)res; (void)cb; (void)vis; (void)log;
    if (type != fmi2ModelExchange || strcmp(guid, TOKEN) != 0) return NULL;
    return new_inst();
}
void fmi2FreeInstance(fmi2Component c) { free(c); }
fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean td, fmi2Real tol, fmi2Real t0, fmi2Boolean sd, fmi2Real stop) {
    (void)td; (void)tol; (void)sd; (void)stop; ((Inst *)c)->m.time = t0; return fmi2OK;
}
fmi2Status fmi2EnterInitializationMode(fmi2Component c) { (void)c; return fmi2OK; }
fmi2Status fmi2ExitInitializationMode(fmi2Component c) { update(&((Inst *)c)->m); return fmi2OK; }
fmi2Status fmi2Terminate(fmi2Component c) { (void)c; return fmi2OK; }
fmi2Status fmi2Reset(fmi2Component c) { defaults(&((Inst *)c)->m); update(&((Inst *)c)->m); return fmi2OK; }
fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Real v[]) {
    for (size_t i = 0; i < n; i++) if (!get_real(&((Inst *)c)->m, vr[i], &v[i])) return fmi2Error;
    return fmi2OK;
}
fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Real v[]) {
    for (size_t i = 0; i < n; i++) if (!set_real(&((Inst *)c)->m, vr[i], v[i])) return fmi2Error;
    return fmi2OK;
}
fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Integer v[]) {
    for (size_t i = 0; i < n; i++) { if (vr[i] != 0) return fmi2Error; v[i] = ((Inst *)c)->m.counter; }
    return fmi2OK;
}
fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer v[]) {
    (void)c; (void)vr; (void)v; return n ? fmi2Error : fmi2OK;
}
fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Boolean v[]) {
    (void)c; (void)vr; (void)v; return n ? fmi2Error : fmi2OK;
}
fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Boolean v[]) {
    (void)c; (void)vr; (void)v; return n ? fmi2Error : fmi2OK;
}
fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2String v[]) {
    (void)c; (void)vr; (void)v; return n ? fmi2Error : fmi2OK;
}
fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2String v[]) {
    (void)c; (void)vr; (void)v; return n ? fmi2Error : fmi2OK;
}
fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *st) {
    Model *s = (Model *)malloc(sizeof(Model));
    if (!s) return fmi2Error;
    *s = ((Inst *)c)->m; *st = s; return fmi2OK;
}
fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate st) { ((Inst *)c)->m = *(Model *)st; return fmi2OK; }
fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *st) { (void)c; free(*st); *st = NULL; return fmi2OK; }
fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate st, size_t *n) { (void)c; (void)st; *n = sizeof(Model); return fmi2OK; }
fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate st, fmi2Byte b[], size_t n) {
    (void)c; if (n != sizeof(Model)) return fmi2Error; memcpy(b, st, n); return fmi2OK;
}
fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte b[], size_t n, fmi2FMUstate *st) {
    (void)c; if (n != sizeof(Model)) return fmi2Error;
    Model *s = (Model *)malloc(sizeof(Model));
    if (!s) return fmi2Error;
    memcpy(s, b, n); *st = s; return fmi2OK;
}
fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference u[], size_t nu, const fmi2ValueReference z[], size_t nz, const fmi2Real dv[], fmi2Real dz[]) {
    (void)c; (void)u; (void)nu; (void)z; (void)nz; (void)dv; (void)dz; return fmi2Error;
}
fmi2Status fmi2EnterEventMode(fmi2Component c) { (void)c; return fmi2OK; }
fmi2Status fmi2NewDiscreteStates(fmi2Component c, fmi2EventInfo *e) {
    int vc, nd, term; double next;
    event(&((Inst *)c)->m, &vc, &nd, &next, &term);
    e->newDiscreteStatesNeeded = fmi2False; e->terminateSimulation = term;
    e->nominalsOfContinuousStatesChanged = fmi2False; e->valuesOfContinuousStatesChanged = vc;
    e->nextEventTimeDefined = nd; e->nextEventTime = next;
    return fmi2OK;
}
fmi2Status fmi2EnterContinuousTimeMode(fmi2Component c) { (void)c; return fmi2OK; }
fmi2Status fmi2CompletedIntegratorStep(fmi2Component c, fmi2Boolean noSet, fmi2Boolean *enter, fmi2Boolean *term) {
    (void)noSet; *enter = step_event(&((Inst *)c)->m); *term = fmi2False; return fmi2OK;
}
fmi2Status fmi2SetTime(fmi2Component c, fmi2Real t) { ((Inst *)c)->m.time = t; return fmi2OK; }
fmi2Status fmi2SetContinuousStates(fmi2Component c, const fmi2Real x[], size_t nx) {
    Model *m = &((Inst *)c)->m;
    if (nx != NX) return fmi2Error;
    for (size_t i = 0; i < nx; i++) m->r[XS + i] = x[i];
    update(m);
    return fmi2OK;
}
fmi2Status fmi2GetDerivatives(fmi2Component c, fmi2Real dx[], size_t nx) {
    Model *m = &((Inst *)c)->m;
    if (nx != NX) return fmi2Error;
    fault(m);
    update(m);
    for (size_t i = 0; i < nx; i++) dx[i] = m->r[DX + i];
    return fmi2OK;
}
fmi2Status fmi2GetEventIndicators(fmi2Component c, fmi2Real z[], size_t nz) {
    if (nz != NZ) return fmi2Error;
    indicators(&((Inst *)c)->m, z);
    return fmi2OK;
}
fmi2Status fmi2GetContinuousStates(fmi2Component c, fmi2Real x[], size_t nx) {
    Model *m = &((Inst *)c)->m;
    if (nx != NX) return fmi2Error;
    for (size_t i = 0; i < nx; i++) x[i] = m->r[XS + i];
    return fmi2OK;
}
fmi2Status fmi2GetNominalsOfContinuousStates(fmi2Component c, fmi2Real x[], size_t nx) {
    (void)c;
    if (nx != NX) return fmi2Error;
    for (size_t i = 0; i < nx; i++) x[i] = 1.0;
    return fmi2OK;
}
#else
#include "fmi3Functions.h"

const char *fmi3GetVersion(void) { return fmi3Version; }
fmi3Status fmi3SetDebugLogging(fmi3Instance c, fmi3Boolean on, size_t n, const fmi3String cat[]) {
    (void)c; (void)on; (void)n; (void)cat; return fmi3OK;
}
fmi3Instance fmi3InstantiateModelExchange(fmi3String name, fmi3String token, fmi3String res, fmi3Boolean vis,
                                          fmi3Boolean log, fmi3InstanceEnvironment env, fmi3LogMessageCallback cb) {
    (void)name; (void)res; (void)vis; (void)log; (void)env; (void)cb;
    if (strcmp(token, TOKEN) != 0) return NULL;
    return new_inst();
}
void fmi3FreeInstance(fmi3Instance c) { free(c); }
fmi3Status fmi3EnterInitializationMode(fmi3Instance c, fmi3Boolean td, fmi3Float64 tol, fmi3Float64 t0, fmi3Boolean sd, fmi3Float64 stop) {
    (void)td; (void)tol; (void)sd; (void)stop; ((Inst *)c)->m.time = t0; return fmi3OK;
}
fmi3Status fmi3ExitInitializationMode(fmi3Instance c) { update(&((Inst *)c)->m); return fmi3OK; }
fmi3Status fmi3Terminate(fmi3Instance c) { (void)c; return fmi3OK; }
fmi3Status fmi3Reset(fmi3Instance c) { defaults(&((Inst *)c)->m); update(&((Inst *)c)->m); return fmi3OK; }
fmi3Status fmi3GetFloat64(fmi3Instance c, const fmi3ValueReference vr[], size_t n, fmi3Float64 v[], size_t nv) {
    if (nv != n) return fmi3Error;
    for (size_t i = 0; i < n; i++) if (!get_real(&((Inst *)c)->m, vr[i], &v[i])) return fmi3Error;
    return fmi3OK;
}
fmi3Status fmi3SetFloat64(fmi3Instance c, const fmi3ValueReference vr[], size_t n, const fmi3Float64 v[], size_t nv) {
    if (nv != n) return fmi3Error;
    for (size_t i = 0; i < n; i++) if (!set_real(&((Inst *)c)->m, vr[i], v[i])) return fmi3Error;
    return fmi3OK;
}
fmi3Status fmi3GetInt32(fmi3Instance c, const fmi3ValueReference vr[], size_t n, fmi3Int32 v[], size_t nv) {
    (void)nv;
    for (size_t i = 0; i < n; i++) { if (vr[i] != 0) return fmi3Error; v[i] = ((Inst *)c)->m.counter; }
    return fmi3OK;
}
/* The other typed getters and setters: no variables of those types. */
#define NONE(T, t) \
    fmi3Status fmi3Get##T(fmi3Instance c, const fmi3ValueReference vr[], size_t n, t v[], size_t nv) { \
        (void)c; (void)vr; (void)v; (void)nv; return n ? fmi3Error : fmi3OK; } \
    fmi3Status fmi3Set##T(fmi3Instance c, const fmi3ValueReference vr[], size_t n, const t v[], size_t nv) { \
        (void)c; (void)vr; (void)v; (void)nv; return n ? fmi3Error : fmi3OK; }
NONE(Float32, fmi3Float32) NONE(Int8, fmi3Int8) NONE(UInt8, fmi3UInt8) NONE(Int16, fmi3Int16)
NONE(UInt16, fmi3UInt16) NONE(UInt32, fmi3UInt32) NONE(Int64, fmi3Int64) NONE(UInt64, fmi3UInt64)
NONE(Boolean, fmi3Boolean) NONE(String, fmi3String)
fmi3Status fmi3SetInt32(fmi3Instance c, const fmi3ValueReference vr[], size_t n, const fmi3Int32 v[], size_t nv) {
    (void)c; (void)vr; (void)v; (void)nv; return n ? fmi3Error : fmi3OK;
}
fmi3Status fmi3GetFMUState(fmi3Instance c, fmi3FMUState *st) {
    Model *s = (Model *)malloc(sizeof(Model));
    if (!s) return fmi3Error;
    *s = ((Inst *)c)->m; *st = s; return fmi3OK;
}
fmi3Status fmi3SetFMUState(fmi3Instance c, fmi3FMUState st) { ((Inst *)c)->m = *(Model *)st; return fmi3OK; }
fmi3Status fmi3FreeFMUState(fmi3Instance c, fmi3FMUState *st) { (void)c; free(*st); *st = NULL; return fmi3OK; }
fmi3Status fmi3EnterEventMode(fmi3Instance c) { (void)c; return fmi3OK; }
fmi3Status fmi3UpdateDiscreteStates(fmi3Instance c, fmi3Boolean *again, fmi3Boolean *term, fmi3Boolean *nom,
                                    fmi3Boolean *val, fmi3Boolean *nd, fmi3Float64 *next) {
    int vc, d, t; double nt;
    event(&((Inst *)c)->m, &vc, &d, &nt, &t);
    *again = fmi3False; *term = t; *nom = fmi3False; *val = vc; *nd = d; *next = nt;
    return fmi3OK;
}
fmi3Status fmi3EnterContinuousTimeMode(fmi3Instance c) { (void)c; return fmi3OK; }
fmi3Status fmi3CompletedIntegratorStep(fmi3Instance c, fmi3Boolean noSet, fmi3Boolean *enter, fmi3Boolean *term) {
    (void)noSet; *enter = step_event(&((Inst *)c)->m); *term = fmi3False; return fmi3OK;
}
fmi3Status fmi3SetTime(fmi3Instance c, fmi3Float64 t) { ((Inst *)c)->m.time = t; return fmi3OK; }
fmi3Status fmi3SetContinuousStates(fmi3Instance c, const fmi3Float64 x[], size_t nx) {
    Model *m = &((Inst *)c)->m;
    if (nx != NX) return fmi3Error;
    for (size_t i = 0; i < nx; i++) m->r[XS + i] = x[i];
    update(m);
    return fmi3OK;
}
fmi3Status fmi3GetContinuousStateDerivatives(fmi3Instance c, fmi3Float64 dx[], size_t nx) {
    Model *m = &((Inst *)c)->m;
    if (nx != NX) return fmi3Error;
    fault(m);
    update(m);
    for (size_t i = 0; i < nx; i++) dx[i] = m->r[DX + i];
    return fmi3OK;
}
fmi3Status fmi3GetEventIndicators(fmi3Instance c, fmi3Float64 z[], size_t nz) {
    if (nz != NZ) return fmi3Error;
    indicators(&((Inst *)c)->m, z);
    return fmi3OK;
}
fmi3Status fmi3GetContinuousStates(fmi3Instance c, fmi3Float64 x[], size_t nx) {
    Model *m = &((Inst *)c)->m;
    if (nx != NX) return fmi3Error;
    for (size_t i = 0; i < nx; i++) x[i] = m->r[XS + i];
    return fmi3OK;
}
fmi3Status fmi3GetNominalsOfContinuousStates(fmi3Instance c, fmi3Float64 x[], size_t nx) {
    (void)c;
    if (nx != NX) return fmi3Error;
    for (size_t i = 0; i < nx; i++) x[i] = 1.0;
    return fmi3OK;
}
fmi3Status fmi3GetNumberOfEventIndicators(fmi3Instance c, size_t *n) { (void)c; *n = NZ; return fmi3OK; }
fmi3Status fmi3GetNumberOfContinuousStates(fmi3Instance c, size_t *n) { (void)c; *n = NX; return fmi3OK; }
#endif
