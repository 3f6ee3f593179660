// SPDX-License-Identifier: GPL-3.0-or-later
#include "skinkit/influences.hpp"

#include <algorithm>
#include <cmath>
#include <string>
#include <utility>
#include <vector>

#include "skinkit/error.hpp"

namespace skinkit {
namespace {

std::string at(int32_t vertex, int32_t entry) {
  return "vertex " + std::to_string(vertex) + " (entry " + std::to_string(entry) + ")";
}

}  // namespace

PackedInfluences pack_influences(const SparseInfluences& in, int32_t num_bones,
                                 int32_t max_influences, int32_t rest_slot,
                                 bool smooth_pruning) {
  const int32_t nv = in.num_vertices;
  if (nv < 0) throw InvalidArgument("num_vertices must be >= 0");
  if (nv > 0 && (!in.offsets || !in.bones || !in.weights))
    throw InvalidArgument("bone_indices/bone_weights: null pointer");
  if (nv > 0 && in.offsets[0] != 0)
    throw InvalidArgument("influence offsets must start at 0");
  // Every offset before any entry: bones and weights hold offsets[V]
  // entries, so an inner offset past that (the offsets then decrease later)
  // would have an earlier vertex read beyond their end.
  for (int32_t v = 0; v < nv; ++v)
    if (in.offsets[v + 1] < in.offsets[v])
      throw InvalidArgument("influence offsets decrease at vertex " + std::to_string(v));

  // Pass 1: validate, and find the largest number of distinct non-zero
  // influences of any vertex (a repeated bone is one influence: its
  // weights are summed below).
  int32_t max_count = 0;
  std::vector<int32_t> distinct;  // bind time only
  for (int32_t v = 0; v < nv; ++v) {
    const int32_t b = in.offsets[v], e = in.offsets[v + 1];
    distinct.clear();
    for (int32_t j = b; j < e; ++j) {
      const int32_t bone = in.bones[j];
      const float w = in.weights[j];
      if (bone < 0 || bone >= num_bones)
        throw InvalidArgument("bone_indices: " + at(v, j - b) + " refers to bone " +
                              std::to_string(bone) + ", but there are " +
                              std::to_string(num_bones) + " bones");
      if (!std::isfinite(w))
        throw InvalidArgument("bone_weights: " + at(v, j - b) + " is not finite");
      if (w < 0.0f)
        throw InvalidArgument("bone_weights: " + at(v, j - b) + " is negative (" +
                              std::to_string(w) + ")");
      if (w > 0.0f) distinct.push_back(bone);
    }
    std::sort(distinct.begin(), distinct.end());
    const auto count = std::unique(distinct.begin(), distinct.end()) - distinct.begin();
    max_count = std::max(max_count, static_cast<int32_t>(count));
  }

  PackedInfluences out;
  out.num_vertices = nv;
  int32_t k = max_influences > 0 ? std::min(max_influences, max_count) : max_count;
  k = std::max(k, 1);
  out.per_vertex = k;
  out.bones.assign(static_cast<size_t>(nv) * k, 0);
  out.weights.assign(static_cast<size_t>(nv) * k, 0.0f);

  // (weight, bone), bind time only. Double: repeated bones are summed, and
  // two finite float weights can sum past FLT_MAX (then inf / inf = NaN).
  std::vector<std::pair<double, int32_t>> scratch;
  for (int32_t v = 0; v < nv; ++v) {
    scratch.clear();
    for (int32_t j = in.offsets[v]; j < in.offsets[v + 1]; ++j)
      if (in.weights[j] > 0.0f) scratch.emplace_back(in.weights[j], in.bones[j]);
    // Merge duplicate bones (sum their weights).
    std::sort(scratch.begin(), scratch.end(),
              [](const auto& a, const auto& b) { return a.second < b.second; });
    size_t n = 0;
    for (size_t j = 0; j < scratch.size(); ++j) {
      if (n > 0 && scratch[n - 1].second == scratch[j].second)
        scratch[n - 1].first += scratch[j].first;
      else
        scratch[n++] = scratch[j];
    }
    scratch.resize(n);
    // Heaviest first; ties by bone index, so the result never depends on
    // input order.
    std::sort(scratch.begin(), scratch.end(), [](const auto& a, const auto& b) {
      return a.first != b.first ? a.first > b.first : a.second < b.second;
    });
    double total = 0.0;
    for (const auto& p : scratch) total += p.first;

    int32_t* bones = &out.bones[static_cast<size_t>(v) * k];
    float* weights = &out.weights[static_cast<size_t>(v) * k];
    if (!(total > kMinTotalWeight)) {
      bones[0] = rest_slot;
      weights[0] = 1.0f;
      for (int32_t j = 1; j < k; ++j) bones[j] = rest_slot;
      ++out.rest_vertices;
      continue;
    }
    const int32_t kept = std::min<int32_t>(k, static_cast<int32_t>(scratch.size()));
    if (static_cast<int32_t>(scratch.size()) > k) ++out.pruned_vertices;
    // Continuous pruning: subtract the largest dropped weight from the kept
    // ones, so a weight reaches zero exactly where its bone leaves the top K
    // and the surface does not crease there. (If that leaves nothing, the
    // kept weights are used as they are.)
    const double floor = smooth_pruning && static_cast<int32_t>(scratch.size()) > k
                             ? scratch[k].first / total
                             : 0.0;
    double kept_total = 0.0, reduced_total = 0.0;
    for (int32_t j = 0; j < kept; ++j) {
      kept_total += scratch[j].first;
      reduced_total += std::max(0.0, scratch[j].first / total - floor);
    }
    const bool reduce = floor > 0.0 && reduced_total > 1e-12;
    for (int32_t j = 0; j < k; ++j) {
      if (j < kept) {
        bones[j] = scratch[j].second;
        weights[j] = reduce ? static_cast<float>(std::max(0.0, scratch[j].first / total - floor) /
                                                 reduced_total)
                            : static_cast<float>(scratch[j].first / kept_total);
      } else {
        bones[j] = scratch[0].second;
        weights[j] = 0.0f;
      }
    }
  }
  return out;
}

}  // namespace skinkit
