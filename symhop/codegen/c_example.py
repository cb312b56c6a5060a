"""C templates of the closed-loop example ``main.c`` and the ``Makefile``.

``main.c`` takes the options of ``symhop simulate`` (``--height``, ``--theta0``,
``--phi0``, ``--zdot0``, ``--t-end``, ``--rtol``, ``--atol``, ``--step``, ``--param
NAME=VALUE``) with the same defaults, runs the engine's ``sh_run`` (the C that
:func:`symhop.simulate` calls) and prints the apex heights: the crossings of the
observer :func:`symhop.hopper.analysis.apex_observer`, then the ``symhop simulate``
command to compare.
"""

#: C shared by the example programs (``main.c`` of the hopper and of any model): the
#: engine's status names (sh_status order), the option-number parser, the engine's own
#: options and its settings (inserted after ``#define WORK`` and the engine header).
SHARED_C = r"""
static const char *const status_names[] = {"completed", "zeno", "constraint", "max_events",
                                           "nonfinite", "step_size", "max_steps", "observer",
                                           "failed", "buffer", "interrupted"};

static int number(const char *option, const char *text, double *out) {
  char *end;
  double v = strtod(text, &end);
  if (end == text || *end != 0 || !isfinite(v)) {
    fprintf(stderr, "$EXAMPLE: %s expects a finite number, got '%s'\n", option, text);
    return 0;
  }
  *out = v;
  return 1;
}

/* The run's status, and its events, final mode and steps. */
static void print_status(const sh_output *out, const sh_result *result) {
  printf("status: %s\n", status_names[result->status]);
  printf("events: %ld, final mode: %s, steps: %ld\n", out->n_events,
         result->mode >= 0 ? $P_modes[result->mode].name : "none", result->n_steps);
}

/* The option argv[i] has a value argv[i + 1]: 1, or 0 (said) at the end of argv. */
static int has_value(int argc, char **argv, int i) {
  if (i + 1 < argc) return 1;
  fprintf(stderr, "$EXAMPLE: unknown option or missing value: '%s'\n", argv[i]);
  return 0;
}

/* --t-end, --step, --rtol, --atol: 1 (read), 0 (bad value, said), -1 (not one of them).
 * The accepted ranges are symhop's (symhop.validate): what `symhop simulate` accepts. */
static int step_given = 0;
static int engine_option(const char *option, const char *text, double *t_end, double *step,
                         double *rtol, double *atol) {
  double *value = strcmp(option, "--t-end") == 0 ? t_end
                  : strcmp(option, "--step") == 0 ? step
                  : strcmp(option, "--rtol") == 0 ? rtol
                  : strcmp(option, "--atol") == 0 ? atol : NULL;
  if (value == NULL) return -1;
  if (!number(option, text, value)) return 0;
  if (value == step) {
    step_given = 1;
    if (!(*step > 0)) {
      fprintf(stderr, "$EXAMPLE: --step must be > 0 [s], got %s\n", text);
      return 0;
    }
  }
  if (value == rtol && !(*rtol >= $RTOLLOW && *rtol <= $RTOLHIGH)) {
    fprintf(stderr, "$EXAMPLE: --rtol must be in [%g, %g], got %s\n", $RTOLLOW, $RTOLHIGH,
            text);
    return 0;
  }
  if (value == atol && !(*atol >= $ATOLLOW && *atol <= $ATOLHIGH)) {
    fprintf(stderr, "$EXAMPLE: --atol must be in [%g, %g], got %s\n", $ATOLLOW, $ATOLHIGH,
            text);
    return 0;
  }
  return 1;
}

/* The run's engine settings: 0, or the exit status (2: bad --t-end or --step, said; 1:
 * the work buffer is too small). */
static int engine_config(sh_config *config, double t_end, double step, double rtol,
                         double atol) {
  if (!(t_end > 0)) {
    fprintf(stderr, "$EXAMPLE: --t-end must be > 0, got %g\n", t_end);
    return 2;
  }
  if (sh_work_size(&$P_eng_model, 0) > WORK) {
    fprintf(stderr, "$EXAMPLE: work buffer too small (%ld > %d)\n",
            sh_work_size(&$P_eng_model, 0), WORK);
    return 1;
  }
  $P_engine_defaults(config, t_end);
  if (step_given && !(step >= t_end / (double) config->max_steps && step <= t_end)) {
    fprintf(stderr, "$EXAMPLE: --step must be in [%.3g, %g] s for --t-end %g (at most %ld "
            "steps), got %g\n", t_end / (double) config->max_steps, t_end, t_end,
            config->max_steps, step);
    return 2;
  }
  if (!step_given && step > t_end) step = t_end;  /* the model's step, on a short run */
  if (step > 0) config->fixed_step = step;
  if (rtol > 0) config->rtol = rtol;
  if (atol > 0) config->atol = atol;
  config->max_samples = 2;  /* the example keeps no samples: first and last */
  return 0;
}
"""


MAIN = r"""/* main.c -- closed loop of "$SYSTEM" in C; prints the apex heights (symhop codegen).
 *
 * usage: $EXAMPLE [--height Z] [--theta0 A] [--phi0 A] [--zdot0 V] [--t-end T]
 *                 [--rtol R] [--atol A] [--step H] [--param NAME=VALUE]...
 * The run is sh_run of sh_engine.c, the same C that `symhop simulate` calls, with
 * the defaults of symhop.engine.DEFAULT ($P_engine_defaults); --step asks for fixed
 * steps.  Apexes are the crossings of the observer "zdot falls through 0 in flight".
 * Do not edit: regenerate.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "$P.h"
#include "$P_engine.h"

#define MAXAPEX $MAXAPEX
#define WORK $WORKSIZE

""" + SHARED_C + r"""/* The shortest of %.15g, %.16g, %.17g that reads back exactly. */
static void print_real(const char *before, double v) {
  char text[40];
  int digits;
  for (digits = 15; digits < 17; ++digits) {
    snprintf(text, sizeof text, "%.*g", digits, v);
    if (strtod(text, 0) == v) break;
  }
  printf("%s%.*g", before, digits, v);
}


static int set_param(const char *text, casadi_real *p, char *given, size_t len) {
  const char *eq = strchr(text, '=');
  double v;
  int i;
  size_t used = strlen(given);
  if (!eq || eq == text) {
    fprintf(stderr, "$EXAMPLE: --param expects NAME=VALUE, got '%s'\n", text);
    return 0;
  }
  for (i = 0; i < $PU_NP; ++i) {
    if (strlen($P_param_names[i]) == (size_t) (eq - text) &&
        strncmp($P_param_names[i], text, (size_t) (eq - text)) == 0) break;
  }
  if (i == $PU_NP) {
    fprintf(stderr, "$EXAMPLE: unknown parameter '%.*s'\n", (int) (eq - text), text);
    return 0;
  }
  if (!number("--param", eq + 1, &v)) return 0;
  if (!(v > $P_param_low[i] && v <= $P_param_high[i])) {
    fprintf(stderr, "$EXAMPLE: parameter '%s' = %g is outside its accepted range (%g, %g]\n",
            $P_param_names[i], v, $P_param_low[i], $P_param_high[i]);
    return 0;
  }
  p[i] = (casadi_real) v;
  snprintf(given + used, len - used, " --param %s=%s", $P_param_names[i], eq + 1);
  return 1;
}

int main(int argc, char **argv) {
  static sh_real work[WORK], s_t[2], s_x[2 * $PU_NX], o_t[MAXAPEX], o_x[MAXAPEX * $PU_NX];
  static int s_mode[2], o_row[MAXAPEX], o_mode[MAXAPEX];
  sh_config config;
  sh_output out;
  sh_result result;
  sh_real x0[$PU_NX], p[$PU_NP], xf[$PU_NX];
  double init[$NINIT] = {$INITDEFAULTS};
  static const char *const init_options[$NINIT] = {$INITOPTIONS};
  static const int init_index[$NINIT] = {$INITINDEX};
  double t_end = $TEND, step = 0, rtol = -1, atol = -1;
  char given[1024] = "$BAKED";
  int i, k, matched, rc;
  long n_apex;

  for (i = 0; i < $PU_NP; ++i) p[i] = (sh_real) $P_default_params[i];
  for (i = 1; i < argc; ++i) {
    matched = 0;
    if (strcmp(argv[i], "--help") == 0 || strcmp(argv[i], "-h") == 0) {
      printf("usage: %s [--height Z] [--theta0 A] [--phi0 A] [--zdot0 V] [--t-end T] "
             "[--rtol R] [--atol A] [--step H] [--param NAME=VALUE]...\n", argv[0]);
      return 0;
    }
    if (!has_value(argc, argv, i)) return 2;
    for (k = 0; k < $NINIT; ++k) {
      if (strcmp(argv[i], init_options[k]) == 0) {
        if (!number(argv[i], argv[i + 1], &init[k])) return 2;
        matched = 1;
      }
    }
    rc = engine_option(argv[i], argv[i + 1], &t_end, &step, &rtol, &atol);
    if (rc == 0) return 2;
    if (rc == 1) {
      matched = 1;
    } else if (strcmp(argv[i], "--param") == 0) {
      casadi_real pc[$PU_NP];
      for (k = 0; k < $PU_NP; ++k) pc[k] = (casadi_real) p[k];
      if (!set_param(argv[i + 1], pc, given, sizeof given)) return 2;
      for (k = 0; k < $PU_NP; ++k) p[k] = (sh_real) pc[k];
      matched = 1;
    }
    if (!matched) {
      fprintf(stderr, "$EXAMPLE: unknown option '%s'\n", argv[i]);
      return 2;
    }
    ++i;
  }
  rc = engine_config(&config, t_end, step, rtol, atol);
  if (rc) return rc;
  if (!(init[0] > 0)) {
    fprintf(stderr, "$EXAMPLE: %s must be > 0, got %g\n", init_options[0], init[0]);
    return 2;
  }
  for (i = 0; i < $PU_NX; ++i) x0[i] = 0;
  for (k = 0; k < $NINIT; ++k) x0[init_index[k]] = (sh_real) init[k];

  memset(&out, 0, sizeof out);
  out.cap_samples = 2; out.s_t = s_t; out.s_x = s_x; out.s_mode = s_mode;
  out.cap_obs = MAXAPEX; out.o_t = o_t; out.o_x = o_x; out.o_row = o_row;
  out.o_mode = o_mode;
  out.grow = 0;  /* events are counted, not stored */
  sh_run(&$P_eng_model, &config, p, x0, -1, work, &out, &result, xf);

  printf("model: $SYSTEM ($DESCRIPTION, engine in double, controller in $REAL)\n");
  print_status(&out, &result);
  n_apex = out.n_obs < MAXAPEX ? out.n_obs : MAXAPEX;
  printf("apex heights [m]:");
  for (i = 0; i < n_apex; ++i) printf("%s %.17g", i ? "," : "", (double) o_x[i * $PU_NX + $IZ]);
  printf("%s\n", n_apex ? "" : " none");
  if (out.n_obs > n_apex) printf("(%ld more apex heights not stored)\n", out.n_obs - n_apex);
  printf("final state at t=%.17g s:", result.t);
  for (i = 0; i < $PU_NX; ++i) printf(" %s=%.17g", $P_state_names[i], (double) xf[i]);
  printf("\ncompare: symhop simulate$PYARGS");
  for (k = 0; k < $NINIT; ++k) {
    printf(" %s", init_options[k]);
    print_real(" ", init[k]);
  }
  print_real(" --t-end ", t_end);
  if (step > 0) print_real(" --step ", step);
  printf("%s --json\n", given);
  return result.status == SH_FAILED ? 1 : 0;
}
"""

MAKEFILE = r"""# Makefile of the C export of "$SYSTEM" (generated by `symhop codegen`).
#   make            build the closed-loop example ./$EXAMPLE
#   make objects    only compile the library objects (controller, supervisor, simulator)
#   make clean
# -ffp-contract=off rounds as the engine in `symhop simulate` does (no fused multiply-add);
# -ffast-math / -Ofast are refused by sh_engine.h (the NaN and inf checks need IEEE 754).
CC ?= cc
CFLAGS ?= -std=c99 -Wall -Wextra -Werror -O2 -ffp-contract=off
LDLIBS ?= -lm

LIB_OBJS = $OBJECTS

.PHONY: all objects clean
all: $EXAMPLE
objects: $(LIB_OBJS)

$EXAMPLE: main.o $(LIB_OBJS)
	$(CC) $(CFLAGS) -o $@ main.o $(LIB_OBJS) $(LDLIBS)

%.o: %.c $HEADERS
	$(CC) $(CFLAGS) -c -o $@ $<

clean:
	rm -f $EXAMPLE main.o $(LIB_OBJS)
"""
