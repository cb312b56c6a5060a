"""C templates of the fixed-step closed-loop simulator ``<P>_sim.h`` / ``<P>_sim.c``.

The C is :func:`symhop.simulate.simulate` transcribed step for step, so that both
give the same trajectory to rounding: fixed RK8 (DOP853 tableau, ``$RKA``/``$RKB``
from SciPy) steps of length ``h`` on the chunk grid of :mod:`symhop.kernel`
(``t = t_chunk + j h``), a guard sign change over a step localised by the same
safeguarded Newton iteration on the step length, the same bag of simultaneous
events, cascades, Zeno and constraint stops.  After an event the step grid restarts
at the event time, as in Python.  Placeholders as in :mod:`symhop.codegen.c_supervisor`.
"""

SIM_HEADER = r"""/* $P_sim.h -- fixed-step closed-loop simulator of "$SYSTEM" (symhop codegen).
 *
 * The same scheme as symhop.simulate.simulate: RK8 (DOP853 tableau) steps of fixed
 * length `step` on a grid that restarts after each event; a guard that changes sign
 * over a step is localised by safeguarded Newton on the step length (|dt| < 1e-15 s
 * or 60 iterations); every guard at zero (to event_tol seconds) and falling joins the
 * same bag and the supervisor takes the bag in one transition; cascades at the same
 * instant are followed; zeno_count dwell times under zeno_dwell, or an endless
 * cascade, stop the run with $PU_ZENO.  No heap: all memory is in $P_sim_work.
 */
#ifndef $PU_SIM_H
#define $PU_SIM_H

#include "$P.h"

#ifdef __cplusplus
extern "C" {
#endif

#define $PU_RK_STAGES $STAGES

typedef enum {
  $PU_COMPLETED = 0,   /* reached t_end */
  $PU_ZENO = 1,        /* ever shorter dwell times or an endless cascade */
  $PU_CONSTRAINT = 2,  /* a validity constraint failed (see message) */
  $PU_MAX_EVENTS = 3,
  $PU_NONFINITE = 4,   /* the state became NaN or infinite */
  $PU_FAILED = 5       /* no initial mode, or an event with no guard */
} $P_status;

/* Defaults ($P_sim_defaults) are those of symhop.simulate.simulate. */
typedef struct {
  double t_end;           /* [s] */
  double step;            /* fixed RK8 step [s] */
  long max_events;
  casadi_real event_tol;  /* guards reaching zero within this many seconds join the bag */
  casadi_real abs_tol;    /* guard value taken as zero */
  double zeno_dwell;      /* [s] */
  int zeno_count;
  int n_chunk;            /* steps per time-grid chunk (symhop.kernel n_chunk) */
} $P_sim_config;

typedef struct {
  $P_status status;
  double t;               /* time of the last sample [s] */
  long n_events;
  int mode;
  casadi_real x[$PU_NX];
  char message[200];
} $P_sim_result;

typedef struct {
  $P_work w;
  casadi_real k[$PU_RK_STAGES][$PU_NX];
  casadi_real xi[$PU_NX];
} $P_sim_work;

/* Called for every sample Python records: the start, each step, each event (with
 * the mode and state after the transition). */
typedef void (*$P_sample_fn)(void *user, double t, const casadi_real *x, int mode);
/* Called for every transition: the bag rows of `source` and their guard values. */
typedef void (*$P_event_fn)(void *user, double t, int source, int target, int n,
                            const int *rows, const casadi_real *g);

void $P_sim_defaults($P_sim_config *config, double t_end);
/* One RK8 step of length h of the closed loop of `mode`: x1 = Phi_h(x) (x1 != x). */
void $P_rk8_step(int mode, const casadi_real *x, const casadi_real *p, casadi_real h,
                 casadi_real *x1, $P_sim_work *ws);
/* Simulate from x0 (mode0 < 0: the first mode containing x0); returns the status. */
$P_status $P_simulate(const $P_sim_config *config, const casadi_real *x0,
                      const casadi_real *p, int mode0, $P_sample_fn on_sample,
                      $P_event_fn on_event, void *user, $P_sim_work *ws,
                      $P_sim_result *result);

#ifdef __cplusplus
}
#endif
#endif /* $PU_SIM_H */
"""

SIM_SOURCE = r"""/* $P_sim.c -- fixed-step closed-loop simulator of "$SYSTEM" (symhop codegen).
 * Transcribes symhop.simulate.simulate; see $P_sim.h.  Do not edit. */
#include <math.h>
#include <stdio.h>

#include "$P_sim.h"

/* DOP853 tableau (scipy.integrate._ivp.dop853_coefficients), 12 stages. */
static const double $P_rk_a[$PU_RK_STAGES][$PU_RK_STAGES] = {
$RKA
};
static const double $P_rk_b[$PU_RK_STAGES] = {
$RKB
};

void $P_sim_defaults($P_sim_config *c, double t_end) {
  c->t_end = t_end;
  c->step = $STEP;
  c->max_events = $MAXEVENTS;
  c->event_tol = (casadi_real) $EVENTTOL;
  c->abs_tol = (casadi_real) $ABSTOL;
  c->zeno_dwell = $ZENODWELL;
  c->zeno_count = $ZENOCOUNT;
  c->n_chunk = $NCHUNK;
}

void $P_rk8_step(int mode, const casadi_real *x, const casadi_real *p, casadi_real h,
                 casadi_real *x1, $P_sim_work *ws) {
  int i, j, n;
  casadi_real a;
  for (i = 0; i < $PU_RK_STAGES; ++i) {
    for (n = 0; n < $PU_NX; ++n) ws->xi[n] = x[n];
    for (j = 0; j < i; ++j) {
      if ($P_rk_a[i][j] == 0.0) continue;
      a = h * (casadi_real) $P_rk_a[i][j];
      for (n = 0; n < $PU_NX; ++n) ws->xi[n] = ws->xi[n] + a * ws->k[j][n];
    }
    $P_closed_flow(mode, ws->xi, p, ws->k[i], &ws->w);
  }
  for (n = 0; n < $PU_NX; ++n) x1[n] = x[n];
  for (i = 0; i < $PU_RK_STAGES; ++i) {
    if ($P_rk_b[i] == 0.0) continue;
    a = h * (casadi_real) $P_rk_b[i];
    for (n = 0; n < $PU_NX; ++n) x1[n] = x1[n] + a * ws->k[i][n];
  }
}

/* x1 = Phi_tau(x) and the guards there (Python: _Run.point). */
static void $P_point(int m, const casadi_real *x, const casadi_real *p, casadi_real tau,
                     casadi_real *x1, casadi_real *g, casadi_real *gd, $P_sim_work *ws) {
  $P_rk8_step(m, x, p, tau, x1, ws);
  $P_guards(m, x1, p, g, gd, &ws->w);
}

/* Earliest tau in (0, h] where one of rows reaches zero (Python: _Run.localise). */
static casadi_real $P_localise(int m, const casadi_real *x, const casadi_real *p,
                               const int *rows, int n, const casadi_real *g0,
                               const casadi_real *g1, casadi_real h, $P_sim_work *ws) {
  casadi_real best = h, lo, hi, flo, fhi, tau, val, slope, next;
  casadi_real x1[$PU_NX], g[$PU_NROWS], gd[$PU_NROWS];
  int i, r, it, done, bracketed;
  for (i = 0; i < n; ++i) {
    r = rows[i];
    lo = 0; hi = h; flo = g0[r]; fhi = g1[r];
    if (flo <= 0) {
      /* at zero and rising (a fresh bounce): bracket from a short time in */
      lo = (casadi_real) 0.5 * hi;
      bracketed = 0;
      while (lo > (casadi_real) 1e-18) {
        $P_point(m, x, p, lo, x1, g, gd, ws);
        flo = g[r];
        if (flo > 0) { bracketed = 1; break; }
        lo *= (casadi_real) 0.25;
      }
      if (!bracketed) {
        if (best > 0) best = 0;
        continue;
      }
    }
    tau = flo != fhi ? lo + (hi - lo) * flo / (flo - fhi) : (casadi_real) 0.5 * (lo + hi);
    for (it = 0; it < 60; ++it) {
      $P_point(m, x, p, tau, x1, g, gd, ws);
      val = g[r]; slope = gd[r];
      if (val > 0) lo = tau; else hi = tau;
      next = slope != 0 ? tau - val / slope : (casadi_real) 0.5 * (lo + hi);
      if (!(lo <= next && next <= hi)) next = (casadi_real) 0.5 * (lo + hi);
      done = fabs(next - tau) < (casadi_real) 1e-15 || hi - lo < (casadi_real) 1e-15;
      tau = next;
      if (done) break;
    }
    if (tau < best) best = tau;
  }
  return best;
}

static int $P_finite(const casadi_real *x) {
  int n;
  for (n = 0; n < $PU_NX; ++n) if (!isfinite(x[n])) return 0;
  return 1;
}

static void $P_copy(const casadi_real *a, casadi_real *b, int n) {
  int i;
  for (i = 0; i < n; ++i) b[i] = a[i];
}

typedef struct {
  const $P_sim_config *c;
  const casadi_real *p;
  $P_sim_work *ws;
  $P_event_fn on_event;
  void *user;
  double last_event;
  int have_event, n_short;
  long n_events;
} $P_run;

/* Take the bag `rows` of *m at (t, x); follows cascades.  Returns -1 to go on, or
 * the status that stops the run (Python: the nested transition()). */
static int $P_transition($P_run *run, double t, int *m, casadi_real *x, casadi_real *g,
                         casadi_real *gd, int *rows, int n, char *message, size_t len) {
  int depth, target, bad = -1, i, r, first;
  for (depth = 0; depth < 4 * $PU_NROWS + 4; ++depth) {
    target = $P_take(*m, x, run->p, rows, n, &bad, &run->ws->w);
    if (target == $PU_ERR_CONSTRAINT) {
      int used = 0;
      first = 1;
      message[0] = 0;
      for (i = 0; i < n; ++i) {
        r = rows[i];
        if ($P_rows[*m][r].kind != $PU_ROW_CONSTRAINT) continue;
        used += snprintf(message + used, used < (int) len ? len - (size_t) used : 0, "%s%s",
                         first ? "" : "; ", $P_rows[*m][r].message);
        first = 0;
        if (used >= (int) len) break;
      }
      return $PU_CONSTRAINT;
    }
    if (target < 0) {
      snprintf(message, len, "mode %s has no guard for event %s", $P_modes[*m].name,
               bad >= 0 ? $P_labels[$P_rows[*m][bad].label] : "?");
      return $PU_FAILED;
    }
    if (run->on_event) run->on_event(run->user, t, *m, target, n, rows, g);
    run->n_events += 1;
    *m = target;
    if (depth == 0) {
      run->n_short = run->have_event && t - run->last_event < run->c->zeno_dwell
                     ? run->n_short + 1 : 0;
      run->last_event = t;
      run->have_event = 1;
    }
    $P_guards(*m, x, run->p, g, gd, &run->ws->w);
    n = $P_bag(*m, g, gd, run->c->event_tol, run->c->abs_tol, rows);
    if (n == 0) return -1;
  }
  snprintf(message, len, "endless cascade of events at t = %.12g s", t);
  return $PU_ZENO;
}

$P_status $P_simulate(const $P_sim_config *c, const casadi_real *x0, const casadi_real *p,
                      int mode0, $P_sample_fn on_sample, $P_event_fn on_event, void *user,
                      $P_sim_work *ws, $P_sim_result *res) {
  casadi_real x[$PU_NX], xs[$PU_NX], X[$PU_NX];
  casadi_real g[$PU_NROWS], gd[$PU_NROWS], G[$PU_NROWS], GD[$PU_NROWS], g0[$PU_NROWS];
  int rows[$PU_NROWS], n, nrow, m, j, jj, hit, bad, r, stop = -1;
  double t = 0, t0, t_end = c->t_end, h;
  long n_full;
  casadi_real tau;
  $P_run run;
  run.c = c; run.p = p; run.ws = ws; run.on_event = on_event; run.user = user;
  run.last_event = 0; run.have_event = 0; run.n_short = 0; run.n_events = 0;
  res->status = $PU_COMPLETED;
  snprintf(res->message, sizeof res->message, "reached t_end = %.12g s", t_end);
  $P_copy(x0, x, $PU_NX);
  m = mode0 >= 0 ? mode0 : $P_mode_select(x, p, &ws->w);
  if (m < 0 || m >= $PU_NMODES) {
    snprintf(res->message, sizeof res->message, "the initial state lies in no mode's domain");
    res->status = $PU_FAILED; res->t = t; res->mode = -1; res->n_events = 0;
    $P_copy(x, res->x, $PU_NX);
    return res->status;
  }
  if (on_sample) on_sample(user, t, x, m);
  $P_guards(m, x, p, g, gd, &ws->w);
  n = $P_bag(m, g, gd, c->event_tol, c->abs_tol, rows);
  if (n > 0) {
    stop = $P_transition(&run, t, &m, x, g, gd, rows, n, res->message, sizeof res->message);
    if (stop >= 0) { res->status = ($P_status) stop; t_end = t; }
  }
  while (t < t_end - 1e-12 * (t_end > 1.0 ? t_end : 1.0)) {
    nrow = $P_modes[m].n_rows;
    n_full = (long) floor((t_end - t) / c->step + 1e-9);
    if (n_full == 0) { h = t_end - t; n = 1; }
    else { h = c->step; n = n_full < c->n_chunk ? (int) n_full : c->n_chunk; }
    t0 = t;
    hit = -1; bad = -1;
    $P_copy(x, xs, $PU_NX);
    for (j = 0; j < n; ++j) {
      $P_point(m, xs, p, (casadi_real) h, X, G, GD, ws);
      if (!$P_finite(X)) { bad = j; break; }
      for (r = 0; r < nrow; ++r) if (G[r] <= 0) { hit = j; break; }
      if (hit >= 0) break;
      if (on_sample) on_sample(user, t0 + h * (double) (j + 1), X, m);
      $P_copy(X, xs, $PU_NX);
    }
    if (bad >= 0) {
      if (bad > 0) { $P_copy(xs, x, $PU_NX); t = t0 + h * (double) bad; }
      res->status = $PU_NONFINITE;
      snprintf(res->message, sizeof res->message, "state not finite after t = %.6g s",
               t0 + h * (double) bad);
      break;
    }
    if (hit < 0) {
      $P_copy(xs, x, $PU_NX);
      t = t0 + h * (double) n;
      continue;
    }
    if (hit > 0) { $P_copy(xs, x, $PU_NX); t = t0 + h * (double) hit; }
    $P_guards(m, x, p, g0, NULL, &ws->w);
    for (jj = 0, r = 0; r < nrow; ++r) if (G[r] <= 0) rows[jj++] = r;
    tau = $P_localise(m, x, p, rows, jj, g0, G, (casadi_real) h, ws);
    if (tau > 0) {
      $P_point(m, x, p, tau, X, g, gd, ws);
      $P_copy(X, x, $PU_NX);
    } else {
      $P_guards(m, x, p, g, gd, &ws->w);
    }
    t += tau;
    n = $P_bag(m, g, gd, c->event_tol, c->abs_tol, rows);
    if (n == 0) {  /* the root row itself, even if it sits a hair above zero */
      rows[0] = 0;
      for (r = 1; r < nrow; ++r) if (g[r] < g[rows[0]]) rows[0] = r;
      n = 1;
    }
    stop = $P_transition(&run, t, &m, x, g, gd, rows, n, res->message, sizeof res->message);
    if (on_sample) on_sample(user, t, x, m);
    if (stop >= 0) { res->status = ($P_status) stop; break; }
    if (run.n_short >= c->zeno_count) {
      res->status = $PU_ZENO;
      snprintf(res->message, sizeof res->message,
               "%d consecutive dwell times under %g s before t = %.12g s", run.n_short,
               c->zeno_dwell, t);
      break;
    }
    if (run.n_events >= c->max_events) {
      res->status = $PU_MAX_EVENTS;
      snprintf(res->message, sizeof res->message, "stopped after %ld events", run.n_events);
      break;
    }
  }
  res->t = t; res->mode = m; res->n_events = run.n_events;
  $P_copy(x, res->x, $PU_NX);
  return res->status;
}
"""
