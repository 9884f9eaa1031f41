// ---- Projection onto a waypoint spline (docs/paths.md) -------------------------------------
// One text, two users: the emitted controller carries it verbatim (its firmware needs no
// library) and pfgen compiles the same text for its checks, so both project alike. It needs
// <cmath> and a type Scalar from its includer, and keeps no state of its own. The functions
// that work on points are templates on the output dimension P (2 or 3).
//
// The curve sigma is a C2 cubic spline in the chord-length parameter theta: on segment k,
// with t = theta - knots[k] in [0, knots[k+1] - knots[k]], component d is
// c[0] + c[1] t + c[2] t^2 + c[3] t^3, c = coefficients + (k * dimension + d) * 4.
struct SplineTable {
  int segments;
  int dimension;               // p: 2 or 3
  bool closed;                 // periodic: theta lives on [0, length) and wraps
  const Scalar* knots;         // segments + 1, from 0 to the length
  const Scalar* coefficients;  // segments * dimension * 4
  // p = 3: the frame's first normal u_k and its derivative du/dtheta at every knot,
  // (segments + 1) * 6 (see spline_frame); nullptr for p = 2.
  const Scalar* frame;
  // Within this distance of the curve every point has one closest point, and it is where
  // the projection is smooth (the reach: the smallest radius of curvature, and half the
  // narrowest gap between parts of the curve). Beyond it a local search could settle on a
  // closest point that is not the closest, so the projection is refused there.
  Scalar tube_radius;
};

// Why a projection failed; `ok` is 0.
enum class PathResult : int {
  ok = 0,
  non_finite = 1,     // y (or the warm start) is NaN or infinite
  not_converged = 2,  // Newton's method did not settle within its iteration bound
  outside_tube = 3,   // |lambda| reaches the tube radius: no unique, smooth projection
  beyond_end = 4,     // an open path's closest point is one of its ends
};

// The projection of y and the derivatives of the virtual outputs in y, exact for the spline.
// With r = y - sigma(theta*), t = sigma', a = sigma'', j = sigma''' at theta* and
// D = t.t - r.a (> 0 inside the tube), the implicit function theorem on r.t = 0 gives
//   grad theta* = g = t / D,
//   Hess theta* = (a t' + t a' - (3 t.a - r.j) t t' / D) / D^2.
// The transversal components are lambda_i = r.n_i(theta*) with unit normals n_i orthogonal
// to t (p = 2: n = t / |t| turned by +90 degrees; p = 3: the frame of spline_frame). As
// t.n_i = 0 everywhere,
//   grad lambda_i = n_i + (r.n_i') g,
//   Hess lambda_i = n_i' g^T + g n_i'^T + (r.n_i'' - t.n_i') g g^T + (r.n_i') Hess theta*,
// which for p = 2 (n' = -kappa t) is Hess lambda = -kappa t t' / D, kappa = a.n / t.t.
// Arrays hold p = 3; p = 2 uses their first entries. Component i of grad_lambda starts at
// i * p, of hess_lambda at i * p * p; Hessians are row-major p x p.
struct PathLocal {
  Scalar theta;            // theta*, the position along the path (varpi)
  Scalar lambda[2];        // the p - 1 transversal components
  Scalar grad_lambda[6];   // d lambda_i / dy
  Scalar hess_lambda[18];  // d2 lambda_i / dy2
  Scalar grad_theta[3];    // d theta* / dy
  Scalar hess_theta[9];    // d2 theta* / dy2
  Scalar point[3];         // sigma(theta*)
  Scalar curvature;        // p = 2: signed, (a.n) / (t.t), positive where the path turns
                           // left; p = 3: |t x a| / |t|^3
};

inline Scalar spline_length(const SplineTable& s) {
  return s.knots[s.segments];
}

// The segment holding theta (already in [0, length]): a binary search, O(log segments).
inline int spline_segment(const SplineTable& s, Scalar theta) {
  int lo = 0, hi = s.segments - 1;
  while (lo < hi) {
    const int mid = (lo + hi + 1) / 2;
    if (s.knots[mid] <= theta) {
      lo = mid;
    } else {
      hi = mid - 1;
    }
  }
  return lo;
}

// theta moved into the parameter range: wrapped on a closed path, clamped on an open one.
inline Scalar spline_reduce(const SplineTable& s, Scalar theta) {
  const Scalar length = spline_length(s);
  if (!s.closed) return theta < Scalar(0) ? Scalar(0) : (theta > length ? length : theta);
  // One lap off is what a step or a warm start gives; fmod only for more.
  if (theta >= length) theta -= length;
  if (theta < Scalar(0)) theta += length;
  if (!(theta >= Scalar(0) && theta < length)) {
    theta = std::fmod(theta, length);
    if (theta < Scalar(0)) theta += length;
  }
  return theta >= length ? Scalar(0) : theta;
}

// The segment holding theta (in range), looked for first at `hint` and its neighbours (the
// segment of the previous projection), then by binary search.
inline int spline_segment_near(const SplineTable& s, Scalar theta, int hint) {
  for (int k = hint - 1; k <= hint + 1; ++k) {
    if (k >= 0 && k < s.segments && s.knots[k] <= theta &&
        (theta < s.knots[k + 1] || k == s.segments - 1))
      return k;
  }
  return spline_segment(s, theta);
}

template <int P>
inline Scalar spline_dot(const Scalar* a, const Scalar* b) {
  Scalar sum = a[0] * b[0];
  for (int i = 1; i < P; ++i) sum += a[i] * b[i];
  return sum;
}

// sigma and its first three derivatives at theta (in range) on segment k: d[order * 3 + i]
// (entries 2, 5, 8, 11 unset for p = 2).
template <int P>
inline void spline_derivatives(const SplineTable& s, int k, Scalar theta, Scalar* d) {
  const Scalar t = theta - s.knots[k];
  for (int i = 0; i < P; ++i) {
    const Scalar* c = s.coefficients + (k * P + i) * 4;
    d[i] = c[0] + t * (c[1] + t * (c[2] + t * c[3]));
    d[3 + i] = c[1] + t * (Scalar(2) * c[2] + t * Scalar(3) * c[3]);
    d[6 + i] = Scalar(2) * c[2] + t * Scalar(6) * c[3];
    d[9 + i] = Scalar(6) * c[3];
  }
}

// Halley's method on F(theta) = (y - sigma(theta)).sigma'(theta) from theta (`segment` its
// segment's hint), at most `iterations` steps, each at most one segment long. With
// F' = -D, D = t.t - r.a, and F'' = -E, E = 3 t.a - r.j, the step 2 F D / (2 D^2 + F E)
// converges cubically (Newton's F / D where that denominator is small); Gauss-Newton's
// F / t.t where D is not clearly positive, so that every step goes downhill in the
// distance. Halley's error after a step s is about C s^3 with
// C = F''^2 / (4 F'^2) - F''' / (6 F'), F''' = -(3 a.a + 4 t.j) (sigma'''' = 0 on a segment):
// once ten times that bound is within the tolerance, and the step stays on its segment, it
// is the last. On success theta
// is where the iteration stopped, segment its segment and d (12 entries) sigma's
// derivatives there.
template <int P>
inline PathResult spline_newton(const SplineTable& s, const Scalar* y, Scalar& theta, int& segment,
                                int iterations, Scalar tolerance, Scalar* d) {
  const Scalar length = spline_length(s);
  for (int it = 0; it < iterations; ++it) {
    const int k = spline_segment_near(s, theta, segment);
    spline_derivatives<P>(s, k, theta, d);
    Scalar r[P];
    for (int i = 0; i < P; ++i) r[i] = y[i] - d[i];
    const Scalar tt = spline_dot<P>(d + 3, d + 3);
    const Scalar f = spline_dot<P>(r, d + 3);
    const Scalar D = tt - spline_dot<P>(r, d + 6);
    Scalar step = f / tt, error = Scalar(-1);  // error: Halley's bound on the next error
    if (D > Scalar(0.1) * tt) {
      const Scalar e = Scalar(3) * spline_dot<P>(d + 3, d + 6) - spline_dot<P>(r, d + 9);
      const Scalar denominator = Scalar(2) * D * D + f * e;
      if (denominator > D * D) {
        step = Scalar(2) * f * D / denominator;
        const Scalar g =
            Scalar(3) * spline_dot<P>(d + 6, d + 6) + Scalar(4) * spline_dot<P>(d + 3, d + 9);
        // With the next term of the series too, F'''' = -10 a.j (sigma is a cubic on the
        // segment), for a step so long that it matters.
        const Scalar s3 = std::abs(step * step * step);
        error = Scalar(10) * s3 *
                (e * e / (Scalar(4) * D * D) + std::abs(g) / (Scalar(6) * D) +
                 Scalar(10) * std::abs(spline_dot<P>(d + 6, d + 9) * step) / (Scalar(24) * D));
      } else {
        step = f / D;
      }
    }
    const Scalar h = s.knots[k + 1] - s.knots[k];
    const bool clamped = step > h || step < -h;
    if (step > h) step = h;
    if (step < -h) step = -h;
    if (!std::isfinite(step)) return PathResult::non_finite;
    segment = k;
    const Scalar tol = tolerance * (Scalar(1) + length);
    if (std::abs(step) <= tol) return PathResult::ok;
    const Scalar next = theta + step;
    if (!s.closed && (next < Scalar(0) || next > length)) {
      // At an end, the distance still falling beyond it: the closest point is that end.
      if (theta == (next < Scalar(0) ? Scalar(0) : length)) return PathResult::beyond_end;
    }
    theta = spline_reduce(s, next);
    // The bound holds where F is the one polynomial of segment k: a step onto another
    // segment (where sigma''' jumps) is checked by one more evaluation.
    if (!clamped && error >= Scalar(0) && error <= tol && theta == next && s.knots[k] <= next &&
        next <= s.knots[k + 1]) {
      // Converged with this step: sigma's derivatives where it ends.
      spline_derivatives<P>(s, k, theta, d);
      return PathResult::ok;
    }
  }
  return PathResult::not_converged;
}

// [[maybe_unused]]: a p = 2 controller has no frame.
[[maybe_unused]] inline void spline_cross(const Scalar* a, const Scalar* b, Scalar* out) {
  out[0] = a[1] * b[2] - a[2] * b[1];
  out[1] = a[2] * b[0] - a[0] * b[2];
  out[2] = a[0] * b[1] - a[1] * b[0];
}

// p = 3: the frame's unit normals n1, n2 and their first and second derivatives in theta,
// f[(order * 2 + i) * 3 + c] for n_(i+1), from sigma's derivatives d at theta on segment k.
// u(theta) is the cubic Hermite interpolant of the tabulated u_k, du_k (on every knot a
// rotation-minimizing frame's normal, orthogonal to the tangent, and its derivative, so the
// frame hardly turns about the tangent); n1 is u made orthogonal to t and unit, and
// n2 = t / |t| x n1. False where u comes within 30 degrees of t (|u - z t| <= 1/2): pfgen
// refuses a path where that happens on the curve, so this guards against divisions by zero
// off it.
[[maybe_unused]] inline bool spline_frame(const SplineTable& s, int k, Scalar theta,
                                          const Scalar* d, Scalar* f) {
  const Scalar h = s.knots[k + 1] - s.knots[k];
  const Scalar x = (theta - s.knots[k]) / h, x2 = x * x, x3 = x2 * x;
  const Scalar b[3][4] = {
      {2 * x3 - 3 * x2 + 1, h * (x3 - 2 * x2 + x), -2 * x3 + 3 * x2, h * (x3 - x2)},
      {(6 * x2 - 6 * x) / h, 3 * x2 - 4 * x + 1, (-6 * x2 + 6 * x) / h, 3 * x2 - 2 * x},
      {(12 * x - 6) / (h * h), (6 * x - 4) / h, (-12 * x + 6) / (h * h), (6 * x - 2) / h}};
  const Scalar* u0 = s.frame + k * 6;
  Scalar u[3][3];  // u, u', u''
  for (int o = 0; o < 3; ++o) {
    for (int c = 0; c < 3; ++c)
      u[o][c] = b[o][0] * u0[c] + b[o][1] * u0[3 + c] + b[o][2] * u0[6 + c] + b[o][3] * u0[9 + c];
  }
  const Scalar *t = d + 3, *a = d + 6, *j = d + 9;
  // v = P u = u - z t with z = t.u / t.t, and its derivatives.
  const Scalar q = spline_dot<3>(t, t), q1 = Scalar(2) * spline_dot<3>(t, a),
               q2 = Scalar(2) * (spline_dot<3>(a, a) + spline_dot<3>(t, j));
  const Scalar w = spline_dot<3>(t, u[0]), w1 = spline_dot<3>(a, u[0]) + spline_dot<3>(t, u[1]),
               w2 = spline_dot<3>(j, u[0]) + Scalar(2) * spline_dot<3>(a, u[1]) +
                    spline_dot<3>(t, u[2]);
  const Scalar z = w / q, z1 = (w1 - z * q1) / q, z2 = (w2 - Scalar(2) * z1 * q1 - z * q2) / q;
  Scalar v[3], v1[3], v2[3];
  for (int c = 0; c < 3; ++c) {
    v[c] = u[0][c] - z * t[c];
    v1[c] = u[1][c] - z1 * t[c] - z * a[c];
    v2[c] = u[2][c] - z2 * t[c] - Scalar(2) * z1 * a[c] - z * j[c];
  }
  // n1 = v / |v|.
  const Scalar m = std::sqrt(spline_dot<3>(v, v));
  if (!(m > Scalar(0.5))) return false;
  Scalar *n = f, *n1 = f + 6, *n2 = f + 12;
  for (int c = 0; c < 3; ++c) n[c] = v[c] / m;
  const Scalar m1 = spline_dot<3>(n, v1);
  for (int c = 0; c < 3; ++c) n1[c] = (v1[c] - m1 * n[c]) / m;
  const Scalar m2 = spline_dot<3>(n, v2) + m * spline_dot<3>(n1, n1);
  for (int c = 0; c < 3; ++c) n2[c] = (v2[c] - m2 * n[c] - Scalar(2) * m1 * n1[c]) / m;
  // n2 = e t x n1 with e = 1 / |t|.
  const Scalar e = Scalar(1) / std::sqrt(q), ta = spline_dot<3>(t, a);
  const Scalar e1 = -ta * e * e * e;
  const Scalar e2 = -(spline_dot<3>(a, a) + spline_dot<3>(t, j)) * e * e * e - 3 * ta * e * e * e1;
  Scalar c0[3], c1[3], c2[3], x0[3], x1[3];
  spline_cross(t, n, c0);
  spline_cross(a, n, c1);
  spline_cross(t, n1, x0);
  spline_cross(j, n, c2);
  spline_cross(a, n1, x1);
  for (int c = 0; c < 3; ++c) {
    c1[c] += x0[c];
    c2[c] += Scalar(2) * x1[c];
  }
  spline_cross(t, n2, x0);
  for (int c = 0; c < 3; ++c) {
    c2[c] += x0[c];
    f[3 + c] = e * c0[c];
    f[9 + c] = e1 * c0[c] + e * c1[c];
    f[15 + c] = e2 * c0[c] + Scalar(2) * e1 * c1[c] + e * c2[c];
  }
  return true;
}

// The virtual outputs' values and derivatives at a converged theta on segment k, from the
// derivatives d spline_newton left there (see PathLocal); not ok outside the tube of unique
// projection (SplineTable::tube_radius) or where less than the fraction `tube` of the local
// radius of curvature is left between y and the centre of curvature (D <= tube * t.t).
template <int P>
inline PathResult spline_local(const SplineTable& s, const Scalar* y, Scalar theta, int k,
                               const Scalar* d, Scalar tube, PathLocal& out) {
  Scalar r[P];
  for (int i = 0; i < P; ++i) r[i] = y[i] - d[i];
  const Scalar *t = d + 3, *a = d + 6;
  const Scalar tt = spline_dot<P>(t, t);
  const Scalar D = tt - spline_dot<P>(r, a);
  out.theta = theta;
  for (int i = 0; i < P; ++i) out.point[i] = d[i];
  const Scalar inverse_d = Scalar(1) / D;
  const Scalar c = (Scalar(3) * spline_dot<P>(t, a) - spline_dot<P>(r, d + 9)) * inverse_d;
  for (int i = 0; i < P; ++i) {
    out.grad_theta[i] = t[i] * inverse_d;
    for (int j = 0; j < P; ++j)
      out.hess_theta[i * P + j] =
          (a[i] * t[j] + t[i] * a[j] - c * t[i] * t[j]) * inverse_d * inverse_d;
  }
  Scalar distance;  // |r|: for p = 2 r is along n, so |lambda|
  if constexpr (P == 2) {
    const Scalar inverse_norm = Scalar(1) / std::sqrt(tt);
    const Scalar n[2] = {-t[1] * inverse_norm, t[0] * inverse_norm};
    out.lambda[0] = spline_dot<2>(r, n);
    distance = std::abs(out.lambda[0]);
    out.curvature = spline_dot<2>(a, n) / tt;
    const Scalar h_lambda = -out.curvature * inverse_d;
    for (int i = 0; i < 2; ++i) {
      out.grad_lambda[i] = n[i];
      for (int j = 0; j < 2; ++j) out.hess_lambda[i * 2 + j] = h_lambda * t[i] * t[j];
    }
  } else {
    distance = std::sqrt(spline_dot<3>(r, r));
    Scalar txa[3];
    spline_cross(t, a, txa);
    out.curvature = std::sqrt(spline_dot<3>(txa, txa)) / (tt * std::sqrt(tt));
    Scalar f[18];
    if (!spline_frame(s, k, theta, d, f)) return PathResult::outside_tube;
    for (int i = 0; i < 2; ++i) {
      const Scalar *n = f + i * 3, *n1 = f + 6 + i * 3, *n2 = f + 12 + i * 3;
      const Scalar rho = spline_dot<3>(r, n1);
      const Scalar g = spline_dot<3>(r, n2) - spline_dot<3>(t, n1);
      out.lambda[i] = spline_dot<3>(r, n);
      for (int l = 0; l < 3; ++l) {
        out.grad_lambda[i * 3 + l] = n[l] + rho * out.grad_theta[l];
        for (int m = 0; m < 3; ++m)
          out.hess_lambda[i * 9 + l * 3 + m] =
              n1[l] * out.grad_theta[m] + out.grad_theta[l] * n1[m] +
              g * out.grad_theta[l] * out.grad_theta[m] + rho * out.hess_theta[l * 3 + m];
      }
    }
  }
  if (!(D > tube * tt) || !(distance < s.tube_radius)) return PathResult::outside_tube;
  return PathResult::ok;
}

// The same where nothing is known about theta but that it converged.
template <int P>
inline PathResult spline_local(const SplineTable& s, const Scalar* y, Scalar theta, Scalar tube,
                               PathLocal& out) {
  Scalar d[12];
  const int k = spline_segment(s, theta);
  spline_derivatives<P>(s, k, theta, d);
  return spline_local<P>(s, y, theta, k, d, tube, out);
}

// The closest point over the whole curve: the best of a few samples per segment, then
// Newton's method from it. O(segments); for a start, not for every control period.
template <int P>
inline PathResult spline_closest(const SplineTable& s, const Scalar* y, Scalar& theta,
                                 Scalar tolerance) {
  for (int i = 0; i < P; ++i) {
    if (!std::isfinite(y[i])) return PathResult::non_finite;
  }
  constexpr int kSamples = 8;
  Scalar best = Scalar(-1);
  for (int k = 0; k < s.segments; ++k) {
    const Scalar h = s.knots[k + 1] - s.knots[k];
    for (int i = 0; i <= kSamples; ++i) {
      const Scalar at = s.knots[k] + h * Scalar(i) / Scalar(kSamples);
      Scalar d[12], r[P];
      spline_derivatives<P>(s, k, at, d);
      for (int c = 0; c < P; ++c) r[c] = y[c] - d[c];
      const Scalar e = spline_dot<P>(r, r);
      if (best < Scalar(0) || e < best) best = e, theta = at;
    }
  }
  int segment = spline_segment(s, theta);
  Scalar d[12];
  return spline_newton<P>(s, y, theta, segment, 64, tolerance, d);
}
