// Mass properties of clump templates (ComputeMassProperties / PrepareClump) against closed
// forms: one sphere, non-overlapping spheres (parallel-axis theorem), and the union of two
// overlapping equal spheres (volume by the lens formula, moments by slicing the union).
#include <gtest/gtest.h>

#include <cstring>

#include <cmath>
#include <string>

#include "worker/engine/clump.h"
#include "worker/engine/simulation.h"

namespace dem {
namespace {

constexpr double kRho = 2100.0;  // kg/m^3

double SphereVolume(double r) { return 4.0 / 3.0 * M_PI * r * r * r; }

// Inertia tensor about the point `about` of a set of disjoint solid spheres at density rho:
// sum of 2/5 m r^2 I + m (|d|^2 I - d d^T), d = centre - about (parallel-axis theorem).
Eigen::Matrix3d DisjointInertia(const ClumpTemplate& t, double rho, const Eigen::Vector3d& about) {
  Eigen::Matrix3d in = Eigen::Matrix3d::Zero();
  for (const SphereSpec& s : t.spheres) {
    const double m = rho * SphereVolume(s.radius);
    const Eigen::Vector3d d = s.center - about;
    in += 0.4 * m * s.radius * s.radius * Eigen::Matrix3d::Identity();
    in += m * (d.squaredNorm() * Eigen::Matrix3d::Identity() - d * d.transpose());
  }
  return in;
}

Eigen::Vector3d DisjointCentre(const ClumpTemplate& t) {
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  double v = 0;
  for (const SphereSpec& s : t.spheres) {
    c += SphereVolume(s.radius) * s.center;
    v += SphereVolume(s.radius);
  }
  return c / v;
}

double MaxRelDiff(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  return (a - b).cwiseAbs().maxCoeff() / b.cwiseAbs().maxCoeff();
}

// Common checks of a result's frame: axes orthonormal and right-handed, the inertia tensor
// diagonalised by them with the principal moments ascending.
void ExpectConsistentFrame(const MassProperties& p) {
  EXPECT_LT((p.axes.transpose() * p.axes - Eigen::Matrix3d::Identity()).norm(), 1e-12);
  EXPECT_NEAR(p.axes.determinant(), 1.0, 1e-12);
  const Eigen::Matrix3d diag = p.axes.transpose() * p.inertia * p.axes;
  EXPECT_LT(MaxRelDiff(diag, Eigen::Matrix3d(p.principal.asDiagonal())), 1e-12);
  EXPECT_LE(p.principal(0), p.principal(1));
  EXPECT_LE(p.principal(1), p.principal(2));
}

TEST(MassPropertiesTest, SingleSphereIsExact) {
  const double r = 4e-3;
  ClumpTemplate t;
  t.spheres = {{Eigen::Vector3d(1e-3, -2e-3, 3e-3), r}};
  auto p = ComputeMassProperties(t, kRho);
  ASSERT_TRUE(p.ok()) << p.status().ToString();
  // V = 4/3 pi r^3, I = 2/5 m r^2 on every axis; the one-sphere quadrature is exact.
  const double v = SphereVolume(r), m = kRho * v, i = 0.4 * m * r * r;
  EXPECT_NEAR(p->volume / v, 1.0, 1e-13);
  EXPECT_NEAR(p->mass / m, 1.0, 1e-13);
  EXPECT_LT((p->center - t.spheres[0].center).norm(), 1e-15);
  EXPECT_LT(MaxRelDiff(p->inertia, i * Eigen::Matrix3d::Identity()), 1e-13);
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(p->principal(k) / i, 1.0, 1e-13);
  EXPECT_EQ(p->relative_error, 0.0);
  ExpectConsistentFrame(*p);
}

TEST(MassPropertiesTest, TwoDisjointSpheresFollowParallelAxisTheorem) {
  // Unequal spheres on a skew line, 1 mm apart at the closest point.
  ClumpTemplate t;
  const double r0 = 3e-3, r1 = 2e-3;
  const Eigen::Vector3d dir = Eigen::Vector3d(1, 2, -0.5).normalized();
  t.spheres = {{Eigen::Vector3d(0.5e-3, 0, 0), r0},
               {Eigen::Vector3d(0.5e-3, 0, 0) + (r0 + r1 + 1e-3) * dir, r1}};
  auto p = ComputeMassProperties(t, kRho);
  ASSERT_TRUE(p.ok()) << p.status().ToString();
  const double v = SphereVolume(r0) + SphereVolume(r1);
  const Eigen::Vector3d com = DisjointCentre(t);
  // No overlap: the radial intervals are whole spheres and the quadrature is exact.
  EXPECT_NEAR(p->volume / v, 1.0, 1e-12);
  EXPECT_LT((p->center - com).norm(), 1e-12 * r0);
  EXPECT_LT(MaxRelDiff(p->inertia, DisjointInertia(t, kRho, com)), 1e-12);
  EXPECT_LT(p->relative_error, 1e-6);
  ExpectConsistentFrame(*p);
  // Axially symmetric about the line of centres: the largest two moments are equal and the
  // smallest belongs to the axis along `dir`.
  EXPECT_NEAR(p->principal(1) / p->principal(2), 1.0, 1e-12);
  EXPECT_NEAR(std::abs(p->axes.col(0).dot(dir)), 1.0, 1e-12);
}

TEST(MassPropertiesTest, FourDisjointSpheresFollowParallelAxisTheorem) {
  ClumpTemplate t;
  t.spheres = {{Eigen::Vector3d(0, 0, 0), 2e-3},
               {Eigen::Vector3d(6e-3, 0, 0), 1.5e-3},
               {Eigen::Vector3d(1e-3, 5e-3, 0), 1e-3},
               {Eigen::Vector3d(2e-3, 1e-3, 4.5e-3), 2.5e-3}};
  auto p = ComputeMassProperties(t, kRho);
  ASSERT_TRUE(p.ok()) << p.status().ToString();
  double v = 0;
  for (const auto& s : t.spheres) v += SphereVolume(s.radius);
  const Eigen::Vector3d com = DisjointCentre(t);
  const Eigen::Matrix3d in = DisjointInertia(t, kRho, com);
  EXPECT_NEAR(p->volume / v, 1.0, 1e-12);
  EXPECT_NEAR(p->mass / (kRho * v), 1.0, 1e-12);
  EXPECT_LT((p->center - com).norm(), 1e-12 * 1e-3);
  EXPECT_LT(MaxRelDiff(p->inertia, in), 1e-12);
  // Principal moments: eigenvalues of the analytic tensor.
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(in);
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(p->principal(k) / eig.eigenvalues()(k), 1.0, 1e-12);
  // Asymmetric: three distinct moments, so each principal axis is determined up to sign.
  EXPECT_GT(p->principal(1) / p->principal(0), 1.05);
  EXPECT_GT(p->principal(2) / p->principal(1), 1.05);
  for (int k = 0; k < 3; ++k)
    EXPECT_NEAR(std::abs(p->axes.col(k).dot(eig.eigenvectors().col(k))), 1.0, 1e-10);
  ExpectConsistentFrame(*p);
}

// Union of two equal spheres of radius r, centres at +-d/2 on z. By symmetry the part above
// z = 0 is sphere B (centre +d/2) cut by the plane z = 0, i.e. the slab Z = z - d/2 in [-a, r]
// with a = d/2 of a ball; slices are discs of radius^2 r^2 - Z^2. Integrating the disc volume
// and disc moments (pi R^4/2 axial, pi R^4/4 + pi R^2 z^2 transverse) over the slab:
struct TwoSphereUnion {
  double volume, i_axial, i_transverse;  // at unit density, about the centre
};
TwoSphereUnion Union2(double r, double d) {
  const double a = 0.5 * d;
  auto vol = [&](double z) { return M_PI * (r * r * z - z * z * z / 3); };
  auto ax = [&](double z) {
    return 0.5 * M_PI * (std::pow(r, 4) * z - 2 * r * r * std::pow(z, 3) / 3 + std::pow(z, 5) / 5);
  };
  // int (r^2 - Z^2)^2 / 4 + (Z + a)^2 (r^2 - Z^2) dZ, times pi.
  auto tr = [&](double z) {
    const double quarter =
        0.25 * (std::pow(r, 4) * z - 2 * r * r * std::pow(z, 3) / 3 + std::pow(z, 5) / 5);
    const double shift = r * r * std::pow(z, 3) / 3 - std::pow(z, 5) / 5 + a * r * r * z * z -
                         a * std::pow(z, 4) / 2 + a * a * r * r * z - a * a * std::pow(z, 3) / 3;
    return M_PI * (quarter + shift);
  };
  return {2 * (vol(r) - vol(-a)), 2 * (ax(r) - ax(-a)), 2 * (tr(r) - tr(-a))};
}

TEST(MassPropertiesTest, TwoOverlappingSpheresMatchLensFormula) {
  const double r = 2e-3;
  for (double d_over_r : {0.3, 1.0, 1.6}) {
    const double d = d_over_r * r;
    // Arbitrary placement: midpoint off the origin, line of centres skew.
    const Eigen::Vector3d mid(1e-3, -3e-3, 2e-3);
    const Eigen::Vector3d dir = Eigen::Vector3d(0.3, -1, 0.7).normalized();
    ClumpTemplate t;
    t.spheres = {{mid - 0.5 * d * dir, r}, {mid + 0.5 * d * dir, r}};
    auto p = ComputeMassProperties(t, kRho);
    ASSERT_TRUE(p.ok()) << p.status().ToString();
    // Union = 2V - lens, lens = pi (4r + d)(2r - d)^2 / 12 (two spherical caps of height r - d/2).
    const double lens = M_PI * (4 * r + d) * (2 * r - d) * (2 * r - d) / 12.0;
    const double v = 2 * SphereVolume(r) - lens;
    const TwoSphereUnion u = Union2(r, d);
    ASSERT_NEAR(u.volume / v, 1.0, 1e-12);  // the slicing reference agrees with the lens formula
    SCOPED_TRACE("d/r = " + std::to_string(d_over_r));
    // Converged quadrature: the default tolerance 1e-6 bounds the last refinement's change;
    // the errors seen are 0.6-4e-8 (d/r 0.3-1.6), so 2e-6 leaves margin.
    EXPECT_NEAR(p->volume / v, 1.0, 2e-6);
    EXPECT_LT((p->center - mid).norm() / r, 1e-6);  // centre at the midpoint by symmetry
    EXPECT_NEAR(p->principal(0) / (kRho * u.i_axial), 1.0, 2e-6);
    EXPECT_NEAR(p->principal(1) / (kRho * u.i_transverse), 1.0, 2e-6);
    EXPECT_NEAR(p->principal(2) / (kRho * u.i_transverse), 1.0, 2e-6);
    EXPECT_NEAR(std::abs(p->axes.col(0).dot(dir)), 1.0, 1e-6);  // symmetry axis: the smallest
    EXPECT_GT(p->relative_error, 0.0);
    EXPECT_LT(p->relative_error, 1e-6);
    // The reported bound is honest: the true error is within a few times it.
    EXPECT_LT(std::abs(p->volume / v - 1.0), 10 * p->relative_error + 1e-12);
    ExpectConsistentFrame(*p);
    std::printf(
        "  d/r = %.1f: volume err %.2e, I_axial err %.2e, I_trans err %.2e, "
        "relative_error %.2e\n",
        d_over_r, p->volume / v - 1, p->principal(0) / (kRho * u.i_axial) - 1,
        p->principal(2) / (kRho * u.i_transverse) - 1, p->relative_error);
  }
}

TEST(MassPropertiesTest, CoarseToleranceStillWithinHalfPercent) {
  const double r = 1e-3, d = 1.2e-3;
  ClumpTemplate t;
  t.spheres = {{Eigen::Vector3d(0, 0, -0.5 * d), r}, {Eigen::Vector3d(0, 0, 0.5 * d), r}};
  auto p = ComputeMassProperties(t, kRho, 1e-3);
  ASSERT_TRUE(p.ok());
  const TwoSphereUnion u = Union2(r, d);
  EXPECT_LT(p->relative_error, 1e-3);
  EXPECT_NEAR(p->volume / u.volume, 1.0, 0.005);
  EXPECT_NEAR(p->principal(0) / (kRho * u.i_axial), 1.0, 0.005);
  EXPECT_NEAR(p->principal(2) / (kRho * u.i_transverse), 1.0, 0.005);
}

TEST(MassPropertiesTest, PreparedClumpBodyOffsetsReproduceTemplate) {
  ClumpTemplate t;
  t.name = "asym";
  t.spheres = {{Eigen::Vector3d(0, 0, 0), 2e-3},
               {Eigen::Vector3d(2.5e-3, 0.5e-3, 0), 1.5e-3},   // overlaps the first
               {Eigen::Vector3d(-1e-3, 3e-3, 1e-3), 1e-3},     // overlaps the first
               {Eigen::Vector3d(6e-3, 4e-3, -2e-3), 0.8e-3}};  // disjoint
  auto pc = PrepareClump(t, kRho);
  ASSERT_TRUE(pc.ok()) << pc.status().ToString();
  const MassProperties& p = pc->props;
  ASSERT_EQ(pc->body_offsets.size(), t.spheres.size());
  ASSERT_EQ(pc->radii.size(), t.spheres.size());
  double bound = 0, rmin = 1e9;
  Eigen::Vector3d weighted = Eigen::Vector3d::Zero();
  for (size_t k = 0; k < t.spheres.size(); ++k) {
    // x_template = center + axes * x_body (clump.h).
    const Eigen::Vector3d back = p.center + p.axes * pc->body_offsets[k];
    EXPECT_LT((back - t.spheres[k].center).norm(), 1e-15) << "sphere " << k;
    EXPECT_EQ(pc->radii[k], t.spheres[k].radius);
    bound = std::max(bound, pc->body_offsets[k].norm() + t.spheres[k].radius);
    rmin = std::min(rmin, t.spheres[k].radius);
    weighted += pc->body_offsets[k];
  }
  EXPECT_NEAR(pc->bounding_radius, bound, 1e-15);
  EXPECT_EQ(pc->min_radius, 0.8e-3);
  // In the body frame the inertia tensor is diagonal: rotating the template inertia by the
  // axes gives diag(principal).
  const Eigen::Matrix3d body = p.axes.transpose() * p.inertia * p.axes;
  EXPECT_LT((body - Eigen::Matrix3d(p.principal.asDiagonal())).norm() / p.principal.norm(), 1e-12);
  ExpectConsistentFrame(p);
  // The same template through the Simulation keeps the numbers.
  Simulation sim;
  Material m;
  m.density = kRho;
  const int mat = sim.AddMaterial(m);
  auto id = sim.AddTemplate(t, mat);
  ASSERT_TRUE(id.ok());
  EXPECT_EQ(sim.prepared_template(*id).props.mass, p.mass);
}

// A scaled copy (a size class) against the union integrated afresh from the scaled spheres:
// mass and volume as s^3, principal moments as s^5, offsets and radii as s, to the
// integration's tolerance; the copy remembers its base.
TEST(MassPropertiesTest, AScaledTemplateIsTheScaledSpheresIntegrated) {
  ClumpTemplate t;
  t.name = "asym";
  t.spheres = {{Eigen::Vector3d(0, 0, 0), 2e-3},
               {Eigen::Vector3d(2.5e-3, 0.5e-3, 0), 1.5e-3},
               {Eigen::Vector3d(-1e-3, 3e-3, 1e-3), 1e-3}};
  const double s = 1.7;
  ClumpTemplate big = t;
  for (SphereSpec& sp : big.spheres) sp.center *= s, sp.radius *= s;
  auto direct = PrepareClump(big, kRho);
  ASSERT_TRUE(direct.ok());
  Simulation sim;
  Material m;
  m.density = kRho;
  const int mat = sim.AddMaterial(m);
  auto base = sim.AddTemplate(t, mat);
  ASSERT_TRUE(base.ok());
  auto scaled = sim.AddScaledTemplate(*base, s);
  ASSERT_TRUE(scaled.ok()) << scaled.status().ToString();
  const PreparedClump& a = sim.prepared_template(*scaled);
  EXPECT_EQ(a.base_template, *base);
  EXPECT_EQ(a.scale, s);
  EXPECT_NEAR(a.props.mass / direct->props.mass, 1.0, 2e-6);
  EXPECT_NEAR(a.props.volume / direct->props.volume, 1.0, 2e-6);
  for (int i = 0; i < 3; ++i)
    EXPECT_NEAR(a.props.principal(i) / direct->props.principal(i), 1.0, 4e-6) << i;
  EXPECT_NEAR(a.bounding_radius / direct->bounding_radius, 1.0, 1e-6);
  EXPECT_EQ(a.min_radius, 1e-3 * s);
  // A copy of a copy scales from the first base.
  auto twice = sim.AddScaledTemplate(*scaled, 0.5);
  ASSERT_TRUE(twice.ok());
  EXPECT_EQ(sim.prepared_template(*twice).base_template, *base);
  EXPECT_DOUBLE_EQ(sim.prepared_template(*twice).scale, 0.85);
  EXPECT_FALSE(sim.AddScaledTemplate(*base, 0).ok());
  EXPECT_FALSE(sim.AddScaledTemplate(*base, NAN).ok());
  EXPECT_FALSE(sim.AddScaledTemplate(7, 1.1).ok());
}

TEST(MassPropertiesTest, InvalidTemplatesNameTheField) {
  ClumpTemplate empty;
  empty.name = "nothing";
  auto a = ComputeMassProperties(empty, kRho);
  ASSERT_FALSE(a.ok());
  EXPECT_EQ(a.status().code(), Status::Code::kInvalidArgument);
  EXPECT_NE(a.status().message().find("spheres"), std::string::npos) << a.status().message();
  EXPECT_NE(a.status().message().find("nothing"), std::string::npos) << a.status().message();

  ClumpTemplate neg;
  neg.spheres = {{Eigen::Vector3d::Zero(), 1e-3}, {Eigen::Vector3d(1e-3, 0, 0), -1e-3}};
  auto b = PrepareClump(neg, kRho);
  ASSERT_FALSE(b.ok());
  EXPECT_NE(b.status().message().find("spheres[1].radius"), std::string::npos)
      << b.status().message();

  ClumpTemplate zero;
  zero.spheres = {{Eigen::Vector3d::Zero(), 0.0}};
  EXPECT_NE(ComputeMassProperties(zero, kRho).status().message().find("spheres[0].radius"),
            std::string::npos);

  ClumpTemplate nan_centre;
  nan_centre.spheres = {{Eigen::Vector3d(NAN, 0, 0), 1e-3}};
  EXPECT_NE(ComputeMassProperties(nan_centre, kRho).status().message().find("spheres[0].center"),
            std::string::npos);

  ClumpTemplate ok;
  ok.spheres = {{Eigen::Vector3d::Zero(), 1e-3}};
  auto c = ComputeMassProperties(ok, -5.0);
  ASSERT_FALSE(c.ok());
  EXPECT_NE(c.status().message().find("density"), std::string::npos) << c.status().message();

  // Through the Simulation: the error comes back from AddTemplate.
  Simulation sim;
  const int mat = sim.AddMaterial(Material{});
  auto d = sim.AddTemplate(neg, mat);
  ASSERT_FALSE(d.ok());
  EXPECT_NE(d.status().message().find("spheres[1].radius"), std::string::npos);
  auto e = sim.AddTemplate(ok, mat + 1);
  ASSERT_FALSE(e.ok());
  EXPECT_NE(e.status().message().find("material"), std::string::npos);
}

}  // namespace
// A template's properties are integrated once a process: a second request (another name, the
// same spheres) gets the same bits, and another density is integrated afresh.
TEST(MassPropertiesTest, ASecondRequestGetsTheSameBitsAndAnotherDensityItsOwn) {
  ClumpTemplate t;
  t.name = "first";
  t.spheres = {{{0, 0, 0}, 0.5}, {{0.6, 0.1, 0}, 0.4}, {{0.2, 0.5, 0.3}, 0.3}};
  auto a = ComputeMassProperties(t, kRho);
  t.name = "second";
  auto b = ComputeMassProperties(t, kRho);
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_EQ(std::memcmp(&a->volume, &b->volume, sizeof(double)), 0);
  EXPECT_EQ(std::memcmp(a->inertia.data(), b->inertia.data(), 9 * sizeof(double)), 0);
  EXPECT_EQ(std::memcmp(a->axes.data(), b->axes.data(), 9 * sizeof(double)), 0);
  auto c = ComputeMassProperties(t, 2 * kRho);
  ASSERT_TRUE(c.ok());
  EXPECT_DOUBLE_EQ(c->mass, 2 * a->mass);
  EXPECT_DOUBLE_EQ(c->volume, a->volume);
  // A refused template is refused every time, naming itself.
  t.spheres[1].radius = -1;
  auto bad = ComputeMassProperties(t, kRho);
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.status().message().find("template second"), std::string::npos);
}

}  // namespace dem
