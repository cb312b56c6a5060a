/* sh_engine.h -- the symhop hybrid engine: adaptive DOP853 with dense output, event
 * location on the dense output, bags of simultaneous events, cascades, Zeno rules.
 *
 * This one source is compiled into the Python extension of every model (symhop.engine)
 * and shipped verbatim by `symhop codegen`, so Python and exported C run the same loop.
 * The model (flows, guard rows, resets, tables) is described by an sh_model; memory is
 * the caller's (sh_work_size), nothing is allocated here.
 *
 * Conventions (symhop.hybrid): a row g(x, p) of a mode is positive while inactive and
 * fires when it falls through zero.  Rows are the mode's guards, then its constraints,
 * then its observers (sections, apexes), padded with rows of kind SH_ROW_NONE.
 */
#ifndef SH_ENGINE_H
#define SH_ENGINE_H

/* NaN and inf must behave as IEEE 754 says: the engine's `nonfinite` status, its error
 * control and sh_tanh's NaN test depend on it, and -ffinite-math-only (part of
 * -ffast-math and -Ofast) lets the compiler fold those tests away. */
#if defined(__FINITE_MATH_ONLY__) && __FINITE_MATH_ONLY__
#error "symhop's C needs IEEE NaN/inf semantics: do not compile it with -ffast-math, -Ofast or -ffinite-math-only"
#endif

#ifdef __cplusplus
extern "C" {
#endif

typedef enum {
  SH_COMPLETED = 0,   /* reached t_end */
  SH_ZENO = 1,        /* ever shorter dwell times, or an endless cascade at one instant */
  SH_CONSTRAINT = 2,  /* a validity constraint fell through zero */
  SH_MAX_EVENTS = 3,  /* the event budget is spent */
  SH_NONFINITE = 4,   /* the state or its derivative became NaN or infinite */
  SH_STEP_SIZE = 5,   /* the error target cannot be met: the step fell below h_min */
  SH_MAX_STEPS = 6,   /* the step budget is spent */
  SH_OBSERVER = 7,    /* a terminal observer (a section) was crossed */
  SH_FAILED = 8,      /* a model error: an evaluation failed, or an event has no guard */
  SH_BUFFER = 9,      /* an output buffer below its configured size is full: run again
                         with larger buffers (the run is deterministic) */
  SH_INTERRUPTED = 10 /* sh_poll_hook asked the run to stop */
} sh_status;

typedef double sh_real;

/* A poll hook, null by default: when set, sh_run calls it with the current time before
 * its first step and then every SH_POLL_STEPS steps, and stops with SH_INTERRUPTED when
 * it returns nonzero.  symhop's Python points it at its progress bar and its check of
 * Ctrl-C; an embedding program may point it at a function reading a flag that its own
 * signal handler sets. */
extern int (*sh_poll_hook)(sh_real t);
#define SH_POLL_STEPS 256L

enum { SH_ROW_NONE = 0, SH_ROW_GUARD = 1, SH_ROW_CONSTRAINT = 2, SH_ROW_OBSERVER = 3,
       SH_ROW_TERMINAL = 4 };

typedef struct {
  int nx, np, nrow, nmode, nguard, nlabel, ndomain;
  const int *row_kind;     /* [nmode * nrow] SH_ROW_* */
  const int *row_ref;      /* [nmode * nrow] guard / constraint / observer index */
  const int *guard_label;  /* [nguard] */
  const int *guard_reset;  /* [nguard] 1 when the guard has a reset */
  const int *label_next;   /* [nmode * nlabel] target of the mode's guard with that label, -1 */
  /* 0 on success.  flow: xdot = F_m(x, p).  vflow: (x, Phi) -> (F, dF/dx Phi), Phi
   * column-major after x.  rows: g and dg/dt along F_m.  reset: x+ = R_k(x, p). */
  int (*flow)(int mode, const sh_real *x, const sh_real *p, sh_real *xdot);
  int (*vflow)(int mode, const sh_real *z, const sh_real *p, sh_real *zdot);
  int (*rows)(int mode, const sh_real *x, const sh_real *p, sh_real *g, sh_real *gdot);
  int (*reset)(int guard, const sh_real *x, const sh_real *p, sh_real *xplus);
  /* domain: h (ndomain rows, padded with 1); x is in mode m iff every h >= 0 */
  int (*domain)(int mode, const sh_real *x, const sh_real *p, sh_real *h);
} sh_model;

/* The first mode whose domain contains x, or -1. */
int sh_mode_of(const sh_model *model, const sh_real *x, const sh_real *p, sh_real *h);

typedef struct {
  sh_real t_end;        /* [s] */
  sh_real rtol, atol;   /* error target of each accepted step (DOP853 5th/3rd-order norm) */
  sh_real h_max;        /* [s] largest step; <= 0: no limit */
  sh_real h_min;        /* [s] smallest step before SH_STEP_SIZE; also 10 ulp of t */
  sh_real fixed_step;   /* [s] > 0: fixed steps, no error control (only if asked for) */
  sh_real event_tol;    /* [s] rows reaching zero within this travel time join the bag */
  sh_real guard_tol;    /* a row value within this of zero counts as zero */
  sh_real time_tol;     /* [s] crossing times are located to this */
  sh_real zeno_dwell;   /* [s] */
  long zeno_count;      /* this many consecutive dwells under zeno_dwell: SH_ZENO */
  long cascade_limit;   /* bags at one instant before SH_ZENO */
  long max_events, max_steps;
  long max_samples;     /* sample buffer; when full, every other sample is dropped */
  sh_real sample_dt;    /* [s] > 0: samples on this grid; 0: every accepted step */
  int interp_points;    /* interior dense-output points checked per step (grazing) */
  int variational;      /* 1: integrate Phi with x; events store the segment's Phi */
} sh_config;

typedef struct {
  /* samples: t, state (nx), mode; capacity cap_samples (>= 2) */
  long cap_samples, n_samples, stride;
  sh_real *s_t, *s_x;
  int *s_mode;
  /* events (one per bag): time, source, target, bag rows and their values,
   * the state before and after the bag, and (variational) Phi of the segment ending
   * here (the identity for the later bags of a cascade) */
  long cap_events, n_events;
  sh_real *e_t, *e_g, *e_xb, *e_x, *e_phi;
  int *e_source, *e_target, *e_nbag, *e_rows;
  /* observer crossings: time, row, mode, state */
  long cap_obs, n_obs;
  sh_real *o_t, *o_x;
  int *o_row, *o_mode;
  /* 1: a buffer smaller than its configured size (max_samples, max_events + 1) that
   * fills stops the run with SH_BUFFER, so the caller can grow it and run again;
   * 0: what does not fit is counted and dropped (samples are decimated). */
  int grow;
} sh_output;

typedef struct {
  sh_status status;
  sh_real t;            /* final time */
  int mode;             /* final mode */
  long n_steps, n_rejected, n_evals;
  int detail;           /* the row (constraint, observer) or label behind the status */
  sh_real value;        /* a number for the message (a step size, a dwell time) */
} sh_result;

/* The bag of mode `mode` (rows that fire now, see sh_engine.c) into rows[]; returns
 * how many.  The one definition of a bag, used by sh_run and by exported supervisors. */
int sh_bag(const sh_model *model, sh_real event_tol, sh_real guard_tol, int mode,
           const sh_real *g, const sh_real *gdot, int *rows);

/* Take the bag rows[0..n) of `mode` at x (in place): the guards' resets in order, then
 * each row's label followed from the current mode (parallel DEVS delta_ext).  Returns
 * the target mode; -1 an event with no guard (*bad = row), -2 a constraint row
 * (*bad = row), -3 an evaluation error.  scratch: nx doubles. */
int sh_take(const sh_model *model, int mode, sh_real *x, const sh_real *p, const int *rows,
            int n, sh_real *scratch, int *bad);

/* Doubles of work memory for a model (nx, nrow) with or without Phi. */
long sh_work_size(const sh_model *model, int variational);

/* Run from z0 (x, then Phi column-major if variational; Phi0 is usually I) in mode0
 * (mode0 < 0: sh_mode_of; none -> SH_FAILED with detail -2).
 * The final state (and Phi) is written to z_final.  Returns result->status. */
sh_status sh_run(const sh_model *model, const sh_config *config, const sh_real *p,
                 const sh_real *z0, int mode0, sh_real *work, sh_output *out,
                 sh_result *result, sh_real *z_final);

#ifdef __cplusplus
}
#endif
#endif /* SH_ENGINE_H */
