// Size distributions of a template's bodies (templates[].size in a scene): a scale factor
// drawn per body from a uniform, normal or log-normal law within bounds, or sizes by a sieve
// curve (cumulative mass fraction passing against the volume-equivalent diameter). Each body
// is a copy of its template scaled as a whole, in classes that share one scaled template: a
// law's scales are rounded to a geometric grid of ratio kScaleStep (0.5 %, so at most 0.25 %
// off the drawn size); a sieve interval is cut into equal steps of ln(d) no wider than that,
// each class at its step's middle, so that every body stays within its interval.
#ifndef DEMSVC_WORKER_SCENE_SIZE_DISTRIBUTION_H_
#define DEMSVC_WORKER_SCENE_SIZE_DISTRIBUTION_H_

#include <cstdint>
#include <string>
#include <vector>

#include "model/status.h"

namespace dem::scene {

inline constexpr double kScaleStep = 1.005;

struct SizeDistribution {
  enum class Kind { kNone, kUniform, kNormal, kLogNormal, kSieve };
  Kind kind = Kind::kNone;
  double min = 1, max = 1;       // bounds of the scale (uniform, normal, log-normal)
  double mean = 1, std = 0;      // normal: of the scale
  double median = 1, sigma = 0;  // log-normal: ln(scale) ~ N(ln median, sigma^2)
  // Sieve: volume-equivalent diameters (m, increasing) and the mass fraction passing each
  // (non-decreasing, first 0, last 1); between two sieves the curve is linear in ln(d).
  std::vector<double> diameters, passing;

  bool enabled() const { return kind != Kind::kNone; }
  // The smallest scale a body can have; `unit_diameter` is the template's volume-equivalent
  // diameter (m), used by a sieve.
  double MinScale(double unit_diameter) const;
};

// The scale of the class holding `s`: kScaleStep^round(ln s / ln kScaleStep).
double QuantizeScale(double s);

// Every class scale the distribution can give, ascending (a factory makes their templates
// before its first insertion, so that a resumed run has the same ones).
std::vector<double> AllClassScales(const SizeDistribution& d, double unit_diameter);

struct SizeClass {
  double scale = 1;  // quantized
  long count = 0;    // bodies
};

// The bodies of one block component: `count` of them (count > 0), else bodies until `mass` kg
// (the last one taken when that leaves the total nearer the target; per sieve interval for a
// sieve, so that each interval's mass is within half a body of its share). `unit_mass` and
// `unit_diameter` are the unscaled template's mass (kg) and volume-equivalent diameter (m).
// Classes ascending by scale; `max_bodies` caps the count (InvalidArgument past it).
Result<std::vector<SizeClass>> DrawSizes(const SizeDistribution& d, double unit_mass,
                                         double unit_diameter, long count, double mass,
                                         uint64_t seed, double max_bodies);

}  // namespace dem::scene

#endif  // DEMSVC_WORKER_SCENE_SIZE_DISTRIBUTION_H_
