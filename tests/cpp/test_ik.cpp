// SPDX-License-Identifier: GPL-3.0-or-later
// Analytic IK (skinkit/ik.hpp and its C ABI): properties over random chains,
// the singular cases, soft IK, stretch, weight, aim.
#include "skinkit/ik.hpp"

#include <cmath>
#include <cstring>
#include <random>
#include <string>
#include <vector>

#include <glm/geometric.hpp>
#include <gtest/gtest.h>

#include "skinkit/error.hpp"
#include "skinkit_c.h"

namespace {

using glm::dquat;
using glm::dvec3;
using skinkit::AimJob;
using skinkit::TwoBoneIKJob;

constexpr double kPi = 3.14159265358979323846;

struct Solved {
  dvec3 mid, end;
  dquat root_rotation, mid_rotation;
  double stretch = 0.0;
  bool reached = false;
};

Solved solve(TwoBoneIKJob job) {
  Solved s;
  job.out_mid = &s.mid;
  job.out_end = &s.end;
  job.out_root_rotation = &s.root_rotation;
  job.out_mid_rotation = &s.mid_rotation;
  job.out_stretch = &s.stretch;
  job.out_reached = &s.reached;
  job.run();
  return s;
}

TwoBoneIKJob chain(dvec3 root, dvec3 mid, dvec3 end, dvec3 target, dvec3 pole) {
  TwoBoneIKJob job;
  job.root = root;
  job.mid = mid;
  job.end = end;
  job.target = target;
  job.pole = pole;
  return job;
}

// A leg along -Z: hip at 1, knee at 0.5 slightly forward (+Y), ankle at 0.
TwoBoneIKJob leg() {
  return chain({0, 0, 1}, {0, 0.05, 0.5}, {0, 0, 0}, {0.2, 0.1, 0.2}, {0, 2, 0.5});
}

bool finite(const dvec3& v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }
bool finite(const dquat& q) {
  return std::isfinite(q.w) && std::isfinite(q.x) && std::isfinite(q.y) && std::isfinite(q.z);
}
bool finite(const Solved& s) {
  return finite(s.mid) && finite(s.end) && finite(s.root_rotation) && finite(s.mid_rotation) &&
         std::isfinite(s.stretch);
}
bool same_bits(const Solved& a, const Solved& b) {
  auto eq = [](const auto& x, const auto& y) { return std::memcmp(&x, &y, sizeof(x)) == 0; };
  return eq(a.mid, b.mid) && eq(a.end, b.end) && eq(a.root_rotation, b.root_rotation) &&
         eq(a.mid_rotation, b.mid_rotation) && eq(a.stretch, b.stretch) && a.reached == b.reached;
}

double angle(const dquat& q) { return 2.0 * std::atan2(glm::length(dvec3(q.x, q.y, q.z)), std::abs(q.w)); }

dvec3 unit_vector(std::mt19937_64& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  for (;;) {
    const dvec3 v(n(rng), n(rng), n(rng));
    if (glm::length(v) > 1e-3) return glm::normalize(v);
  }
}

// The rotations agree with the positions: each input bone, turned by its
// delta and scaled by the stretch, is the solved bone.
void expect_rotations_match(const TwoBoneIKJob& job, const Solved& s, double tol) {
  EXPECT_NEAR(glm::length(s.root_rotation), 1.0, 1e-12);
  EXPECT_NEAR(glm::length(s.mid_rotation), 1.0, 1e-12);
  EXPECT_GE(s.root_rotation.w, 0.0);
  EXPECT_GE(s.mid_rotation.w, 0.0);
  const dvec3 upper = s.stretch * (s.root_rotation * (job.mid - job.root));
  const dvec3 lower = s.stretch * (s.mid_rotation * (job.end - job.mid));
  EXPECT_LE(glm::length(upper - (s.mid - job.root)), tol);
  EXPECT_LE(glm::length(lower - (s.end - s.mid)), tol);
}

// --- Two-bone IK --------------------------------------------------------------

TEST(TwoBoneIK, RandomReachableTargetsAreReachedExactlyWithBonesKept) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> len(0.1, 3.0), unit(0.0, 1.0), coord(-5.0, 5.0);
  int solved = 0;
  for (int i = 0; i < 10000; ++i) {
    const dvec3 root(coord(rng), coord(rng), coord(rng));
    const double l1 = len(rng), l2 = len(rng), L = l1 + l2;
    const dvec3 mid = root + l1 * unit_vector(rng);
    const dvec3 end = mid + l2 * unit_vector(rng);
    const double lo = std::abs(l1 - l2), d = lo + (L - lo) * (0.001 + 0.998 * unit(rng));
    const dvec3 target = root + d * unit_vector(rng);
    const dvec3 pole = root + 3.0 * unit_vector(rng);
    const dvec3 u = glm::normalize(target - root);
    const dvec3 pole_perp = (pole - root) - glm::dot(pole - root, u) * u;
    if (glm::length(pole_perp) < 1e-3) continue;  // near the documented singularity
    TwoBoneIKJob job = chain(root, mid, end, target, pole);
    const Solved s = solve(job);
    ++solved;
    ASSERT_TRUE(finite(s));
    EXPECT_LE(glm::length(s.end - target), 1e-9 * L) << i;
    EXPECT_TRUE(s.reached) << i;
    EXPECT_EQ(s.stretch, 1.0);
    EXPECT_NEAR(glm::length(s.mid - root), l1, 1e-9 * l1) << i;
    EXPECT_NEAR(glm::length(s.end - s.mid), l2, 1e-9 * l2) << i;
    // In the root-target-pole plane, on the pole's side of root->target.
    const dvec3 normal = glm::normalize(glm::cross(target - root, pole - root));
    EXPECT_LE(std::abs(glm::dot(s.mid - root, normal)), 1e-9 * L) << i;
    EXPECT_GE(glm::dot(s.mid - root, pole_perp), -1e-12) << i;
    expect_rotations_match(job, s, 1e-9 * L);
    // The knee's own correction is a hinge about the input's hinge axis.
    const dvec3 hinge = glm::normalize(glm::cross(mid - root, end - mid));
    const dquat knee = glm::conjugate(s.root_rotation) * s.mid_rotation;
    EXPECT_LE(glm::length(knee * hinge - hinge), 1e-9) << i;
    // ... and both deltas carry it onto the solved chain's hinge (no roll).
    const dvec3 solved_hinge = glm::normalize(glm::cross(s.mid - root, s.end - s.mid));
    EXPECT_LE(glm::length(s.root_rotation * hinge - solved_hinge), 1e-9) << i;
  }
  EXPECT_GT(solved, 9900);
}

TEST(TwoBoneIK, UnreachableTargetGivesTheStraightChainPointingAtIt) {
  TwoBoneIKJob job = leg();
  job.target = {3, 1, -2};
  const Solved s = solve(job);
  const double l1 = glm::length(job.mid - job.root), l2 = glm::length(job.end - job.mid);
  const dvec3 u = glm::normalize(job.target - job.root);
  EXPECT_LE(glm::length(s.mid - (job.root + l1 * u)), 1e-12);
  EXPECT_LE(glm::length(s.end - (job.root + (l1 + l2) * u)), 1e-12);
  EXPECT_FALSE(s.reached);
  EXPECT_EQ(s.stretch, 1.0);
  expect_rotations_match(job, s, 1e-12);
}

TEST(TwoBoneIK, TargetNearerThanTheBoneDifferenceFoldsTheChain) {
  // Long upper bone: the mid joint goes beyond the end along u.
  TwoBoneIKJob job = chain({0, 0, 0}, {0, 2, 0.1}, {0, 2.5, 1}, {0.3, 0.1, 0}, {0, 0, 5});
  const double l1 = glm::length(job.mid - job.root), l2 = glm::length(job.end - job.mid);
  ASSERT_GT(l1 - l2, glm::length(job.target - job.root));
  const dvec3 u = glm::normalize(job.target - job.root);
  Solved s = solve(job);
  EXPECT_LE(glm::length(s.mid - l1 * u), 1e-12);
  EXPECT_LE(glm::length(s.end - (l1 - l2) * u), 1e-12);
  EXPECT_FALSE(s.reached);
  expect_rotations_match(job, s, 1e-12);
  // Long lower bone: the mid joint goes behind the root.
  std::swap(job.mid, job.end);
  job.mid = {0, 0.4, 0.1};
  job.end = {0, 2.4, 0.2};
  const double m1 = glm::length(job.mid - job.root), m2 = glm::length(job.end - job.mid);
  s = solve(job);
  EXPECT_LE(glm::length(s.mid + m1 * u), 1e-12);
  EXPECT_LE(glm::length(s.end - (m2 - m1) * u), 1e-12);
  expect_rotations_match(job, s, 1e-12);
}

TEST(TwoBoneIK, TargetOnTheRootIsFiniteAndDeterministic) {
  TwoBoneIKJob job = leg();
  job.target = job.root;
  const Solved a = solve(job), b = solve(job);
  ASSERT_TRUE(finite(a));
  EXPECT_TRUE(same_bits(a, b));
  // Unequal bones: folded, the end at |l1 - l2| from the root.
  const double l1 = glm::length(job.mid - job.root), l2 = glm::length(job.end - job.mid);
  EXPECT_NEAR(glm::length(a.end - job.root), std::abs(l1 - l2), 1e-12);
  expect_rotations_match(job, a, 1e-12);
  // Equal bones fold onto the root exactly and reach it, the mid joint on
  // the pole's side.
  job = chain({0, 0, 1}, {0, 0.1, 0.5}, {0, 0, 0}, {0, 0, 1}, {0, 3, 0.5});
  const Solved c = solve(job);
  ASSERT_TRUE(finite(c));
  EXPECT_LE(glm::length(c.end - job.root), 1e-12);
  EXPECT_TRUE(c.reached);
  EXPECT_GT(c.mid.y, 0.0);
  expect_rotations_match(job, c, 1e-12);
}

TEST(TwoBoneIK, StraightInputLimbSolvesWithConsistentRotations) {
  TwoBoneIKJob job = chain({0, 0, 1}, {0, 0, 0.5}, {0, 0, 0}, {0.1, 0.2, 0.3}, {0, 2, 0.5});
  const Solved s = solve(job);
  ASSERT_TRUE(finite(s));
  EXPECT_LE(glm::length(s.end - job.target), 1e-12);
  EXPECT_GT(glm::dot(s.mid - job.root, dvec3(0, 1, 0)), 0.0);
  expect_rotations_match(job, s, 1e-12);
  // A bend axis changes the bones' roll, not the positions.
  job.bend_axis = {1, 0, 0};
  const Solved t = solve(job);
  EXPECT_LE(glm::length(t.mid - s.mid), 1e-15);
  EXPECT_LE(glm::length(t.end - s.end), 1e-15);
  expect_rotations_match(job, t, 1e-12);
  // ... and the bend axis is carried onto the solved hinge.
  const dvec3 hinge_out = glm::normalize(glm::cross(t.mid - job.root, t.end - t.mid));
  EXPECT_LE(glm::length(t.root_rotation * dvec3(1, 0, 0) - hinge_out), 1e-9);
}

TEST(TwoBoneIK, PoleOnTheTargetLineFallsBackToTheInputBendSide) {
  TwoBoneIKJob job = leg();  // knee slightly forward (+Y)
  job.target = {0, 0, 0.2};
  for (dvec3 pole : {dvec3(0, 0, -3), dvec3(0, 0, 0.6), dvec3(0, 0, 1) /* at the root */}) {
    job.pole = pole;
    const Solved a = solve(job), b = solve(job);
    ASSERT_TRUE(finite(a));
    EXPECT_TRUE(same_bits(a, b));
    EXPECT_GT(a.mid.y, 0.1);  // the input's side
    EXPECT_NEAR(a.mid.x, 0.0, 1e-15);
    EXPECT_LE(glm::length(a.end - job.target), 1e-12);
    expect_rotations_match(job, a, 1e-12);
  }
  // Straight input along the target line too: bend_axis decides, else a
  // fixed perpendicular; both finite and deterministic.
  job = chain({0, 0, 1}, {0, 0, 0.5}, {0, 0, 0}, {0, 0, 0.2}, {0, 0, -1});
  const Solved c = solve(job), d = solve(job);
  ASSERT_TRUE(finite(c));
  EXPECT_TRUE(same_bits(c, d));
  EXPECT_LE(glm::length(c.end - job.target), 1e-12);
  expect_rotations_match(job, c, 1e-12);
  job.bend_axis = {-1, 0, 0};  // closing about -X moves the knee of a chain along -Z to +Y
  const Solved e = solve(job);
  const dvec3 expected_side = glm::cross(dvec3(0, 0, -1), job.bend_axis);
  EXPECT_GT(glm::dot(e.mid - job.root, expected_side), 0.2);
  expect_rotations_match(job, e, 1e-12);
}

TEST(TwoBoneIK, TargetPassingNearThePoleLineDoesNotFlip) {
  // The root->target line sweeps past the pole at 0.05 from it: the bend
  // direction turns fast but continuously. Exactly through it is the
  // documented singularity.
  TwoBoneIKJob job = chain({0, 0, 0}, {0, 0.5, 0.5}, {0, 0, 1}, {0, 0, 0}, {0, 0.05, 3});
  const int steps = 20000;
  dvec3 previous(0.0);
  double largest = 0.0;
  for (int i = 0; i <= steps; ++i) {
    job.target = {-0.8 + 1.6 * i / steps, 0.0, 1.0};
    const Solved s = solve(job);
    ASSERT_TRUE(finite(s));
    ASSERT_LE(glm::length(s.end - job.target), 1e-12);
    if (i > 0) largest = std::max(largest, glm::length(s.mid - previous));
    previous = s.mid;
  }
  EXPECT_LT(largest, 0.01);  // a flip would move the knee by about 1
}

TEST(TwoBoneIK, SoftIKEasesInContinuouslyAndNeverSnapsStraight) {
  TwoBoneIKJob job = leg();
  const double l1 = glm::length(job.mid - job.root), l2 = glm::length(job.end - job.mid);
  const double L = l1 + l2;
  const dvec3 u = glm::normalize(dvec3(0.3, 0.2, -1.0));
  auto knee_angle = [&](const Solved& s) {
    const dvec3 a = s.mid - job.root, b = s.end - s.mid;
    return std::atan2(glm::length(glm::cross(a, b)), glm::dot(a, b));
  };
  for (double soften : {0.05, 0.2, 1.0}) {
    job.soften = soften;
    const double ds = L * (1 - soften);
    double previous_reach = -1.0, previous_angle = 0.0, largest_rate = 0.0;
    const int steps = 4000;
    const double from = 0.5 * L, to = 2.0 * L, step = (to - from) / steps;
    for (int i = 0; i <= steps; ++i) {
      const double d = from + i * step;
      job.target = job.root + d * u;
      const Solved s = solve(job);
      ASSERT_TRUE(finite(s));
      const double reach = glm::length(s.end - job.root);
      const double expected =
          d <= ds ? d : ds + (L - ds) * (1.0 - std::exp(-(d - ds) / (L - ds)));
      EXPECT_NEAR(reach, expected, 1e-12);
      EXPECT_LT(reach, L);  // never fully straight
      EXPECT_NEAR(glm::length(s.mid - job.root), l1, 1e-12);
      EXPECT_NEAR(glm::length(s.end - s.mid), l2, 1e-12);
      if (d <= ds) EXPECT_TRUE(s.reached) << d;
      if (d > ds + 1e-3 * L) EXPECT_FALSE(s.reached) << d;
      const double a = knee_angle(s);
      if (i > 0) {
        EXPECT_GT(reach, previous_reach);               // monotonic
        EXPECT_LE(reach - previous_reach, step + 1e-12);  // 1-Lipschitz
        largest_rate = std::max(largest_rate, std::abs(a - previous_angle) / step);
      }
      previous_reach = reach;
      previous_angle = a;
    }
    // Bounded knee-angle derivative (hard IK's grows without bound at full
    // extension: d(angle)/dd ~ 1/sqrt(L - d)).
    EXPECT_LT(largest_rate, 20.0 / L) << soften;
  }
  // Hard IK for comparison: the knee angle's rate explodes near L.
  job.soften = 0.0;
  job.target = job.root + (L * (1 - 1e-8)) * u;
  const double near_straight = knee_angle(solve(job));
  job.target = job.root + (L * (1 - 2e-8)) * u;
  EXPECT_GT(std::abs(knee_angle(solve(job)) - near_straight) / (1e-8 * L), 1000.0 / L);
}

TEST(TwoBoneIK, SoftenZeroIsHardIKAndSoftIsIdenticalBelowItsRegion) {
  TwoBoneIKJob job = leg();
  const double L = glm::length(job.mid - job.root) + glm::length(job.end - job.mid);
  const dvec3 u = glm::normalize(dvec3(-0.2, 0.1, -1.0));
  for (double f : {0.3, 0.7, 0.95, 1.0, 1.3}) {
    job.target = job.root + f * L * u;
    job.soften = 0.0;
    const Solved hard = solve(job);
    EXPECT_NEAR(glm::length(hard.end - job.root), std::min(f, 1.0) * L, 1e-12);
    EXPECT_EQ(hard.reached, f <= 1.0);
    job.soften = 0.1;  // soft region starts at 0.9 L
    const Solved soft = solve(job);
    if (f <= 0.9) {
      EXPECT_TRUE(same_bits(hard, soft)) << f;
    } else {
      EXPECT_LT(glm::length(soft.end - job.root), glm::length(hard.end - job.root));
    }
  }
}

TEST(TwoBoneIK, StretchReachesTargetsUpToMaxStretchAndReportsTheRatio) {
  TwoBoneIKJob job = leg();
  const double l1 = glm::length(job.mid - job.root), l2 = glm::length(job.end - job.mid);
  const double L = l1 + l2;
  const dvec3 u = glm::normalize(dvec3(0.5, -0.3, -1.0));
  job.max_stretch = 1.5;
  for (double f : {0.5, 1.0, 1.2, 1.5, 1.8}) {
    job.target = job.root + f * L * u;
    const Solved s = solve(job);
    const double ratio = std::clamp(f, 1.0, 1.5);
    EXPECT_NEAR(s.stretch, ratio, 1e-12) << f;
    EXPECT_NEAR(glm::length(s.mid - job.root), ratio * l1, 1e-12) << f;
    EXPECT_NEAR(glm::length(s.end - s.mid), ratio * l2, 1e-12) << f;
    if (f <= 1.5) {
      EXPECT_LE(glm::length(s.end - job.target), 1e-12) << f;
      EXPECT_TRUE(s.reached) << f;
    } else {
      EXPECT_NEAR(glm::length(s.end - job.root), 1.5 * L, 1e-12);
      EXPECT_FALSE(s.reached);
    }
    expect_rotations_match(job, s, 1e-12);
  }
  // With soft IK the bones make up what the easing holds back: the target
  // is reached exactly, the knee keeps the soft angle, stretch is continuous.
  job.soften = 0.2;
  job.max_stretch = 2.0;
  double previous = 1.0;
  for (int i = 0; i <= 1000; ++i) {
    const double d = L * (0.5 + 1.5 * i / 1000.0);
    job.target = job.root + d * u;
    const Solved s = solve(job);
    const double ds = 0.8 * L;
    const double soft = d <= ds ? d : ds + 0.2 * L * (1.0 - std::exp(-(d - ds) / (0.2 * L)));
    const double ratio = std::min(d / soft, 2.0);
    EXPECT_NEAR(s.stretch, ratio, 1e-12);
    EXPECT_GE(s.stretch, previous);
    EXPECT_LE(s.stretch - previous, 0.01);
    previous = s.stretch;
    if (d / soft < 2.0 - 1e-6) EXPECT_TRUE(s.reached) << d;
    if (d / soft > 2.0 + 1e-6) EXPECT_FALSE(s.reached) << d;
    if (s.reached) EXPECT_LE(glm::length(s.end - job.target), 1e-12);
    // The triangle is the soft one scaled: the end is never in line.
    EXPECT_LT(glm::length(s.end - job.root), s.stretch * L * (1 - 1e-9));
  }
}

TEST(TwoBoneIK, WeightBlendsFromTheInputPose) {
  TwoBoneIKJob job = leg();
  job.max_stretch = 1.3;
  job.target = {0.4, 0.3, -0.1};
  job.weight = 0.0;
  const Solved none = solve(job);
  EXPECT_EQ(none.mid, job.mid);
  EXPECT_EQ(none.end, job.end);
  EXPECT_EQ(none.root_rotation, dquat(1, 0, 0, 0));
  EXPECT_EQ(none.mid_rotation, dquat(1, 0, 0, 0));
  EXPECT_EQ(none.stretch, 1.0);
  EXPECT_FALSE(none.reached);
  job.weight = 1.0;
  const Solved full = solve(job);
  ASSERT_TRUE(full.reached);
  ASSERT_GT(full.stretch, 1.0);
  const dquat knee_full = glm::conjugate(full.root_rotation) * full.mid_rotation;
  dvec3 previous = job.end;
  for (int i = 1; i <= 100; ++i) {
    job.weight = i / 100.0;
    const Solved s = solve(job);
    ASSERT_TRUE(finite(s));
    expect_rotations_match(job, s, 1e-12);
    EXPECT_NEAR(s.stretch, 1.0 + job.weight * (full.stretch - 1.0), 1e-12);
    // Each joint's correction turns by weight times its full angle.
    EXPECT_NEAR(angle(s.root_rotation), job.weight * angle(full.root_rotation), 1e-9);
    const dquat knee = glm::conjugate(s.root_rotation) * s.mid_rotation;
    EXPECT_NEAR(angle(knee), job.weight * angle(knee_full), 1e-9);
    EXPECT_LT(glm::length(s.end - previous), 0.05);  // continuous
    EXPECT_EQ(s.reached, i == 100);
    previous = s.end;
  }
  EXPECT_LE(glm::length(previous - full.end), 1e-12);
}

TEST(TwoBoneIK, TwistTurnsTheChainPlaneAboutTheTargetAxis) {
  TwoBoneIKJob job = leg();
  const Solved base = solve(job);
  const dvec3 u = glm::normalize(job.target - job.root);
  for (double twist : {0.3, kPi / 2, -2.0, kPi}) {
    job.twist = twist;
    const Solved s = solve(job);
    const dquat turn = glm::angleAxis(twist, u);
    EXPECT_LE(glm::length((s.mid - job.root) - turn * (base.mid - job.root)), 1e-12) << twist;
    EXPECT_LE(glm::length(s.end - job.target), 1e-12);
    expect_rotations_match(job, s, 1e-12);
  }
}

TEST(TwoBoneIK, BatchedCallsAreBitwiseTheSingleJob) {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> r(-1.0, 1.0), p(0.0, 1.0);
  const int n = 64;
  std::vector<double> root(3 * n), mid(3 * n), end(3 * n), target(3 * n), pole(3 * n);
  std::vector<skinkit_two_bone_ik_params> params(n);
  for (int i = 0; i < 3 * n; ++i) {
    root[i] = r(rng);
    mid[i] = root[i] + r(rng);
    end[i] = mid[i] + r(rng);
    target[i] = 2 * r(rng);
    pole[i] = 3 * r(rng);
  }
  for (auto& q : params) q = {0.3 * p(rng), 1.0 + p(rng), p(rng), r(rng)};
  std::vector<double> out_mid(3 * n), out_end(3 * n), qr(4 * n), qm(4 * n), stretch(n);
  std::vector<int32_t> reached(n);
  ASSERT_EQ(skinkit_two_bone_ik(n, root.data(), mid.data(), end.data(), target.data(), pole.data(),
                                nullptr, params.data(), out_mid.data(), out_end.data(), qr.data(),
                                qm.data(), stretch.data(), reached.data()),
            SKINKIT_OK)
      << skinkit_last_error();
  for (int i = 0; i < n; ++i) {
    auto v = [&](const std::vector<double>& a) { return dvec3(a[3 * i], a[3 * i + 1], a[3 * i + 2]); };
    TwoBoneIKJob job = chain(v(root), v(mid), v(end), v(target), v(pole));
    job.soften = params[i].soften;
    job.max_stretch = params[i].max_stretch;
    job.weight = params[i].weight;
    job.twist = params[i].twist;
    const Solved s = solve(job);
    EXPECT_EQ(s.mid, v(out_mid));
    EXPECT_EQ(s.end, v(out_end));
    EXPECT_EQ(s.root_rotation, dquat(qr[4 * i], qr[4 * i + 1], qr[4 * i + 2], qr[4 * i + 3]));
    EXPECT_EQ(s.mid_rotation, dquat(qm[4 * i], qm[4 * i + 1], qm[4 * i + 2], qm[4 * i + 3]));
    EXPECT_EQ(s.stretch, stretch[i]);
    EXPECT_EQ(s.reached, reached[i] != 0);
  }
}

TEST(TwoBoneIK, ValidateRefusesEveryBadInputNamingIt) {
  struct Case {
    void (*spoil)(TwoBoneIKJob&);
    const char* name;
  };
  const Case cases[] = {
      {[](TwoBoneIKJob& j) { j.root.x = std::nan(""); }, "root"},
      {[](TwoBoneIKJob& j) { j.mid.y = INFINITY; }, "mid"},
      {[](TwoBoneIKJob& j) { j.end.z = std::nan(""); }, "end"},
      {[](TwoBoneIKJob& j) { j.target.x = -INFINITY; }, "target"},
      {[](TwoBoneIKJob& j) { j.pole.y = std::nan(""); }, "pole"},
      {[](TwoBoneIKJob& j) { j.bend_axis.z = std::nan(""); }, "bend_axis"},
      {[](TwoBoneIKJob& j) { j.twist = INFINITY; }, "twist"},
      {[](TwoBoneIKJob& j) { j.soften = -0.1; }, "soften"},
      {[](TwoBoneIKJob& j) { j.soften = std::nan(""); }, "soften"},
      {[](TwoBoneIKJob& j) { j.max_stretch = 0.9; }, "max_stretch"},
      {[](TwoBoneIKJob& j) { j.max_stretch = INFINITY; }, "max_stretch"},
      {[](TwoBoneIKJob& j) { j.weight = 1.5; }, "weight"},
      {[](TwoBoneIKJob& j) { j.mid = j.root; }, "mid"},
      {[](TwoBoneIKJob& j) { j.end = j.mid; }, "end"},
      {[](TwoBoneIKJob& j) { j.end = j.mid + dvec3(1e-12, 0, 0); }, "end"},
      {[](TwoBoneIKJob& j) { j.out_mid = nullptr; }, "out_mid"},
      {[](TwoBoneIKJob& j) { j.out_end = nullptr; }, "out_end"},
  };
  for (const Case& c : cases) {
    TwoBoneIKJob job = leg();
    dvec3 m(7.0), e(7.0);
    job.out_mid = &m;
    job.out_end = &e;
    ASSERT_EQ(job.validate(), nullptr);
    c.spoil(job);
    const char* message = job.validate();
    ASSERT_NE(message, nullptr) << c.name;
    EXPECT_EQ(std::string(message).rfind(std::string(c.name) + ":", 0), 0u) << message;
    EXPECT_THROW(job.run(), skinkit::InvalidArgument);
    EXPECT_EQ(m, dvec3(7.0));  // nothing written
    EXPECT_EQ(e, dvec3(7.0));
  }
}

// --- Aim -----------------------------------------------------------------------

struct Aimed {
  dquat rotation;  // correction
  bool reached = false;
};

Aimed aim(AimJob job) {
  Aimed a;
  job.out_rotation = &a.rotation;
  job.out_reached = &a.reached;
  job.run();
  return a;
}

dquat random_rotation(std::mt19937_64& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  return glm::normalize(dquat(n(rng), n(rng), n(rng), n(rng)));
}

TEST(Aim, ForwardPointsExactlyAtTheTargetAndUpTowardsThePole) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> coord(-3.0, 3.0);
  for (int i = 0; i < 10000; ++i) {
    AimJob job;
    job.joint = {coord(rng), coord(rng), coord(rng)};
    job.joint_rotation = random_rotation(rng);
    job.target = job.joint + (0.1 + std::abs(coord(rng))) * unit_vector(rng);
    job.forward = unit_vector(rng) * 2.0;  // any length
    dvec3 up = unit_vector(rng);
    up = up - glm::dot(up, glm::normalize(job.forward)) * glm::normalize(job.forward);
    if (glm::length(up) < 1e-2) continue;
    job.up = up;
    job.pole = unit_vector(rng);
    const dvec3 dir = glm::normalize(job.target - job.joint);
    const dvec3 pole_perp = job.pole - glm::dot(job.pole, dir) * dir;
    if (glm::length(pole_perp) < 1e-3) continue;
    const Aimed a = aim(job);
    ASSERT_TRUE(finite(a.rotation));
    EXPECT_NEAR(glm::length(a.rotation), 1.0, 1e-12);
    EXPECT_GE(a.rotation.w, 0.0);
    EXPECT_TRUE(a.reached);
    const dquat r = a.rotation * job.joint_rotation;
    const dvec3 f = r * glm::normalize(job.forward), u = r * glm::normalize(job.up);
    EXPECT_LE(glm::length(f - dir), 1e-12) << i;
    // Up in the plane of forward and pole, on the pole's side.
    EXPECT_LE(std::abs(glm::dot(u, glm::normalize(glm::cross(dir, job.pole)))), 1e-12) << i;
    EXPECT_GT(glm::dot(u, pole_perp), 0.0) << i;
  }
}

TEST(Aim, OffsetRayPassesThroughTheTarget) {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> coord(-1.0, 1.0);
  int reached = 0;
  for (int i = 0; i < 2000; ++i) {
    AimJob job;
    job.joint = {coord(rng), coord(rng), coord(rng)};
    job.joint_rotation = random_rotation(rng);
    job.offset = {0.2 * coord(rng), 0.2 * coord(rng), 0.2 * coord(rng)};
    job.target = job.joint + (0.5 + 2 * std::abs(coord(rng))) * unit_vector(rng);
    const Aimed a = aim(job);
    ASSERT_TRUE(finite(a.rotation));
    if (!a.reached) continue;
    ++reached;
    const dquat r = a.rotation * job.joint_rotation;
    const dvec3 origin = job.joint + r * job.offset, f = r * job.forward;
    const dvec3 to_target = job.target - origin;
    EXPECT_LE(glm::length(glm::cross(f, to_target)), 1e-12) << i;  // on the line
    EXPECT_GE(glm::dot(f, to_target), 0.0) << i;                    // ahead of the origin
  }
  EXPECT_GT(reached, 1900);
}

TEST(Aim, SingularCasesAreFiniteAndDeterministic) {
  AimJob job;
  job.joint = {1, 2, 3};
  job.joint_rotation = glm::normalize(dquat(0.9, 0.1, -0.3, 0.2));
  // Target on the joint: no correction.
  job.target = job.joint;
  Aimed a = aim(job);
  EXPECT_EQ(a.rotation, dquat(1, 0, 0, 0));
  EXPECT_FALSE(a.reached);
  // Pole parallel to the aim direction (either sign) or zero: still aims,
  // the roll stays the input's as nearly as it can, twice the same bits.
  for (dvec3 pole : {dvec3(0, 0, 2), dvec3(0, 0, -1), dvec3(0, 0, 0)}) {
    job.target = job.joint + dvec3(0, 0, 5);
    job.pole = pole;
    a = aim(job);
    const Aimed b = aim(job);
    EXPECT_EQ(std::memcmp(&a.rotation, &b.rotation, sizeof(dquat)), 0);
    ASSERT_TRUE(finite(a.rotation));
    const dquat r = a.rotation * job.joint_rotation;
    EXPECT_LE(glm::length(r * job.forward - dvec3(0, 0, 1)), 1e-12);
    // Kept roll: the up axis's new direction is the old one made
    // perpendicular to the aim.
    const dvec3 old_up = job.joint_rotation * job.up;
    const dvec3 expected = glm::normalize(old_up - dvec3(0, 0, old_up.z));
    EXPECT_LE(glm::length(r * job.up - expected), 1e-12);
  }
  // Target straight behind: a half turn, finite.
  job.joint_rotation = dquat(1, 0, 0, 0);
  job.pole = {0, 0, 1};
  job.target = job.joint + dvec3(0, -3, 0);
  a = aim(job);
  ASSERT_TRUE(finite(a.rotation));
  EXPECT_LE(glm::length(a.rotation * dvec3(0, 1, 0) - dvec3(0, -1, 0)), 1e-12);
  EXPECT_LE(glm::length(a.rotation * dvec3(0, 0, 1) - dvec3(0, 0, 1)), 1e-12);
  // Target inside the offset's reach: best effort, not reached.
  job.offset = {1, 0, 0};
  job.target = job.joint + dvec3(0.2, 0.3, 0);
  a = aim(job);
  ASSERT_TRUE(finite(a.rotation));
  EXPECT_FALSE(a.reached);
  // Up along the offsetted aim direction: no roll can bring it nearer the
  // pole, the forward axis keeps its input roll. Here the ray already starts
  // on the target: no correction.
  job.offset = {0, 0, 1};
  job.pole = {1, 0, 0};
  job.target = job.joint + dvec3(0, 0, 1);
  a = aim(job);
  ASSERT_TRUE(finite(a.rotation));
  EXPECT_TRUE(a.reached);
  EXPECT_LE(glm::length(dvec3(a.rotation.x, a.rotation.y, a.rotation.z)), 1e-12);
}

TEST(Aim, WeightScalesTheCorrection) {
  AimJob job;
  job.joint_rotation = glm::normalize(dquat(0.8, 0.3, 0.1, -0.2));
  job.target = {2, 1, -1};
  const Aimed full = aim(job);
  job.weight = 0.0;
  EXPECT_EQ(aim(job).rotation, dquat(1, 0, 0, 0));
  for (double w : {0.25, 0.5, 0.9}) {
    job.weight = w;
    const Aimed a = aim(job);
    EXPECT_NEAR(angle(a.rotation), w * angle(full.rotation), 1e-12);
    EXPECT_LE(glm::length(glm::cross(dvec3(a.rotation.x, a.rotation.y, a.rotation.z),
                                     dvec3(full.rotation.x, full.rotation.y, full.rotation.z))),
              1e-12);  // same axis
    EXPECT_FALSE(a.reached);
  }
}

TEST(Aim, ValidateRefusesBadInputNamingIt) {
  struct Case {
    void (*spoil)(AimJob&);
    const char* name;
  };
  const Case cases[] = {
      {[](AimJob& j) { j.joint.x = std::nan(""); }, "joint"},
      {[](AimJob& j) { j.joint_rotation.w = std::nan(""); }, "joint_rotation"},
      {[](AimJob& j) { j.joint_rotation = dquat(2, 0, 0, 0); }, "joint_rotation"},
      {[](AimJob& j) { j.target.y = INFINITY; }, "target"},
      {[](AimJob& j) { j.forward = dvec3(0.0); }, "forward"},
      {[](AimJob& j) { j.up = dvec3(0.0); }, "up"},
      {[](AimJob& j) { j.up = j.forward * -3.0; }, "up"},
      {[](AimJob& j) { j.pole.z = std::nan(""); }, "pole"},
      {[](AimJob& j) { j.offset.z = std::nan(""); }, "offset"},
      {[](AimJob& j) { j.weight = -0.5; }, "weight"},
      {[](AimJob& j) { j.out_rotation = nullptr; }, "out_rotation"},
  };
  for (const Case& c : cases) {
    AimJob job;
    dquat q(7, 7, 7, 7);
    job.out_rotation = &q;
    ASSERT_EQ(job.validate(), nullptr);
    c.spoil(job);
    const char* message = job.validate();
    ASSERT_NE(message, nullptr) << c.name;
    EXPECT_EQ(std::string(message).rfind(std::string(c.name) + ":", 0), 0u) << message;
    EXPECT_THROW(job.run(), skinkit::InvalidArgument);
    EXPECT_EQ(q, dquat(7, 7, 7, 7));
  }
}

// --- C ABI ---------------------------------------------------------------------

TEST(IKCApi, TwoBoneErrorsNameTheArgumentAndEntryAndWriteNothing) {
  const double root[6] = {0, 0, 1, 0, 0, 1}, mid[6] = {0, 0.1, 0.5, 0, 0.1, 0.5},
               end[6] = {0, 0, 0, 0, 0, 0}, target[6] = {0, 0.2, 0.2, 0.1, 0, 0.3},
               pole[6] = {0, 1, 0, 0, 1, 0};
  skinkit_two_bone_ik_params params[2] = {{0, 1, 1, 0}, {1.5, 1, 1, 0}};
  double out_mid[6], out_end[6];
  std::fill(out_mid, out_mid + 6, 9.0);
  EXPECT_EQ(skinkit_two_bone_ik(2, root, mid, end, target, pole, nullptr, params, out_mid, out_end,
                                nullptr, nullptr, nullptr, nullptr),
            SKINKIT_ERROR_INVALID_ARGUMENT);
  std::string message = skinkit_last_error();
  EXPECT_NE(message.find("soften"), std::string::npos) << message;
  EXPECT_NE(message.find("entry 1"), std::string::npos) << message;
  for (double v : out_mid) EXPECT_EQ(v, 9.0);  // entry 0 was valid, still untouched
  // Null required pointers, negative count.
  EXPECT_EQ(skinkit_two_bone_ik(2, root, mid, end, nullptr, pole, nullptr, nullptr, out_mid, out_end,
                                nullptr, nullptr, nullptr, nullptr),
            SKINKIT_ERROR_INVALID_ARGUMENT);
  EXPECT_NE(std::string(skinkit_last_error()).find("target"), std::string::npos);
  EXPECT_EQ(skinkit_two_bone_ik(2, root, mid, end, target, pole, nullptr, nullptr, out_mid, nullptr,
                                nullptr, nullptr, nullptr, nullptr),
            SKINKIT_ERROR_INVALID_ARGUMENT);
  EXPECT_NE(std::string(skinkit_last_error()).find("out_end"), std::string::npos);
  EXPECT_EQ(skinkit_two_bone_ik(-1, nullptr, nullptr, nullptr, nullptr, nullptr, nullptr, nullptr,
                                nullptr, nullptr, nullptr, nullptr, nullptr, nullptr),
            SKINKIT_ERROR_INVALID_ARGUMENT);
  // Zero-length bone.
  const double flat_mid[6] = {0, 0, 1, 0, 0.1, 0.5};
  EXPECT_EQ(skinkit_two_bone_ik(2, root, flat_mid, end, target, pole, nullptr, nullptr, out_mid,
                                out_end, nullptr, nullptr, nullptr, nullptr),
            SKINKIT_ERROR_INVALID_ARGUMENT);
  message = skinkit_last_error();
  EXPECT_NE(message.find("mid: the upper bone"), std::string::npos) << message;
  EXPECT_NE(message.find("entry 0"), std::string::npos) << message;
  // Success (NULL params: defaults; NULL optional outputs) clears the message.
  ASSERT_EQ(skinkit_two_bone_ik(2, root, mid, end, target, pole, nullptr, nullptr, out_mid, out_end,
                                nullptr, nullptr, nullptr, nullptr),
            SKINKIT_OK);
  EXPECT_STREQ(skinkit_last_error(), "");
  EXPECT_NEAR(out_end[1], 0.2, 1e-12);
  EXPECT_EQ(skinkit_two_bone_ik(0, nullptr, nullptr, nullptr, nullptr, nullptr, nullptr, nullptr,
                                nullptr, nullptr, nullptr, nullptr, nullptr, nullptr),
            SKINKIT_OK);
}

TEST(IKCApi, TwoBoneInPlaceOutputs) {
  double root[3] = {0, 0, 1}, mid[3] = {0, 0.1, 0.5}, end[3] = {0, 0, 0}, target[3] = {0.1, 0.2, 0.3},
         pole[3] = {0, 1, 0};
  ASSERT_EQ(skinkit_two_bone_ik(1, root, mid, end, target, pole, nullptr, nullptr, mid, end, nullptr,
                                nullptr, nullptr, nullptr),
            SKINKIT_OK);
  EXPECT_NEAR(end[0], 0.1, 1e-12);
  EXPECT_NEAR(end[1], 0.2, 1e-12);
  EXPECT_NEAR(end[2], 0.3, 1e-12);
}

TEST(IKCApi, AimErrorsAndDefaults) {
  const double joint[3] = {0, 0, 0}, target[3] = {1, 1, 0}, forward[3] = {0, 1, 0},
               up[3] = {0, 0, 1}, pole[3] = {0, 0, 1}, bad_up[3] = {0, 2, 0};
  const double weight[1] = {2.0};
  double q[4] = {7, 7, 7, 7};
  int32_t reached = -1;
  EXPECT_EQ(skinkit_aim(1, joint, nullptr, target, forward, bad_up, pole, nullptr, nullptr, q, nullptr),
            SKINKIT_ERROR_INVALID_ARGUMENT);
  EXPECT_NE(std::string(skinkit_last_error()).find("up: parallel"), std::string::npos);
  EXPECT_EQ(skinkit_aim(1, joint, nullptr, target, forward, up, pole, nullptr, weight, q, nullptr),
            SKINKIT_ERROR_INVALID_ARGUMENT);
  EXPECT_NE(std::string(skinkit_last_error()).find("weight"), std::string::npos);
  const double zero_rotation[4] = {0, 0, 0, 0};
  EXPECT_EQ(skinkit_aim(1, joint, zero_rotation, target, forward, up, pole, nullptr, nullptr, q,
                        nullptr),
            SKINKIT_ERROR_INVALID_ARGUMENT);
  EXPECT_NE(std::string(skinkit_last_error()).find("joint_rotation"), std::string::npos);
  EXPECT_EQ(skinkit_aim(1, joint, nullptr, target, forward, up, pole, nullptr, nullptr, nullptr,
                        nullptr),
            SKINKIT_ERROR_INVALID_ARGUMENT);
  EXPECT_NE(std::string(skinkit_last_error()).find("out_rotation"), std::string::npos);
  for (double v : q) EXPECT_EQ(v, 7.0);
  ASSERT_EQ(skinkit_aim(1, joint, nullptr, target, forward, up, pole, nullptr, nullptr, q, &reached),
            SKINKIT_OK);
  EXPECT_STREQ(skinkit_last_error(), "");
  EXPECT_EQ(reached, 1);
  // +Y turned 45 degrees about +Z (w, x, y, z).
  EXPECT_NEAR(q[0], std::cos(-kPi / 8), 1e-12);
  EXPECT_NEAR(q[3], std::sin(-kPi / 8), 1e-12);
  EXPECT_NEAR(q[1], 0.0, 1e-12);
  EXPECT_NEAR(q[2], 0.0, 1e-12);
}

}  // namespace
