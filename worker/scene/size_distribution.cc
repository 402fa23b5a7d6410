#include "worker/scene/size_distribution.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <random>

#include "model/text.h"

namespace dem::scene {
namespace {

// [0, 1) from 53 random bits: the same draws on every platform (std's distributions are not).
double Uniform(std::mt19937_64& g) { return static_cast<double>(g() >> 11) * 0x1.0p-53; }

// A standard normal draw (Box-Muller, one of the pair).
double Normal(std::mt19937_64& g) {
  const double u = 1.0 - Uniform(g), v = Uniform(g);
  return std::sqrt(-2.0 * std::log(u)) * std::cos(2.0 * 3.14159265358979323846 * v);
}

// One scale from a number-based law, within [min, max] (rejection: the window holds at least
// 1e-3 of the law, which the scene's parser checks).
double DrawScale(const SizeDistribution& d, std::mt19937_64& g) {
  switch (d.kind) {
    case SizeDistribution::Kind::kUniform:
      return d.min + Uniform(g) * (d.max - d.min);
    case SizeDistribution::Kind::kNormal:
      for (int k = 0; k < 100000; ++k) {
        const double s = d.mean + d.std * Normal(g);
        if (s >= d.min && s <= d.max) return s;
      }
      return d.mean;
    case SizeDistribution::Kind::kLogNormal:
      for (int k = 0; k < 100000; ++k) {
        const double s = d.median * std::exp(d.sigma * Normal(g));
        if (s >= d.min && s <= d.max) return s;
      }
      return d.median;
    default:
      return 1.0;
  }
}

// A diameter within sieve interval [a, b] with the number density that a mass curve linear in
// ln(d) implies: per ln(d), proportional to d^-3.
// The diameter is then put in its class: the interval cut into equal steps of ln(d) no wider
// than ln(kScaleStep), each class at its step's middle, so that no body leaves its interval.
struct SieveSteps {
  double n, w;
};
SieveSteps StepsOf(double a, double b) {
  const double span = std::log(b / a);
  const double n = std::max(1.0, std::ceil(span / std::log(kScaleStep) - 1e-9));
  return {n, span / n};
}
double ClassDiameter(double a, SieveSteps st, double j) { return a * std::exp((j + 0.5) * st.w); }

double DrawInInterval(double a, double b, std::mt19937_64& g) {
  const double ia = 1.0 / (a * a * a), ib = 1.0 / (b * b * b);
  const double d = std::cbrt(1.0 / (ia - Uniform(g) * (ia - ib)));
  const SieveSteps st = StepsOf(a, b);
  const double j = std::min(st.n - 1, std::max(0.0, std::floor(std::log(d / a) / st.w)));
  return ClassDiameter(a, st, j);
}

}  // namespace

double SizeDistribution::MinScale(double unit_diameter) const {
  if (kind == Kind::kNone) return 1.0;
  if (kind == Kind::kSieve) return diameters.front() / unit_diameter;
  return min;
}

std::vector<double> AllClassScales(const SizeDistribution& d, double unit_diameter) {
  std::vector<double> out;
  if (d.kind == SizeDistribution::Kind::kNone) return {1.0};
  if (d.kind == SizeDistribution::Kind::kSieve) {
    for (size_t k = 0; k + 1 < d.diameters.size(); ++k) {
      if (!(d.passing[k + 1] > d.passing[k])) continue;
      const SieveSteps st = StepsOf(d.diameters[k], d.diameters[k + 1]);
      for (double j = 0; j < st.n; ++j)
        out.push_back(ClassDiameter(d.diameters[k], st, j) / unit_diameter);
    }
    return out;
  }
  const double step = std::log(kScaleStep);
  const long k0 = std::lround(std::log(d.min) / step), k1 = std::lround(std::log(d.max) / step);
  for (long k = k0; k <= k1; ++k) out.push_back(std::exp(static_cast<double>(k) * step));
  return out;
}

double QuantizeScale(double s) {
  static const double step = std::log(kScaleStep);
  return std::exp(std::round(std::log(s) / step) * step);
}

Result<std::vector<SizeClass>> DrawSizes(const SizeDistribution& d, double unit_mass,
                                         double unit_diameter, long count, double mass,
                                         uint64_t seed, double max_bodies) {
  std::mt19937_64 g(seed);
  std::map<double, long> classes;
  long bodies = 0;
  auto too_many = [&] {
    return Status::InvalidArgument("the size distribution needs more than " +
                                   ShortNumber(max_bodies) + " bodies");
  };
  // Takes bodies drawn by `draw` (returns a quantized scale) until `target` kg, or `n` of them.
  auto fill = [&](const auto& draw, long n, double target) -> Status {
    double total = 0;
    for (long k = 0; n > 0 ? k < n : true; ++k) {
      const double q = draw();
      if (n <= 0) {
        const double m = unit_mass * q * q * q;
        if (total + 0.5 * m > target) break;  // nearer the target without it
        total += m;
      }
      ++classes[q];
      if (++bodies > max_bodies) return too_many();
    }
    return Status::Ok();
  };
  if (d.kind != SizeDistribution::Kind::kSieve) {
    DEM_RETURN_IF_ERROR(fill([&] { return QuantizeScale(DrawScale(d, g)); }, count, mass));
  } else {
    const size_t n = d.diameters.size();
    if (count > 0) {
      // Number shares of the intervals: mass share times the mean of 1/m over the interval.
      std::vector<double> w(n - 1, 0.0);
      double wsum = 0;
      for (size_t k = 0; k + 1 < n; ++k) {
        const double f = d.passing[k + 1] - d.passing[k], a = d.diameters[k], b = d.diameters[k + 1];
        if (f > 0) w[k] = f * (1 / (a * a * a) - 1 / (b * b * b)) / std::log(b / a);
        wsum += w[k];
      }
      DEM_RETURN_IF_ERROR(fill(
          [&] {
            double u = Uniform(g) * wsum;
            size_t k = 0;
            while (k + 2 < n && (u >= w[k] || w[k] == 0)) u -= w[k++];
            return DrawInInterval(d.diameters[k], d.diameters[k + 1], g) / unit_diameter;
          },
          count, 0));
    } else {
      for (size_t k = 0; k + 1 < n; ++k) {
        const double f = d.passing[k + 1] - d.passing[k];
        if (!(f > 0)) continue;
        const double a = d.diameters[k], b = d.diameters[k + 1];
        DEM_RETURN_IF_ERROR(fill(
            [&] { return DrawInInterval(a, b, g) / unit_diameter; }, 0, f * mass));
      }
    }
  }
  std::vector<SizeClass> out;
  for (const auto& [scale, n] : classes) out.push_back({scale, n});
  return out;
}

}  // namespace dem::scene
