// SPDX-License-Identifier: GPL-3.0-or-later
// Centers of rotation (Le & Hodgins 2016): the binned computation against the
// paper's O(V T) formula, written out here in double, and its properties.
#include "skinkit/cor.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <map>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "skinkit/error.hpp"

namespace skinkit {
namespace {

// A triangle mesh with K packed influences per vertex (rest, object space).
struct Mesh {
  int32_t num_vertices = 0;
  int32_t k = 0;
  std::vector<float> positions;    // #V by 3
  std::vector<int32_t> triangles;  // #T by 3
  std::vector<int32_t> bones;      // #V by K
  std::vector<float> weights;      // #V by K

  int32_t num_triangles() const { return int32_t(triangles.size() / 3); }

  CorDesc desc(int32_t threads = 1) const {
    CorDesc d;
    d.num_vertices = num_vertices;
    d.rest_positions = positions.data();
    d.num_triangles = num_triangles();
    d.triangles = triangles.data();
    d.influences_per_vertex = k;
    d.bones = bones.data();
    d.weights = weights.data();
    d.threads = threads;
    return d;
  }

  double diagonal() const {
    double lo[3] = {1e300, 1e300, 1e300}, hi[3] = {-1e300, -1e300, -1e300};
    for (int32_t v = 0; v < num_vertices; ++v)
      for (int a = 0; a < 3; ++a) {
        lo[a] = std::min(lo[a], double(positions[3 * v + a]));
        hi[a] = std::max(hi[a], double(positions[3 * v + a]));
      }
    return std::sqrt((hi[0] - lo[0]) * (hi[0] - lo[0]) + (hi[1] - lo[1]) * (hi[1] - lo[1]) +
                     (hi[2] - lo[2]) * (hi[2] - lo[2]));
  }
};

// Appends the quads of a rings x segments grid of vertices, closed around
// the segments, as two triangles each.
void add_tube_triangles(Mesh& m, int rings, int segments) {
  for (int r = 0; r + 1 < rings; ++r)
    for (int s = 0; s < segments; ++s) {
      const int32_t a = r * segments + s, b = r * segments + (s + 1) % segments;
      const int32_t c = a + segments, d = b + segments;
      m.triangles.insert(m.triangles.end(), {a, c, d, a, d, b});
    }
}

// An open cylinder along +Y from -length/2 to length/2, K = 2: bone 0 below
// the joint at y = 0, bone 1 above, blended smoothly over |y| < blend. A
// single influence repeats its bone with weight 0, as the packed layout does.
Mesh make_cylinder(int rings = 25, int segments = 16, double length = 2.0, double radius = 0.25,
                   double blend = 0.4, int32_t bone0 = 0, int32_t bone1 = 1) {
  Mesh m;
  m.k = 2;
  for (int r = 0; r < rings; ++r) {
    const double y = length * (double(r) / (rings - 1) - 0.5);
    const double u = std::clamp((y + blend) / (2 * blend), 0.0, 1.0);
    const float w1 = float(u * u * (3 - 2 * u)), w0 = 1.0f - w1;
    for (int s = 0; s < segments; ++s) {
      const double a = 2 * M_PI * s / segments;
      m.positions.insert(m.positions.end(),
                         {float(radius * std::cos(a)), float(y), float(radius * std::sin(a))});
      if (w1 == 0.0f) {
        m.bones.insert(m.bones.end(), {bone0, bone0});
        m.weights.insert(m.weights.end(), {1.0f, 0.0f});
      } else if (w0 == 0.0f) {
        m.bones.insert(m.bones.end(), {bone1, bone1});
        m.weights.insert(m.weights.end(), {1.0f, 0.0f});
      } else if (w0 >= w1) {
        m.bones.insert(m.bones.end(), {bone0, bone1});
        m.weights.insert(m.weights.end(), {w0, w1});
      } else {
        m.bones.insert(m.bones.end(), {bone1, bone0});
        m.weights.insert(m.weights.end(), {w1, w0});
      }
    }
  }
  m.num_vertices = rings * segments;
  add_tube_triangles(m, rings, segments);
  return m;
}

// A bumpy n x n sheet whose vertices have K = 3 random influences on a few
// bones with arbitrary ids: repeats, zeros, and weights with no spatial
// coherence (the hardest case for the binning).
Mesh make_random_sheet(int n = 18, uint32_t seed = 7) {
  Mesh m;
  m.k = 3;
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const int32_t ids[] = {5, 11, 1000, 2, 77};
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) {
      const double x = double(i) / (n - 1), z = double(j) / (n - 1);
      m.positions.insert(m.positions.end(),
                         {float(x), float(0.2 * std::sin(5 * x) * std::cos(4 * z)), float(z)});
      float w[3];
      double total = 0;
      for (int s = 0; s < 3; ++s) {
        m.bones.push_back(ids[rng() % 5]);
        w[s] = unit(rng) < 0.2 ? 0.0f : float(unit(rng));
        total += w[s];
      }
      if (total == 0) w[0] = 1.0f, total = 1;
      for (float x_ : w) m.weights.push_back(float(x_ / total));
    }
  m.num_vertices = n * n;
  for (int i = 0; i + 1 < n; ++i)
    for (int j = 0; j + 1 < n; ++j) {
      const int32_t a = i * n + j, b = a + 1, c = a + n, d = c + 1;
      m.triangles.insert(m.triangles.end(), {a, c, d, a, d, b});
    }
  return m;
}

// A tube along +Y over `num_bones` bones in a chain, K influences per vertex:
// the K bones nearest along the axis, Gaussian falloff, with a small
// variation around the tube so weights do not depend on the height alone.
Mesh make_chain_tube(int rings, int segments, int num_bones, int k) {
  Mesh m;
  m.k = k;
  const double length = 10.0, radius = 0.5, spacing = length / num_bones;
  for (int r = 0; r < rings; ++r) {
    const double y = length * r / (rings - 1);
    for (int s = 0; s < segments; ++s) {
      const double a = 2 * M_PI * s / segments;
      m.positions.insert(m.positions.end(),
                         {float(radius * std::cos(a)), float(y), float(radius * std::sin(a))});
      const int nearest = std::clamp(int(y / spacing), 0, num_bones - 1);
      const int first = std::clamp(nearest - (k - 1) / 2, 0, std::max(0, num_bones - k));
      std::vector<double> w(k);
      double total = 0;
      for (int i = 0; i < k; ++i) {
        const double d = (y - (first + i + 0.5) * spacing) / spacing;
        w[i] = std::exp(-d * d) * (1.0 + 0.05 * std::sin(a + i));
        total += w[i];
      }
      for (int i = 0; i < k; ++i) {
        m.bones.push_back(first + i);
        m.weights.push_back(float(w[i] / total));
      }
    }
  }
  m.num_vertices = rings * segments;
  add_tube_triangles(m, rings, segments);
  return m;
}

// The paper's formula, term by term over every (vertex, triangle), in double.
// fallback[v] says the denominator was 0.
std::vector<double> exact_centers(const Mesh& m, double sigma, std::vector<char>* fallback) {
  std::vector<std::map<int32_t, double>> w(m.num_vertices);
  for (int32_t v = 0; v < m.num_vertices; ++v) {
    double total = 0;
    for (int s = 0; s < m.k; ++s) {
      w[v][m.bones[v * m.k + s]] += m.weights[v * m.k + s];
      total += m.weights[v * m.k + s];
    }
    for (auto& [bone, x] : w[v]) x /= total;
  }
  struct Tri {
    double area, c[3];
    std::map<int32_t, double> w;
  };
  std::vector<Tri> tris;
  for (int32_t t = 0; t < m.num_triangles(); ++t) {
    const int32_t* tri = &m.triangles[3 * t];
    double p[3][3];
    for (int c = 0; c < 3; ++c)
      for (int a = 0; a < 3; ++a) p[c][a] = m.positions[3 * tri[c] + a];
    const double e1[3] = {p[1][0] - p[0][0], p[1][1] - p[0][1], p[1][2] - p[0][2]};
    const double e2[3] = {p[2][0] - p[0][0], p[2][1] - p[0][1], p[2][2] - p[0][2]};
    const double n[3] = {e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2],
                         e1[0] * e2[1] - e1[1] * e2[0]};
    Tri out;
    out.area = 0.5 * std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
    for (int a = 0; a < 3; ++a) out.c[a] = (p[0][a] + p[1][a] + p[2][a]) / 3;
    for (int c = 0; c < 3; ++c)
      for (const auto& [bone, x] : w[tri[c]]) out.w[bone] += x / 3;
    tris.push_back(out);
  }
  std::vector<double> centers(3 * m.num_vertices);
  fallback->assign(m.num_vertices, 0);
  for (int32_t v = 0; v < m.num_vertices; ++v) {
    double num[3] = {0, 0, 0}, den = 0;
    for (const Tri& t : tris) {
      double s = 0;
      for (const auto& [j, wpj] : w[v])
        for (const auto& [k, wpk] : w[v]) {
          if (j == k || !t.w.count(j) || !t.w.count(k)) continue;
          const double wvj = t.w.at(j), wvk = t.w.at(k);
          const double d = wpj * wvk - wpk * wvj;
          s += wpj * wpk * wvj * wvk * std::exp(-d * d / (sigma * sigma));
        }
      den += s * t.area;
      for (int a = 0; a < 3; ++a) num[a] += s * t.area * t.c[a];
    }
    for (int a = 0; a < 3; ++a)
      centers[3 * v + a] = den > 0 ? num[a] / den : m.positions[3 * v + a];
    (*fallback)[v] = !(den > 0);
  }
  return centers;
}

std::vector<float> centers_of(const Mesh& m, CorResult* result = nullptr, int32_t threads = 1,
                              float sigma = 0.1f) {
  std::vector<float> out(3 * m.num_vertices, std::numeric_limits<float>::quiet_NaN());
  CorDesc d = m.desc(threads);
  d.sigma = sigma;
  const CorResult r = compute_cor_centers(d, out.data());
  if (result) *result = r;
  return out;
}

// Largest distance between the binned and the exact centers, as a fraction
// of the mesh's bounding-box diagonal; also checks the fallbacks agree.
double max_error_vs_exact(const Mesh& m, float sigma) {
  std::vector<char> fallback;
  const auto exact = exact_centers(m, sigma, &fallback);
  CorResult r;
  const auto got = centers_of(m, &r, 1, sigma);
  EXPECT_EQ(r.fallback_vertices, std::count(fallback.begin(), fallback.end(), 1));
  double worst = 0;
  for (int32_t v = 0; v < m.num_vertices; ++v) {
    double d2 = 0;
    for (int a = 0; a < 3; ++a) d2 += std::pow(got[3 * v + a] - exact[3 * v + a], 2);
    worst = std::max(worst, std::sqrt(d2));
  }
  return worst / m.diagonal();
}

std::string scientific(double x) {
  char text[32];
  std::snprintf(text, sizeof text, "%.2e", x);
  return text;
}

TEST(Cor, BinnedCentersMatchTheExactFormulaOnACylinder) {
  const Mesh m = make_cylinder();
  for (float sigma : {0.1f, 0.05f, 0.3f}) {
    const double err = max_error_vs_exact(m, sigma);
    EXPECT_LT(err, 1e-4) << "sigma " << sigma;
    RecordProperty("max_error_sigma_" + std::to_string(sigma), scientific(err));
  }
}

TEST(Cor, BinnedCentersMatchTheExactFormulaWithRandomWeights) {
  // Measured: ~3e-5 of the diagonal (cor.cpp's grid, h = sigma / 8).
  for (uint32_t seed : {7u, 8u, 9u}) {
    const Mesh m = make_random_sheet(18, seed);
    const double err = max_error_vs_exact(m, 0.1f);
    EXPECT_LT(err, 2e-4) << "seed " << seed;
    RecordProperty("max_error_seed_" + std::to_string(seed), scientific(err));
  }
}

TEST(Cor, BinnedCentersMatchTheExactFormulaWithFourInfluences) {
  const Mesh m = make_chain_tube(40, 12, 6, 4);
  for (float sigma : {0.1f, 0.01f}) EXPECT_LT(max_error_vs_exact(m, sigma), 1e-4) << sigma;
}

TEST(Cor, ExtremeSigmasGiveFiniteCentersInsideTheMesh) {
  const Mesh m = make_random_sheet(18, 3);
  for (float sigma : {1e-6f, 1e-3f, 100.0f}) {
    const auto c = centers_of(m, nullptr, 1, sigma);
    for (int32_t v = 0; v < m.num_vertices; ++v) {
      ASSERT_TRUE(std::isfinite(c[3 * v]) && std::isfinite(c[3 * v + 1]) &&
                  std::isfinite(c[3 * v + 2]))
          << "sigma " << sigma << " vertex " << v;
      EXPECT_GE(c[3 * v], -1e-3f) << "sigma " << sigma << " vertex " << v;
      EXPECT_LE(c[3 * v], 1.001f) << "sigma " << sigma << " vertex " << v;
      EXPECT_GE(c[3 * v + 2], -1e-3f) << "sigma " << sigma << " vertex " << v;
      EXPECT_LE(c[3 * v + 2], 1.001f) << "sigma " << sigma << " vertex " << v;
    }
  }
}

TEST(Cor, BlendedVerticesNearTheJointHaveCentersOnTheAxis) {
  const double radius = 0.25;
  const Mesh m = make_cylinder(41, 24, 2.0, radius, 0.4);
  CorResult r;
  const auto c = centers_of(m, &r);
  int checked = 0;
  for (int32_t v = 0; v < m.num_vertices; ++v) {
    const float w_minor = m.weights[2 * v + 1];
    if (m.bones[2 * v] == m.bones[2 * v + 1] || w_minor < 0.05f) continue;  // hardly blended
    ++checked;
    EXPECT_LT(std::abs(c[3 * v]), 0.01 * radius) << "vertex " << v;
    EXPECT_LT(std::abs(c[3 * v + 2]), 0.01 * radius) << "vertex " << v;
    // On the axis at about the vertex's own height, not pulled to the joint.
    EXPECT_NEAR(c[3 * v + 1], m.positions[3 * v + 1], 0.1) << "vertex " << v;
  }
  EXPECT_GT(checked, 8 * 24);
}

TEST(Cor, SingleInfluenceVerticesKeepTheirPositionAndAreCounted) {
  Mesh m = make_cylinder();
  // Two more vertices: one with two bones that no triangle has together,
  // and one whose two slots name the same bone (a single influence once
  // merged), in a triangle with two vertices of the top ring (bone 1 alone).
  m.positions.insert(m.positions.end(), {5.0f, 6.0f, 7.0f, 0.0f, 1.5f, 0.0f});
  m.bones.insert(m.bones.end(), {7, 8, 1, 1});
  m.weights.insert(m.weights.end(), {0.5f, 0.5f, 0.7f, 0.3f});
  m.num_vertices += 2;
  m.triangles.insert(m.triangles.end(), {m.num_vertices - 4, m.num_vertices - 3, m.num_vertices - 1});

  CorResult r;
  const auto c = centers_of(m, &r);
  int32_t single = 0;
  for (int32_t v = 0; v < m.num_vertices; ++v) {
    const bool one_bone = m.bones[2 * v] == m.bones[2 * v + 1] || m.weights[2 * v + 1] == 0.0f;
    const bool isolated = v == m.num_vertices - 2;
    if (!one_bone && !isolated) {  // blended: a center well inside the tube
      EXPECT_LT(std::hypot(c[3 * v], c[3 * v + 2]), 0.5 * 0.25) << "vertex " << v;
      continue;
    }
    ++single;
    for (int a = 0; a < 3; ++a) EXPECT_EQ(c[3 * v + a], m.positions[3 * v + a]) << "vertex " << v;
  }
  EXPECT_GT(single, 2);
  EXPECT_EQ(r.fallback_vertices, single);
}

TEST(Cor, PaddingSlotsAndBoneIdsChangeNothing) {
  const Mesh m = make_cylinder();
  const auto c = centers_of(m);

  // The same influences in K = 4 slots, padded with zero-weight repeats.
  Mesh padded = m;
  padded.k = 4;
  padded.bones.clear();
  padded.weights.clear();
  for (int32_t v = 0; v < m.num_vertices; ++v) {
    const int32_t b0 = m.bones[2 * v], b1 = m.bones[2 * v + 1];
    padded.bones.insert(padded.bones.end(), {b0, b1, b0, b0});
    padded.weights.insert(padded.weights.end(), {m.weights[2 * v], m.weights[2 * v + 1], 0, 0});
  }
  EXPECT_EQ(centers_of(padded), c);

  // Other ids, in the other order: the same centers up to rounding.
  const Mesh renamed = make_cylinder(25, 16, 2.0, 0.25, 0.4, 1000, 3);
  const auto c2 = centers_of(renamed);
  for (size_t i = 0; i < c.size(); ++i) EXPECT_NEAR(c2[i], c[i], 1e-6) << "entry " << i;
}

TEST(Cor, OneAndTwoThreadsGiveIdenticalBits) {
  const Mesh m = make_chain_tube(400, 32, 16, 4);  // 12,800 vertices: several chunks
  CorResult r1, r2;
  const auto one = centers_of(m, &r1, 1);
  const auto two = centers_of(m, &r2, 2);
  ASSERT_EQ(one.size(), two.size());
  EXPECT_EQ(std::memcmp(one.data(), two.data(), one.size() * sizeof(float)), 0);
  EXPECT_EQ(r1.fallback_vertices, r2.fallback_vertices);
  for (float x : one) ASSERT_TRUE(std::isfinite(x));
}

void expect_invalid(const CorDesc& d, float* out, const std::string& name) {
  try {
    compute_cor_centers(d, out);
    ADD_FAILURE() << "accepted bad " << name;
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find(name), std::string::npos) << e.what();
  }
}

TEST(Cor, RejectsBadInputWithTheArgumentName) {
  Mesh m = make_cylinder(5, 4);
  std::vector<float> out(3 * m.num_vertices);
  {
    Mesh bad = m;
    bad.triangles[7] = bad.num_vertices;
    expect_invalid(bad.desc(), out.data(), "triangles");
    bad.triangles[7] = -1;
    expect_invalid(bad.desc(), out.data(), "triangles");
  }
  {
    Mesh bad = m;
    bad.positions[4] = std::numeric_limits<float>::quiet_NaN();
    expect_invalid(bad.desc(), out.data(), "rest_positions");
    bad.positions[4] = std::numeric_limits<float>::infinity();
    expect_invalid(bad.desc(), out.data(), "rest_positions");
  }
  {
    Mesh bad = m;
    bad.weights[3] = -0.25f;
    expect_invalid(bad.desc(), out.data(), "weights");
    bad.weights[3] = std::numeric_limits<float>::quiet_NaN();
    expect_invalid(bad.desc(), out.data(), "weights");
  }
  {
    Mesh bad = m;
    bad.bones[2] = -3;
    expect_invalid(bad.desc(), out.data(), "bones");
  }
  CorDesc d = m.desc();
  d.rest_positions = nullptr;
  expect_invalid(d, out.data(), "rest_positions");
  d = m.desc();
  d.triangles = nullptr;
  expect_invalid(d, out.data(), "triangles");
  d = m.desc();
  d.bones = nullptr;
  expect_invalid(d, out.data(), "bones");
  d = m.desc();
  d.weights = nullptr;
  expect_invalid(d, out.data(), "weights");
  expect_invalid(m.desc(), nullptr, "out_centers");
  d = m.desc();
  d.sigma = 0.0f;
  expect_invalid(d, out.data(), "sigma");
  d.sigma = std::numeric_limits<float>::quiet_NaN();
  expect_invalid(d, out.data(), "sigma");
  d = m.desc();
  d.influences_per_vertex = 0;
  expect_invalid(d, out.data(), "influences_per_vertex");
  d = m.desc();
  d.num_triangles = -1;
  expect_invalid(d, out.data(), "num_triangles");
  d = m.desc();
  d.num_vertices = -1;
  expect_invalid(d, out.data(), "num_vertices");

  // Nothing to do is fine, without pointers.
  CorDesc empty;
  empty.influences_per_vertex = 1;
  EXPECT_EQ(compute_cor_centers(empty, nullptr).fallback_vertices, 0);
}

TEST(Cor, DegenerateAndRepeatedTrianglesGiveFiniteCenters) {
  const Mesh m = make_cylinder();
  const auto c = centers_of(m);

  // Every triangle twice, plus zero-area ones: a repeated corner, and three
  // collinear vertices (one angle around the tube, three heights).
  Mesh twice = m;
  twice.triangles.insert(twice.triangles.end(), m.triangles.begin(), m.triangles.end());
  const int32_t s = 16;
  for (int32_t r = 0; r + 2 < 25; ++r) {
    const int32_t a = r * s + 3;
    twice.triangles.insert(twice.triangles.end(), {a, a, a + s, a, a + s, a + 2 * s});
  }
  CorResult r;
  const auto c2 = centers_of(twice, &r);
  for (size_t i = 0; i < c.size(); ++i) {
    ASSERT_TRUE(std::isfinite(c2[i])) << "entry " << i;
    EXPECT_NEAR(c2[i], c[i], 1e-6) << "entry " << i;
  }

  // Only zero-area triangles: every vertex falls back to its position.
  Mesh flat = m;
  flat.triangles.assign(twice.triangles.end() - 6 * 23, twice.triangles.end());
  const auto c3 = centers_of(flat, &r);
  EXPECT_EQ(r.fallback_vertices, flat.num_vertices);
  EXPECT_EQ(c3, flat.positions);
}

}  // namespace
}  // namespace skinkit
