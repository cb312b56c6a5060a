"""C templates of the closed-loop example ``main.c`` and the ``Makefile``.

``main.c`` takes the options of ``symhop simulate`` (``--height``, ``--theta0``,
``--phi0``, ``--zdot0``, ``--t-end``, ``--step``, ``--param NAME=VALUE``) with the same
defaults, runs :c:func:`<P>_simulate` and prints the apex heights exactly as
:func:`symhop.hopper.analysis.apex_heights` computes them (on each maximal run of
flight samples in which ``zdot`` goes from positive to non-positive, ``z + zdot^2 /
(2 g)`` at its first rising sample), then the ``symhop simulate`` command to compare.
"""

MAIN = r"""/* main.c -- closed loop of "$SYSTEM" in C; prints the apex heights (symhop codegen).
 *
 * usage: $EXAMPLE [--height Z] [--theta0 A] [--phi0 A] [--zdot0 V] [--t-end T]
 *                 [--step H] [--param NAME=VALUE]... [--events]
 *                 [--event-tol S] [--abs-tol G]
 * The defaults are those of `symhop simulate` (the bag tolerances: of
 * symhop.simulate.simulate, or wider in float, see $P_sim_defaults).
 * Do not edit: regenerate.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "$P_sim.h"

typedef struct {
  int in_flight, rising;
  double candidate, last_zdot, gravity;
  double apex[$MAXAPEX];
  int n_apex, dropped, print_events;
} apex_tracker;

static int is_flight(int mode) { return $P_modes[mode].contact == 0u; }

/* Close the current run of flight samples (analysis.apex_heights). */
static void close_flight(apex_tracker *a) {
  if (a->in_flight && a->rising && a->last_zdot <= 0) {
    if (a->n_apex < $MAXAPEX) a->apex[a->n_apex++] = a->candidate;
    else a->dropped += 1;
  }
  a->in_flight = 0;
  a->rising = 0;
}

static void on_sample(void *user, double t, const casadi_real *x, int mode) {
  apex_tracker *a = (apex_tracker *) user;
  double z = (double) x[$IZ], zdot = (double) x[$IZDOT];
  (void) t;
  if (!is_flight(mode)) { close_flight(a); return; }
  a->in_flight = 1;
  if (!a->rising && zdot > 0) {
    a->rising = 1;
    a->candidate = z + zdot * zdot / (2 * a->gravity);
  }
  a->last_zdot = zdot;
}

static void on_event(void *user, double t, int source, int target, int n, const int *rows,
                     const casadi_real *g) {
  apex_tracker *a = (apex_tracker *) user;
  int i;
  if (!a->print_events) return;
  printf("event t=%.15g %s -> %s:", t, $P_modes[source].name, $P_modes[target].name);
  for (i = 0; i < n; ++i)
    printf(" %s (g=%.3g)", $P_labels[$P_rows[source][rows[i]].label], (double) g[rows[i]]);
  printf("\n");
}

static const char *const status_names[] = {"completed", "zeno", "constraint", "max_events",
                                           "nonfinite", "failed"};

/* The shortest of %.15g, %.16g, %.17g that reads back exactly. */
static void print_real(const char *before, double v) {
  char text[40];
  int digits;
  for (digits = 15; digits < 17; ++digits) {
    snprintf(text, sizeof text, "%.*g", digits, v);
    if (strtod(text, 0) == v) break;
  }
  printf("%s%.*g", before, digits, v);
}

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
  static $P_sim_work ws;
  $P_sim_config config;
  $P_sim_result result;
  apex_tracker apex;
  casadi_real x0[$PU_NX], p[$PU_NP];
  double init[$NINIT] = {$INITDEFAULTS};
  static const char *const init_options[$NINIT] = {$INITOPTIONS};
  static const int init_index[$NINIT] = {$INITINDEX};
  double t_end = $TEND, step = $STEP, event_tol = -1, abs_tol = -1;
  char given[1024] = "$BAKED";
  int i, k, matched;

  memset(&apex, 0, sizeof apex);
  for (i = 0; i < $PU_NP; ++i) p[i] = $P_default_params[i];
  for (i = 1; i < argc; ++i) {
    matched = 0;
    if (strcmp(argv[i], "--events") == 0) { apex.print_events = 1; continue; }
    if (strcmp(argv[i], "--help") == 0 || strcmp(argv[i], "-h") == 0) {
      printf("usage: %s [--height Z] [--theta0 A] [--phi0 A] [--zdot0 V] [--t-end T] "
             "[--step H] [--param NAME=VALUE]... [--events] [--event-tol S] "
             "[--abs-tol G]\n", argv[0]);
      return 0;
    }
    if (i + 1 >= argc) {
      fprintf(stderr, "$EXAMPLE: unknown option or missing value: '%s'\n", argv[i]);
      return 2;
    }
    for (k = 0; k < $NINIT; ++k) {
      if (strcmp(argv[i], init_options[k]) == 0) {
        if (!number(argv[i], argv[i + 1], &init[k])) return 2;
        matched = 1;
      }
    }
    if (strcmp(argv[i], "--t-end") == 0) {
      if (!number(argv[i], argv[i + 1], &t_end)) return 2;
      matched = 1;
    } else if (strcmp(argv[i], "--step") == 0) {
      if (!number(argv[i], argv[i + 1], &step)) return 2;
      matched = 1;
    } else if (strcmp(argv[i], "--event-tol") == 0) {
      if (!number(argv[i], argv[i + 1], &event_tol)) return 2;
      matched = 1;
    } else if (strcmp(argv[i], "--abs-tol") == 0) {
      if (!number(argv[i], argv[i + 1], &abs_tol)) return 2;
      matched = 1;
    } else if (strcmp(argv[i], "--param") == 0) {
      if (!set_param(argv[i + 1], p, given, sizeof given)) return 2;
      matched = 1;
    }
    if (!matched) {
      fprintf(stderr, "$EXAMPLE: unknown option '%s'\n", argv[i]);
      return 2;
    }
    ++i;
  }
  if (!(t_end > 0) || !(step > 0 && step <= t_end)) {
    fprintf(stderr, "$EXAMPLE: --step must be in (0, --t-end = %g], got %g\n", t_end, step);
    return 2;
  }
  if (!(init[0] > 0)) {
    fprintf(stderr, "$EXAMPLE: %s must be > 0, got %g\n", init_options[0], init[0]);
    return 2;
  }
  for (i = 0; i < $PU_NX; ++i) x0[i] = 0;
  for (k = 0; k < $NINIT; ++k) x0[init_index[k]] = (casadi_real) init[k];
  apex.gravity = (double) p[$IGRAVITY];

  $P_sim_defaults(&config, t_end);
  config.step = step;
  if (event_tol >= 0) config.event_tol = (casadi_real) event_tol;
  if (abs_tol >= 0) config.abs_tol = (casadi_real) abs_tol;
  $P_simulate(&config, x0, p, -1, on_sample, on_event, &apex, &ws, &result);
  close_flight(&apex);

  printf("model: $SYSTEM ($DESCRIPTION, casadi_real = $REAL)\n");
  printf("status: %s (%s)\n", status_names[result.status], result.message);
  printf("events: %ld, final mode: %s\n", result.n_events,
         result.mode >= 0 ? $P_modes[result.mode].name : "none");
  printf("apex heights [m]:");
  for (i = 0; i < apex.n_apex; ++i) printf("%s %.12f", i ? "," : "", apex.apex[i]);
  printf("%s\n", apex.n_apex ? "" : " none");
  if (apex.dropped) printf("(%d more apex heights not stored)\n", apex.dropped);
  printf("final state at t=%.12g s:", result.t);
  for (i = 0; i < $PU_NX; ++i) printf(" %s=%.12g", $P_state_names[i], (double) result.x[i]);
  printf("\ncompare: symhop simulate$PYARGS");
  for (k = 0; k < $NINIT; ++k) {
    printf(" %s", init_options[k]);
    print_real(" ", init[k]);
  }
  print_real(" --t-end ", t_end);
  print_real(" --step ", step);
  printf("%s --json\n", given);
  return result.status == $PU_FAILED ? 1 : 0;
}
"""

MAKEFILE = r"""# Makefile of the C export of "$SYSTEM" (generated by `symhop codegen`).
#   make            build the closed-loop example ./$EXAMPLE
#   make objects    only compile the library objects (controller, supervisor, simulator)
#   make clean
CC ?= cc
CFLAGS ?= -std=c99 -Wall -Wextra -Werror -O2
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
