/* sh_engine.c -- the symhop hybrid engine (see sh_engine.h).  Do not edit a copy:
 * symhop.engine compiles this file and `symhop codegen` ships it unchanged.
 *
 * The integrator is DOP853 (Hairer, Norsett & Wanner; the tableau of sh_tableau.h is
 * generated from scipy.integrate._ivp.dop853_coefficients) with its combined 5th/3rd
 * order error estimate, the step control of scipy's RungeKutta (safety 0.9, factors
 * 0.2..10, exponent -1/8) and the 7th-order dense output.  Events are located on the
 * dense output by bracketed Newton, using the exact time derivative of each row. */
#include <limits.h>
#include <math.h>
#include <string.h>

#include "sh_engine.h"
#include "sh_tableau.h"

int (*sh_poll_hook)(sh_real t) = 0;

#define SH_MAX_INTERP 16



typedef struct {
  const sh_model *md;
  const sh_config *cf;
  const sh_real *p;
  int n, nx, nrow;
  sh_real *K, *y, *yn, *yd, *F, *tmp, *xs;
  sh_real *g0, *gd0, *g1, *gd1, *g, *gd, *gi, *hd;
  int *bag;
  long evals;
  sh_output *out;
  long skip;
  int full;
} sh_run_t;

long sh_work_size(const sh_model *md, int variational) {
  long n = md->nx + (variational ? (long) md->nx * md->nx : 0);
  return n * (SH_SE + 7 + 5) + (long) md->nrow * (6 + SH_MAX_INTERP + 2) + md->nrow + md->ndomain + 8;
}

static int sh_deriv(sh_run_t *r, int m, const sh_real *z, sh_real *dz) {
  r->evals++;
  if (r->cf->variational) return r->md->vflow(m, z, r->p, dz);
  return r->md->flow(m, z, r->p, dz);
}

static int sh_finite(const sh_real *v, int n) {
  int i;
  for (i = 0; i < n; ++i) if (!isfinite(v[i])) return 0;
  return 1;
}

static sh_real sh_rms(const sh_real *v, const sh_real *scale, int n) {
  sh_real s = 0.0;
  int i;
  for (i = 0; i < n; ++i) { sh_real q = v[i] / scale[i]; s += q * q; }
  return sqrt(s / n);
}

/* Hairer's initial step (scipy's select_initial_step, error order 7). */
static int sh_initial_step(sh_run_t *r, int m, sh_real *h) {
  int i, n = r->n;
  const sh_config *c = r->cf;
  sh_real *f0 = r->K, *scale = r->xs, *f1 = r->yd;
  sh_real d0, d1, d2, h0, h1;
  if (c->fixed_step > 0) { *h = c->fixed_step; return 0; }
  for (i = 0; i < n; ++i) scale[i] = c->atol + fabs(r->y[i]) * c->rtol;
  d0 = sh_rms(r->y, scale, n);
  d1 = sh_rms(f0, scale, n);
  h0 = (d0 < 1e-5 || d1 < 1e-5) ? 1e-6 : 0.01 * d0 / d1;
  for (i = 0; i < n; ++i) r->tmp[i] = r->y[i] + h0 * f0[i];
  if (sh_deriv(r, m, r->tmp, f1)) return -1;
  for (i = 0; i < n; ++i) r->tmp[i] = f1[i] - f0[i];
  d2 = sh_rms(r->tmp, scale, n) / h0;
  if (d1 <= 1e-15 && d2 <= 1e-15) h1 = fmax(1e-6, h0 * 1e-3);
  else h1 = pow(0.01 / fmax(d1, d2), 1.0 / 8.0);
  *h = fmin(100.0 * h0, h1);
  if (!isfinite(*h) || *h <= 0) *h = 1e-6;
  return 0;
}

/* The Runge-Kutta stages K[from..to) of a step of length h from y (the tableau's rows
 * SH_A[s]): the step's own stages and the extra ones of the dense output.  0, or -1. */
static int sh_stages(sh_run_t *r, int m, sh_real h, int from, int to) {
  int s, j, i, n = r->n;
  sh_real *K = r->K;
  for (s = from; s < to; ++s) {
    for (i = 0; i < n; ++i) {
      sh_real acc = 0.0;
      for (j = 0; j < s; ++j) acc += SH_A[s][j] * K[j * n + i];
      r->tmp[i] = r->y[i] + h * acc;
    }
    if (sh_deriv(r, m, r->tmp, K + s * n)) return -1;
  }
  return 0;
}

/* One DOP853 step of length h from y (K[0] = f(y)); writes yn, K[12] = f(yn) and
 * returns the error norm (0 for fixed steps), INFINITY when not finite, -1 on error. */
static sh_real sh_step(sh_run_t *r, int m, sh_real h) {
  int s, i, n = r->n;
  sh_real *K = r->K, e5 = 0.0, e3 = 0.0;
  const sh_config *c = r->cf;
  if (sh_stages(r, m, h, 1, SH_S)) return -1.0;
  for (i = 0; i < n; ++i) {
    sh_real acc = 0.0;
    for (s = 0; s < SH_S; ++s) acc += SH_B[s] * K[s * n + i];
    r->yn[i] = r->y[i] + h * acc;
  }
  if (!sh_finite(r->yn, n)) return INFINITY;
  if (sh_deriv(r, m, r->yn, K + SH_S * n)) return -1.0;
  if (!sh_finite(K + SH_S * n, n)) return INFINITY;
  if (c->fixed_step > 0) return 0.0;
  for (i = 0; i < n; ++i) {
    sh_real a5 = 0.0, a3 = 0.0, scale = c->atol + fmax(fabs(r->y[i]), fabs(r->yn[i])) * c->rtol;
    for (s = 0; s <= SH_S; ++s) { a5 += SH_E5[s] * K[s * n + i]; a3 += SH_E3[s] * K[s * n + i]; }
    a5 /= scale; a3 /= scale;
    e5 += a5 * a5; e3 += a3 * a3;
  }
  if (e5 == 0.0 && e3 == 0.0) return 0.0;
  return fabs(h) * e5 / sqrt((e5 + 0.01 * e3) * n);
}

/* The dense-output coefficients F of the step y -> yn of length h. */
static int sh_dense_build(sh_run_t *r, int m, sh_real h) {
  int j, i, k, n = r->n;
  sh_real *K = r->K, *F = r->F;
  if (sh_stages(r, m, h, SH_S + 1, SH_SE)) return -1;
  for (i = 0; i < n; ++i) {
    sh_real dy = r->yn[i] - r->y[i];
    F[i] = dy;
    F[n + i] = h * K[i] - dy;
    F[2 * n + i] = 2.0 * dy - h * (K[SH_S * n + i] + K[i]);
    for (k = 0; k < 4; ++k) {
      sh_real acc = 0.0;
      for (j = 0; j < SH_SE; ++j) acc += SH_D[k][j] * K[j * n + i];
      F[(3 + k) * n + i] = h * acc;
    }
  }
  return 0;
}

/* The dense output at theta in [0, 1] of the step (scipy's Dop853DenseOutput). */
static void sh_dense(const sh_run_t *r, sh_real theta, sh_real *out) {
  int i, k, n = r->n;
  for (i = 0; i < n; ++i) {
    sh_real acc = 0.0;
    for (k = 6; k >= 0; --k) {
      acc += r->F[k * n + i];
      acc *= ((6 - k) % 2 == 0) ? theta : 1.0 - theta;
    }
    out[i] = r->y[i] + acc;
  }
}

static int sh_kind(const sh_run_t *r, int m, int row) {
  return r->md->row_kind[m * r->nrow + row];
}

/* Append a sample (forced samples always land; others every stride-th).  A full
 * buffer drops every other sample and doubles the stride: memory stays bounded. */
static void sh_sample(sh_run_t *r, sh_real t, const sh_real *x, int m, int force) {
  sh_output *o = r->out;
  long i;
  if (o->cap_samples < 2) return;
  if (!force && (++r->skip % o->stride) != 0) return;
  if (o->grow && o->n_samples == o->cap_samples && o->cap_samples < r->cf->max_samples) {
    r->full = 1; /* the caller gives a larger buffer and runs again */
    return;
  }
  if (o->n_samples == o->cap_samples) {
    long keep = 0;
    for (i = 0; i < o->n_samples; i += 2, ++keep) {
      o->s_t[keep] = o->s_t[i];
      o->s_mode[keep] = o->s_mode[i];
      memcpy(o->s_x + keep * r->nx, o->s_x + i * r->nx, sizeof(sh_real) * r->nx);
    }
    o->n_samples = keep;
    if (o->stride < LONG_MAX / 2) o->stride *= 2; /* (a tiny buffer fills often) */
  }
  o->s_t[o->n_samples] = t;
  o->s_mode[o->n_samples] = m;
  memcpy(o->s_x + o->n_samples * r->nx, x, sizeof(sh_real) * r->nx);
  o->n_samples++;
}

/* Rows that fire now: at zero (within event_tol seconds of travel, or guard_tol) and
 * falling, or past zero by more than that band.  A row inside the band but rising does
 * not fire: a leg that touched (or left) a hair before its neighbour.  Only guard and
 * constraint rows form bags; observers never do. */
int sh_bag(const sh_model *md, sh_real event_tol, sh_real guard_tol, int mode,
           const sh_real *g, const sh_real *gd, int *rows) {
  int k, nb = 0;
  if (mode < 0 || mode >= md->nmode) return 0;
  for (k = 0; k < md->nrow; ++k) {
    int kind = md->row_kind[mode * md->nrow + k];
    sh_real band;
    if (kind != SH_ROW_GUARD && kind != SH_ROW_CONSTRAINT) continue;
    band = event_tol * fabs(gd[k]) + guard_tol;
    if (g[k] < -band || (fabs(g[k]) <= band && gd[k] < 0.0)) rows[nb++] = k;
  }
  return nb;
}

int sh_take(const sh_model *md, int mode, sh_real *x, const sh_real *p, const int *rows,
            int n, sh_real *scratch, int *bad) {
  int i, target = mode;
  if (mode < 0 || mode >= md->nmode) return -1;
  for (i = 0; i < n; ++i)
    if (md->row_kind[mode * md->nrow + rows[i]] != SH_ROW_GUARD) {
      if (bad) *bad = rows[i];
      return -2;
    }
  for (i = 0; i < n; ++i) {
    int guard = md->row_ref[mode * md->nrow + rows[i]];
    if (md->guard_reset[guard]) {
      if (md->reset(guard, x, p, scratch)) return -3;
      memcpy(x, scratch, sizeof(sh_real) * md->nx);
    }
  }
  for (i = 0; i < n; ++i) {
    int guard = md->row_ref[mode * md->nrow + rows[i]];
    target = md->label_next[target * md->nlabel + md->guard_label[guard]];
    if (target < 0) {
      if (bad) *bad = rows[i];
      return -1;
    }
  }
  return target;
}

static int sh_bag_of(sh_run_t *r, int m, const sh_real *g, const sh_real *gd) {
  return sh_bag(r->md, r->cf->event_tol, r->cf->guard_tol, m, g, gd, r->bag);
}

/* Take the bag r->bag[0..nb) of mode *m at time t, then every bag that the new mode
 * fires at once (a cascade).  The state is r->y (x, then Phi). */
static sh_status sh_transition(sh_run_t *r, int *m, sh_real t, int nb, sh_result *res) {
  sh_output *o = r->out;
  int depth, i, j, nx = r->nx, bad = -1;
  for (depth = 0; depth < r->cf->cascade_limit; ++depth) {
    int target;
    long e = o->n_events;
    if (nb == 0) return SH_COMPLETED;
    if (e < o->cap_events) {
      o->e_t[e] = t;
      o->e_source[e] = *m;
      o->e_nbag[e] = nb;
      for (i = 0; i < r->nrow; ++i) {
        o->e_rows[e * r->nrow + i] = i < nb ? r->bag[i] : -1;
        o->e_g[e * r->nrow + i] = i < nb ? r->g[r->bag[i]] : 0.0;
      }
      memcpy(o->e_xb + e * nx, r->y, sizeof(sh_real) * nx);
      if (r->cf->variational && o->e_phi)
        memcpy(o->e_phi + e * nx * nx, r->y + nx, sizeof(sh_real) * nx * nx);
    }
    target = sh_take(r->md, *m, r->y, r->p, r->bag, nb, r->xs, &bad);
    if (target == -2) { res->detail = bad; return SH_CONSTRAINT; }
    if (target < 0) { res->detail = bad; return SH_FAILED; }
    if (r->cf->variational)
      for (i = 0; i < nx; ++i)
        for (j = 0; j < nx; ++j) r->y[nx + j * nx + i] = (i == j) ? 1.0 : 0.0;
    if (e < o->cap_events) {
      o->e_target[e] = target;
      memcpy(o->e_x + e * nx, r->y, sizeof(sh_real) * nx);
    }
    o->n_events++;
    if (o->grow && o->n_events >= o->cap_events && o->cap_events <= r->cf->max_events)
      r->full = 1;
    *m = target;
    if (!sh_finite(r->y, nx)) return SH_NONFINITE;
    if (r->md->rows(*m, r->y, r->p, r->g, r->gd)) return SH_FAILED;
    nb = sh_bag_of(r, *m, r->g, r->gd);
  }
  return SH_ZENO;
}

/* The first crossing of row k inside the step, as theta in [0, 1], or -1.  `vals` are
 * the row's values at the nodes th[0..nn); the root is refined on the dense output by
 * bracketed Newton with the row's exact time derivative. */
static sh_real sh_root(sh_run_t *r, int m, int k, const sh_real *th, const sh_real *vals,
                       int nn, sh_real h, int at_zero) {
  int j, it;
  sh_real lo = -1, hi = -1, flo = 0, fhi = 0, tau, tol = r->cf->time_tol / fabs(h);
  int from_zero = 0;
  /* at_zero: the row starts at zero (within its band), 1 not rising (a leg resting on
   * the ground), 2 rising (just reset).  Once a node is clearly below zero (beyond
   * guard_tol) without a positive node before it, the row has crossed: 1 at once, 2 at
   * its first return below zero even when no node sees it positive (a bounce below
   * resolution).  A row that stays at zero (a constant switch function) never fires. */
  for (j = 1; j < nn; ++j) {
    if (vals[j - 1] > 0.0 && vals[j] <= 0.0) {
      lo = th[j - 1]; hi = th[j]; flo = vals[j - 1]; fhi = vals[j];
      break;
    }
    if (at_zero && vals[j] < -r->cf->guard_tol) {
      int i, seen = 0;
      for (i = 1; i < j; ++i) seen |= vals[i] > 0.0;
      if (!seen) {
        lo = th[0]; hi = th[j]; flo = r->cf->guard_tol; fhi = vals[j]; from_zero = 1;
        break;
      }
    }
  }
  if (hi < 0) return -1.0;
  if (from_zero && at_zero == 1) return lo;
  tau = (flo != fhi) ? lo + (hi - lo) * flo / (flo - fhi) : 0.5 * (lo + hi);
  for (it = 0; it < 60; ++it) {
    sh_real val, slope, nw;
    int done;
    sh_dense(r, tau, r->yd);
    if (r->md->rows(m, r->yd, r->p, r->g, r->gd)) return -2.0;
    val = r->g[k];
    slope = r->gd[k] * h;
    if (val > 0.0) lo = tau; else hi = tau;
    nw = (slope != 0.0) ? tau - val / slope : 0.5 * (lo + hi);
    if (!(lo <= nw && nw <= hi)) nw = 0.5 * (lo + hi);
    done = fabs(nw - tau) < tol || hi - lo < tol;
    tau = nw;
    if (done) break;
  }
  return tau;
}

/* Could row k cross zero inside the step although both ends are positive?  The cubic
 * Hermite interpolant of its end values and exact slopes dips to zero or below. */
static int sh_may_graze(sh_real g0, sh_real d0, sh_real g1, sh_real d1, int npts) {
  int j;
  for (j = 1; j <= npts; ++j) {
    sh_real s = (sh_real) j / (npts + 1), s2 = s * s, s3 = s2 * s;
    sh_real v = (2 * s3 - 3 * s2 + 1) * g0 + (s3 - 2 * s2 + s) * d0 + (-2 * s3 + 3 * s2) * g1
                + (s3 - s2) * d1;
    if (v <= 0.0) return 1;
  }
  return 0;
}

static void sh_observe(sh_run_t *r, sh_real t, const sh_real *x, int row, int m) {
  sh_output *o = r->out;
  if (o->n_obs < o->cap_obs) {
    o->o_t[o->n_obs] = t;
    o->o_row[o->n_obs] = row;
    o->o_mode[o->n_obs] = m;
    memcpy(o->o_x + o->n_obs * r->nx, x, sizeof(sh_real) * r->nx);
  }
  o->n_obs++;
  if (o->grow && o->n_obs >= o->cap_obs && o->cap_obs < r->cf->max_samples) r->full = 1;
}

static void sh_layout(sh_run_t *r, sh_real *w) {
  int n = r->n, nr = r->nrow;
  r->K = w; w += (long) SH_SE * n;
  r->F = w; w += 7L * n;
  r->y = w; w += n;
  r->yn = w; w += n;
  r->yd = w; w += n;
  r->tmp = w; w += n;
  r->xs = w; w += n;
  r->g0 = w; w += nr;
  r->gd0 = w; w += nr;
  r->g1 = w; w += nr;
  r->gd1 = w; w += nr;
  r->g = w; w += nr;
  r->gd = w; w += nr;
  r->gi = w; w += (long) nr * (SH_MAX_INTERP + 2);
  r->hd = w; w += r->md->ndomain;
  r->bag = (int *) w; /* nrow ints fit in nrow doubles */
}

/* Samples on the grid k * sample_dt in (t0, t1] of the current step. */
static void sh_grid(sh_run_t *r, sh_real t0, sh_real h, sh_real t1, int m) {
  sh_real dt = r->cf->sample_dt, tk;
  long k = (long) floor(t0 / dt) + 1;
  for (tk = k * dt; tk <= t1 + 1e-15 * fabs(t1); tk = (++k) * dt) {
    sh_dense(r, (tk - t0) / h, r->yd);
    sh_sample(r, tk, r->yd, m, 1);
  }
}

int sh_mode_of(const sh_model *md, const sh_real *x, const sh_real *p, sh_real *h) {
  int m, j;
  for (m = 0; m < md->nmode; ++m) {
    if (md->domain(m, x, p, h)) return -1;
    for (j = 0; j < md->ndomain && h[j] >= 0.0; ++j) {}
    if (j == md->ndomain) return m;
  }
  return -1;
}

/* One accepted step of length *h from (t, r->y) in mode m, rejecting and shrinking while
 * the error is too large: r->yn and K[SH_S] hold the result, *tn its end time (exactly
 * t_end when clipped), *err its error norm and *rejected whether a step was rejected (2:
 * for a non-finite error).  SH_COMPLETED, or the status that stops the run (res->value:
 * the step size that failed). */
static sh_status sh_accept(sh_run_t *r, int m, sh_real t, sh_real *h, sh_real *tn,
                           sh_real *err, int *rejected, sh_result *res) {
  const sh_config *c = r->cf;
  for (;;) {
    sh_real hmin = fmax(c->h_min, 10.0 * (nextafter(t, INFINITY) - t));
    if (c->h_max > 0 && *h > c->h_max) *h = c->h_max;
    if (*h < hmin && c->fixed_step <= 0) {
      res->value = *h;
      return *rejected == 2 ? SH_NONFINITE : SH_STEP_SIZE;
    }
    *tn = t + *h;
    if (*tn > c->t_end) { *tn = c->t_end; *h = *tn - t; }
    *err = sh_step(r, m, *h);
    if (*err < 0) return SH_FAILED;
    if (c->fixed_step > 0) return isfinite(*err) ? SH_COMPLETED : SH_NONFINITE;
    if (*err < 1.0) return SH_COMPLETED;
    *h *= isfinite(*err) ? fmax(0.2, 0.9 * pow(*err, -1.0 / 8.0)) : 0.2;
    *rejected = isfinite(*err) ? 1 : 2;
    res->n_rejected++;
  }
}

/* The rows that cross inside the accepted step [t, t + h] of mode m: end values, then
 * interior dense points when an end is non-positive or the Hermite interpolant of a row
 * dips (grazing).  *best (fraction of h) and *best_row: the earliest guard or constraint
 * crossing (-1: none); recording observers crossing before it are recorded here; *dense:
 * whether the dense output was built.  SH_COMPLETED or SH_FAILED. */
static sh_status sh_scan(sh_run_t *r, int m, sh_real t, sh_real h, int interp,
                         sh_real *best, int *best_row, int *dense) {
  const sh_config *c = r->cf;
  sh_real th[SH_MAX_INTERP + 2];
  int k, need = 0, nn = 2;
  if (r->md->rows(m, r->yn, r->p, r->g1, r->gd1)) return SH_FAILED;
  for (k = 0; k < r->nrow; ++k) {
    int kind = sh_kind(r, m, k);
    if (kind == SH_ROW_NONE) continue;
    if (r->g1[k] <= 0.0) need = 1;
    else if (r->g0[k] > 0.0 && interp > 0 &&
             sh_may_graze(r->g0[k], r->gd0[k] * h, r->g1[k], r->gd1[k] * h, interp))
      need = 1;
  }
  if (need || c->sample_dt > 0) {
    if (sh_dense_build(r, m, h)) return SH_FAILED;
    *dense = 1;
  }
  if (!need) return SH_COMPLETED;
  th[0] = 0.0;
  for (k = 0; k < r->nrow; ++k) r->gi[k] = r->g0[k];
  for (nn = 1; nn <= interp; ++nn) {
    th[nn] = (sh_real) nn / (interp + 1);
    sh_dense(r, th[nn], r->yd);
    if (r->md->rows(m, r->yd, r->p, r->gi + nn * r->nrow, r->g)) return SH_FAILED;
  }
  th[nn] = 1.0;
  for (k = 0; k < r->nrow; ++k) r->gi[nn * r->nrow + k] = r->g1[k];
  nn++;
  for (k = 0; k < r->nrow; ++k) {
    int kind = sh_kind(r, m, k), j, at_zero = 0;
    sh_real vals[SH_MAX_INTERP + 2], root;
    if (kind == SH_ROW_NONE) continue;
    for (j = 0; j < nn; ++j) vals[j] = r->gi[j * r->nrow + k];
    /* a guard at zero and not rising at the step's start fires (a leg resting on
     * the ground); an observer must start strictly positive (a section at x0) */
    if ((kind == SH_ROW_GUARD || kind == SH_ROW_CONSTRAINT) &&
        fabs(r->g0[k]) <= c->event_tol * fabs(r->gd0[k]) + c->guard_tol)
      at_zero = r->gd0[k] <= 0.0 ? 1 : 2;
    root = sh_root(r, m, k, th, vals, nn, h, at_zero);
    if (root < -1.5) return SH_FAILED;
    if (root < 0 || kind == SH_ROW_OBSERVER) continue; /* observers: recorded below */
    if (root < *best) { *best = root; *best_row = k; }
  }
  /* non-terminal observers crossing before the earliest event */
  for (k = 0; k < r->nrow; ++k) {
    int j;
    sh_real vals[SH_MAX_INTERP + 2], root;
    if (sh_kind(r, m, k) != SH_ROW_OBSERVER) continue;
    for (j = 0; j < nn; ++j) vals[j] = r->gi[j * r->nrow + k];
    root = sh_root(r, m, k, th, vals, nn, h, 0);
    if (root < -1.5) return SH_FAILED;
    if (root >= 0 && root <= *best) {
      sh_dense(r, root, r->yd);
      sh_observe(r, t + root * h, r->yd, k, m);
    }
  }
  return SH_COMPLETED;
}

/* Move to the earliest crossing (fraction `best` of the step [*t, *t + h], row
 * `best_row`) and take it: a terminal observer stops the run (SH_OBSERVER), a bag of
 * guards is taken with its cascade (sh_transition), then the Zeno and event limits are
 * checked.  SH_COMPLETED means: go on from the new mode *m at the new time *t. */
static sh_status sh_event(sh_run_t *r, int *m, sh_real *t, sh_real h, sh_real best,
                          int best_row, sh_real *last_event, long *short_dwells,
                          sh_result *res) {
  const sh_config *c = r->cf;
  sh_real tev = *t + best * h;
  sh_status st;
  int nb;
  if (c->sample_dt > 0) sh_grid(r, *t, h, tev, *m);
  sh_dense(r, best, r->yd);
  memcpy(r->y, r->yd, sizeof(sh_real) * r->n);
  *t = tev;
  if (r->md->rows(*m, r->y, r->p, r->g, r->gd)) return SH_FAILED;
  if (sh_kind(r, *m, best_row) == SH_ROW_TERMINAL) {
    sh_observe(r, *t, r->y, best_row, *m);
    res->detail = best_row;
    sh_sample(r, *t, r->y, *m, 1);
    return SH_OBSERVER;
  }
  nb = sh_bag_of(r, *m, r->g, r->gd);
  if (nb == 0) { r->bag[0] = best_row; nb = 1; } /* the root row, a hair above zero */
  *short_dwells = (*t - *last_event < c->zeno_dwell) ? *short_dwells + 1 : 0;
  res->value = *t - *last_event;
  *last_event = *t;
  st = sh_transition(r, m, *t, nb, res);
  sh_sample(r, *t, r->y, *m, 1);
  if (st != SH_COMPLETED) return st;
  if (*short_dwells >= c->zeno_count) { res->detail = -1; return SH_ZENO; }
  if (r->out->n_events >= c->max_events) return SH_MAX_EVENTS;
  return SH_COMPLETED;
}

/* Set up the run state and the starting mode; take the bags firing at t = 0. */
static sh_status sh_start(sh_run_t *r, const sh_real *z0, int *m, sh_result *res) {
  const sh_model *md = r->md;
  sh_output *out = r->out;
  sh_status st = SH_COMPLETED;
  int nb;
  memcpy(r->y, z0, sizeof(sh_real) * r->n);
  out->n_samples = out->n_events = out->n_obs = 0;
  out->stride = 1;
  if (*m < 0) {
    *m = sh_mode_of(md, r->y, r->p, r->hd);
    if (*m < 0) { res->detail = -2; *m = 0; return SH_FAILED; }
  }
  sh_sample(r, 0.0, r->y, *m, 1);
  /* rows already firing at the start */
  if (md->rows(*m, r->y, r->p, r->g, r->gd)) return SH_FAILED;
  nb = sh_bag_of(r, *m, r->g, r->gd);
  if (nb) {
    st = sh_transition(r, m, 0.0, nb, res);
    if (out->n_events) out->s_mode[out->n_samples - 1] = *m;
    if (out->n_events) memcpy(out->s_x + (out->n_samples - 1) * r->nx, r->y,
                              sizeof(sh_real) * r->nx);
  }
  return st;
}

/* A fresh start in mode m after an event (or at t = 0): rows, f, the initial step. */
static sh_status sh_restart(sh_run_t *r, int m, sh_real *h) {
  if (r->md->rows(m, r->y, r->p, r->g0, r->gd0)) return SH_FAILED;
  if (sh_deriv(r, m, r->y, r->K)) return SH_FAILED;
  if (!sh_finite(r->K, r->n)) return SH_NONFINITE;
  if (sh_initial_step(r, m, h)) return SH_FAILED;
  return SH_COMPLETED;
}

sh_status sh_run(const sh_model *md, const sh_config *c, const sh_real *p, const sh_real *z0,
                 int mode0, sh_real *work, sh_output *out, sh_result *res, sh_real *z_final) {
  sh_run_t run, *r = &run;
  sh_status st;
  int m = mode0, interp = c->interp_points;
  sh_real t = 0.0, h = 0.0, last_event = -INFINITY;
  long short_dwells = 0;
  memset(res, 0, sizeof(*res));
  r->md = md; r->cf = c; r->p = p; r->out = out; r->evals = 0; r->skip = 0; r->full = 0;
  r->nx = md->nx; r->nrow = md->nrow;
  r->n = md->nx + (c->variational ? md->nx * md->nx : 0);
  sh_layout(r, work);
  if (interp > SH_MAX_INTERP) interp = SH_MAX_INTERP;
  if (interp < 0) interp = 0;
  st = sh_start(r, z0, &m, res);
  if (st == SH_COMPLETED) st = sh_restart(r, m, &h);
  while (st == SH_COMPLETED && t < c->t_end) {
    sh_real err = 0.0, tn = t, best = 2.0;
    int rejected = 0, dense = 0, best_row = -1;
    if (r->full) { st = SH_BUFFER; break; }
    if (res->n_steps >= c->max_steps) { st = SH_MAX_STEPS; break; }
    if (sh_poll_hook && res->n_steps % SH_POLL_STEPS == 0 && sh_poll_hook(t)) {
      st = SH_INTERRUPTED; break;
    }
    st = sh_accept(r, m, t, &h, &tn, &err, &rejected, res);
    if (st != SH_COMPLETED) break;
    res->n_steps++;
    st = sh_scan(r, m, t, h, interp, &best, &best_row, &dense);
    if (st != SH_COMPLETED) break;
    if (best_row >= 0) {  /* the earliest crossing: move to it, take it, start afresh */
      st = sh_event(r, &m, &t, h, best, best_row, &last_event, &short_dwells, res);
      if (st == SH_COMPLETED) st = sh_restart(r, m, &h);
      continue;
    }
    /* no event in the step: accept it */
    if (dense && c->sample_dt > 0) sh_grid(r, t, h, tn, m);
    t = tn;
    memcpy(r->y, r->yn, sizeof(sh_real) * r->n);
    memcpy(r->K, r->K + SH_S * r->n, sizeof(sh_real) * r->n);
    memcpy(r->g0, r->g1, sizeof(sh_real) * r->nrow);
    memcpy(r->gd0, r->gd1, sizeof(sh_real) * r->nrow);
    if (c->sample_dt <= 0) sh_sample(r, t, r->y, m, t >= c->t_end);
    if (!sh_finite(r->y, r->nx)) { st = SH_NONFINITE; break; }
    if (c->fixed_step <= 0) {
      sh_real f = err == 0.0 ? 10.0 : fmin(10.0, 0.9 * pow(err, -1.0 / 8.0));
      if (rejected) f = fmin(1.0, f);
      h *= f;
    }
  }
  if (r->full && st != SH_FAILED) st = SH_BUFFER;
  res->status = st;
  res->t = t;
  res->mode = m;
  res->n_evals = r->evals;
  memcpy(z_final, r->y, sizeof(sh_real) * r->n);
  if (out->n_samples == 0 || out->s_t[out->n_samples - 1] != t) sh_sample(r, t, r->y, m, 1);
  return st;
}
