// The CKF time update's 34-point spread of Heun's transition of eq. 16 as one XLA FFI kernel (bench/fused_spread.py).
// A measurement for issue 14 item 2, not used by navbench: its numbers differ from the JAX loop's by rounding.
#include <cmath>
#include "xla/ffi/api/ffi.h"
namespace ffi = xla::ffi;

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

static ffi::Error Spread(ffi::Buffer<ffi::F64> x, ffi::Buffer<ffi::F64> S, ffi::Buffer<ffi::F64> nom0,
                         ffi::Buffer<ffi::F64> nom1, ffi::Buffer<ffi::F64> par, ffi::ResultBuffer<ffi::F64> Y) {
  const int N = 17;
  const double *xs = x.typed_data(), *Ss = S.typed_data(), *p = par.typed_data();
  Nom n0 = unpack(nom0.typed_data()), n1 = unpack(nom1.typed_data());
  double c = p[4], dt = p[3];
  const Earth e{p[5], p[6], p[7]};
  double *y = Y->typed_data();  // (17, 34) row-major
  for (int j = 0; j < 2 * N; j++) {
    double pt[N], k1[N], k2[N], mid[N];
    int col = j % N; double sgn = j < N ? 1.0 : -1.0;
    for (int i = 0; i < N; i++) pt[i] = xs[i] + c * (sgn * Ss[i * N + col]);
    derivative(e, pt, n0, p, k1);
    for (int i = 0; i < N; i++) mid[i] = pt[i] + dt * k1[i];
    derivative(e, mid, n1, p, k2);
    for (int i = 0; i < N; i++) y[i * 2 * N + j] = pt[i] + 0.5 * dt * (k1[i] + k2[i]);
  }
  return ffi::Error::Success();
}

XLA_FFI_DEFINE_HANDLER_SYMBOL(CkfSpread, Spread,
    ffi::Ffi::Bind().Arg<ffi::Buffer<ffi::F64>>().Arg<ffi::Buffer<ffi::F64>>().Arg<ffi::Buffer<ffi::F64>>()
        .Arg<ffi::Buffer<ffi::F64>>().Arg<ffi::Buffer<ffi::F64>>().Ret<ffi::Buffer<ffi::F64>>());
