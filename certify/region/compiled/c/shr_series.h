/* shr_series.h -- Taylor-mode automatic differentiation on interval coefficients.
 *
 * A node's series is a row w[0..K-1] of intervals (w[j] encloses the j-th Taylor
 * coefficient).  shs_<op>(w, u, v, k) computes coefficient k of the node from
 * coefficients <= k of its arguments (and < k of itself): the classical recurrences of
 * the automatic Taylor method (Moore 1966; Jorba & Zou 2005), each an identity of
 * power series evaluated in the interval arithmetic of shr_ivl.h, so every computed
 * interval contains the exact coefficient when the inputs' intervals contain theirs.
 * k = 0 is plain interval evaluation.
 */
#ifndef SHR_SERIES_H
#define SHR_SERIES_H

#include "shr_ivl.h"

static inline shr_iv shs_idx(shr_iv a, int j) { return shr_scale(a, (double)j); }
static inline shr_iv shs_over(shr_iv a, int k) { return shr_div(a, shr_pt((double)k)); }

static inline void shs_const(shr_iv *w, shr_iv c, int k) { w[k] = k == 0 ? c : shr_zero(); }
static inline void shs_add(shr_iv *w, const shr_iv *u, const shr_iv *v, int k) { w[k] = shr_add(u[k], v[k]); }
static inline void shs_sub(shr_iv *w, const shr_iv *u, const shr_iv *v, int k) { w[k] = shr_sub(u[k], v[k]); }
static inline void shs_neg(shr_iv *w, const shr_iv *u, int k) { w[k] = shr_neg(u[k]); }
static inline void shs_twice(shr_iv *w, const shr_iv *u, int k) { w[k] = shr_add(u[k], u[k]); }

static inline void shs_mul(shr_iv *w, const shr_iv *u, const shr_iv *v, int k) {
  shr_iv acc = shr_mul(u[0], v[k]);
  for (int j = 1; j <= k; j++) acc = shr_add(acc, shr_mul(u[j], v[k - j]));
  w[k] = acc;
}

/* w = c v with c constant in time (c_j = 0 for j > 0): w_k = c_0 v_k */
static inline void shs_mul_timeless(shr_iv *w, const shr_iv *c, const shr_iv *v, int k) {
  w[k] = shr_mul(c[0], v[k]);
}

/* (u^2)_k = 2 sum_{j < k/2} u_j u_{k-j} + [k even] u_{k/2}^2 */
static inline shr_iv shs_sq_at(const shr_iv *u, int k) {
  shr_iv acc = shr_zero();
  for (int j = 0; 2 * j < k; j++) acc = shr_add(acc, shr_mul(u[j], u[k - j]));
  acc = shr_add(acc, acc);
  if (k % 2 == 0) acc = shr_add(acc, shr_sqr(u[k / 2]));
  return acc;
}
static inline void shs_sq(shr_iv *w, const shr_iv *u, int k) { w[k] = shs_sq_at(u, k); }

/* w = u / v: w_k = (u_k - sum_{j<k} w_j v_{k-j}) / v_0 */
static inline void shs_div(shr_iv *w, const shr_iv *u, const shr_iv *v, int k) {
  shr_iv acc = u[k];
  for (int j = 0; j < k; j++) acc = shr_sub(acc, shr_mul(w[j], v[k - j]));
  w[k] = shr_div(acc, v[0]);
}

/* w = u / c with c constant in time: w_k = u_k / c_0 */
static inline void shs_div_timeless(shr_iv *w, const shr_iv *u, const shr_iv *c, int k) {
  w[k] = shr_div(u[k], c[0]);
}

static inline void shs_inv(shr_iv *w, const shr_iv *v, int k) {
  shr_iv acc = k == 0 ? shr_pt(1.0) : shr_zero();
  for (int j = 0; j < k; j++) acc = shr_sub(acc, shr_mul(w[j], v[k - j]));
  w[k] = shr_div(acc, v[0]);
}

/* w = exp(u): w' = u' w, so k w_k = sum_{j=1}^k j u_j w_{k-j} */
static inline void shs_exp(shr_iv *w, const shr_iv *u, int k) {
  if (k == 0) { w[0] = shr_exp(u[0]); return; }
  shr_iv acc = shr_zero();
  for (int j = 1; j <= k; j++) acc = shr_add(acc, shr_mul(shs_idx(u[j], j), w[k - j]));
  w[k] = shs_over(acc, k);
}

/* w = log(u): u w' = u', so u_0 w_k = u_k - (1/k) sum_{j=1}^{k-1} j w_j u_{k-j} */
static inline void shs_log(shr_iv *w, const shr_iv *u, int k) {
  if (k == 0) { w[0] = shr_log(u[0]); return; }
  shr_iv acc = shr_zero();
  for (int j = 1; j < k; j++) acc = shr_add(acc, shr_mul(shs_idx(w[j], j), u[k - j]));
  w[k] = shr_div(shr_sub(u[k], shs_over(acc, k)), u[0]);
}

/* w = sqrt(u): w^2 = u, so 2 w_0 w_k = u_k - sum_{j=1}^{k-1} w_j w_{k-j} */
static inline void shs_sqrt(shr_iv *w, const shr_iv *u, int k) {
  if (k == 0) { w[0] = shr_sqrt(u[0]); return; }
  shr_iv acc = u[k];
  for (int j = 1; j < k; j++) acc = shr_sub(acc, shr_mul(w[j], w[k - j]));
  w[k] = shr_div(acc, shr_add(w[0], w[0]));
}

/* s = sin(u), c = cos(u): s' = u' c, c' = -u' s */
static inline void shs_sincos(shr_iv *s, shr_iv *c, const shr_iv *u, int k) {
  if (k == 0) { s[0] = shr_sin(u[0]); c[0] = shr_cos(u[0]); return; }
  shr_iv as = shr_zero(), ac = shr_zero();
  for (int j = 1; j <= k; j++) {
    shr_iv ju = shs_idx(u[j], j);
    as = shr_add(as, shr_mul(ju, c[k - j]));
    ac = shr_add(ac, shr_mul(ju, s[k - j]));
  }
  s[k] = shs_over(as, k);
  c[k] = shr_neg(shs_over(ac, k));
}

/* w = tanh(u), q = 1 - w^2: w' = u' q */
static inline void shs_tanh(shr_iv *w, shr_iv *q, const shr_iv *u, int k) {
  if (k == 0) {
    w[0] = shr_tanh(u[0]);
    q[0] = shr_sub(shr_pt(1.0), shr_sqr(w[0]));
    return;
  }
  shr_iv acc = shr_zero();
  for (int j = 1; j <= k; j++) acc = shr_add(acc, shr_mul(shs_idx(u[j], j), q[k - j]));
  w[k] = shs_over(acc, k);
  q[k] = shr_neg(shs_sq_at(w, k));
}

#endif
