// SPDX-License-Identifier: GPL-3.0-or-later
#include "skinkit_osd.h"

#include <memory>
#include <new>
#include <stdexcept>
#include <string>
#include <vector>

#include <opensubdiv/far/stencilTable.h>
#include <opensubdiv/far/stencilTableFactory.h>
#include <opensubdiv/far/topologyDescriptor.h>
#include <opensubdiv/far/topologyRefinerFactory.h>

#include "skinkit/parallel.hpp"

using namespace OpenSubdiv;

// The stencil table as OpenSubdiv's factory makes it, StencilTableReal<float>:
// its StencilTable wrapper static_casts that object to a derived type it is
// not (undefined behaviour, which UBSan reports), and deleting it through
// that type would be another.
using Stencils = Far::StencilTableReal<float>;
using StencilFactory = Far::StencilTableFactoryReal<float>;

struct skinkit_subdivider {
  int32_t control = 0;
  std::vector<int32_t> faces;  // refined quads
  std::unique_ptr<const Stencils> stencils;
};

namespace {

thread_local std::string g_error;

template <class F>
int32_t guarded(F&& f) noexcept {
  try {
    f();
    g_error.clear();
    return 0;
  } catch (const std::invalid_argument& e) {
    g_error = e.what();
    return 1;
  } catch (const std::bad_alloc&) {
    g_error = "out of memory";
    return 2;
  } catch (const std::exception& e) {
    g_error = e.what();
    return 3;
  } catch (...) {
    g_error = "unknown internal error";
    return 3;
  }
}

void require(bool ok, const char* message) {
  if (!ok) throw std::invalid_argument(message);
}

}  // namespace

extern "C" {

int32_t skinkit_subdivider_create(int32_t num_vertices, int32_t num_faces, const int32_t* face_sizes,
                                  const int32_t* face_indices, int32_t num_creases,
                                  const int32_t* crease_edges, const float* crease_weights,
                                  int32_t level, int32_t boundary, skinkit_subdivider** out) {
  return guarded([&] {
    require(out != nullptr, "out: null pointer");
    *out = nullptr;
    require(num_vertices > 0 && num_faces > 0, "faces: the cage has no faces");
    require(face_sizes && face_indices, "faces: null pointer");
    require(level >= 1 && level <= 6, "level: must be in [1, 6]");
    require(boundary == 0 || boundary == 1, "boundary: unknown rule");
    int64_t total = 0;
    for (int32_t f = 0; f < num_faces; ++f) {
      require(face_sizes[f] >= 3, "faces: a face has fewer than 3 vertices");
      total += face_sizes[f];
    }
    for (int64_t i = 0; i < total; ++i)
      require(face_indices[i] >= 0 && face_indices[i] < num_vertices,
              "faces: a vertex index is out of range");
    require(num_creases >= 0, "creases: negative count");
    require(num_creases == 0 || (crease_edges && crease_weights), "creases: null pointer");
    std::vector<float> sharpness(num_creases);
    for (int32_t c = 0; c < num_creases; ++c) {
      require(crease_edges[2 * c] >= 0 && crease_edges[2 * c] < num_vertices &&
                  crease_edges[2 * c + 1] >= 0 && crease_edges[2 * c + 1] < num_vertices,
              "creases: a vertex index is out of range");
      // Blender maps crease c in [0, 1] to OpenSubdiv sharpness 10 c.
      sharpness[c] = 10.0f * std::min(1.0f, std::max(0.0f, crease_weights[c]));
    }
    Far::TopologyDescriptor desc;
    desc.numVertices = num_vertices;
    desc.numFaces = num_faces;
    desc.numVertsPerFace = face_sizes;
    desc.vertIndicesPerFace = face_indices;
    desc.numCreases = num_creases;
    desc.creaseVertexIndexPairs = crease_edges;
    desc.creaseWeights = sharpness.data();
    Sdc::Options sdc;
    sdc.SetVtxBoundaryInterpolation(boundary == 0 ? Sdc::Options::VTX_BOUNDARY_EDGE_ONLY
                                                  : Sdc::Options::VTX_BOUNDARY_EDGE_AND_CORNER);
    sdc.SetCreasingMethod(Sdc::Options::CREASE_UNIFORM);
    using Factory = Far::TopologyRefinerFactory<Far::TopologyDescriptor>;
    std::unique_ptr<Far::TopologyRefiner> refiner(
        Factory::Create(desc, Factory::Options(Sdc::SCHEME_CATMARK, sdc)));
    require(refiner != nullptr, "faces: OpenSubdiv refused the topology (non-manifold?)");
    Far::TopologyRefiner::UniformOptions uniform(level);
    uniform.fullTopologyInLastLevel = true;
    refiner->RefineUniform(uniform);
    StencilFactory::Options options;
    options.generateIntermediateLevels = false;
    options.generateOffsets = true;
    auto s = std::make_unique<skinkit_subdivider>();
    s->control = num_vertices;
    s->stencils.reset(StencilFactory::Create(*refiner, options));
    const Far::TopologyLevel& last = refiner->GetLevel(level);
    s->faces.reserve(4 * static_cast<size_t>(last.GetNumFaces()));
    for (int f = 0; f < last.GetNumFaces(); ++f) {
      const Far::ConstIndexArray v = last.GetFaceVertices(f);
      require(v.size() == 4, "faces: a refined face is not a quad");
      for (int k = 0; k < 4; ++k) s->faces.push_back(v[k]);
    }
    *out = s.release();
  });
}

void skinkit_subdivider_destroy(skinkit_subdivider* s) { delete s; }

int32_t skinkit_subdivider_info(const skinkit_subdivider* s, int32_t* num_vertices,
                                int32_t* num_faces) {
  return guarded([&] {
    require(s != nullptr, "subdivider: null handle");
    if (num_vertices) *num_vertices = s->stencils->GetNumStencils();
    if (num_faces) *num_faces = static_cast<int32_t>(s->faces.size() / 4);
  });
}

int32_t skinkit_subdivider_faces(const skinkit_subdivider* s, int32_t* out) {
  return guarded([&] {
    require(s != nullptr && out != nullptr, "subdivider: null pointer");
    std::copy(s->faces.begin(), s->faces.end(), out);
  });
}

int32_t skinkit_subdivider_apply(const skinkit_subdivider* s, const float* cage, float* out) {
  return guarded([&] {
    require(s != nullptr && cage != nullptr && out != nullptr, "subdivider: null pointer");
    const Stencils& t = *s->stencils;
    const int* sizes = t.GetSizes().data();
    const Far::Index* offsets = t.GetOffsets().data();
    const Far::Index* indices = t.GetControlIndices().data();
    const float* weights = t.GetWeights().data();
    skinkit::parallel_for(t.GetNumStencils(), 4096, 0, [=](int64_t begin, int64_t end) {
      for (int64_t i = begin; i < end; ++i) {
        float x = 0, y = 0, z = 0;
        const int n = sizes[i];
        const Far::Index o = offsets[i];
        for (int j = 0; j < n; ++j) {
          const float w = weights[o + j];
          const float* p = cage + 3 * static_cast<size_t>(indices[o + j]);
          x += w * p[0];
          y += w * p[1];
          z += w * p[2];
        }
        out[3 * i] = x;
        out[3 * i + 1] = y;
        out[3 * i + 2] = z;
      }
    });
  });
}

const char* skinkit_osd_last_error(void) { return g_error.c_str(); }

}  // extern "C"
