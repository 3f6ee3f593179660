/* SPDX-License-Identifier: GPL-3.0-or-later
 * SkinKit subdivision: Catmull-Clark refinement of a skinned cage with
 * OpenSubdiv stencil tables built once per topology. A separate library
 * (libskinkit_osd.so, linked to OpenSubdiv's libosdCPU) so that the main
 * library stays free of dependencies. Same rules as skinkit_c.h. */
#ifndef SKINKIT_OSD_H
#define SKINKIT_OSD_H

#include <stdint.h>

#if defined(_WIN32)
#define SKINKIT_OSD_API __declspec(dllexport)
#else
#define SKINKIT_OSD_API __attribute__((visibility("default")))
#endif

#ifdef __cplusplus
extern "C" {
#endif

typedef struct skinkit_subdivider skinkit_subdivider;

/* Boundary rules, as Blender's Subdivision Surface "Boundary Smooth". */
enum skinkit_osd_boundary {
  SKINKIT_OSD_BOUNDARY_ALL = 0,              /* smooth all boundaries (edge only) */
  SKINKIT_OSD_BOUNDARY_PRESERVE_CORNERS = 1  /* keep corners sharp */
};

/* Builds the refiner and the stencils: num_vertices control points,
 * num_faces faces with face_sizes[f] vertices each (face_indices, in order);
 * num_creases edges (crease_edges: pairs of vertex indices) with sharpness
 * crease_weights in [0, 1] (Blender's edge crease; 1 is infinitely sharp);
 * level >= 1. */
SKINKIT_OSD_API int32_t skinkit_subdivider_create(int32_t num_vertices, int32_t num_faces,
                                                  const int32_t* face_sizes,
                                                  const int32_t* face_indices,
                                                  int32_t num_creases,
                                                  const int32_t* crease_edges,
                                                  const float* crease_weights, int32_t level,
                                                  int32_t boundary, skinkit_subdivider** out);
SKINKIT_OSD_API void skinkit_subdivider_destroy(skinkit_subdivider* s);
/* Refined vertex and face (quad) counts. */
SKINKIT_OSD_API int32_t skinkit_subdivider_info(const skinkit_subdivider* s,
                                                int32_t* num_vertices, int32_t* num_faces);
/* The refined quads: num_faces by 4 vertex indices. */
SKINKIT_OSD_API int32_t skinkit_subdivider_faces(const skinkit_subdivider* s, int32_t* out);
/* cage: control points by 3 float; out: refined vertices by 3 float. */
SKINKIT_OSD_API int32_t skinkit_subdivider_apply(const skinkit_subdivider* s, const float* cage,
                                                 float* out);
SKINKIT_OSD_API const char* skinkit_osd_last_error(void);

#ifdef __cplusplus
}
#endif

#endif /* SKINKIT_OSD_H */
