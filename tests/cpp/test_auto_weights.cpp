// SPDX-License-Identifier: GPL-3.0-or-later
// compute_auto_weights: properties of the heat sources (Blender's rule: the
// nearest bones by normal-weighted distance, if visible), independent of the
// triangles' winding, and of the Laplacian (independent of how the surface is
// triangulated).
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <vector>

#include "skinkit/auto_weights.hpp"
#include "skinkit/error.hpp"

namespace skinkit {
namespace {

struct Mesh {
  std::vector<float> positions;  // #V by 3
  std::vector<int32_t> triangles;
};

// A closed tube along +Z around (cx, cy): `rings` x `segments`, caps fanned
// from a centre vertex, outward winding.
void add_tube(Mesh& m, float cx, float cy, float radius, float z0, float z1, int rings,
              int segments) {
  const int32_t base = static_cast<int32_t>(m.positions.size() / 3);
  for (int r = 0; r < rings; ++r)
    for (int s = 0; s < segments; ++s) {
      const double a = 2 * M_PI * s / segments;
      m.positions.insert(m.positions.end(),
                         {cx + radius * float(std::cos(a)), cy + radius * float(std::sin(a)),
                          z0 + (z1 - z0) * r / float(rings - 1)});
    }
  const int32_t bottom = base + rings * segments, top = bottom + 1;
  m.positions.insert(m.positions.end(), {cx, cy, z0, cx, cy, z1});
  auto id = [&](int r, int s) { return base + r * segments + (s % segments); };
  for (int r = 0; r + 1 < rings; ++r)
    for (int s = 0; s < segments; ++s) {
      m.triangles.insert(m.triangles.end(), {id(r, s), id(r, s + 1), id(r + 1, s + 1)});
      m.triangles.insert(m.triangles.end(), {id(r, s), id(r + 1, s + 1), id(r + 1, s)});
    }
  for (int s = 0; s < segments; ++s) {
    m.triangles.insert(m.triangles.end(), {bottom, id(0, s + 1), id(0, s)});
    m.triangles.insert(m.triangles.end(), {top, id(rings - 1, s), id(rings - 1, s + 1)});
  }
}

// A closed tube like add_tube whose rings are each turned by half a segment
// from the one below, so that each quad between rings is a parallelogram;
// split along its short diagonal (triangles with angles about 60 degrees) or
// along its long one (every triangle with a 120 degree angle): the same
// vertices and surface, two triangulations.
void add_twisted_tube(Mesh& m, float radius, float z0, float z1, int rings, int segments,
                      bool long_diagonals) {
  const int32_t base = static_cast<int32_t>(m.positions.size() / 3);
  for (int r = 0; r < rings; ++r)
    for (int s = 0; s < segments; ++s) {
      const double a = 2 * M_PI * (s + 0.5 * r) / segments;
      m.positions.insert(m.positions.end(), {radius * float(std::cos(a)), radius * float(std::sin(a)),
                                             z0 + (z1 - z0) * r / float(rings - 1)});
    }
  const int32_t bottom = base + rings * segments, top = bottom + 1;
  m.positions.insert(m.positions.end(), {0, 0, z0, 0, 0, z1});
  auto id = [&](int r, int s) { return base + r * segments + (s % segments); };
  // Ring r + 1's vertex s sits half a segment past ring r's vertex s: the
  // short diagonal of the quad (r, s), (r, s + 1), (r + 1, s + 1), (r + 1, s)
  // runs from (r, s + 1) to (r + 1, s).
  for (int r = 0; r + 1 < rings; ++r)
    for (int s = 0; s < segments; ++s) {
      if (long_diagonals) {
        m.triangles.insert(m.triangles.end(), {id(r, s), id(r, s + 1), id(r + 1, s + 1)});
        m.triangles.insert(m.triangles.end(), {id(r, s), id(r + 1, s + 1), id(r + 1, s)});
      } else {
        m.triangles.insert(m.triangles.end(), {id(r, s), id(r, s + 1), id(r + 1, s)});
        m.triangles.insert(m.triangles.end(), {id(r, s + 1), id(r + 1, s + 1), id(r + 1, s)});
      }
    }
  for (int s = 0; s < segments; ++s) {
    m.triangles.insert(m.triangles.end(), {bottom, id(0, s + 1), id(0, s)});
    m.triangles.insert(m.triangles.end(), {top, id(rings - 1, s), id(rings - 1, s + 1)});
  }
}

struct Result {
  std::vector<int32_t> bones;
  std::vector<float> weights;
  AutoWeightsReport report;
};

Result solve(const Mesh& m, const std::vector<float>& heads, const std::vector<float>& tails,
             int k = 4, const std::vector<int32_t>* parents = nullptr) {
  AutoWeightsDesc d;
  d.bone_parents = parents ? parents->data() : nullptr;
  d.num_vertices = static_cast<int32_t>(m.positions.size() / 3);
  d.positions = m.positions.data();
  d.num_triangles = static_cast<int32_t>(m.triangles.size() / 3);
  d.triangles = m.triangles.data();
  d.num_bones = static_cast<int32_t>(heads.size() / 3);
  d.bone_heads = heads.data();
  d.bone_tails = tails.data();
  d.max_influences = k;
  Result r;
  r.bones.resize(static_cast<size_t>(d.num_vertices) * k);
  r.weights.resize(r.bones.size());
  r.report = compute_auto_weights(d, r.bones.data(), r.weights.data());
  return r;
}

// Dense #V by #B weights.
std::vector<double> dense(const Result& r, int nv, int nb, int k = 4) {
  std::vector<double> out(static_cast<size_t>(nv) * nb, 0.0);
  for (int v = 0; v < nv; ++v)
    for (int j = 0; j < k; ++j) out[v * nb + r.bones[v * k + j]] += r.weights[v * k + j];
  return out;
}

TEST(AutoWeights, WindingDoesNotChangeTheWeights) {
  // Reversed faces and every other face reversed give the weights of the
  // outward-wound mesh: the normals come from the shape (one consistent
  // winding per piece, facing away from the bones), not from the winding.
  Mesh clean;
  add_tube(clean, 0, 0, 0.25f, 0, 2, 24, 16);
  const std::vector<float> heads{0, 0, 0, 0, 0, 1}, tails{0, 0, 1, 0, 0, 2};
  const int nv = static_cast<int>(clean.positions.size() / 3);
  const auto want = dense(solve(clean, heads, tails), nv, 2);
  for (int variant : {0, 1}) {
    Mesh m = clean;
    for (size_t t = 0; t < m.triangles.size() / 3; ++t)
      if (variant == 0 || t % 2 == 0) std::swap(m.triangles[3 * t + 1], m.triangles[3 * t + 2]);
    const auto got = dense(solve(m, heads, tails), nv, 2);
    for (size_t i = 0; i < want.size(); ++i)
      ASSERT_NEAR(got[i], want[i], 1e-6) << "variant " << variant << " entry " << i;
  }
}

TEST(AutoWeightsHeat, NearestBoneBehindASurfaceGivesNoHeatToAFartherOne) {
  // A limb around bone 0, and beside it a plate with no bone inside (armour,
  // a pouch): the plate's nearest bone is bone 0, behind the limb's surface.
  // Bone 1 stands in open air beyond the plate, where the plate sees it. The
  // plate must follow the limb (the surface around it), not bone 1: before,
  // the nearest *visible* bone gave its heat, wherever it was.
  Mesh m;
  add_tube(m, 0, 0, 0.25f, 0, 2, 16, 12);
  add_tube(m, 0.45f, 0, 0.1f, 0.6f, 1.4f, 6, 12);
  const std::vector<float> heads{0, 0, 0.1f, 2.0f, 0, 0.1f};
  const std::vector<float> tails{0, 0, 1.9f, 2.0f, 0, 1.9f};
  const int nv = static_cast<int>(m.positions.size() / 3);
  const Result r = solve(m, heads, tails);
  const auto w = dense(r, nv, 2);
  for (int v = 0; v < nv; ++v) EXPECT_GT(w[v * 2], 0.99) << "vertex " << v;
}

TEST(AutoWeightsHeat, APieceOverAnotherSeesItsBonesThroughIt) {
  // A sleeve (a piece of its own) over a limb, across the limb's joint. The
  // segment from a sleeve vertex to its bone crosses the limb's surface:
  // another piece, which hides nothing. Before, it hid the bones from every
  // sleeve vertex, so the sleeve was a piece that no bone reaches, filled with
  // copies of the nearest limb vertices' weights (report: 1 hidden piece, 156
  // copied vertices); now it is solved, blending along the sleeve as the limb
  // does.
  Mesh m;
  add_tube(m, 0, 0, 0.25f, 0, 2, 21, 12);
  const int limb = static_cast<int>(m.positions.size() / 3);
  add_tube(m, 0, 0, 0.32f, 0.5f, 1.5f, 13, 12);
  const std::vector<float> heads{0, 0, 0.1f, 0, 0, 1.0f};
  const std::vector<float> tails{0, 0, 1.0f, 0, 0, 1.9f};
  const std::vector<int32_t> parents{-1, 0};
  const int nv = static_cast<int>(m.positions.size() / 3);
  const Result r = solve(m, heads, tails, 4, &parents);
  EXPECT_EQ(r.report.components, 2);
  EXPECT_EQ(r.report.hidden_components, 0);
  EXPECT_EQ(r.report.copied_vertices, 0);
  EXPECT_EQ(r.report.unseen_vertices, 0);
  const auto w = dense(r, nv, 2);
  // Ring by ring (the caps' centres left out): bone 1's weight grows along
  // the sleeve, from bone 0 at its lower end to bone 1 at its upper one.
  double previous = -1.0;
  for (int ring = 0; ring < 13; ++ring) {
    double sum = 0.0;
    for (int s = 0; s < 12; ++s) sum += w[(limb + ring * 12 + s) * 2 + 1];
    const double mean = sum / 12;
    EXPECT_GE(mean, previous - 1e-6) << "ring " << ring;
    previous = mean;
    if (ring == 0) EXPECT_LT(mean, 0.1);
    if (ring == 12) EXPECT_GT(mean, 0.9);
  }
}

TEST(AutoWeightsHeat, ALeafFoldedBackOverItsParentTakesWhatLiesBeyondTheChain) {
  // A neck bone up a tube, and its child (the head) starting at the neck's
  // top and running back down over it, as the glTF importer makes leaf bones
  // (CesiumMan's head). Every vertex above the neck is nearest to the joint
  // on both, a tie: with the hierarchy the child takes that region (the
  // artist's choice on CesiumMan, 0.94); without it both are sources there,
  // 0.50 / 0.50. Along the overlap the rule changes nothing (there the
  // nearest points are inside the segments).
  Mesh m;
  add_tube(m, 0, 0, 0.25f, 0, 2, 21, 12);
  const std::vector<float> heads{0, 0, 0.1f, 0, 0, 1.2f};
  const std::vector<float> tails{0, 0, 1.2f, 0.002f, 0, 0.1f};
  const std::vector<int32_t> parents{-1, 0};
  const int nv = static_cast<int>(m.positions.size() / 3);
  const auto with = dense(solve(m, heads, tails, 4, &parents), nv, 2);
  const auto without = dense(solve(m, heads, tails, 4), nv, 2);
  int above = 0, along = 0;
  for (int v = 0; v < nv; ++v) {
    const float z = m.positions[3 * v + 2];
    if (z > 1.5f) {
      ++above;
      EXPECT_GT(with[v * 2 + 1], 0.9) << "vertex " << v;
      EXPECT_NEAR(without[v * 2 + 1], 0.5, 0.1) << "vertex " << v;
    } else if (z > 0.3f && z < 0.8f) {
      ++along;
      EXPECT_NEAR(with[v * 2 + 1], without[v * 2 + 1], 0.1) << "vertex " << v;
    }
  }
  EXPECT_GT(above, 50);
  EXPECT_GT(along, 40);
}

TEST(AutoWeightsHeat, JointsOffAParentsSegmentMoveWithTheParent) {
  // A trunk (a tube of radius 0.5) around a pelvis bone that is a short stub
  // pointing back from the centre, as the glTF importer makes Mixamo's Hips:
  // its three children (two legs and the spine) start off its segment. The
  // skin between the stub and those joints moves with the pelvis (a child
  // turns about its own head). With the hierarchy the pelvis owns the
  // connectors from its segment to those heads as sources of its heat; the
  // segments alone (without the hierarchy, and Blender's bone heat) give the
  // band round the hips mostly to the legs and the spine.
  Mesh m;
  add_tube(m, 0, 0, 0.5f, 0, 2, 41, 24);
  const std::vector<float> heads{0, 0, 1.0f,         // 0 pelvis (stub)
                                 0.3f, 0, 0.85f,     // 1 left leg
                                 -0.3f, 0, 0.85f,    // 2 right leg
                                 0, 0, 1.25f};       // 3 spine
  const std::vector<float> tails{0, -0.08f, 1.0f,  0.3f, 0, 0.05f,
                                 -0.3f, 0, 0.05f,  0, 0, 1.95f};
  const std::vector<int32_t> parents{-1, 0, 0, 0};
  const int nv = static_cast<int>(m.positions.size() / 3);
  const auto with = dense(solve(m, heads, tails, 4, &parents), nv, 4);
  const auto without = dense(solve(m, heads, tails, 4), nv, 4);
  double pelvis_with = 0, pelvis_without = 0;
  int band = 0;
  for (int v = 0; v < nv; ++v) {
    const float z = m.positions[3 * v + 2];
    if (z < 0.9f || z > 1.1f) continue;
    ++band;
    pelvis_with += with[v * 4];
    pelvis_without += without[v * 4];
  }
  ASSERT_GT(band, 50);
  pelvis_with /= band;
  pelvis_without /= band;
  EXPECT_GT(pelvis_with, 0.5) << "without the hierarchy " << pelvis_without;
  EXPECT_LT(pelvis_without, 0.35);
  // Far from the hips little changes: the legs' lower parts stay the legs'.
  for (int v = 0; v < nv; ++v)
    if (m.positions[3 * v + 2] < 0.4f)
      EXPECT_GT(with[v * 4 + 1] + with[v * 4 + 2], 0.9) << "vertex " << v;
}

TEST(AutoWeightsHeat, AGameRigsRootOnTheGroundTakesNoneOfTheLegs) {
  // A game rig's root on the ground between the feet, with two children:
  // the pelvis, up between the legs, and a foot IK bone (Unreal's
  // ik_foot_root; glTF importers make every joint a deform bone), so the root
  // owns connectors to both. The one to the pelvis runs up the gap between
  // the legs, outside the mesh, nearer to the inner thighs than their own
  // bones; but their normals face it, and Blender's normal-weighted distance
  // (d / (0.5 (cos + 1.001))) puts it far: the legs stay on the legs (the
  // artist gives the root none).
  Mesh m;
  add_tube(m, 0.2f, 0, 0.12f, 0, 1.05f, 21, 16);   // left leg
  add_tube(m, -0.2f, 0, 0.12f, 0, 1.05f, 21, 16);  // right leg
  add_tube(m, 0, 0, 0.35f, 0.95f, 2, 21, 24);      // trunk
  const std::vector<float> heads{0, 0, 0,          // 0 root, on the ground
                                 0, 0, 1.0f,       // 1 pelvis
                                 0.2f, 0, 0.95f,   // 2 left thigh
                                 -0.2f, 0, 0.95f,  // 3 right thigh
                                 0, 0, 1.15f,      // 4 spine
                                 0.2f, 0, -0.05f}; // 5 foot IK, under the foot
  const std::vector<float> tails{0, 0.1f, 0,   0, 0, 1.15f,  0.2f, 0, 0.05f,
                                 -0.2f, 0, 0.05f,  0, 0, 1.9f,  0.2f, 0.1f, -0.05f};
  const std::vector<int32_t> parents{-1, 0, 1, 1, 1, 0};
  const int nv = static_cast<int>(m.positions.size() / 3);
  const auto w = dense(solve(m, heads, tails, 4, &parents), nv, 6);
  int legs = 0;
  for (int v = 0; v < nv; ++v) {
    const float z = m.positions[3 * v + 2];
    if (z < 0.3f || z > 0.7f) continue;  // below, the foot IK bone's; above, the hip
    ++legs;
    EXPECT_LT(w[v * 6], 0.02) << "vertex " << v;
    EXPECT_GT(w[v * 6 + 2] + w[v * 6 + 3], 0.95) << "vertex " << v;
  }
  EXPECT_GT(legs, 250);
}

TEST(AutoWeightsHeat, ABoneWithOneChildOwnsNoConnector) {
  // A root bone along one side of a tube, with its only child starting off
  // its segment (the Fox's root, through the body, which the artist leaves
  // unweighted): its segment was placed away from that child on purpose, so
  // the hierarchy adds no connector and the weights are those without it.
  Mesh m;
  add_tube(m, 0, 0, 0.5f, 0, 2, 21, 16);
  const std::vector<float> heads{0.2f, 0, 0.1f, 0, 0, 1.0f};
  const std::vector<float> tails{0.2f, 0, 1.9f, 0, 0, 1.9f};
  const std::vector<int32_t> parents{-1, 0};
  const int nv = static_cast<int>(m.positions.size() / 3);
  const Result a = solve(m, heads, tails, 4, &parents), b = solve(m, heads, tails, 4);
  EXPECT_EQ(a.bones, b.bones);
  EXPECT_EQ(a.weights, b.weights);
  EXPECT_EQ(static_cast<int>(a.weights.size()), 4 * nv);
}

TEST(AutoWeightsHeat, BonePokingOutOfItsLimbIsSeenFromInside) {
  // A limb whose second bone leans out through the skin near the tip (rigs
  // often do: arm or tail bones not quite inside the mesh). A vertex on the
  // far side of the limb has its nearest point on that bone outside the skin:
  // the segment to it runs through the limb and leaves it just before the
  // bone. A bone that passes through a piece's surface is not hidden by that
  // piece where the segment leaves it (Blender's bone heat never counts a
  // surface left from inside); before, every vertex on that side (35) had no
  // heat. A piece the bone does not pass through still hides it (the plate
  // of NearestBoneBehindASurfaceGivesNoHeatToAFartherOne, which Blender's
  // rule would let see a far bone through its own back).
  Mesh m;
  add_tube(m, 0, 0, 0.25f, 0, 2, 24, 16);
  const std::vector<float> heads{0, 0, 0.1f, 0, 0, 1.0f};
  const std::vector<float> tails{0, 0, 1.0f, 0.35f, 0, 1.9f};
  const int nv = static_cast<int>(m.positions.size() / 3);
  for (bool reversed : {false, true}) {  // the sides come from the shape, not the winding
    Mesh mm = m;
    if (reversed)
      for (size_t t = 0; t < mm.triangles.size() / 3; ++t)
        std::swap(mm.triangles[3 * t + 1], mm.triangles[3 * t + 2]);
    const Result r = solve(mm, heads, tails);
    EXPECT_EQ(r.report.unseen_vertices, 0) << "reversed " << reversed;
    const auto w = dense(r, nv, 2);
    for (int v = 0; v < nv; ++v)
      if (m.positions[3 * v + 2] > 1.7f) EXPECT_GT(w[v * 2 + 1], 0.99) << "vertex " << v;
  }
}

TEST(AutoWeightsHeat, ThinPartBelongsToTheBoneInsideIt) {
  // A flat fin (an ear, a finger seen edge-on) along +Z, its bone inside it,
  // and a second bone just past the fin's thin edge, outside the surface and
  // nearer to the edge vertices than the fin's own bone is. The edge vertices'
  // normals point away from their own bone's side: Blender's normal-weighted
  // distance keeps them on the fin's bone (the plain distance gave them to
  // the other bone, which they can see).
  Mesh m;
  // fin: a tube squashed in y, wide in x (half width 0.5, half thickness 0.05)
  add_tube(m, 0, 0, 1.0f, 0, 2, 20, 32);
  for (size_t v = 0; v < m.positions.size() / 3; ++v) {
    m.positions[3 * v] *= 0.5f;
    m.positions[3 * v + 1] *= 0.05f;
  }
  const std::vector<float> heads{0, 0, 0.1f, 0.62f, 0.3f, 0.1f};
  const std::vector<float> tails{0, 0, 1.9f, 0.62f, 0.3f, 1.9f};
  const int nv = static_cast<int>(m.positions.size() / 3);
  const auto w = dense(solve(m, heads, tails), nv, 2);
  double on_fin_bone = 0;
  for (int v = 0; v < nv; ++v) on_fin_bone += w[v * 2];
  EXPECT_GT(on_fin_bone / nv, 0.95);
  for (int v = 0; v < nv; ++v) EXPECT_GT(w[v * 2], 0.5) << "vertex " << v;
}

TEST(AutoWeightsLaplacian, WeightsDoNotDependOnTheTriangulation) {
  // One twisted tube around a two-bone chain, its quads split along their
  // short or their long diagonals: the same surface, so the same weights up
  // to the discretization's error. Clamping the long diagonals' negative
  // cotangents at zero (as before) made diffusion follow the triangulation:
  // subdivided characters, whose quads split in two are two thirds obtuse,
  // were weighted further from their artists' weights than Blender's bone
  // heat, which keeps the negative cotangents.
  // Measured: the largest difference of a weight 0.0020, then 0.0005 with
  // twice the rings and segments (the error of the discretization, a quarter
  // at half the edge length); with the clamp 0.034, then 0.043.
  const std::vector<float> heads{0, 0, 0, 0, 0, 1}, tails{0, 0, 1, 0, 0, 2};
  double coarse = 0;
  for (int refine : {1, 2}) {
    Mesh short_split, long_split;
    add_twisted_tube(short_split, 0.25f, 0, 2, 24 * refine, 16 * refine, false);
    add_twisted_tube(long_split, 0.25f, 0, 2, 24 * refine, 16 * refine, true);
    const int nv = static_cast<int>(short_split.positions.size() / 3);
    const auto a = dense(solve(short_split, heads, tails), nv, 2);
    const auto b = dense(solve(long_split, heads, tails), nv, 2);
    double worst = 0;
    for (int v = 0; v < nv; ++v) worst = std::max(worst, std::abs(a[v * 2] - b[v * 2]));
    EXPECT_LT(worst, 0.01) << "refined " << refine << "x";
    if (refine == 1) coarse = worst;
    else EXPECT_LT(worst, 0.5 * coarse) << "the triangulations' weights do not converge";
  }
}

TEST(AutoWeightsPruning, PrunedWeightGoesToTheKeptBoneNearestInTheHierarchy) {
  // A tube around a chain of four bones, pruned to two: a vertex's pruned
  // weight goes to the kept bone whose motion differs least from the pruned
  // one's there (in a chain: the sum of the vertex's distances to the heads
  // of the bones between them), so each weight is the unpruned one plus
  // what it receives. Without the hierarchy the two kept weights are scaled
  // to one instead, which the test tells apart.
  // Short bones in a wide tube, so that many vertices get heat from three or
  // four of them.
  Mesh m;
  constexpr float kLength = 0.3f;
  add_tube(m, 0, 0, 0.5f, 0, 4 * kLength, 24, 12);
  const int nv = static_cast<int>(m.positions.size() / 3), nb = 4;
  std::vector<float> heads, tails;
  for (int b = 0; b < nb; ++b) {
    heads.insert(heads.end(), {0, 0, kLength * b});
    tails.insert(tails.end(), {0, 0, kLength * (b + 1)});
  }
  const std::vector<int32_t> chain{-1, 0, 1, 2};
  const auto all = dense(solve(m, heads, tails, 4), nv, nb, 4);
  const auto tree = dense(solve(m, heads, tails, 2, &chain), nv, nb, 2);
  const auto scaled = dense(solve(m, heads, tails, 2), nv, nb, 2);
  int pruned = 0;
  double tree_vs_scaled = 0;
  for (int v = 0; v < nv; ++v) {
    const double* u = &all[v * nb];
    std::array<int, 4> order{0, 1, 2, 3};
    std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return u[a] > u[b]; });
    std::array<double, 4> want{};
    const int a = order[0], b = order[1];
    want[a] = u[a];
    want[b] = u[b];
    const float* p = &m.positions[3 * v];
    auto cost = [&](int x, int y) {  // heads strictly above min(x, y), up to max(x, y)
      double c = 0;
      for (int j = std::min(x, y) + 1; j <= std::max(x, y); ++j)
        c += std::hypot(p[0], p[1], p[2] - kLength * j);
      return c;
    };
    for (int j : {order[2], order[3]}) {
      if (u[j] <= 1e-6) continue;
      ++pruned;
      want[cost(j, a) <= cost(j, b) ? a : b] += u[j];
    }
    for (int j = 0; j < nb; ++j) {
      ASSERT_NEAR(tree[v * nb + j], want[j], 1e-5) << "vertex " << v << " bone " << j;
      tree_vs_scaled = std::max(tree_vs_scaled, std::abs(tree[v * nb + j] - scaled[v * nb + j]));
    }
  }
  EXPECT_GT(pruned, nv / 4);  // many vertices had more than two bones
  EXPECT_GT(tree_vs_scaled, 0.05);
}

TEST(AutoWeightsPruning, ParentsOutOfRangeOrInACycleAreRefused) {
  Mesh m;
  add_tube(m, 0, 0, 0.25f, 0, 2, 8, 8);
  const std::vector<float> heads{0, 0, 0, 0, 0, 1, 0, 0, 2}, tails{0, 0, 1, 0, 0, 2, 0, 0, 3};
  for (const std::vector<int32_t>& bad :
       {std::vector<int32_t>{-1, 0, 3}, std::vector<int32_t>{-2, 0, 1},
        std::vector<int32_t>{2, 0, 1}, std::vector<int32_t>{-1, 1, 0}}) {
    try {
      solve(m, heads, tails, 2, &bad);
      ADD_FAILURE() << "parents " << bad[0] << " " << bad[1] << " " << bad[2] << " accepted";
    } catch (const InvalidArgument& e) {
      EXPECT_NE(std::string(e.what()).find("bone_parents"), std::string::npos) << e.what();
    }
  }
}

}  // namespace
}  // namespace skinkit
