/* agile-wrist: a driver of the generated re-plan, tracking_replan(). It runs the re-plan
 * recorded in tracking_inputs.h (the state, the target samples, the previous plan shifted and
 * the multipliers DAQP starts from, taken from the Python tracker) a number of times and prints the plan and its timings.
 *
 *   cc -O3 -I<casadi>/include tracker_driver.c tracking_replan.c <casadi>/libdaqpstat.a -lm
 *      (or `make`, which adds the Makefile's ARENA:
 *       -DAGILE_WRIST_DAQP_ARENA -Wl,--wrap=malloc -Wl,--wrap=free)
 *   ./a.out [runs]        timings: p50, p95 and max in microseconds
 *   ./a.out --plan        the plan, one scaled acceleration per line (%.17g)
 *
 * The work arrays are sized here, at compile time, from the sizes the generator wrote into
 * tracking_inputs.h; nothing is allocated in the loop. Built with the Makefile's ARENA, DAQP's
 * workspace comes from an arena sized in the first call, and the timings line is followed by
 * the system allocations the timed calls made.
 */
long agile_wrist_system_allocations(void); /* tracking_replan.c */
#define _POSIX_C_SOURCE 199309L
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "tracking_replan.h"
#include "tracking_inputs.h"

static const casadi_real* arg[TRACKING_SZ_ARG];
static casadi_real* res[TRACKING_SZ_RES];
static casadi_int iw[TRACKING_SZ_IW > 0 ? TRACKING_SZ_IW : 1];
static casadi_real w[TRACKING_SZ_W > 0 ? TRACKING_SZ_W : 1];
static casadi_real u_out[TRACKING_NU], status_out, iterations_out, f_out, violation_out;
static casadi_real lam_out[TRACKING_NQ];

static double now_us(void) {
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return 1e6 * (double)ts.tv_sec + 1e-3 * (double)ts.tv_nsec;
}

static int by_value(const void* a, const void* b) {
  double x = *(const double*)a, y = *(const double*)b;
  return (x > y) - (x < y);
}

static int replan(int mem) {
  static const casadi_real limit = TRACKING_MAX_ITERATIONS;
  arg[0] = TRACKING_GUESS;
  arg[1] = TRACKING_P;
  arg[2] = &limit;
  arg[3] = TRACKING_LAM0;
  res[0] = u_out;
  res[1] = &status_out;
  res[2] = &iterations_out;
  res[3] = &f_out;
  res[4] = &violation_out;
  res[5] = lam_out;
  return tracking_replan(arg, res, iw, w, mem);
}

int main(int argc, char** argv) {
  casadi_int sz_arg, sz_res, sz_iw, sz_w;
  int mem, k, runs = 1000, print_plan = argc > 1 && strcmp(argv[1], "--plan") == 0;
  long allocations;
  double* times;
  tracking_replan_work(&sz_arg, &sz_res, &sz_iw, &sz_w);
  if (sz_arg > TRACKING_SZ_ARG || sz_res > TRACKING_SZ_RES || sz_iw > TRACKING_SZ_IW ||
      sz_w > TRACKING_SZ_W) {
    fprintf(stderr, "work arrays too small for this tracking_replan.c\n");
    return 2;
  }
  if (argc > 1 && !print_plan) runs = atoi(argv[1]);
  if (runs < 1) runs = 1;
  tracking_replan_incref();
  mem = tracking_replan_checkout();
  if (print_plan) {
    if (replan(mem)) return 1;
    for (k = 0; k < TRACKING_NU; ++k) printf("%.17g\n", u_out[k]);
    printf("status %g iterations %g f %.17g violation %.3g\n", status_out, iterations_out, f_out,
           violation_out);
    return 0;
  }
  times = (double*)malloc(sizeof(double) * (size_t)runs); /* outside the timed calls */
  if (!times) return 1;
  /* one call first, as a controller runs its code before it goes live: DAQP's arena is
     sized there (built with ARENA) */
  if (replan(mem)) return 1;
  allocations = agile_wrist_system_allocations();
  for (k = 0; k < runs; ++k) {
    double start = now_us();
    if (replan(mem)) return 1;
    times[k] = now_us() - start;
  }
  qsort(times, (size_t)runs, sizeof(double), by_value);
  printf("re-plan, horizon %d, at most %d iterations (%g done): p50 %.1f us, p95 %.1f us, max "
         "%.1f us over %d runs\n",
         TRACKING_HORIZON, TRACKING_MAX_ITERATIONS, iterations_out, times[runs / 2],
         times[(int)(0.95 * (runs - 1))], times[runs - 1], runs);
  if (allocations >= 0)
    printf("system allocations in the timed calls: %ld\n",
           agile_wrist_system_allocations() - allocations);
  else
    printf("system allocations in the timed calls: not counted (built without ARENA: DAQP "
           "allocates in each QP)\n");
  tracking_replan_release(mem);
  tracking_replan_decref();
  free(times);
  return 0;
}
