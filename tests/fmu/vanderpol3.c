/* The van der Pol oscillator as an FMI 3.0 Co-Simulation FMU, after the Reference-FMUs'
 * VanDerPol (same variables and value references):
 *   der(x0) = x1,  der(x1) = mu (1 - x0^2) x1 - x0,
 * x0(0) = 2, x1(0) = 0, mu = 1; doStep integrates with explicit Euler substeps of at most
 * 1e-3 s (ceil(h / 1e-3) equal substeps). Built by tests/fmi3_foreign.rs with the layer
 * tests/fmu/fmi3_layer.c.
 * Value references: 0 time, 1 x0 (output), 2 der(x0), 3 x1 (output), 4 der(x1), 5 mu (parameter). */
#include <math.h>
#include "fmi3_layer.h"

typedef struct {
    double x0, dx0, x1, dx1, mu;
} Model;

static const VarDef VARS[] = {
    {1, T_F64, offsetof(Model, x0), 1}, {2, T_F64, offsetof(Model, dx0), 1}, {3, T_F64, offsetof(Model, x1), 1},
    {4, T_F64, offsetof(Model, dx1), 1}, {5, T_F64, offsetof(Model, mu), 1},
};

static void model_defaults(Model *m) { m->x0 = 2.0; m->x1 = 0.0; m->mu = 1.0; m->dx0 = m->dx1 = 0.0; }

static void model_calc(Model *m) {
    m->dx0 = m->x1;
    m->dx1 = m->mu * (1.0 - m->x0 * m->x0) * m->x1 - m->x0;
}

static void model_step(Model *m, double t, double h) {
    int i, n = (int)ceil(h / 1e-3 - 1e-9);
    double dt;
    (void)t;
    if (n < 1) n = 1;
    dt = h / n;
    for (i = 0; i < n; i++) {
        model_calc(m);
        m->x0 += dt * m->dx0;
        m->x1 += dt * m->dx1;
    }
    model_calc(m);
}

#include "fmi3_layer.c"
