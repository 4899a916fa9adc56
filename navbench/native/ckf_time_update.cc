// Eq. (16)'s CKF time update (paper sec. 2.4, eqs. 14-15) as one XLA FFI kernel: the 2n cubature
// points through Heun's transition of the 17-state error model (navbench/models/error_state.py:
// derivative, transition), their weighted mean and covariance, P + Q and its Cholesky factor.
// navbench/native/time_update.py calls it; the JAX path (navbench/filters/sigma.py) is its oracle.
// Every argument carries the leading batch axes of jax.vmap (vmap_method "broadcast_all").
#include <cmath>
#include <cstdint>
#include <limits>
#include "xla/ffi/api/ffi.h"
namespace ffi = xla::ffi;

constexpr int N = 17, P2 = 2 * N, NOM = 18, PAR = 8;

// The Earth model constants come from navbench.physics.earth (par[5..7]), not copied here.
struct Earth { double a_m, e2, wie; };

struct Nom { double lat, lon, h, v[3], c[3][3], f[3]; };

static void rates(const Earth &e, double sl, double cl, double h, double ve, double vn, double wie[3], double wen[3], double &rm, double &rn) {
  double w2 = 1.0 - e.e2 * sl * sl, w = std::sqrt(w2);
  rm = e.a_m * (1.0 - e.e2) / (w2 * w); rn = e.a_m / w;
  wie[0] = 0.0; wie[1] = e.wie * cl; wie[2] = e.wie * sl;
  wen[0] = -vn / (rm + h); wen[1] = ve / (rn + h); wen[2] = ve * (sl / cl) / (rn + h);
}

static void derivative(const Earth &e, const double *x, const Nom &n, const double *p, double *d) {
  double sx = std::sin(x[4]), cx = std::cos(x[4]), sy = std::sin(x[5]), cy = std::cos(x[5]);
  double sz = std::sin(x[6]), cz = std::cos(x[6]);
  double lat_t = n.lat - x[0], st = std::sin(lat_t), ct = std::cos(lat_t);
  double vt[3] = {n.v[0] - x[2], n.v[1] - x[3], n.v[2]};
  double wie_c[3], wen_c[3], rmc, rnc, wie_t[3], wen_t[3], rmt, rnt;
  rates(e, std::sin(n.lat), std::cos(n.lat), n.h, n.v[0], n.v[1], wie_c, wen_c, rmc, rnc);
  rates(e, st, ct, n.h, vt[0], vt[1], wie_t, wen_t, rmt, rnt);
  double C[3][3] = {{cy * cz - sy * sx * sz, cy * sz + sy * sx * cz, -sy * cx},
                    {-cx * sz, cx * cz, sx},
                    {sy * cz + cy * sx * sz, sy * sz - cy * sx * cz, cy * cx}};
  double cbt[3][3];
  for (int i = 0; i < 3; i++) for (int j = 0; j < 3; j++) {
    double s = 0; for (int k = 0; k < 3; k++) s += C[k][i] * n.c[k][j]; cbt[i][j] = s; }
  double win[3], dwin[3], u[3];
  for (int i = 0; i < 3; i++) { win[i] = wie_c[i] + wen_c[i]; dwin[i] = win[i] - (wie_t[i] + wen_t[i]); }
  for (int i = 0; i < 3; i++) {
    double a = 0, b = 0, g = 0;
    for (int k = 0; k < 3; k++) { a += ((i == k) - C[i][k]) * win[k]; b += C[i][k] * dwin[k]; g += n.c[i][k] * x[9 + k]; }
    u[i] = a + b - g;
  }
  double Ci[3][3] = {{cy * cx / cx, 0.0, sy * cx / cx}, {sx * sy / cx, cx / cx, -sx * cy / cx}, {-sy / cx, 0.0, cy / cx}};
  for (int i = 0; i < 3; i++) d[4 + i] = Ci[i][0] * u[0] + Ci[i][1] * u[1] + Ci[i][2] * u[2];
  double ab[3] = {x[7], x[8], 0.0}, dv[3] = {x[2], x[3], 0.0}, a1[3], a2[3];
  for (int i = 0; i < 3; i++) { a1[i] = 2.0 * (wie_c[i] - wie_t[i]) + (wen_c[i] - wen_t[i]); a2[i] = 2.0 * wie_c[i] + wen_c[i]; }
  double c1[3] = {a1[1] * vt[2] - a1[2] * vt[1], a1[2] * vt[0] - a1[0] * vt[2], a1[0] * vt[1] - a1[1] * vt[0]};
  double c2[3] = {a2[1] * dv[2] - a2[2] * dv[1], a2[2] * dv[0] - a2[0] * dv[2], a2[0] * dv[1] - a2[1] * dv[0]};
  for (int i = 0; i < 2; i++) {
    double b1 = C[0][i] * n.f[0] + C[1][i] * n.f[1] + C[2][i] * n.f[2];
    double b2 = cbt[i][0] * ab[0] + cbt[i][1] * ab[1] + cbt[i][2] * ab[2];
    d[2 + i] = n.f[i] - b1 + b2 - c1[i] - c2[i];
  }
  d[0] = n.v[1] / (rmc + n.h) - vt[1] / (rmt + n.h);
  d[1] = n.v[0] / ((rnc + n.h) * std::cos(n.lat)) - vt[0] / ((rnt + n.h) * ct);
  for (int i = 7; i < 12; i++) d[i] = 0.0;
  d[12] = x[13]; d[13] = -x[13] / p[0]; d[14] = -x[14] / p[1]; d[15] = -x[15] / p[2]; d[16] = 0.0;
}

static Nom unpack(const double *a) {
  Nom n; n.lat = a[0]; n.lon = a[1]; n.h = a[2];
  for (int i = 0; i < 3; i++) n.v[i] = a[3 + i];
  for (int i = 0; i < 9; i++) n.c[i / 3][i % 3] = a[6 + i];
  for (int i = 0; i < 3; i++) n.f[i] = a[15 + i];
  return n;
}


// The points x +/- c S_i through Heun's step (eq. 16): Y (17, 34), column j the image of point j.
static void spread(const double *x, const double *S, const Nom &n0, const Nom &n1, const double *p, double *Y) {
  const double dt = p[3], c = p[4];
  const Earth e{p[5], p[6], p[7]};
  for (int j = 0; j < P2; j++) {
    double pt[N], k1[N], k2[N], mid[N];
    const int col = j % N;
    const double sgn = j < N ? 1.0 : -1.0;
    for (int i = 0; i < N; i++) pt[i] = x[i] + c * (sgn * S[i * N + col]);
    derivative(e, pt, n0, p, k1);
    for (int i = 0; i < N; i++) mid[i] = pt[i] + dt * k1[i];
    derivative(e, mid, n1, p, k2);
    for (int i = 0; i < N; i++) Y[i * P2 + j] = pt[i] + 0.5 * dt * (k1[i] + k2[i]);
  }
}

// Lower Cholesky factor of A (n x n, row-major) into L; NaN throughout where A is not positive definite.
static void cholesky(const double *A, double *L) {
  for (int i = 0; i < N * N; i++) L[i] = 0.0;
  for (int j = 0; j < N; j++) {
    double d = A[j * N + j];
    for (int k = 0; k < j; k++) d -= L[j * N + k] * L[j * N + k];
    if (!(d > 0.0)) {
      for (int i = 0; i < N * N; i++) L[i] = std::numeric_limits<double>::quiet_NaN();
      return;
    }
    const double ljj = std::sqrt(d);
    L[j * N + j] = ljj;
    for (int i = j + 1; i < N; i++) {
      double s = A[i * N + j];
      for (int k = 0; k < j; k++) s -= L[i * N + k] * L[j * N + k];
      L[i * N + j] = s / ljj;
    }
  }
}

static ffi::Error TimeUpdate(ffi::Buffer<ffi::F64> x, ffi::Buffer<ffi::F64> S, ffi::Buffer<ffi::F64> nom0,
                             ffi::Buffer<ffi::F64> nom1, ffi::Buffer<ffi::F64> par, ffi::Buffer<ffi::F64> Q,
                             ffi::Buffer<ffi::F64> wm, ffi::Buffer<ffi::F64> wc, ffi::ResultBuffer<ffi::F64> x_out,
                             ffi::ResultBuffer<ffi::F64> S_out) {
  const int64_t runs = x.element_count() / N;
  for (int64_t r = 0; r < runs; r++) {
    const double *xs = x.typed_data() + r * N, *Ss = S.typed_data() + r * N * N, *p = par.typed_data() + r * PAR;
    const double *q = Q.typed_data() + r * N * N, *m = wm.typed_data() + r * P2, *w = wc.typed_data() + r * P2;
    const Nom n0 = unpack(nom0.typed_data() + r * NOM), n1 = unpack(nom1.typed_data() + r * NOM);
    double Y[N * P2], y[N], A[N * N], P[N * N];
    spread(xs, Ss, n0, n1, p, Y);
    for (int i = 0; i < N; i++) {
      double s = 0.0;
      for (int j = 0; j < P2; j++) s += Y[i * P2 + j] * m[j];
      y[i] = s;
    }
    for (int i = 0; i < N; i++)
      for (int j = 0; j < P2; j++) Y[i * P2 + j] -= y[i];
    for (int i = 0; i < N; i++)
      for (int k = 0; k <= i; k++) {
        double s = 0.0;
        for (int j = 0; j < P2; j++) s += Y[i * P2 + j] * w[j] * Y[k * P2 + j];
        P[i * N + k] = P[k * N + i] = s;
      }
    for (int i = 0; i < N; i++)
      for (int k = 0; k < N; k++) A[i * N + k] = 0.5 * ((P[i * N + k] + q[i * N + k]) + (P[k * N + i] + q[k * N + i]));
    double *xo = x_out->typed_data() + r * N, *So = S_out->typed_data() + r * N * N;
    for (int i = 0; i < N; i++) xo[i] = y[i];
    cholesky(A, So);
  }
  return ffi::Error::Success();
}

XLA_FFI_DEFINE_HANDLER_SYMBOL(CkfTimeUpdate, TimeUpdate,
                              ffi::Ffi::Bind()
                                  .Arg<ffi::Buffer<ffi::F64>>()
                                  .Arg<ffi::Buffer<ffi::F64>>()
                                  .Arg<ffi::Buffer<ffi::F64>>()
                                  .Arg<ffi::Buffer<ffi::F64>>()
                                  .Arg<ffi::Buffer<ffi::F64>>()
                                  .Arg<ffi::Buffer<ffi::F64>>()
                                  .Arg<ffi::Buffer<ffi::F64>>()
                                  .Arg<ffi::Buffer<ffi::F64>>()
                                  .Ret<ffi::Buffer<ffi::F64>>()
                                  .Ret<ffi::Buffer<ffi::F64>>());
