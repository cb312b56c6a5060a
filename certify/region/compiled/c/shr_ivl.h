/* shr_ivl.h -- outward-rounded interval arithmetic on IEEE doubles (symhop region proofs).
 *
 * Every function here must be called with the rounding mode FE_UPWARD (the exported
 * entry points set it, see shr_step.h).  The soundness argument is written out in
 * certify/region/compiled/__init__.py; in short:
 *
 *  - + - * / sqrt are correctly rounded by IEEE-754, so in FE_UPWARD a result is the
 *    least double >= the exact value: an upper bound.  A lower bound of a op b is
 *    -((-a) op' b) (the "opposite" trick: -RU(-x) = RD(x)); the negations are exact and
 *    are hidden from the compiler (SHR_OPAQUE) so it cannot fold them away.
 *  - exp, log, tanh, sin, cos are built from those operations only: an argument
 *    reduction done in interval arithmetic with interval constants (checked against arb
 *    in tests/test_region_compiled_arith.py), a Taylor polynomial evaluated in interval
 *    arithmetic, and a Lagrange remainder bound added as an interval.  No libm result
 *    is trusted except sqrt (one IEEE instruction) and the exact frexp, ldexp of a power
 *    of two, floor and nextafter.
 */
#ifndef SHR_IVL_H
#define SHR_IVL_H

#include <float.h>
#include <math.h>

#if !defined(FLT_EVAL_METHOD) || FLT_EVAL_METHOD != 0
#error "shr_ivl.h needs double arithmetic evaluated in double (SSE2, not x87)"
#endif

/* An opaque barrier: the compiler must assume v was changed, so it cannot rewrite
 * -((-a) * b) as a * b (which differ under directed rounding). */
#if defined(__x86_64__)
#define SHR_OPAQUE(v) __asm__ volatile("" : "+x"(v))
#elif defined(__aarch64__)
#define SHR_OPAQUE(v) __asm__ volatile("" : "+w"(v))
#else
#define SHR_OPAQUE(v) do { volatile double shr_t_ = (v); (v) = shr_t_; } while (0)
#endif

typedef struct { double lo, hi; } shr_iv;

#define SHR_INF INFINITY

static inline shr_iv shr_make(double lo, double hi) { shr_iv r; r.lo = lo; r.hi = hi; return r; }
static inline shr_iv shr_pt(double x) { return shr_make(x, x); }
static inline shr_iv shr_entire(void) { return shr_make(-SHR_INF, SHR_INF); }
static inline shr_iv shr_zero(void) { return shr_make(0.0, 0.0); }

/* NaN bounds (0 * inf, inf - inf) widen to the whole line: the enclosure stays true and
 * the caller sees a non-finite result. */
static inline shr_iv shr_fix(shr_iv a) {
  if (a.lo != a.lo) a.lo = -SHR_INF;
  if (a.hi != a.hi) a.hi = SHR_INF;
  return a;
}

/* rounded-down operations in FE_UPWARD: RD(x) = -RU(-x) */
static inline double shr_add_dn(double a, double b) {
  double na = -a; SHR_OPAQUE(na);
  double t = na - b; SHR_OPAQUE(t);
  return -t;
}
static inline double shr_sub_dn(double a, double b) {  /* RD(a - b) = -RU(b - a) */
  double t = b - a; SHR_OPAQUE(t);
  return -t;
}
static inline double shr_mul_dn(double a, double b) {
  double na = -a; SHR_OPAQUE(na);
  double t = na * b; SHR_OPAQUE(t);
  return -t;
}
static inline double shr_div_dn(double a, double b) {
  double na = -a; SHR_OPAQUE(na);
  double t = na / b; SHR_OPAQUE(t);
  return -t;
}
static inline double shr_up(double x) { SHR_OPAQUE(x); return x; }

static inline double shr_min_nan(double m, double x) { return (x < m || x != x) ? x : m; }
static inline double shr_max_nan(double m, double x) { return (x > m || x != x) ? x : m; }

static inline shr_iv shr_add(shr_iv a, shr_iv b) {
  return shr_fix(shr_make(shr_add_dn(a.lo, b.lo), shr_up(a.hi + b.hi)));
}
static inline shr_iv shr_sub(shr_iv a, shr_iv b) {
  return shr_fix(shr_make(shr_sub_dn(a.lo, b.hi), shr_up(a.hi - b.lo)));
}
static inline shr_iv shr_neg(shr_iv a) { return shr_make(-a.hi, -a.lo); }

/* [a] [b]: the least and the greatest of the four endpoint products (the extremes of a
 * bilinear function on a box), picked by the signs of the endpoints where those decide
 * which products they are, and rounded outward (RD and RU are monotone, so the rounded
 * extreme is the extreme of the rounded products). */
static inline shr_iv shr_mul(shr_iv a, shr_iv b) {
  double lo, hi;
  if (a.lo >= 0.0) {
    if (b.lo >= 0.0) { lo = shr_mul_dn(a.lo, b.lo); hi = shr_up(a.hi * b.hi); }
    else if (b.hi <= 0.0) { lo = shr_mul_dn(a.hi, b.lo); hi = shr_up(a.lo * b.hi); }
    else { lo = shr_mul_dn(a.hi, b.lo); hi = shr_up(a.hi * b.hi); }
  } else if (a.hi <= 0.0) {
    if (b.lo >= 0.0) { lo = shr_mul_dn(a.lo, b.hi); hi = shr_up(a.hi * b.lo); }
    else if (b.hi <= 0.0) { lo = shr_mul_dn(a.hi, b.hi); hi = shr_up(a.lo * b.lo); }
    else { lo = shr_mul_dn(a.lo, b.hi); hi = shr_up(a.lo * b.lo); }
  } else if (b.lo >= 0.0) {  /* a.lo < 0 < a.hi */
    lo = shr_mul_dn(a.lo, b.hi); hi = shr_up(a.hi * b.hi);
  } else if (b.hi <= 0.0) {
    lo = shr_mul_dn(a.hi, b.lo); hi = shr_up(a.lo * b.lo);
  } else {  /* both contain 0 in their interiors (or a bound is NaN) */
    lo = shr_mul_dn(a.lo, b.lo);
    lo = shr_min_nan(lo, shr_mul_dn(a.lo, b.hi));
    lo = shr_min_nan(lo, shr_mul_dn(a.hi, b.lo));
    lo = shr_min_nan(lo, shr_mul_dn(a.hi, b.hi));
    hi = shr_up(a.lo * b.lo);
    hi = shr_max_nan(hi, shr_up(a.lo * b.hi));
    hi = shr_max_nan(hi, shr_up(a.hi * b.lo));
    hi = shr_max_nan(hi, shr_up(a.hi * b.hi));
  }
  if (lo != lo || hi != hi) {
    /* 0 * inf: an infinite bound meets a zero one */
    return shr_entire();
  }
  return shr_make(lo, hi);
}

static inline shr_iv shr_div(shr_iv a, shr_iv b) {
  if (!(b.lo > 0.0 || b.hi < 0.0)) return shr_entire(); /* 0 in b, or NaN */
  double lo = shr_div_dn(a.lo, b.lo);
  lo = shr_min_nan(lo, shr_div_dn(a.lo, b.hi));
  lo = shr_min_nan(lo, shr_div_dn(a.hi, b.lo));
  lo = shr_min_nan(lo, shr_div_dn(a.hi, b.hi));
  double hi = shr_up(a.lo / b.lo);
  hi = shr_max_nan(hi, shr_up(a.lo / b.hi));
  hi = shr_max_nan(hi, shr_up(a.hi / b.lo));
  hi = shr_max_nan(hi, shr_up(a.hi / b.hi));
  if (lo != lo || hi != hi) return shr_entire();  /* inf / inf */
  return shr_make(lo, hi);
}

static inline shr_iv shr_sqr(shr_iv a) {
  if (a.lo >= 0.0) return shr_fix(shr_make(shr_mul_dn(a.lo, a.lo), shr_up(a.hi * a.hi)));
  if (a.hi <= 0.0) return shr_fix(shr_make(shr_mul_dn(a.hi, a.hi), shr_up(a.lo * a.lo)));
  double m = -a.lo > a.hi ? -a.lo : a.hi;
  return shr_fix(shr_make(0.0, shr_up(m * m)));
}

static inline shr_iv shr_scale(shr_iv a, double c) { return shr_mul(a, shr_pt(c)); }
static inline shr_iv shr_hull(shr_iv a, shr_iv b) {
  return shr_make(a.lo < b.lo ? a.lo : b.lo, a.hi > b.hi ? a.hi : b.hi);
}
static inline int shr_finite(shr_iv a) { return isfinite(a.lo) && isfinite(a.hi) && a.lo <= a.hi; }
/* |a| <= shr_mag(a) */
static inline double shr_mag(shr_iv a) { return fmax(-a.lo, a.hi); }

/* sqrt: RU(sqrt(x)) is one correctly rounded instruction; RD(sqrt(x)) >= pred(RU) */
static inline shr_iv shr_sqrt(shr_iv a) {
  if (!(a.lo >= 0.0)) return shr_make(NAN, NAN); /* undefined below 0 */
  double s = sqrt(a.lo);
  SHR_OPAQUE(s);
  double lo = s > 0.0 ? nextafter(s, 0.0) : 0.0;
  double hi = sqrt(a.hi);
  SHR_OPAQUE(hi);
  return shr_make(lo, hi);
}

/* ---- constants: doubles and exact splits, each checked against arb in the tests ---- */
/* ln 2 = SHR_LN2_1 + [SHR_LN2_2_LO, SHR_LN2_2_HI], SHR_LN2_1 with 42 significant bits */
#define SHR_LN2_1 0x1.62e42fefa3800p-1
#define SHR_LN2_2_LO 0x1.ef35793c76730p-45
#define SHR_LN2_2_HI 0x1.ef35793c76731p-45
/* pi / 2 = SHR_PIO2_1 + [SHR_PIO2_2_LO, SHR_PIO2_2_HI], SHR_PIO2_1 with 33 bits */
#define SHR_PIO2_1 0x1.921fb54400000p+0
#define SHR_PIO2_2_LO 0x1.0b4611a626331p-34
#define SHR_PIO2_2_HI 0x1.0b4611a626332p-34
#define SHR_PI_LO 0x1.921fb54442d18p+1
#define SHR_PI_HI 0x1.921fb54442d19p+1
/* float approximations only used to choose a reduction integer (any integer is sound) */
#define SHR_INVLN2 0x1.71547652b82fep+0
#define SHR_TWOOPI 0x1.45f306dc9c883p-1

#define SHR_NFACT 32
/* shr_ifact[k] contains 1/k!, built by interval division in shr_init() */
static shr_iv shr_ifact[SHR_NFACT];
static shr_iv shr_iodd[SHR_NFACT]; /* shr_iodd[k] contains 1/(2k+1) */

static void shr_init_tables(void) {
  shr_ifact[0] = shr_pt(1.0);
  for (int k = 1; k < SHR_NFACT; k++) shr_ifact[k] = shr_div(shr_ifact[k - 1], shr_pt((double)k));
  for (int k = 0; k < SHR_NFACT; k++) shr_iodd[k] = shr_div(shr_pt(1.0), shr_pt(2.0 * k + 1.0));
}

static inline shr_iv shr_ln2(void) {
  return shr_add(shr_pt(SHR_LN2_1), shr_make(SHR_LN2_2_LO, SHR_LN2_2_HI));
}

/* ---- exp ---- */
#define SHR_EXP_N 20
/* an interval containing e^x for one double x */
static shr_iv shr_exp_point(double x) {
  if (x != x) return shr_entire();
  if (x > 710.0) return shr_make(DBL_MAX, SHR_INF); /* e^710 > DBL_MAX */
  if (x < -746.0) return shr_make(0.0, 0x1p-1074); /* e^-746 < 2^-1075 */
  double k = floor(x * SHR_INVLN2 + 0.5);
  /* r = x - k ln 2, in interval arithmetic (k ln2_1 is exact: 11 + 42 bits) */
  shr_iv r = shr_sub(shr_pt(x), shr_mul(shr_pt(k), shr_pt(SHR_LN2_1)));
  r = shr_sub(r, shr_mul(shr_pt(k), shr_make(SHR_LN2_2_LO, SHR_LN2_2_HI)));
  double rho = shr_mag(r);
  if (!(rho <= 0.5)) return shr_make(0.0, SHR_INF);
  /* e^r = sum_{j <= N} r^j / j! + e^xi r^(N+1) / (N+1)!, |e^xi| <= e^0.5 < 2 */
  shr_iv p = shr_ifact[SHR_EXP_N];
  for (int j = SHR_EXP_N - 1; j >= 0; j--) p = shr_add(shr_mul(p, r), shr_ifact[j]);
  double rem = 2.0;
  for (int j = 0; j <= SHR_EXP_N; j++) rem = shr_up(rem * rho);
  rem = shr_up(rem * shr_ifact[SHR_EXP_N + 1].hi);
  p = shr_add(p, shr_make(-rem, rem));
  if (p.lo < 0.0) p.lo = 0.0;
  /* times 2^k as two exact powers of two (each in the normal range) */
  int ki = (int)k, k1 = ki / 2, k2 = ki - k1;
  p = shr_scale(p, ldexp(1.0, k1));
  p = shr_scale(p, ldexp(1.0, k2));
  if (p.lo < 0.0) p.lo = 0.0;
  return p;
}

static inline shr_iv shr_exp(shr_iv a) {
  if (a.lo != a.lo || a.hi != a.hi) return shr_entire();
  return shr_make(shr_exp_point(a.lo).lo, shr_exp_point(a.hi).hi); /* exp increases */
}

/* e^x - 1 for one double |x| <= 1: x (1 + x/2 (1 + x/3 (...))) as sum x^j/j!, j >= 1 */
#define SHR_EXPM1_N 24
static shr_iv shr_expm1_point(double x) {
  shr_iv X = shr_pt(x);
  shr_iv p = shr_ifact[SHR_EXPM1_N];
  for (int j = SHR_EXPM1_N - 1; j >= 1; j--) p = shr_add(shr_mul(p, X), shr_ifact[j]);
  p = shr_mul(p, X);
  double rho = fabs(x), rem = 3.0; /* e^|xi| <= e < 3 */
  for (int j = 0; j <= SHR_EXPM1_N; j++) rem = shr_up(rem * rho);
  rem = shr_up(rem * shr_ifact[SHR_EXPM1_N + 1].hi);
  return shr_add(p, shr_make(-rem, rem));
}

/* ---- log ---- */
#define SHR_LOG_N 16
/* an interval containing log x for one double x > 0 */
static shr_iv shr_log_point(double x) {
  if (x != x || x < 0.0) return shr_make(NAN, NAN);
  if (x == 0.0) return shr_make(-SHR_INF, -SHR_INF);
  if (x == SHR_INF) return shr_make(DBL_MAX, SHR_INF);
  int e;
  double m = frexp(x, &e); /* x = m 2^e exactly, m in [1/2, 1) */
  if (m < 0.70710678118654752) { m = m * 2.0; e -= 1; } /* exact; m in [0.707, 1.414) */
  /* log m = 2 atanh(s), s = (m - 1)/(m + 1), |s| <= 0.1716 */
  shr_iv M = shr_pt(m);
  shr_iv s = shr_div(shr_sub(M, shr_pt(1.0)), shr_add(M, shr_pt(1.0)));
  shr_iv s2 = shr_sqr(s);
  shr_iv p = shr_iodd[SHR_LOG_N];
  for (int j = SHR_LOG_N - 1; j >= 0; j--) p = shr_add(shr_mul(p, s2), shr_iodd[j]);
  /* tail sum_{j > N} s^(2j+1)/(2j+1) <= rho^(2N+3) / ((2N+3) (1 - rho^2)), as a factor of s:
   * |tail / s| <= rho^(2N+2) / (1 - rho^2) <= 1.04 rho^(2N+2) */
  double rho = shr_mag(s), rem = 1.04;
  if (!(rho <= 0.2)) return shr_entire();
  for (int j = 0; j < 2 * SHR_LOG_N + 2; j++) rem = shr_up(rem * rho);
  p = shr_add(p, shr_make(-rem, rem));
  p = shr_mul(shr_mul(p, s), shr_pt(2.0));
  shr_iv ek = shr_pt((double)e);
  shr_iv l2 = shr_add(shr_mul(ek, shr_pt(SHR_LN2_1)), shr_mul(ek, shr_make(SHR_LN2_2_LO, SHR_LN2_2_HI)));
  return shr_add(l2, p);
}

static inline shr_iv shr_log(shr_iv a) {
  if (!(a.lo >= 0.0)) return shr_make(NAN, NAN); /* undefined: NaN */
  return shr_make(shr_log_point(a.lo).lo, shr_log_point(a.hi).hi); /* log increases */
}

/* ---- tanh ---- */
/* an interval containing tanh x for one double x >= 0 */
static shr_iv shr_tanh_nonneg(double x) {
  if (x < 0.5) {
    /* tanh x = E / (E + 2), E = e^(2x) - 1 (no cancellation near 0); increasing in E */
    shr_iv E = shr_expm1_point(2.0 * x); /* 2x exact */
    shr_iv lo = shr_div(shr_pt(E.lo), shr_add(shr_pt(E.lo), shr_pt(2.0)));
    shr_iv hi = shr_div(shr_pt(E.hi), shr_add(shr_pt(E.hi), shr_pt(2.0)));
    return shr_make(lo.lo, hi.hi);
  }
  /* tanh x = 1 - 2 / (e^(2x) + 1) >= 0.46: no cancellation */
  shr_iv E = shr_exp_point(2.0 * x); /* 2x exact (or +inf: then E = [DBL_MAX, inf]) */
  shr_iv t = shr_sub(shr_pt(1.0), shr_div(shr_pt(2.0), shr_add(E, shr_pt(1.0))));
  if (t.hi > 1.0) t.hi = 1.0;
  return t;
}

static inline shr_iv shr_tanh_point(double x) {
  if (x != x) return shr_entire();
  if (x >= 0.0) return shr_tanh_nonneg(x);
  return shr_neg(shr_tanh_nonneg(-x)); /* odd */
}

static inline shr_iv shr_tanh(shr_iv a) {
  if (a.lo != a.lo || a.hi != a.hi) return shr_make(-1.0, 1.0);
  return shr_make(shr_tanh_point(a.lo).lo, shr_tanh_point(a.hi).hi); /* tanh increases */
}

/* ---- sin, cos ---- */
#define SHR_TRIG_N 13
#define SHR_TRIG_MAX 0x1p20
/* intervals containing sin x and cos x for one double |x| <= 2^20 */
static void shr_sincos_point(double x, shr_iv *sn, shr_iv *cs) {
  double k = floor(x * SHR_TWOOPI + 0.5);
  /* r = x - k pi/2 (k pio2_1 is exact: 21 + 33 bits) */
  shr_iv r = shr_sub(shr_pt(x), shr_mul(shr_pt(k), shr_pt(SHR_PIO2_1)));
  r = shr_sub(r, shr_mul(shr_pt(k), shr_make(SHR_PIO2_2_LO, SHR_PIO2_2_HI)));
  double rho = shr_mag(r);
  shr_iv s = shr_make(-1.0, 1.0), c = shr_make(-1.0, 1.0);
  if (rho <= 1.0) {
    shr_iv r2 = shr_sqr(r);
    /* sin r = sum (-1)^j r^(2j+1)/(2j+1)!, cos r = sum (-1)^j r^(2j)/(2j)!, j <= N;
     * Lagrange: |sin tail| <= rho^(2N+3)/(2N+3)!, |cos tail| <= rho^(2N+2)/(2N+2)! */
    shr_iv ps = shr_ifact[2 * SHR_TRIG_N + 1], pc = shr_ifact[2 * SHR_TRIG_N];
    if (SHR_TRIG_N % 2) { ps = shr_neg(ps); pc = shr_neg(pc); }
    for (int j = SHR_TRIG_N - 1; j >= 0; j--) {
      shr_iv fs = shr_ifact[2 * j + 1], fc = shr_ifact[2 * j];
      if (j % 2) { fs = shr_neg(fs); fc = shr_neg(fc); }
      ps = shr_add(shr_mul(ps, r2), fs);
      pc = shr_add(shr_mul(pc, r2), fc);
    }
    ps = shr_mul(ps, r);
    double rs = 1.0, rc = 1.0;
    for (int j = 0; j < 2 * SHR_TRIG_N + 3; j++) rs = shr_up(rs * rho);
    for (int j = 0; j < 2 * SHR_TRIG_N + 2; j++) rc = shr_up(rc * rho);
    rs = shr_up(rs * shr_ifact[2 * SHR_TRIG_N + 3].hi);
    rc = shr_up(rc * shr_ifact[2 * SHR_TRIG_N + 2].hi);
    s = shr_add(ps, shr_make(-rs, rs));
    c = shr_add(pc, shr_make(-rc, rc));
  }
  int q = (int)fmod(k, 4.0);
  if (q < 0) q += 4;
  switch (q) {  /* sin(r + q pi/2), cos(r + q pi/2) */
    case 0: *sn = s; *cs = c; break;
    case 1: *sn = c; *cs = shr_neg(s); break;
    case 2: *sn = shr_neg(s); *cs = shr_neg(c); break;
    default: *sn = shr_neg(c); *cs = s; break;
  }
}

static inline shr_iv shr_clip1(shr_iv a) {
  if (a.lo < -1.0) a.lo = -1.0;
  if (a.hi > 1.0) a.hi = 1.0;
  return a;
}

/* sin(a) if phase = 0, cos(a) if phase = 1.  Between its critical points a function is
 * monotone, so the range over a is the hull of the endpoint values and of the values
 * (+-1) at the critical points inside a: those of sin are pi/2 + j pi (value (-1)^j),
 * those of cos j pi (value (-1)^j); j is bracketed in interval arithmetic. */
static shr_iv shr_trig(shr_iv a, int phase) {
  if (!(fabs(a.lo) <= SHR_TRIG_MAX && fabs(a.hi) <= SHR_TRIG_MAX) || a.hi - a.lo > 6.0)
    return shr_make(-1.0, 1.0);
  shr_iv s0, c0, s1, c1;
  shr_sincos_point(a.lo, &s0, &c0);
  shr_sincos_point(a.hi, &s1, &c1);
  shr_iv out = phase ? shr_hull(c0, c1) : shr_hull(s0, s1);
  shr_iv pi = shr_make(SHR_PI_LO, SHR_PI_HI);
  shr_iv shift = phase ? shr_zero() : shr_scale(pi, 0.5);
  double jlo = shr_div(shr_sub(shr_pt(a.lo), shift), pi).lo;
  double jhi = shr_div(shr_sub(shr_pt(a.hi), shift), pi).hi;
  for (double j = ceil(jlo); j <= floor(jhi); j += 1.0) {
    if (fmod(j, 2.0) == 0.0) out.hi = 1.0; else out.lo = -1.0;
  }
  return shr_clip1(out);
}

static inline shr_iv shr_sin(shr_iv a) { return shr_trig(a, 0); }
static inline shr_iv shr_cos(shr_iv a) { return shr_trig(a, 1); }

/* ---- integer powers ---- */
static shr_iv shr_ipow(shr_iv a, long n) {
  if (n == 0) return shr_pt(1.0);
  if (n < 0) return shr_div(shr_pt(1.0), shr_ipow(a, -n));
  if (n % 2 == 0) return shr_sqr(shr_ipow(a, n / 2));
  return shr_mul(a, shr_ipow(a, n - 1));
}

#endif
