/* shr_step.h -- validated Taylor steps of x' = f(x, p) on generated interval code.
 *
 * Included once by a generated library after its fields.  A field is a generated
 * function coef(k, W, K, P) computing coefficient k of every node of a CasADi graph
 * (node i's series is W[i*K .. i*K+K-1]), with the nodes of its state inputs and of its
 * outputs.  Every exported function sets FE_UPWARD, calls the work function (noipa: the
 * compiler cannot move its floating-point operations across the mode switch) and
 * restores the caller's rounding mode.
 */
#ifndef SHR_STEP_H
#define SHR_STEP_H

#include <fenv.h>
#include <stdlib.h>

#include "shr_series.h"


typedef struct {
  int nn, nx, np, nout;
  const int *xin; /* node of state component j */
  const int *out; /* node of output component j (nout of them; nout = nx for a field) */
  void (*coef)(int k, shr_iv *W, int K, const shr_iv *P);
} shr_field;

#define SHR_API __attribute__((visibility("default")))
#define SHR_WORK static __attribute__((noipa, noinline))

enum { SHR_OK = 0, SHR_NO_ENCLOSURE = 1, SHR_NOT_FINITE = 2, SHR_BAD_ARGS = 3, SHR_NO_MODE = 4 };

static int shr_ready = 0;

#define SHR_ROUNDED(expr)                                   \
  do {                                                      \
    int old_ = fegetround();                                \
    if (fesetround(FE_UPWARD)) return SHR_NO_MODE;          \
    if (!shr_ready) { shr_init_tables(); shr_ready = 1; }   \
    int r_ = (expr);                                        \
    fesetround(old_);                                       \
    return r_;                                              \
  } while (0)

/* x_k, k <= order, of the solution through x0 (state rows of W hold them after) */
static void shr_series(const shr_field *F, const shr_iv *x0, const shr_iv *P, int order,
                       shr_iv *W, int K) {
  for (int j = 0; j < F->nx; j++) W[F->xin[j] * K] = x0[j];
  for (int k = 0; k < order; k++) {
    F->coef(k, W, K, P);
    /* x' = f: x_{k+1} = f_k / (k + 1) */
    for (int j = 0; j < F->nx; j++)
      W[F->xin[j] * K + k + 1] = shs_over(W[F->out[j] * K + k], k + 1);
  }
}

static void shr_f(const shr_field *F, const shr_iv *x, const shr_iv *P, shr_iv *W, shr_iv *fx) {
  for (int j = 0; j < F->nx; j++) W[F->xin[j]] = x[j];
  F->coef(0, W, 1, P);
  for (int j = 0; j < F->nout; j++) fx[j] = W[F->out[j]];
}

/* Picard-Lindeloef: a box B with X + [0, h] f(B) inside the interior of B, so every
 * solution from X exists on [0, h] and stays in B.  The inflation only guides the
 * search; the accepted B is checked as it is. */
static int shr_apriori(const shr_field *F, const shr_iv *X, const shr_iv *P, double h,
                       int tries, shr_iv *B, shr_iv *W, shr_iv *fb) {
  int n = F->nx;
  shr_iv span = shr_make(0.0, h);
  shr_f(F, X, P, W, fb);
  for (int j = 0; j < n; j++) B[j] = shr_add(X[j], shr_mul(span, fb[j]));
  for (int t = 0; t < tries; t++) {
    for (int j = 0; j < n; j++) {
      double m = 0.5 * (B[j].lo + B[j].hi);
      if (!isfinite(m)) return 0;
      double r = fmax(shr_up(B[j].hi - m), shr_up(m - B[j].lo));
      r = shr_up(shr_up(r * 1.1) + shr_up(fabs(m) * 1e-15) + 1e-30);
      B[j] = shr_make(shr_sub_dn(m, r), shr_up(m + r));
    }
    shr_f(F, B, P, W, fb);
    int inside = 1;
    for (int j = 0; j < n; j++) {
      shr_iv nj = shr_add(X[j], shr_mul(span, fb[j]));
      if (!shr_finite(nj)) return 0;
      if (!(B[j].lo < nj.lo && nj.hi < B[j].hi)) inside = 0;
      fb[j] = nj;
    }
    if (inside) return 1;
    for (int j = 0; j < n; j++) B[j] = fb[j];
  }
  return 0;
}

SHR_WORK int shr_step_work(const shr_field *F, const shr_iv *X, const shr_iv *P, int order,
                           double h, double h_min, int tries, double max_width,
                           double *h_out, shr_iv *coeffs, shr_iv *rem, shr_iv *encl) {
  int n = F->nx, K = order + 2;
  if (order < 0 || !(h > 0.0) || !(h_min > 0.0) || F->nout != F->nx) return SHR_BAD_ARGS;
  shr_iv *W = malloc(sizeof(shr_iv) * ((size_t)F->nn * K + n));
  if (!W) return SHR_BAD_ARGS;
  shr_iv *fb = W + (size_t)F->nn * K;
  int status = SHR_OK;
  shr_series(F, X, P, order, W, K);
  for (int k = 0; k <= order && status == SHR_OK; k++)
    for (int j = 0; j < n; j++) {
      coeffs[k * n + j] = W[F->xin[j] * K + k];
      if (!shr_finite(coeffs[k * n + j])) status = SHR_NOT_FINITE;
    }
  if (status == SHR_OK) {
    status = SHR_NO_ENCLOSURE;
    for (; h >= h_min; h *= 0.5) {  /* halving a double is exact */
      if (!shr_apriori(F, X, P, h, tries, encl, W, fb)) continue;
      int ok = 1;
      for (int j = 0; j < n; j++)
        if (!(encl[j].hi - encl[j].lo <= max_width)) ok = 0;
      if (!ok) continue;  /* a box grown past the bound is shortened, never accepted */
      shr_series(F, encl, P, order + 1, W, K);
      for (int j = 0; j < n; j++) {
        rem[j] = W[F->xin[j] * K + order + 1];
        if (!shr_finite(rem[j])) ok = 0;
      }
      if (ok) { status = SHR_OK; *h_out = h; break; }
    }
  }
  free(W);
  return status;
}

SHR_WORK int shr_series_work(const shr_field *F, const shr_iv *X, const shr_iv *P, int order,
                             shr_iv *coeffs) {
  int n = F->nx, K = order + 1;
  if (F->nout != F->nx) return SHR_BAD_ARGS;
  shr_iv *W = malloc(sizeof(shr_iv) * (size_t)F->nn * K);
  if (!W) return SHR_BAD_ARGS;
  shr_series(F, X, P, order, W, K);
  for (int k = 0; k <= order; k++)
    for (int j = 0; j < n; j++) coeffs[k * n + j] = W[F->xin[j] * K + k];
  free(W);
  return SHR_OK;
}

SHR_WORK int shr_eval_work(const shr_field *F, const shr_iv *X, const shr_iv *P, shr_iv *out) {
  shr_iv *W = malloc(sizeof(shr_iv) * (size_t)F->nn);
  if (!W) return SHR_BAD_ARGS;
  shr_f(F, X, P, W, out);
  free(W);
  return SHR_OK;
}

/* sum_k c_k s^k + r s^(order+1) by Horner */
SHR_WORK int shr_at_work(int n, int order, const shr_iv *coeffs, const shr_iv *rem,
                         const shr_iv *s, shr_iv *out) {
  for (int j = 0; j < n; j++) {
    shr_iv acc = rem[j];
    for (int k = order; k >= 0; k--) acc = shr_add(shr_mul(acc, *s), coeffs[k * n + j]);
    out[j] = acc;
  }
  return SHR_OK;
}

/* one elementary operation on n argument pairs (for the tests against arb) */
SHR_WORK int shr_ops_work(int code, int n, const shr_iv *a, const shr_iv *b, shr_iv *out) {
  for (int i = 0; i < n; i++) {
    shr_iv x = a[i], y = b[i], r;
    switch (code) {
      case 0: r = shr_add(x, y); break;
      case 1: r = shr_sub(x, y); break;
      case 2: r = shr_mul(x, y); break;
      case 3: r = shr_div(x, y); break;
      case 4: r = shr_sqr(x); break;
      case 5: r = shr_sqrt(x); break;
      case 6: r = shr_exp(x); break;
      case 7: r = shr_log(x); break;
      case 8: r = shr_tanh(x); break;
      case 9: r = shr_sin(x); break;
      case 10: r = shr_cos(x); break;
      case 11: r = shr_ipow(x, (long)y.lo); break;
      default: return SHR_BAD_ARGS;
    }
    out[i] = r;
  }
  return SHR_OK;
}

/* 1: directed rounding is in effect here (RD(1/3) < RU(1/3) and RU(1 + 2^-60) > 1) */
SHR_WORK int shr_selftest_work(const double *one, const double *three) {
  double a = *one, b = *three;
  double up = shr_up(a / b), dn = shr_div_dn(a, b);
  double tiny = ldexp(a, -60);
  double s = shr_up(a + tiny), sd = shr_add_dn(a, tiny);
  return dn < up && s > a && sd == a;
}

SHR_API int shr_step(const shr_field *F, const shr_iv *X, const shr_iv *P, int order, double h,
                     double h_min, int tries, double max_width, double *h_out,
                     shr_iv *coeffs, shr_iv *rem, shr_iv *encl) {
  SHR_ROUNDED(shr_step_work(F, X, P, order, h, h_min, tries, max_width, h_out, coeffs, rem,
                            encl));
}
SHR_API int shr_taylor(const shr_field *F, const shr_iv *X, const shr_iv *P, int order,
                       shr_iv *coeffs) {
  SHR_ROUNDED(shr_series_work(F, X, P, order, coeffs));
}
SHR_API int shr_eval(const shr_field *F, const shr_iv *X, const shr_iv *P, shr_iv *out) {
  SHR_ROUNDED(shr_eval_work(F, X, P, out));
}
SHR_API int shr_at(int n, int order, const shr_iv *coeffs, const shr_iv *rem, const shr_iv *s,
                   shr_iv *out) {
  SHR_ROUNDED(shr_at_work(n, order, coeffs, rem, s, out));
}
SHR_API int shr_ops(int code, int n, const shr_iv *a, const shr_iv *b, shr_iv *out) {
  SHR_ROUNDED(shr_ops_work(code, n, a, b, out));
}
SHR_API int shr_selftest(void) {
  double one = 1.0, three = 3.0;
  SHR_ROUNDED(shr_selftest_work(&one, &three));
}
SHR_API int shr_field_sizes(const shr_field *F, int *sizes) {
  sizes[0] = F->nn; sizes[1] = F->nx; sizes[2] = F->np; sizes[3] = F->nout;
  return SHR_OK;
}

#endif
