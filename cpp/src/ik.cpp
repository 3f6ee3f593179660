// SPDX-License-Identifier: GPL-3.0-or-later
// Analytic two-bone IK and aim; see ik.hpp for the conventions.
// The two-bone construction is the classic law-of-cosines solution (the mid
// joint on the intersection of the two bone spheres, disambiguated by the
// pole), built from positions rather than accumulated rotations so that the
// end lands on the target to rounding; soft IK follows Andy Nicholas'
// exponential easing (softimageblog.com, "Soft IK"), with stretch making up
// the distance the easing holds back.
#include "skinkit/ik.hpp"

#include <algorithm>
#include <cmath>
#include <utility>

#include <glm/geometric.hpp>
#include <glm/mat3x3.hpp>

#include "skinkit/error.hpp"

namespace skinkit {
namespace {

using glm::dquat;
using glm::dvec3;

bool finite(const dvec3& v) {
  return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z);
}

bool finite(const dquat& q) {
  return std::isfinite(q.w) && std::isfinite(q.x) && std::isfinite(q.y) && std::isfinite(q.z);
}

// Square root of x >= 0, NaN for NaN: the guard lets the compiler use the
// bare instruction (no errno path, no libm call).
inline double root_of(double x) { return x >= 0.0 ? std::sqrt(x) : x; }
inline double norm(const dvec3& v) { return root_of(glm::dot(v, v)); }
inline double norm(const dquat& q) { return root_of(glm::dot(q, q)); }

double max_abs(const dvec3& v) { return std::max({std::abs(v.x), std::abs(v.y), std::abs(v.z)}); }

// The part of v perpendicular to the unit vector u.
dvec3 perpendicular_part(const dvec3& v, const dvec3& u) { return v - glm::dot(v, u) * u; }

// A unit vector perpendicular to the unit vector u, chosen the same way for
// the same u: the world axis least aligned with u, made perpendicular.
dvec3 any_perpendicular(const dvec3& u) {
  const dvec3 a = glm::abs(u);
  dvec3 axis(0.0);
  if (a.x <= a.y && a.x <= a.z)
    axis.x = 1.0;
  else if (a.y <= a.z)
    axis.y = 1.0;
  else
    axis.z = 1.0;
  return glm::normalize(perpendicular_part(axis, u));
}

// Unit v / |v| if |v| > threshold, else false.
bool normalized_if_above(const dvec3& v, double threshold, dvec3* out) {
  const double len = norm(v);
  if (!(len > threshold)) return false;
  *out = v / len;
  return true;
}

// The same rotation with w >= 0.
dquat canonical(const dquat& q) { return q.w < 0.0 ? -q : q; }

// The rotation taking the orthonormal frame (a1, a2, a1 x a2) to
// (b1, b2, b1 x b2): unit a1, b1; unit a2 perpendicular to a1, b2 to b1.
dquat frame_rotation(const dvec3& a1, const dvec3& a2, const dvec3& b1, const dvec3& b2) {
  const glm::dmat3 from(a1, a2, glm::cross(a1, a2));  // columns
  const glm::dmat3 to(b1, b2, glm::cross(b1, b2));
  const glm::dmat3 m = to * glm::transpose(from);  // m[column][row]
  // Shepperd's method: the largest of 4w^2, 4x^2, 4y^2, 4z^2 gives the
  // accurate square root.
  const double t = m[0][0] + m[1][1] + m[2][2];
  dquat q;
  if (t >= m[0][0] && t >= m[1][1] && t >= m[2][2]) {
    const double r = root_of(1.0 + t), s = 0.5 / r;
    q = dquat(0.5 * r, (m[1][2] - m[2][1]) * s, (m[2][0] - m[0][2]) * s, (m[0][1] - m[1][0]) * s);
  } else if (m[0][0] >= m[1][1] && m[0][0] >= m[2][2]) {
    const double r = root_of(1.0 + m[0][0] - m[1][1] - m[2][2]), s = 0.5 / r;
    q = dquat((m[1][2] - m[2][1]) * s, 0.5 * r, (m[0][1] + m[1][0]) * s, (m[2][0] + m[0][2]) * s);
  } else if (m[1][1] >= m[2][2]) {
    const double r = root_of(1.0 - m[0][0] + m[1][1] - m[2][2]), s = 0.5 / r;
    q = dquat((m[2][0] - m[0][2]) * s, (m[0][1] + m[1][0]) * s, 0.5 * r, (m[1][2] + m[2][1]) * s);
  } else {
    const double r = root_of(1.0 - m[0][0] - m[1][1] + m[2][2]), s = 0.5 / r;
    q = dquat((m[0][1] - m[1][0]) * s, (m[2][0] + m[0][2]) * s, (m[1][2] + m[2][1]) * s, 0.5 * r);
  }
  // Unit to rounding even when a frame is orthonormal only to ~1e-9 (a bone
  // 1e-8 of the chain's length, solved by cancellation): the outputs are
  // documented unit. |q| >= 1/2 here (its largest component is 0.5 r, r >= 1).
  return canonical(q * (1.0 / norm(q)));
}

// Unit v made perpendicular to the unit u (v not parallel to u).
dvec3 orthonormal_to(const dvec3& v, const dvec3& u) {
  return glm::normalize(perpendicular_part(v, u));
}

// slerp(identity, q, t) for a unit q with q.w >= 0: the same axis, t times
// the angle.
dquat scale_rotation(const dquat& q, double t) {
  const dvec3 v(q.x, q.y, q.z);
  const double s = norm(v);
  if (s == 0.0) return dquat(1.0, 0.0, 0.0, 0.0);
  const double half = std::atan2(s, q.w) * t;
  const dvec3 axis = v / s;
  const double sh = std::sin(half);
  return dquat(std::cos(half), sh * axis.x, sh * axis.y, sh * axis.z);
}

// --- Two-bone IK -------------------------------------------------------------

// validate()'s checks, also giving the bone lengths to run().
const char* check_two_bone(const TwoBoneIKJob& j, double* upper_length, double* lower_length) {
  if (!finite(j.root)) return "root: not finite";
  if (!finite(j.mid)) return "mid: not finite";
  if (!finite(j.end)) return "end: not finite";
  if (!finite(j.target)) return "target: not finite";
  if (!finite(j.pole)) return "pole: not finite";
  if (!finite(j.bend_axis)) return "bend_axis: not finite";
  if (!std::isfinite(j.twist)) return "twist: not finite";
  if (!(j.soften >= 0.0 && j.soften <= 1.0)) return "soften: must be in [0, 1]";
  if (!(j.max_stretch >= 1.0 && std::isfinite(j.max_stretch)))
    return "max_stretch: must be finite and >= 1";
  if (!(j.weight >= 0.0 && j.weight <= 1.0)) return "weight: must be in [0, 1]";
  const double l1 = norm(j.mid - j.root), l2 = norm(j.end - j.mid);
  const double chain = l1 + l2;
  if (!std::isfinite(chain)) return "mid: the chain is too long to measure";
  if (!(chain > 1e-100) || !(l1 > 1e-9 * chain))
    return "mid: the upper bone (root to mid) has zero length";
  if (!(l2 > 1e-9 * chain)) return "end: the lower bone (mid to end) has zero length";
  if (j.out_mid == nullptr) return "out_mid: null pointer";
  if (j.out_end == nullptr) return "out_end: null pointer";
  *upper_length = l1;
  *lower_length = l2;
  return nullptr;
}

}  // namespace

const char* TwoBoneIKJob::validate() const noexcept {
  double l1, l2;
  return check_two_bone(*this, &l1, &l2);
}

void TwoBoneIKJob::run() const {
  double l1, l2;
  if (const char* message = check_two_bone(*this, &l1, &l2)) throw InvalidArgument(message);
  const dvec3 upper = mid - root, lower = end - mid;  // input bones, armature space
  const double chain = l1 + l2;
  const dvec3 e1 = upper / l1, e2 = lower / l2;

  // Input hinge axis (unit, perpendicular to e1), if the input pose has one.
  dvec3 hinge_in(0.0);
  const bool bent = normalized_if_above(glm::cross(e1, e2), 1e-9, &hinge_in);
  bool has_hinge_in = bent;
  if (!bent && bend_axis != dvec3(0.0))
    has_hinge_in = normalized_if_above(perpendicular_part(glm::normalize(bend_axis), e1), 1e-9,
                                       &hinge_in);

  // Unit root->target direction u and distance d.
  const dvec3 to_target = target - root;
  double d = norm(to_target);
  dvec3 u;
  if (d > 1e-12 * chain) {
    u = to_target / d;
  } else {
    d = 0.0;
    if (!normalized_if_above(end - root, 1e-12 * chain, &u)) u = e1;
  }

  // Soft IK, then stretch (ik.hpp): reach is where the end goes along u.
  const double ds = chain * (1.0 - soften);
  const double span = chain - ds;
  double soft = d;
  if (d > ds) soft = span > 0.0 ? ds - span * std::expm1(-(d - ds) / span) : chain;
  double stretch = 1.0;
  if (max_stretch > 1.0 && soft > 0.0 && d > soft) stretch = std::min(d / soft, max_stretch);
  const double a = stretch * l1, c = stretch * l2;
  const double reach = std::clamp(std::min(d, stretch * soft), std::abs(a - c), a + c);

  // Unit bend direction b, perpendicular to u, on the pole's side.
  dvec3 b;
  const dvec3 to_pole = pole - root;
  const dvec3 pole_perp = perpendicular_part(to_pole, u);
  const double pole_perp_len = norm(pole_perp);
  if (pole_perp_len > 1e-9 * norm(to_pole) && pole_perp_len > 1e-15 * chain) {
    b = pole_perp / pole_perp_len;
  } else if (!normalized_if_above(perpendicular_part(upper, u), 1e-9 * l1, &b) &&
             !(has_hinge_in && normalized_if_above(glm::cross(u, hinge_in), 1e-9, &b))) {
    b = any_perpendicular(u);
  }
  if (twist != 0.0) b = std::cos(twist) * b + std::sin(twist) * glm::cross(u, b);

  // Triangle (a, c, reach): the mid joint at x along u and h along b. Heron's
  // factors keep h accurate near full extension and full fold, in Kahan's
  // order (sides p >= q >= r, each difference where it is exact): written
  // as reach + c - a, a needle such as reach << a = c (a target almost on
  // the root) loses all of reach below c's last bit, and a bone its length.
  double x, h;
  if (reach > 0.0) {
    x = 0.5 * ((a - c) * (a + c) / reach + reach);
    double p = a, q = c, r = reach;
    if (p < q) std::swap(p, q);
    if (q < r) std::swap(q, r);
    if (p < q) std::swap(p, q);
    const double f1 = p + (q + r), f2 = std::max(0.0, r - (p - q));
    const double f3 = r + (p - q), f4 = p + (q - r);
    h = 0.5 * root_of(f1 * f2 * f3 * f4) / reach;
  } else {  // equal bones folded onto the root
    x = 0.0;
    h = a;
  }
  const dvec3 solved_mid = root + x * u + h * b;
  // Exact when the target itself is reached.
  const dvec3 solved_end = (reach == d && d > 0.0) ? target : root + reach * u;

  dvec3 out_m, out_e;
  dquat out_qr(1.0, 0.0, 0.0, 0.0), out_qm(1.0, 0.0, 0.0, 0.0);
  double out_s = 1.0;
  if (weight <= 0.0) {
    out_m = mid;
    out_e = end;
  } else {
    const bool rotations = weight < 1.0 || out_root_rotation || out_mid_rotation;
    dquat root_rot(1.0, 0.0, 0.0, 0.0), mid_rot(1.0, 0.0, 0.0, 0.0);
    if (rotations) {
      // Solved hinge axis: the solved chain bends positively about b x u.
      // Input hinge fallback for a straight limb: the solved hinge made
      // perpendicular to the upper bone (the smallest turn), else any.
      const dvec3 hinge_out = glm::cross(b, u);
      if (!has_hinge_in &&
          !normalized_if_above(perpendicular_part(hinge_out, e1), 1e-9, &hinge_in))
        hinge_in = any_perpendicular(e1);
      const dvec3 solved_e1 = (x * u + h * b) / a;
      const dvec3 solved_e2 = ((reach - x) * u - h * b) / c;
      root_rot = frame_rotation(e1, hinge_in, solved_e1, hinge_out);
      // A straight input's hinge is perpendicular to e2 only to 1e-9.
      mid_rot = frame_rotation(e2, bent ? hinge_in : orthonormal_to(hinge_in, e2), solved_e2,
                               hinge_out);
    }
    if (weight >= 1.0) {
      out_m = solved_mid;
      out_e = solved_end;
      out_qr = root_rot;
      out_qm = mid_rot;
      out_s = stretch;
    } else {
      // Blend each joint's own correction (the root's, then the knee's
      // hinge correction relative to it), as an FK/IK blend of local
      // rotations does; positions follow from the blended rotations.
      const dquat knee = canonical(glm::conjugate(root_rot) * mid_rot);
      out_qr = scale_rotation(root_rot, weight);
      out_qm = canonical(out_qr * scale_rotation(knee, weight));
      out_s = 1.0 + weight * (stretch - 1.0);
      out_m = root + out_s * (out_qr * upper);
      out_e = out_m + out_s * (out_qm * lower);
    }
  }

  *out_mid = out_m;
  *out_end = out_e;
  if (out_root_rotation) *out_root_rotation = out_qr;
  if (out_mid_rotation) *out_mid_rotation = out_qm;
  if (out_stretch) *out_stretch = out_s;
  if (out_reached) {
    const double tolerance = 1e-9 * out_s * chain + 1e-15 * (max_abs(root) + max_abs(target));
    *out_reached = norm(out_e - target) <= tolerance;
  }
}

// --- Aim ---------------------------------------------------------------------

const char* AimJob::validate() const noexcept {
  if (!finite(joint)) return "joint: not finite";
  if (!finite(joint_rotation)) return "joint_rotation: not finite";
  if (!(std::abs(norm(joint_rotation) - 1.0) <= 1e-3))
    return "joint_rotation: not a unit quaternion";
  if (!finite(target)) return "target: not finite";
  if (!finite(forward)) return "forward: not finite";
  if (!finite(up)) return "up: not finite";
  if (!finite(pole)) return "pole: not finite";
  if (!finite(offset)) return "offset: not finite";
  if (!(weight >= 0.0 && weight <= 1.0)) return "weight: must be in [0, 1]";
  const double lf = norm(forward), lu = norm(up);
  if (!(lf > 1e-100) || !std::isfinite(lf)) return "forward: zero length";
  if (!(lu > 1e-100) || !std::isfinite(lu)) return "up: zero length";
  if (!(norm(glm::cross(forward / lf, up / lu)) > 1e-6)) return "up: parallel to forward";
  if (out_rotation == nullptr) return "out_rotation: null pointer";
  return nullptr;
}

void AimJob::run() const {
  if (const char* message = validate()) throw InvalidArgument(message);
  const dquat q0 = canonical(glm::normalize(joint_rotation));
  const dvec3 f = glm::normalize(forward), up_l = glm::normalize(up);  // local
  const dvec3 v = target - joint;                                        // model
  const double dist = norm(v);
  if (!(dist > 1e-100) || dist <= 1e-14 * std::max(max_abs(joint), max_abs(target))) {
    *out_rotation = dquat(1.0, 0.0, 0.0, 0.0);
    if (out_reached) *out_reached = false;
    return;
  }

  // The direction (local, from the joint) that the target must take once
  // aimed: the point of the forward line through the offset at distance
  // |v| from the joint (ozz's "offsetted forward"); the offset's
  // perpendicular part alone when the line never gets that far.
  const double along = glm::dot(offset, f);
  const dvec3 offset_perp = offset - along * f;
  const double disc = dist * dist - glm::dot(offset_perp, offset_perp);
  const double root_disc = root_of(std::max(disc, 0.0));
  const dvec3 aim_l = glm::normalize(offset_perp + root_disc * f);
  const dvec3 aim_m = v / dist;

  // Frames: (aim, up made perpendicular) in local space to (target direction,
  // pole made perpendicular) in armature space; fallbacks keep the input roll.
  dvec3 second_l;
  bool uses_up = normalized_if_above(perpendicular_part(up_l, aim_l), 1e-9, &second_l);
  if (!uses_up) second_l = glm::normalize(perpendicular_part(f, aim_l));
  dvec3 second_m;
  const double pole_len = norm(pole);
  if (!(uses_up && pole_len > 0.0 &&
        normalized_if_above(perpendicular_part(pole / pole_len, aim_m), 1e-9, &second_m)) &&
      !normalized_if_above(perpendicular_part(q0 * second_l, aim_m), 1e-9, &second_m))
    second_m = any_perpendicular(aim_m);
  const dquat aimed = frame_rotation(aim_l, second_l, aim_m, second_m);  // local -> model
  const dquat correction = canonical(aimed * glm::conjugate(q0));
  *out_rotation = weight >= 1.0 ? correction : scale_rotation(correction, weight);
  if (out_reached) *out_reached = weight >= 1.0 && disc >= 0.0 && root_disc - along >= 0.0;
}

}  // namespace skinkit
