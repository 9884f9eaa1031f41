// ---- Projection onto a waypoint spline (docs/paths.md) -------------------------------------
// One text, two users: the emitted controller carries it verbatim (its firmware needs no
// library) and pfgen compiles the same text for its checks, so both project alike. It needs
// <cmath> and a type Scalar from its includer, and keeps no state of its own.
//
// The curve sigma is a C2 cubic spline in the chord-length parameter theta: on segment k,
// with t = theta - knots[k] in [0, knots[k+1] - knots[k]], component d is
// c[0] + c[1] t + c[2] t^2 + c[3] t^3, c = coefficients + (k * dimension + d) * 4.
struct SplineTable {
  int segments;
  int dimension;               // p = 2 (p = 3 is not emitted yet)
  bool closed;                 // periodic: theta lives on [0, length) and wraps
  const Scalar* knots;         // segments + 1, from 0 to the length
  const Scalar* coefficients;  // segments * dimension * 4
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

// The projection of y and the derivatives of the virtual outputs in y, exact for the spline:
// with r = y - sigma(theta*), t = sigma', a = sigma'', j = sigma''' at theta* and
// D = t.t - r.a (> 0 inside the tube), the implicit function theorem on r.t = 0 gives
//   grad theta* = t / D,
//   Hess theta* = (a t' + t a' - (3 t.a - r.j) t t' / D) / D^2,
// and for lambda = r.n, n the unit tangent turned by +90 degrees,
//   grad lambda = n,  Hess lambda = -(a.n) t t' / (t.t D).
struct PathLocal {
  Scalar theta;           // theta*, the position along the path (varpi)
  Scalar lambda;          // the signed distance (y - sigma(theta*)).n
  Scalar grad_lambda[2];  // d lambda / dy
  Scalar hess_lambda[4];  // row-major 2 x 2
  Scalar grad_theta[2];   // d theta* / dy
  Scalar hess_theta[4];   // row-major 2 x 2
  Scalar point[2];        // sigma(theta*)
  Scalar curvature;       // signed: (a.n) / (t.t), positive where the path turns left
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

// sigma and its first three derivatives at theta (in range) on segment k: d[order * 2 + i].
inline void spline_derivatives(const SplineTable& s, int k, Scalar theta, Scalar* d) {
  const Scalar t = theta - s.knots[k];
  for (int i = 0; i < 2; ++i) {
    const Scalar* c = s.coefficients + (k * s.dimension + i) * 4;
    d[i] = c[0] + t * (c[1] + t * (c[2] + t * c[3]));
    d[2 + i] = c[1] + t * (Scalar(2) * c[2] + t * Scalar(3) * c[3]);
    d[4 + i] = Scalar(2) * c[2] + t * Scalar(6) * c[3];
    d[6 + i] = Scalar(6) * c[3];
  }
}

// Halley's method on F(theta) = (y - sigma(theta)).sigma'(theta) from theta (`segment` its
// segment's hint), at most `iterations` steps, each at most one segment long. With
// F' = -D, D = t.t - r.a, and F'' = -E, E = 3 t.a - r.j, the step 2 F D / (2 D^2 + F E)
// converges cubically (Newton's F / D where that denominator is small); Gauss-Newton's
// F / t.t where D is not clearly positive, so that every step goes downhill in the
// distance. On success theta is the last point evaluated (its step was within the
// tolerance), segment its segment and d (8 entries) sigma's derivatives there.
inline PathResult spline_newton(const SplineTable& s, const Scalar* y, Scalar& theta, int& segment,
                                int iterations, Scalar tolerance, Scalar* d) {
  const Scalar length = spline_length(s);
  for (int it = 0; it < iterations; ++it) {
    const int k = spline_segment_near(s, theta, segment);
    spline_derivatives(s, k, theta, d);
    const Scalar r0 = y[0] - d[0], r1 = y[1] - d[1];
    const Scalar tt = d[2] * d[2] + d[3] * d[3];
    const Scalar f = r0 * d[2] + r1 * d[3];
    const Scalar D = tt - (r0 * d[4] + r1 * d[5]);
    Scalar step = f / tt;
    if (D > Scalar(0.1) * tt) {
      const Scalar e = Scalar(3) * (d[2] * d[4] + d[3] * d[5]) - (r0 * d[6] + r1 * d[7]);
      const Scalar denominator = Scalar(2) * D * D + f * e;
      step = denominator > D * D ? Scalar(2) * f * D / denominator : f / D;
    }
    const Scalar h = s.knots[k + 1] - s.knots[k];
    if (step > h) step = h;
    if (step < -h) step = -h;
    if (!std::isfinite(step)) return PathResult::non_finite;
    segment = k;
    if (std::abs(step) <= tolerance * (Scalar(1) + length)) return PathResult::ok;
    const Scalar next = theta + step;
    if (!s.closed && (next < Scalar(0) || next > length)) {
      // At an end, the distance still falling beyond it: the closest point is that end.
      if (theta == (next < Scalar(0) ? Scalar(0) : length)) return PathResult::beyond_end;
    }
    theta = spline_reduce(s, next);
  }
  return PathResult::not_converged;
}

// The virtual outputs' values and derivatives at a converged theta, from the derivatives d
// spline_newton left there (see PathLocal); not ok outside the tube of unique projection
// (SplineTable::tube_radius) or where less than the fraction `tube` of the local radius of
// curvature is left between y and the centre of curvature (1 - curvature * lambda <= tube).
inline PathResult spline_local(const SplineTable& s, const Scalar* y, Scalar theta, const Scalar* d,
                               Scalar tube, PathLocal& out) {
  const Scalar r0 = y[0] - d[0], r1 = y[1] - d[1];
  const Scalar tt = d[2] * d[2] + d[3] * d[3];
  const Scalar inverse_norm = Scalar(1) / std::sqrt(tt);
  const Scalar n0 = -d[3] * inverse_norm, n1 = d[2] * inverse_norm;
  const Scalar ra = r0 * d[4] + r1 * d[5], rj = r0 * d[6] + r1 * d[7];
  const Scalar ta = d[2] * d[4] + d[3] * d[5];
  const Scalar an = d[4] * n0 + d[5] * n1;
  const Scalar D = tt - ra;
  out.theta = theta;
  out.lambda = r0 * n0 + r1 * n1;
  out.point[0] = d[0];
  out.point[1] = d[1];
  out.curvature = an / tt;
  if (!(D > tube * tt) || !(std::abs(out.lambda) < s.tube_radius)) return PathResult::outside_tube;
  const Scalar t[2] = {d[2], d[3]}, a[2] = {d[4], d[5]};
  out.grad_lambda[0] = n0;
  out.grad_lambda[1] = n1;
  const Scalar inverse_d = Scalar(1) / D;
  const Scalar c = (Scalar(3) * ta - rj) * inverse_d;
  const Scalar h_lambda = -out.curvature * inverse_d, h_theta = inverse_d * inverse_d;
  for (int i = 0; i < 2; ++i) {
    out.grad_theta[i] = t[i] * inverse_d;
    for (int j = 0; j < 2; ++j) {
      out.hess_lambda[i * 2 + j] = h_lambda * t[i] * t[j];
      out.hess_theta[i * 2 + j] = (a[i] * t[j] + t[i] * a[j] - c * t[i] * t[j]) * h_theta;
    }
  }
  return PathResult::ok;
}

// The same where nothing is known about theta but that it converged.
inline PathResult spline_local(const SplineTable& s, const Scalar* y, Scalar theta, Scalar tube,
                               PathLocal& out) {
  Scalar d[8];
  spline_derivatives(s, spline_segment(s, theta), theta, d);
  return spline_local(s, y, theta, d, tube, out);
}

// The closest point over the whole curve: the best of a few samples per segment, then
// Newton's method from it. O(segments); for a start, not for every control period.
inline PathResult spline_closest(const SplineTable& s, const Scalar* y, Scalar& theta,
                                 Scalar tolerance) {
  if (!std::isfinite(y[0]) || !std::isfinite(y[1])) return PathResult::non_finite;
  constexpr int kSamples = 8;
  Scalar best = Scalar(-1);
  for (int k = 0; k < s.segments; ++k) {
    const Scalar h = s.knots[k + 1] - s.knots[k];
    for (int i = 0; i <= kSamples; ++i) {
      const Scalar at = s.knots[k] + h * Scalar(i) / Scalar(kSamples);
      Scalar d[8];
      spline_derivatives(s, k, at, d);
      const Scalar e = (y[0] - d[0]) * (y[0] - d[0]) + (y[1] - d[1]) * (y[1] - d[1]);
      if (best < Scalar(0) || e < best) best = e, theta = at;
    }
  }
  int segment = spline_segment(s, theta);
  Scalar d[8];
  return spline_newton(s, y, theta, segment, 64, tolerance, d);
}
