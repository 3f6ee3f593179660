// SPDX-License-Identifier: GPL-3.0-or-later
// Analytic inverse kinematics: exact two-bone IK (pole, twist, soft IK,
// stretch, FK/IK weight) and aim (look-at) for one bone.
//
// In the manner of ozz-animation's IKTwoBoneJob / IKAimJob: a job is a struct
// of inputs with defaults and caller-owned outputs; validate() checks every
// precondition and run() refuses a job that fails it. Closed form, single
// pass, no allocation, deterministic; double precision throughout.
//
// Spaces: "armature space" is the armature object's own space (Blender: armature object
// space); "local" is a bone's own frame (Blender: bones point along local +Y).
// Quaternions are glm::dquat (w, x, y, z); outputs have w >= 0.
#pragma once

#include <glm/gtc/quaternion.hpp>
#include <glm/vec3.hpp>

namespace skinkit {

// Two-bone IK on a root (hip/shoulder) -> mid (knee/elbow) -> end
// (ankle/wrist) chain, given by its joint positions.
//
// Solution: the end is put at root + d' * u, u the unit root->target
// direction and d' the effective distance below; the mid joint at its
// bone-length distances, in the plane of root, target and pole, on the
// pole's side of the root->target line, turned by `twist` about u.
//
// Soft IK and stretch, with chain length L = l1 + l2 and target distance d:
//  - soft(d) = d for d <= ds = L * (1 - soften), and
//    ds + (L - ds) * (1 - exp(-(d - ds) / (L - ds))) beyond (it tends to L,
//    never reaching it, C1 at ds); soften = 0 is hard IK: soft(d) = min(d, L).
//  - stretch s = clamp(d / soft(d), 1, max_stretch): the bones grow
//    uniformly to make up what the softening (or the chain's length) leaves
//    short, so with enough stretch the end reaches the target while the knee
//    keeps the soft angle (the triangle is soft's, scaled by s). Beyond
//    max_stretch the end falls behind: d' = min(d, s * soft(d)).
//  - the reach of the stretched chain is [|s l1 - s l2|, s L]: a nearer
//    target folds the chain (the end at the nearest reachable point on u).
// Both s and d' are continuous and monotonic in d.
//
// Singular cases (deterministic, NaN-free):
//  - target at the root (d <= 1e-12 L): u falls back to the input root->end
//    direction, else root->mid;
//  - pole on the root->target line (or at the root): the bend direction falls
//    back to the input mid joint's side of the line, else u x (input hinge
//    axis or bend_axis), else a fixed perpendicular of u (the world axis
//    least aligned with u, made perpendicular). The chain flips only there.
//  - straight input limb: the input hinge axis (needed for the rotations
//    only) is bend_axis made perpendicular to the upper bone, else the
//    solved hinge axis made perpendicular to it (the smallest rotation), else
//    a fixed perpendicular.
struct TwoBoneIKJob {
  // --- Inputs. Positions and directions in armature space. ---
  glm::dvec3 root{0.0, 0.0, 0.0};  // start joint: head of the upper bone
  glm::dvec3 mid{0.0, 1.0, 0.0};   // middle joint: tail of upper, head of lower
  glm::dvec3 end{0.0, 2.0, 0.0};   // end joint: tail of the lower bone
  glm::dvec3 target{0.0, 2.0, 0.0};  // where the end joint should go
  // Pole target: a position; the mid joint goes to its side of the
  // root->target line (only its component perpendicular to that line counts).
  // For a pole direction v, pass root + v.
  glm::dvec3 pole{0.0, 0.0, 1.0};
  // Optional hinge axis of the input pose (the direction about which a
  // positive rotation closes the knee: (mid - root) x (end - mid) when bent);
  // only used when the input limb is straight. Zero: none.
  glm::dvec3 bend_axis{0.0, 0.0, 0.0};
  double twist = 0.0;        // radians, right-handed about root->target
  double soften = 0.0;       // [0, 1]: fraction of L over which soft IK eases
  double max_stretch = 1.0;  // >= 1: largest bone length ratio (1: rigid)
  // [0, 1]: 0 = the input (FK) pose exactly, 1 = full IK. In between, each
  // joint's own correction (the root's, then the knee's relative to it) is
  // slerped from identity and the stretch lerped from 1, as an FK/IK blend
  // of local rotations does; the positions follow from them.
  double weight = 1.0;

  // --- Outputs, caller-owned. out_mid and out_end are required. ---
  glm::dvec3* out_mid = nullptr;  // solved mid joint, armature space
  glm::dvec3* out_end = nullptr;  // solved end joint, armature space
  // Armature-space delta rotations of each bone: the solved upper bone is
  // out_root_rotation applied to the input one about the root, (mid' - root)
  // = stretch * R_root (mid - root); the solved lower bone likewise,
  // (end' - mid') = stretch * R_mid (end - mid). R_mid includes R_root: the
  // knee's own hinge correction is conj(R_root) * R_mid (a rotation about the
  // input hinge axis). Both map the input hinge axis to the solved one, so no
  // bone rolls about its own length beyond what the chain plane asks.
  glm::dquat* out_root_rotation = nullptr;  // optional
  glm::dquat* out_mid_rotation = nullptr;   // optional
  double* out_stretch = nullptr;  // optional: the bone length ratio applied
  // Optional: the output end lies within 1e-9 L (plus coordinate rounding)
  // of the target. False when soft IK holds the end back, the target is out
  // of reach, or weight < 1 leaves the end short.
  bool* out_reached = nullptr;

  // nullptr if the job can run, else a static message naming the offending
  // field as the Python API spells it ("soften: ...").
  // Checks: every input finite; soften and weight in [0, 1]; max_stretch >= 1;
  // both bones longer than 1e-9 of the chain (and the chain longer than
  // 1e-100); out_mid and out_end not null.
  const char* validate() const noexcept;
  // Solves; throws InvalidArgument with validate()'s message (writing
  // nothing) when the job is invalid.
  void run() const;
};

// Aim (look-at) for one bone: the rotation that makes the bone's forward
// axis, cast from the offset point, pass through the target, rolled about
// the joint->target axis so that the up axis is as close to the pole as it
// can be (with offset zero and up perpendicular to forward: up lies in the
// plane of forward and pole, on the pole's side).
//
// Singular cases: target on the joint: identity (not reached). Offset point
// farther from the forward line than the target is from the joint: the best
// direction (the end of the offset's perpendicular part), not reached.
// Pole parallel to the joint->target axis, or zero: the roll keeps the
// input's up as it is, as nearly as it can.
struct AimJob {
  // --- Inputs ---
  glm::dvec3 joint{0.0, 0.0, 0.0};         // joint position, armature space
  glm::dquat joint_rotation{1.0, 0.0, 0.0, 0.0};  // joint's rotation, armature space (unit)
  glm::dvec3 target{0.0, 1.0, 0.0};        // armature space
  glm::dvec3 forward{0.0, 1.0, 0.0};       // aim axis, joint local space (any length > 0)
  glm::dvec3 up{0.0, 0.0, 1.0};            // joint local space, not parallel to forward
  glm::dvec3 pole{0.0, 0.0, 1.0};          // wanted up direction, armature space
  glm::dvec3 offset{0.0, 0.0, 0.0};        // forward ray origin, joint local space
  double weight = 1.0;                      // [0, 1]

  // --- Outputs, caller-owned ---
  // Required: armature-space correction q; the aimed joint's armature-space
  // rotation is q * joint_rotation. Weighted by slerp from identity.
  glm::dquat* out_rotation = nullptr;
  // Optional: the forward ray from the offset point (weight 1) passes through
  // the target.
  bool* out_reached = nullptr;

  // nullptr or a static message naming the field: inputs finite,
  // joint_rotation unit within 1e-3, forward and up non-zero and not
  // parallel, weight in [0, 1], out_rotation not null.
  const char* validate() const noexcept;
  // Throws InvalidArgument (writing nothing) when validate() fails.
  void run() const;
};

}  // namespace skinkit
