#include "client/report/paper.h"

#include <cmath>

namespace dem::report {
namespace {

// Transcribed from ../shared/paper (Table 2, "Measured value of static accumulation angle").
constexpr PaperAngle kTable2[] = {
    {30, 0, 13.58, 13.46}, {30, 30, 12.94, 13.13}, {30, 50, 12.48, 13.32}, {30, 70, 12.03, 11.27},
    {45, 0, 8.25, 8.21},   {45, 30, 6.85, 7.31},   {45, 50, 7.28, 6.92},   {45, 70, 7.78, 7.24},
    {65, 0, 4.17, 4.28},   {65, 30, 4.25, 4.59},   {65, 50, 4.26, 4.89},   {65, 70, 4.96, 4.74},
};

}  // namespace

std::span<const PaperAngle> PaperTable2() { return kTable2; }

const PaperAngle* FindPaperAngle(double slope_deg, double stone_pct) {
  for (const PaperAngle& a : kTable2)
    if (std::abs(a.slope_deg - slope_deg) < 1e-9 && std::abs(a.stone_pct - stone_pct) < 1e-9)
      return &a;
  return nullptr;
}

}  // namespace dem::report
