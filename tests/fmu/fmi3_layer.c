/* A small FMI 3.0 Co-Simulation layer shared by the test models of tests/fmi3_foreign.rs
 * (tests/fmu/vanderpol3.c, tests/fmu/feedthrough3.c), after the Reference-FMUs: one file
 * per model over one FMI layer. A model file defines, then #includes this file:
 *
 *   typedef struct { ... } Model;          every variable a field (arrays as C arrays)
 *   static const VarDef VARS[];            value reference, type, offsetof, element count
 *   static void model_defaults(Model *m);  the start values
 *   static void model_calc(Model *m);      outputs from inputs, parameters and states
 *   static void model_step(Model *m, double t, double h);  advance the states over [t, t+h]
 *   -DTOKEN="..."                          the instantiationToken, on the cc command line
 *
 * fmi3Get/Set<Type> copy the elements of each value reference in order (an array
 * variable takes as many values as it has elements; nValues must be their sum); a
 * value reference of another type is an error. The FMU state is a copy of the Model.
 * Linked with tests/fmu/fmi3_stubs.c (the functions FMPy looks up but never calls here). */
#include <stddef.h>
#include <stdlib.h>
#include <string.h>
#include "fmi3Functions.h"

typedef struct {
    Model m;
    void *env;
    fmi3LogMessageCallback log;
    double t;
} Inst;

static const VarDef *find(unsigned vr) {
    size_t i;
    for (i = 0; i < sizeof VARS / sizeof VARS[0]; i++)
        if (VARS[i].vr == vr) return &VARS[i];
    return NULL;
}

static void say(Inst *s, fmi3Status st, const char *msg) {
    if (s->log) s->log(s->env, st, st == fmi3OK ? "logEvents" : "logStatusError", msg);
}

/* Copy the values of `n` value references of type `ty` (element size `sz`) between the model and `v`. */
static fmi3Status xfer(Inst *s, const fmi3ValueReference vr[], size_t n, void *v, size_t nv, VType ty, size_t sz, int set) {
    size_t i, k = 0;
    if (!set) model_calc(&s->m);
    for (i = 0; i < n; i++) {
        const VarDef *d = find(vr[i]);
        char *field;
        if (!d || d->type != ty) { say(s, fmi3Error, "value reference of another type or unknown"); return fmi3Error; }
        if (k + d->n > nv) { say(s, fmi3Error, "nValues is smaller than the elements of the value references"); return fmi3Error; }
        field = (char *)&s->m + d->offset;
        if (set) memcpy(field, (const char *)v + k * sz, d->n * sz);
        else memcpy((char *)v + k * sz, field, d->n * sz);
        k += d->n;
    }
    if (k != nv) { say(s, fmi3Error, "nValues is not the number of elements of the value references"); return fmi3Error; }
    return fmi3OK;
}

#define GETSET(T, N, TY)                                                                                          \
    fmi3Status fmi3Get##N(fmi3Instance c, const fmi3ValueReference vr[], size_t n, T v[], size_t nv) {         \
        return xfer((Inst *)c, vr, n, v, nv, TY, sizeof(T), 0);                                                 \
    }                                                                                                         \
    fmi3Status fmi3Set##N(fmi3Instance c, const fmi3ValueReference vr[], size_t n, const T v[], size_t nv) {   \
        return xfer((Inst *)c, vr, n, (void *)v, nv, TY, sizeof(T), 1);                                         \
    }
GETSET(fmi3Float64, Float64, T_F64)
GETSET(fmi3Float32, Float32, T_F32)
GETSET(fmi3Int8, Int8, T_I8)
GETSET(fmi3UInt8, UInt8, T_U8)
GETSET(fmi3Int16, Int16, T_I16)
GETSET(fmi3UInt16, UInt16, T_U16)
GETSET(fmi3Int32, Int32, T_I32)
GETSET(fmi3UInt32, UInt32, T_U32)
GETSET(fmi3Int64, Int64, T_I64)
GETSET(fmi3UInt64, UInt64, T_U64)
GETSET(fmi3Boolean, Boolean, T_BOOL)

const char *fmi3GetVersion(void) { return fmi3Version; }
fmi3Status fmi3SetDebugLogging(fmi3Instance c, fmi3Boolean on, size_t n, const fmi3String cat[]) {
    (void)c; (void)on; (void)n; (void)cat; return fmi3OK;
}

fmi3Instance fmi3InstantiateCoSimulation(fmi3String name, fmi3String token, fmi3String res, fmi3Boolean visible,
    fmi3Boolean logging, fmi3Boolean eventMode, fmi3Boolean early, const fmi3ValueReference req[], size_t nreq,
    fmi3InstanceEnvironment env, fmi3LogMessageCallback log, fmi3IntermediateUpdateCallback upd) {
    Inst *s;
    (void)name; (void)res; (void)visible; (void)logging; (void)eventMode; (void)early; (void)req; (void)nreq; (void)upd;
    if (strcmp(token, TOKEN) != 0) {
        if (log) log(env, fmi3Error, "logStatusError", "instantiationToken mismatch");
        return NULL;
    }
    s = (Inst *)calloc(1, sizeof(Inst));
    if (!s) return NULL;
    model_defaults(&s->m);
    s->env = env; s->log = log;
    return s;
}
void fmi3FreeInstance(fmi3Instance c) { free(c); }
fmi3Status fmi3EnterInitializationMode(fmi3Instance c, fmi3Boolean td, fmi3Float64 tol, fmi3Float64 t0, fmi3Boolean sd, fmi3Float64 stop) {
    (void)td; (void)tol; (void)sd; (void)stop; ((Inst *)c)->t = t0; return fmi3OK;
}
fmi3Status fmi3ExitInitializationMode(fmi3Instance c) { model_calc(&((Inst *)c)->m); return fmi3OK; }
fmi3Status fmi3Terminate(fmi3Instance c) { (void)c; return fmi3OK; }
fmi3Status fmi3Reset(fmi3Instance c) { model_defaults(&((Inst *)c)->m); return fmi3OK; }

fmi3Status fmi3DoStep(fmi3Instance c, fmi3Float64 t, fmi3Float64 h, fmi3Boolean noSet, fmi3Boolean *event,
                      fmi3Boolean *term, fmi3Boolean *early, fmi3Float64 *last) {
    Inst *s = (Inst *)c;
    (void)noSet;
    *event = fmi3False; *term = fmi3False; *early = fmi3False;
    model_step(&s->m, t, h);
    s->t = t + h; *last = t + h;
    return fmi3OK;
}

fmi3Status fmi3GetFMUState(fmi3Instance c, fmi3FMUState *st) {
    Model *m = (Model *)malloc(sizeof(Model));
    if (!m) return fmi3Error;
    *m = ((Inst *)c)->m; *st = m; return fmi3OK;
}
fmi3Status fmi3SetFMUState(fmi3Instance c, fmi3FMUState st) { ((Inst *)c)->m = *(Model *)st; return fmi3OK; }
fmi3Status fmi3FreeFMUState(fmi3Instance c, fmi3FMUState *st) { (void)c; free(*st); *st = NULL; return fmi3OK; }
