/* Stand-alone C timing of CasADi's generated fd and fd_jac, without Rust in the loop.
 *
 * It cross-checks the in-process measurement of `biped bench dynamics --casadi` (which calls the
 * same library through libloading): both use 1024 states drawn the same way (SplitMix64, seed 42,
 * the ranges of cli/src/cmd/bench/dynamics.rs) and report the median over rounds of ns per call.
 *
 *   gcc -O3 -march=native -o target/casadi/harness bench/casadi/harness.c \
 *       -Ltarget/casadi -lbiped_casadi -Wl,-rpath,$PWD/target/casadi -lm
 *   target/casadi/harness [rounds]
 */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#include "biped_casadi.h"

#define N 1024

static uint64_t seed = 42;
static double uniform(double lo, double hi) {
  seed += 0x9E3779B97F4A7C15ull;
  uint64_t z = seed;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  z ^= z >> 31;
  return lo + (hi - lo) * (double)(z >> 11) / (double)(1ull << 53);
}

static double now_ns(void) {
  struct timespec t;
  clock_gettime(CLOCK_MONOTONIC, &t);
  return (double)t.tv_sec * 1e9 + (double)t.tv_nsec;
}

static int cmp(const void *a, const void *b) {
  double x = *(const double *)a, y = *(const double *)b;
  return (x > y) - (x < y);
}

static double xs[N][6], us[N][2];
static volatile double sink;

typedef int (*casadi_fn)(const casadi_real **, casadi_real **, casadi_int *, casadi_real *, int);

static double median_ns(casadi_fn f, int rounds, int n_res) {
  double out[3][18];
  double *samples = malloc(sizeof(double) * rounds);
  for (int r = 0; r < rounds; r++) {
    double t = now_ns();
    for (int i = 0; i < N; i++) {
      const casadi_real *arg[2] = {xs[i], us[i]};
      casadi_real *res[3] = {out[0], out[1], out[2]};
      f(arg, res, 0, 0, 0);
      sink = out[0][0];
      __asm__ volatile("" ::: "memory");
    }
    samples[r] = (now_ns() - t) / N;
  }
  qsort(samples, rounds, sizeof(double), cmp);
  double m = samples[rounds / 2];
  free(samples);
  (void)n_res;
  return m;
}

int main(int argc, char **argv) {
  int rounds = argc > 1 ? atoi(argv[1]) : 51;
  if (rounds < 1) rounds = 1;
  for (int i = 0; i < N; i++) {
    /* Same order as dynamics.rs::states: q, q̇, u. */
    xs[i][0] = uniform(-0.6, 0.6);
    xs[i][1] = uniform(-0.6, 0.6);
    xs[i][2] = uniform(-0.4, 0.6);
    xs[i][3] = uniform(-3.0, 3.0);
    xs[i][4] = uniform(-3.0, 3.0);
    xs[i][5] = uniform(-6.0, 6.0);
    us[i][0] = uniform(-30.0, 30.0);
    us[i][1] = uniform(-30.0, 30.0);
  }
  /* Work arrays: the generated functions of this model need none (SZ_IW = SZ_W = 0). */
  if (fd_SZ_IW || fd_SZ_W || fd_jac_SZ_IW || fd_jac_SZ_W) {
    fprintf(stderr, "harness: the generated functions need work arrays; extend the harness\n");
    return 1;
  }
  median_ns(fd_jac, rounds < 5 ? rounds : 5, 3); /* warm-up */
  for (int k = 0; k < 3; k++) {
    double a = median_ns(fd, rounds, 1);
    double b = median_ns(fd_jac, rounds, 3);
    printf("{\"round\": %d, \"casadi_c_forward_dynamics_ns\": %.2f, "
           "\"casadi_c_forward_dynamics_jacobian_ns\": %.2f}\n", k, a, b);
  }
  return 0;
}
