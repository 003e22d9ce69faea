/* The minimal loop of the B-dot benchmark case: the floor for a campaign of its runs.

   What bench_vs_basilisk.py's case computes, and nothing else: per run, RK4 at h of
       q' = 1/2 Omega(w) q                      (scalar-last q, Giesselmann 2006, eq. 2.14)
       I w' = -w x I w + m x B_b + 3 mu / |r|^5 r_b x I r_b       (B_b = A(q) B_N, r_b = A(q) r_N)
   with q normalised after each step, and every fsw_every steps the B-dot law of
   Giesselmann eq. 5.9-5.13 on the ideal magnetometer's sample B_b (forward-Euler
   state-variable filter): Bdot = w_c (B_b - Bhat), Bhat += Ts Bdot, m = clip(C Bdot, +-m_max).
   |w| is kept every log_every steps, and the run's settling time (the first logged time after
   which |w| stays below the threshold, as adcskit.results.metrics.settling_time) returned.
   The orbit and field at the stage times, shared by the runs, come precomputed (adcskit's own
   ephemeris, so that both programs see the same world). Runs are split over threads.

   cc -O3 -march=native -pthread minimal_bdot.c -o minimal_bdot -lm
   minimal_bdot WORLD.bin INITIAL.bin OUT.bin THREADS

   WORLD.bin: 13 doubles (h, n_steps, log_every, fsw_every, I1, I2, I3, C, w_c, Ts, m_max, mu,
   threshold), then (2 n_steps + 1) rows of (B_N[3], r_N[3]) at t = k h / 2. INITIAL.bin: the
   runs' initial w (3 doubles each; q starts at identity). OUT.bin: per run w_final[3] and
   the settling time (-1 if the run ends above the threshold). Prints the loop's wall time. */
#include <math.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

typedef struct {
  double h, I[3], C, wc, Ts, mmax, mu, thr;
  long n_steps, log_every, fsw_every;
  const double *world; /* (2 n_steps + 1) x 6 */
} Case;

typedef struct {
  const Case *c;
  const double *w0;
  double *out;
  long first, last;
} Job;

static void attitude(const double *q, double A[3][3]) {
  double x = q[0], y = q[1], z = q[2], s = q[3];
  double d = s * s - x * x - y * y - z * z;
  A[0][0] = d + 2 * x * x;     A[0][1] = 2 * (x * y + s * z); A[0][2] = 2 * (x * z - s * y);
  A[1][0] = 2 * (x * y - s * z); A[1][1] = d + 2 * y * y;     A[1][2] = 2 * (y * z + s * x);
  A[2][0] = 2 * (x * z + s * y); A[2][1] = 2 * (y * z - s * x); A[2][2] = d + 2 * z * z;
}

static void rotate(double A[3][3], const double *v, double *out) {
  for (int i = 0; i < 3; i++) out[i] = A[i][0] * v[0] + A[i][1] * v[1] + A[i][2] * v[2];
}

static void cross(const double *a, const double *b, double *out) {
  out[0] = a[1] * b[2] - a[2] * b[1];
  out[1] = a[2] * b[0] - a[0] * b[2];
  out[2] = a[0] * b[1] - a[1] * b[0];
}

/* (q', w') at the world row k (t = k h / 2) with the held dipole m */
static void derivative(const Case *c, long k, const double *q, const double *w, const double *m,
                       double *dq, double *dw) {
  const double *row = c->world + 6 * k;
  double A[3][3], b[3], r[3], Ir[3], Iw[3], t1[3], t2[3], t3[3];
  attitude(q, A);
  rotate(A, row, b);
  rotate(A, row + 3, r);
  double r2 = row[3] * row[3] + row[4] * row[4] + row[5] * row[5];
  double gg = 3.0 * c->mu / (r2 * r2 * sqrt(r2));
  for (int i = 0; i < 3; i++) { Ir[i] = c->I[i] * r[i]; Iw[i] = c->I[i] * w[i]; }
  cross(m, b, t1);
  cross(r, Ir, t2);
  cross(w, Iw, t3);
  for (int i = 0; i < 3; i++) dw[i] = (t1[i] + gg * t2[i] - t3[i]) / c->I[i];
  dq[0] = 0.5 * (w[2] * q[1] - w[1] * q[2] + w[0] * q[3]);
  dq[1] = 0.5 * (-w[2] * q[0] + w[0] * q[2] + w[1] * q[3]);
  dq[2] = 0.5 * (w[1] * q[0] - w[0] * q[1] + w[2] * q[3]);
  dq[3] = 0.5 * (-w[0] * q[0] - w[1] * q[1] - w[2] * q[2]);
}

static void run(const Case *c, const double *w0, double *out) {
  double q[4] = {0, 0, 0, 1}, w[3] = {w0[0], w0[1], w0[2]}, m[3] = {0, 0, 0}, bhat[3] = {0, 0, 0};
  double last_above = -1.0, t_after = -1.0;
  for (long n = 0; n < c->n_steps; n++) {
    if (n % c->fsw_every == 0) {
      double A[3][3], b[3];
      attitude(q, A);
      rotate(A, c->world + 6 * (2 * n), b);
      for (int i = 0; i < 3; i++) {
        double bdot = c->wc * (b[i] - bhat[i]);
        bhat[i] += c->Ts * bdot;
        m[i] = fmin(fmax(c->C * bdot, -c->mmax), c->mmax);
      }
    }
    if (n % c->log_every == 0) {
      double t = n * c->h, rate = sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2]);
      if (rate >= c->thr) { last_above = t; t_after = -1.0; }
      else if (t_after < 0) t_after = t;
    }
    double k1q[4], k1w[3], k2q[4], k2w[3], k3q[4], k3w[3], k4q[4], k4w[3], qs[4], ws[3];
    double h = c->h;
    derivative(c, 2 * n, q, w, m, k1q, k1w);
    for (int i = 0; i < 4; i++) qs[i] = q[i] + 0.5 * h * k1q[i];
    for (int i = 0; i < 3; i++) ws[i] = w[i] + 0.5 * h * k1w[i];
    derivative(c, 2 * n + 1, qs, ws, m, k2q, k2w);
    for (int i = 0; i < 4; i++) qs[i] = q[i] + 0.5 * h * k2q[i];
    for (int i = 0; i < 3; i++) ws[i] = w[i] + 0.5 * h * k2w[i];
    derivative(c, 2 * n + 1, qs, ws, m, k3q, k3w);
    for (int i = 0; i < 4; i++) qs[i] = q[i] + h * k3q[i];
    for (int i = 0; i < 3; i++) ws[i] = w[i] + h * k3w[i];
    derivative(c, 2 * n + 2, qs, ws, m, k4q, k4w);
    double norm = 0;
    for (int i = 0; i < 4; i++) {
      q[i] += h / 6 * (k1q[i] + 2 * k2q[i] + 2 * k3q[i] + k4q[i]);
      norm += q[i] * q[i];
    }
    for (int i = 0; i < 4; i++) q[i] /= sqrt(norm);
    for (int i = 0; i < 3; i++) w[i] += h / 6 * (k1w[i] + 2 * k2w[i] + 2 * k3w[i] + k4w[i]);
  }
  for (int i = 0; i < 3; i++) out[i] = w[i];
  out[3] = last_above < 0 ? 0.0 : (t_after < 0 ? -1.0 : t_after);
}

static void *work(void *arg) {
  Job *j = arg;
  for (long r = j->first; r < j->last; r++) run(j->c, j->w0 + 3 * r, j->out + 4 * r);
  return NULL;
}

static double *slurp(const char *path, long *count) {
  FILE *f = fopen(path, "rb");
  if (!f) { perror(path); exit(2); }
  fseek(f, 0, SEEK_END);
  long bytes = ftell(f);
  fseek(f, 0, SEEK_SET);
  double *data = malloc(bytes);
  if (fread(data, 1, bytes, f) != (size_t)bytes) { perror(path); exit(2); }
  fclose(f);
  *count = bytes / 8;
  return data;
}

int main(int argc, char **argv) {
  if (argc != 5) {
    fprintf(stderr, "usage: %s WORLD.bin INITIAL.bin OUT.bin THREADS\n", argv[0]);
    return 2;
  }
  long n_world, n_init;
  double *p = slurp(argv[1], &n_world), *w0 = slurp(argv[2], &n_init);
  Case c = {.h = p[0], .n_steps = (long)p[1], .log_every = (long)p[2], .fsw_every = (long)p[3],
            .I = {p[4], p[5], p[6]}, .C = p[7], .wc = p[8], .Ts = p[9], .mmax = p[10],
            .mu = p[11], .thr = p[12], .world = p + 13};
  if (n_world != 13 + 6 * (2 * c.n_steps + 1)) { fprintf(stderr, "WORLD.bin: bad size\n"); return 2; }
  long runs = n_init / 3;
  int threads = atoi(argv[4]);
  double *out = malloc(sizeof(double) * 4 * runs);
  pthread_t tid[64];
  Job jobs[64];
  struct timespec t0, t1;
  clock_gettime(CLOCK_MONOTONIC, &t0);
  for (int k = 0; k < threads; k++) {
    jobs[k] = (Job){&c, w0, out, runs * k / threads, runs * (k + 1) / threads};
    pthread_create(&tid[k], NULL, work, &jobs[k]);
  }
  for (int k = 0; k < threads; k++) pthread_join(tid[k], NULL);
  clock_gettime(CLOCK_MONOTONIC, &t1);
  FILE *f = fopen(argv[3], "wb");
  fwrite(out, sizeof(double), 4 * runs, f);
  fclose(f);
  printf("%.6f\n", (t1.tv_sec - t0.tv_sec) + 1e-9 * (t1.tv_nsec - t0.tv_nsec));
  return 0;
}
