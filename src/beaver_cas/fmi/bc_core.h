/* beaver_cas FMU core (part of beaver_cas, MIT licence): the FMU's state, its domain checks and the
 * calls into the CasADi-generated model.c. Shared by the FMI 2.0 and FMI 3.0 wrappers; bc_data.h
 * (generated per FMU) gives the sizes, names, start values and the model's domain.
 *
 * The model: z' = f(z, u, t, c) (bcfmu_deriv), outputs y(z, u, t, c) (bcfmu_out), one co-simulation slot
 * of RK4 steps (bcfmu_slot) and forward directional derivatives of [z'; y] (bcfmu_fwd); c are the tunable
 * aircraft-file numbers (BC_NP of them, part of the FMU state). No allocation
 * but the instance and the FMU states; every instance has its own work arrays (reentrant).
 */
#ifndef BC_CORE_H
#define BC_CORE_H

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "model.h"
#include "bc_data.h"

enum { BC_INSTANTIATED = 0, BC_INITIALIZING = 1, BC_RUNNING = 2, BC_TERMINATED = 3 };

/* Everything an FMU state holds: restoring it reproduces the run bit for bit. */
typedef struct {
    unsigned long magic;
    double z[BC_NZ];
    double u[BC_NU];
    double x0[BC_NX];
    double p[BC_NP + 1];
    double t;
    int mode;
} bc_state;

typedef void (*bc_logger)(void *owner, int error, const char *message);

typedef struct {
    bc_state s;
    int cs;
    int debug;
    bc_logger log;
    void *owner;
    double zdot[BC_NZ];
    double y[BC_NY + 1];
    const casadi_real *arg[BC_SZ_ARG];
    casadi_real *res[BC_SZ_RES];
    casadi_int iw[BC_SZ_IW];
    casadi_real w[BC_SZ_W];
} bc_core;

static void bc_logf(bc_core *c, int error, const char *fmt, ...) {
    char message[512];
    va_list args;
    if (c->log == NULL || (!error && !c->debug)) return;
    va_start(args, fmt);
    vsnprintf(message, sizeof message, fmt, args);
    va_end(args);
    c->log(c->owner, error, message);
}

static void bc_reset(bc_core *c) {
    int i;
    memset(&c->s, 0, sizeof c->s);
    c->s.magic = BC_STATE_MAGIC;
    for (i = 0; i < BC_NZ; ++i) c->s.z[i] = bc_z_start[i];
    for (i = 0; i < BC_NX; ++i) c->s.x0[i] = bc_z_start[i];
    for (i = 0; i < BC_NU; ++i) c->s.u[i] = bc_u_start[i];
    for (i = 0; i < BC_NP; ++i) c->s.p[i] = bc_p_start[i];
    c->s.mode = BC_INSTANTIATED;
}

static bc_core *bc_new(int cs, bc_logger log, void *owner, int debug) {
    bc_core *c = (bc_core *)calloc(1, sizeof(bc_core));
    if (c == NULL) return NULL;
    c->cs = cs;
    c->log = log;
    c->owner = owner;
    c->debug = debug;
    bc_reset(c);
    return c;
}

/* 0 if value lies in the domain row i (BC_NX aircraft states, then the inputs), else 1. */
static int bc_outside(int i, double value) {
    if (!(value == value)) return 1;
    if (bc_open_lo[i] ? value <= bc_lo[i] : value < bc_lo[i]) return 1;
    if (bc_open_hi[i] ? value >= bc_hi[i] : value > bc_hi[i]) return 1;
    return 0;
}

/* Every state and input finite and the aircraft states and model inputs inside the model's domain;
 * else an error naming the variable, its value and the valid range. */
static int bc_check(bc_core *c, const double *z, const char *when) {
    int i;
    for (i = 0; i < BC_NZ; ++i) {
        if (!isfinite(z[i]) || (i < BC_NX && bc_outside(i, z[i]))) {
            bc_logf(c, 1, "state %s = %.17g %s is outside the model's domain %s %s (%s, t = %.9g s)", bc_names[BC_VR_Z + i],
                    z[i], bc_units[BC_VR_Z + i], i < BC_NX ? bc_range[i] : "(finite)", bc_units[BC_VR_Z + i], when, c->s.t);
            return 1;
        }
    }
    for (i = 0; i < BC_NU; ++i) {
        if (!isfinite(c->s.u[i]) || (bc_u_checked[i] && bc_outside(BC_NX + i, c->s.u[i]))) {
            bc_logf(c, 1, "input %s = %.17g %s is outside the model's domain %s %s (%s, t = %.9g s)", bc_names[BC_VR_U + i],
                    c->s.u[i], bc_units[BC_VR_U + i], bc_u_checked[i] ? bc_range[BC_NX + i] : "(finite)",
                    bc_units[BC_VR_U + i], when, c->s.t);
            return 1;
        }
    }
    return 0;
}

static int bc_results_finite(bc_core *c, const double *v, int n, int vr0, const char *what) {
    int i;
    for (i = 0; i < n; ++i) {
        if (!isfinite(v[i])) {
            bc_logf(c, 1, "%s %s is %g at t = %.9g s", what, bc_names[vr0 + i], v[i], c->s.t);
            return 1;
        }
    }
    return 0;
}

static int bc_derivatives(bc_core *c) {
    double t = c->s.t;
    if (bc_check(c, c->s.z, "evaluating the derivatives")) return 1;
    c->arg[0] = c->s.z;
    c->arg[1] = c->s.u;
    c->arg[2] = &t;
    c->arg[3] = c->s.p;
    c->res[0] = c->zdot;
    if (bcfmu_deriv(c->arg, c->res, c->iw, c->w, 0) != 0) {
        bc_logf(c, 1, "the derivative function failed at t = %.9g s", t);
        return 1;
    }
    return bc_results_finite(c, c->zdot, BC_NZ, BC_VR_DER, "derivative");
}

static int bc_outputs(bc_core *c) {
    double t = c->s.t;
    if (BC_NY == 0) return 0;
    if (bc_check(c, c->s.z, "evaluating the outputs")) return 1;
    c->arg[0] = c->s.z;
    c->arg[1] = c->s.u;
    c->arg[2] = &t;
    c->arg[3] = c->s.p;
    c->res[0] = c->y;
    if (bcfmu_out(c->arg, c->res, c->iw, c->w, 0) != 0) {
        bc_logf(c, 1, "the output function failed at t = %.9g s", t);
        return 1;
    }
    return bc_results_finite(c, c->y, BC_NY, BC_VR_Y, "output");
}

static int bc_kind_of(unsigned int vr) {
    if (vr < BC_VR_DER) return 0;
    if (vr < BC_VR_U) return 1;
    if (vr < BC_VR_Y) return 2;
    if (vr < BC_VR_X0) return 3;
    if (vr < BC_VR_P) return 4;
    if (vr < BC_VR_TIME) return 6;
    if (vr == BC_VR_TIME) return 5;
    return -1;
}

static int bc_get(bc_core *c, const unsigned int vr[], size_t n, double values[]) {
    size_t k;
    int derivatives = 0, outputs = 0;
    for (k = 0; k < n; ++k) {
        int kind = bc_kind_of(vr[k]);
        if (kind < 0) {
            bc_logf(c, 1, "get: unknown value reference %u", vr[k]);
            return 1;
        }
        if (kind == 1 && !derivatives) {
            if (bc_derivatives(c)) return 1;
            derivatives = 1;
        }
        if (kind == 3 && !outputs) {
            if (bc_outputs(c)) return 1;
            outputs = 1;
        }
        switch (kind) {
        case 0: values[k] = c->s.z[vr[k] - BC_VR_Z]; break;
        case 1: values[k] = c->zdot[vr[k] - BC_VR_DER]; break;
        case 2: values[k] = c->s.u[vr[k] - BC_VR_U]; break;
        case 3: values[k] = c->y[vr[k] - BC_VR_Y]; break;
        case 4: values[k] = c->s.x0[vr[k] - BC_VR_X0]; break;
        case 6: values[k] = c->s.p[vr[k] - BC_VR_P]; break;
        default: values[k] = c->s.t; break;
        }
    }
    return 0;
}

static int bc_set(bc_core *c, const unsigned int vr[], size_t n, const double values[]) {
    size_t k;
    for (k = 0; k < n; ++k) {
        int kind = bc_kind_of(vr[k]);
        if (kind == 2) {
            c->s.u[vr[k] - BC_VR_U] = values[k];
        } else if (kind == 4 && c->s.mode <= BC_INITIALIZING) {
            c->s.x0[vr[k] - BC_VR_X0] = values[k];
            c->s.z[vr[k] - BC_VR_X0] = values[k];
        } else if (kind == 6 && isfinite(values[k])) {
            c->s.p[vr[k] - BC_VR_P] = values[k];
        } else if (kind == 6) {
            bc_logf(c, 1, "set: the parameter %s = %g must be finite", bc_names[vr[k]], values[k]);
            return 1;
        } else if (kind == 4) {
            bc_logf(c, 1, "set: the initial state %s can be set only before the initialisation ends", bc_names[vr[k]]);
            return 1;
        } else {
            bc_logf(c, 1, "set: %s (value reference %u) is not an input or a parameter", kind < 0 ? "?" : bc_names[vr[k]],
                    vr[k]);
            return 1;
        }
    }
    return 0;
}

static int bc_exit_initialization(bc_core *c) {
    int i;
    for (i = 0; i < BC_NX; ++i) c->s.z[i] = c->s.x0[i];
    if (bc_check(c, c->s.z, "at the end of the initialisation")) return 1;
    c->s.mode = BC_RUNNING;
    return 0;
}

/* One communication step: slots of at most BC_MAX_STEP, each BC_SUBSTEPS RK4 steps (as the simulator). */
static int bc_do_step(bc_core *c, double tc, double H) {
    double znew[BC_NZ], t, hs;
    long k, n;
    if (c->s.mode != BC_RUNNING) {
        bc_logf(c, 1, "doStep called before the initialisation ended");
        return 1;
    }
    if (!(H > 0.0) || !isfinite(H) || !isfinite(tc)) {
        bc_logf(c, 1, "doStep: the communication step size %g s must be positive and finite", H);
        return 1;
    }
    c->s.t = tc;
    if (bc_check(c, c->s.z, "at the start of the step")) return 1;
    n = (long)ceil(H / BC_MAX_STEP * (1.0 - 1e-12));
    if (n < 1) n = 1;
    hs = H / (double)n;
    for (k = 0; k < n; ++k) {
        t = tc + (double)k * hs;
        c->arg[0] = c->s.z;
        c->arg[1] = c->s.u;
        c->arg[2] = &t;
        c->arg[3] = &hs;
        c->arg[4] = c->s.p;
        c->res[0] = znew;
        if (bcfmu_slot(c->arg, c->res, c->iw, c->w, 0) != 0) {
            bc_logf(c, 1, "the RK4 slot failed at t = %.9g s", t);
            return 1;
        }
        c->s.t = t + hs;
        if (bc_check(c, znew, "after an RK4 slot")) {
            c->s.t = t;
            return 1;
        }
        memcpy(c->s.z, znew, sizeof znew);
    }
    c->s.t = tc + H;
    return 0;
}

/* Directional derivatives of derivatives, outputs and states (the unknowns) along a seed of states and inputs
 * (the knowns), by CasADi's forward mode on the model's graph. */
static int bc_directional(bc_core *c, const unsigned int unknown[], size_t n_unknown, const unsigned int known[],
                          size_t n_known, const double seed[], double sensitivity[]) {
    double dz[BC_NZ], du[BC_NU + 1], dzdot[BC_NZ], dy[BC_NY + 1], t = c->s.t;
    size_t k;
    memset(dz, 0, sizeof dz);
    memset(du, 0, sizeof du);
    for (k = 0; k < n_known; ++k) {
        int kind = bc_kind_of(known[k]);
        if (kind == 0) {
            dz[known[k] - BC_VR_Z] = seed[k];
        } else if (kind == 2) {
            du[known[k] - BC_VR_U] = seed[k];
        } else {
            bc_logf(c, 1, "directional derivative: the known %u is not a state or an input", known[k]);
            return 1;
        }
    }
    if (bc_check(c, c->s.z, "evaluating a directional derivative")) return 1;
    c->arg[0] = c->s.z;
    c->arg[1] = c->s.u;
    c->arg[2] = &t;
    c->arg[3] = dz;
    c->arg[4] = du;
    c->arg[5] = c->s.p;
    c->res[0] = dzdot;
    c->res[1] = dy;
    if (bcfmu_fwd(c->arg, c->res, c->iw, c->w, 0) != 0) {
        bc_logf(c, 1, "the directional derivative failed at t = %.9g s", t);
        return 1;
    }
    for (k = 0; k < n_unknown; ++k) {
        int kind = bc_kind_of(unknown[k]);
        if (kind == 0) {
            sensitivity[k] = dz[unknown[k] - BC_VR_Z];
        } else if (kind == 1) {
            sensitivity[k] = dzdot[unknown[k] - BC_VR_DER];
        } else if (kind == 3) {
            sensitivity[k] = dy[unknown[k] - BC_VR_Y];
        } else {
            bc_logf(c, 1, "directional derivative: the unknown %u is not a derivative, state or output", unknown[k]);
            return 1;
        }
    }
    return 0;
}

/* The FMU's state into *slot: over the state already there, else into a new one; 1 if out of memory. */
static int bc_save_state(const bc_core *c, void **slot) {
    if (*slot == NULL) *slot = malloc(sizeof(bc_state));
    if (*slot == NULL) return 1;
    memcpy(*slot, &c->s, sizeof(bc_state));
    return 0;
}

/* 0 if s can be a state of this FMU (its mode one of the four, its time and states finite), else 1, logged. */
static int bc_state_invalid(bc_core *c, const bc_state *s, const char *what) {
    int i;
    if (s->mode < BC_INSTANTIATED || s->mode > BC_TERMINATED || !isfinite(s->t)) {
        bc_logf(c, 1, "%s: not a state of this FMU (mode %d, t = %g s)", what, s->mode, s->t);
        return 1;
    }
    for (i = 0; i < BC_NZ; ++i) {
        if (!isfinite(s->z[i])) {
            bc_logf(c, 1, "%s: not a state of this FMU (state %s = %g)", what, bc_names[BC_VR_Z + i], s->z[i]);
            return 1;
        }
    }
    for (i = 0; i < BC_NX; ++i) {
        if (!isfinite(s->x0[i])) {
            bc_logf(c, 1, "%s: not a state of this FMU (initial state %s = %g)", what, bc_names[BC_VR_X0 + i], s->x0[i]);
            return 1;
        }
    }
    for (i = 0; i < BC_NP; ++i) {
        if (!isfinite(s->p[i])) {
            bc_logf(c, 1, "%s: not a state of this FMU (parameter %s = %g)", what, bc_names[BC_VR_P + i], s->p[i]);
            return 1;
        }
    }
    return 0;
}

static int bc_restore_state(bc_core *c, const bc_state *from) {
    if (from == NULL || from->magic != BC_STATE_MAGIC) {
        bc_logf(c, 1, "set state: not a state of this FMU");
        return 1;
    }
    if (bc_state_invalid(c, from, "set state")) return 1;
    memcpy(&c->s, from, sizeof(bc_state));
    return 0;
}

static int bc_deserialize(bc_core *c, const char *bytes, size_t size, bc_state **out) {
    bc_state probe;
    if (size != sizeof(bc_state)) {
        bc_logf(c, 1, "deserialize: %lu bytes given, a state of this FMU has %lu", (unsigned long)size,
                (unsigned long)sizeof(bc_state));
        return 1;
    }
    memcpy(&probe, bytes, sizeof probe);
    if (probe.magic != BC_STATE_MAGIC) {
        bc_logf(c, 1, "deserialize: the bytes are not a state of this FMU");
        return 1;
    }
    if (bc_state_invalid(c, &probe, "deserialize")) return 1;
    if (*out == NULL) *out = (bc_state *)malloc(sizeof(bc_state));
    if (*out == NULL) return 1;
    memcpy(*out, &probe, sizeof probe);
    return 0;
}

#endif
