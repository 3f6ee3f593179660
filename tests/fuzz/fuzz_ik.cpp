// SPDX-License-Identifier: GPL-3.0-or-later
// skinkit_two_bone_ik and skinkit_aim: batches of chains (joints), well-formed
// (straight limbs, targets on the root, poles on the target line, out of
// reach, soft IK, stretch, partial weights) or with one entry broken (NaN and
// infinity, zero-length bones, parameters out of range, parallel axes, a
// rotation that is not unit) or a null pointer. Properties (skinkit_ik.h):
//  - the status the contract predicts; an error names the entry and
//    changes no output;
//  - on success every output is finite, quaternions unit with w >= 0, the
//    bones keep their lengths times the stretch in [1, max_stretch], the
//    rotations carry the input bones onto the solved ones, "reached" holds
//    only within the stated tolerance, weight 0 is the input pose;
//  - outputs may alias the inputs of their layout (same results), and a
//    batch gives each entry what a call on it alone gives.
#include <string>

#include "fuzz_util.hpp"

namespace {

using fuzz::Block;
using fuzz::Expect;

struct V3 {
  double x, y, z;
};
V3 load(const double* p, size_t i) { return {p[3 * i], p[3 * i + 1], p[3 * i + 2]}; }
V3 operator-(V3 a, V3 b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
V3 operator+(V3 a, V3 b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
V3 operator*(double s, V3 a) { return {s * a.x, s * a.y, s * a.z}; }
double dot(V3 a, V3 b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
V3 cross(V3 a, V3 b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
double norm(V3 a) { return std::sqrt(dot(a, a)); }

// q (w, x, y, z) applied to v.
V3 rotate(const double* q, V3 v) {
  const V3 u{q[1], q[2], q[3]};
  const V3 t = 2.0 * cross(u, v);
  return v + q[0] * t + cross(u, t);
}

void mul_quat(const double* a, const double* b, double* out) {
  const double w = a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3];
  const double x = a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2];
  const double y = a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1];
  const double z = a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0];
  out[0] = w, out[1] = x, out[2] = y, out[3] = z;
}

void check_unit_quaternion(const double* q) {
  const double n = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
  FUZZ_TRACE("  quaternion %.17g %.17g %.17g %.17g, |q| - 1 = %g\n", q[0], q[1], q[2], q[3],
             n - 1.0);
  FUZZ_CHECK(std::fabs(n - 1.0) <= 1e-9);
  FUZZ_CHECK(q[0] >= 0.0);
}

double real(FuzzedDataProvider& in, double lo, double hi) {
  return in.ConsumeFloatingPointInRange<double>(lo, hi);
}

double coord(FuzzedDataProvider& in, int extent) {
  switch (extent) {
    case 0: return real(in, -100.0, 100.0);
    case 1: return real(in, -1e-6, 1e-6);
    case 2: return 1e5 + real(in, -1.0, 1.0);
    default: return fuzz::wild<double>(in);
  }
}

V3 point(FuzzedDataProvider& in, int extent) {
  return {coord(in, extent), coord(in, extent), coord(in, extent)};
}

void store(double* p, size_t i, V3 v) {
  p[3 * i] = v.x;
  p[3 * i + 1] = v.y;
  p[3 * i + 2] = v.z;
}

// The entry's one broken input must be named by the message.
void check_names_entry(int32_t bad) {
  const std::string message = skinkit_last_error();
  FUZZ_CHECK(message.find("(entry " + std::to_string(bad) + ")") != std::string::npos);
}

void two_bone(FuzzedDataProvider& in) {
  const int32_t count = in.ConsumeIntegralInRange<int32_t>(0, 12);
  const int extent = in.ConsumeIntegralInRange(0, 3);
  const size_t n = size_t(count);
  Block<double> root(3 * n), mid(3 * n), end(3 * n), target(3 * n), pole(3 * n), bend(3 * n);
  Block<skinkit_two_bone_ik_params> params{n};
  Expect expect = Expect::kOk;
  for (size_t i = 0; i < n; ++i) {
    const V3 r = point(in, extent);
    V3 m = point(in, extent), e = point(in, extent);
    switch (in.ConsumeIntegralInRange(0, 7)) {
      case 0: e = m + real(in, 0.1, 3.0) * (m - r); break;  // straight
      case 1: e = r; break;  // folded onto the root
      default: break;
    }
    V3 t = point(in, extent), p = point(in, extent);
    switch (in.ConsumeIntegralInRange(0, 7)) {
      case 0: t = r; break;                                                          // on the root
      case 1: p = r + real(in, -2.0, 2.0) * (t - r); break;  // on the line
      case 2: t = r + 1e3 * (t - r); break;                                          // out of reach
      default: break;
    }
    store(root.get(), i, r);
    store(mid.get(), i, m);
    store(end.get(), i, e);
    store(target.get(), i, t);
    store(pole.get(), i, p);
    store(bend.get(), i, in.ConsumeBool() ? V3{0, 0, 0} : point(in, 0));
    params[i].soften = in.ConsumeBool() ? 0.0 : real(in, 0.0, 1.0);
    params[i].max_stretch = in.ConsumeBool() ? 1.0 : real(in, 1.0, 3.0);
    params[i].weight = in.ConsumeBool() ? 1.0 : real(in, 0.0, 1.0);
    params[i].twist = real(in, -7.0, 7.0);
    // Bones clearly longer than 1e-9 of the chain pass; exactly zero fails;
    // between, the contract's test decides.
    const double l1 = norm(m - r), l2 = norm(e - m);
    if (extent == 3 || !(l1 > 1e-6 * (l1 + l2) && l2 > 1e-6 * (l1 + l2))) expect = Expect::kAny;
  }
  const bool use_bend = in.ConsumeBool(), use_params = in.ConsumeBool();
  const bool clean = expect == Expect::kOk;  // every entry clearly valid so far
  int32_t bad = -1;  // the entry broken on purpose
  int32_t call_count = count;
  int null_which = -1;
  switch (in.ConsumeIntegralInRange(0, 15)) {
    case 0:
    case 1:
      if (count > 0) {
        bad = in.ConsumeIntegralInRange<int32_t>(0, count - 1);
        Block<double>* arrays[] = {&root, &mid, &end, &target, &pole, &bend};
        const int which = in.ConsumeIntegralInRange(0, use_bend ? 5 : 4);
        (*arrays[which])[3 * size_t(bad) + in.ConsumeIntegralInRange(0, 2)] =
            fuzz::non_finite<double>(in);
      }
      break;
    case 2:
      if (count > 0) {  // a zero-length bone
        bad = in.ConsumeIntegralInRange<int32_t>(0, count - 1);
        const size_t b = 3 * size_t(bad);
        if (in.ConsumeBool())
          std::copy(&root[b], &root[b] + 3, &mid[b]);
        else
          std::copy(&mid[b], &mid[b] + 3, &end[b]);
      }
      break;
    case 3:
      if (count > 0 && use_params) {
        bad = in.ConsumeIntegralInRange<int32_t>(0, count - 1);
        skinkit_two_bone_ik_params& p = params[size_t(bad)];
        switch (in.ConsumeIntegralInRange(0, 4)) {
          case 0:
            p.soften = in.ConsumeBool() ? -real(in, 1e-9, 1e9) : 1.0 + real(in, 1e-9, 1e9);
            break;
          case 1:
            p.max_stretch =
                in.ConsumeBool() ? 1.0 - real(in, 1e-9, 1e9) : fuzz::non_finite<double>(in);
            break;
          case 2:
            p.weight = in.ConsumeBool() ? -real(in, 1e-9, 1.0) : 1.0 + real(in, 1e-9, 1.0);
            break;
          case 3: p.twist = fuzz::non_finite<double>(in); break;
          default: p.soften = std::numeric_limits<double>::quiet_NaN(); break;
        }
      }
      break;
    case 4:
      call_count = fuzz::at_most(in, -1);
      expect = Expect::kInvalid;
      break;
    case 5:
      if (count > 0) {
        null_which = in.ConsumeIntegralInRange(0, 6);  // root mid end target pole out_mid out_end
        expect = Expect::kInvalid;
      }
      break;
    default:
      break;
  }
  if (bad >= 0) expect = Expect::kInvalid;

  // Outputs start as a pattern that a refused call must leave.
  constexpr double kSentinel = -12345.0;
  Block<double> out_mid(3 * n), out_end(3 * n), root_rot(4 * n), mid_rot(4 * n), stretch(n);
  Block<int32_t> reached(n);
  for (Block<double>* b : {&out_mid, &out_end, &root_rot, &mid_rot, &stretch})
    std::fill(b->get(), b->get() + b->size(), kSentinel);
  std::fill(reached.get(), reached.get() + n, -1);
  const bool want_rot = in.ConsumeBool(), want_extra = in.ConsumeBool();
  auto call = [&](int32_t c, size_t first, double* omid, double* oend, double* orr, double* omr,
                  double* os, int32_t* ore) {
    const size_t a3 = 3 * first;
    return fuzz::status(skinkit_two_bone_ik(
        c, null_which == 0 ? nullptr : root.get() + a3, null_which == 1 ? nullptr : mid.get() + a3,
        null_which == 2 ? nullptr : end.get() + a3, null_which == 3 ? nullptr : target.get() + a3,
        null_which == 4 ? nullptr : pole.get() + a3, use_bend ? bend.get() + a3 : nullptr,
        use_params ? params.get() + first : nullptr, null_which == 5 ? nullptr : omid,
        null_which == 6 ? nullptr : oend, orr, omr, os, ore));
  };
  const int32_t rc =
      call(call_count, 0, out_mid.get(), out_end.get(), want_rot ? root_rot.get() : nullptr,
           want_rot ? mid_rot.get() : nullptr, want_extra ? stretch.get() : nullptr,
           want_extra ? reached.get() : nullptr);
  FUZZ_TRACE("two_bone_ik: %d chains, extent %d, bad entry %d -> %d (%s)\n", call_count, extent,
             bad, rc, skinkit_last_error());
  fuzz::expect(rc, expect);
  if (rc != SKINKIT_OK) {
    if (bad >= 0 && clean) check_names_entry(bad);
    for (Block<double>* b : {&out_mid, &out_end, &root_rot, &mid_rot, &stretch})
      for (size_t i = 0; i < b->size(); ++i) FUZZ_CHECK((*b)[i] == kSentinel);
    for (size_t i = 0; i < n; ++i) FUZZ_CHECK(reached[i] == -1);
    return;
  }
  if (count == 0 || extent == 3) return;

  for (size_t i = 0; i < n; ++i) {
    const V3 r = load(root.get(), i), m = load(mid.get(), i), e = load(end.get(), i),
             t = load(target.get(), i);
    const V3 om = load(out_mid.get(), i), oe = load(out_end.get(), i);
    FUZZ_CHECK(std::isfinite(om.x) && std::isfinite(om.y) && std::isfinite(om.z));
    FUZZ_CHECK(std::isfinite(oe.x) && std::isfinite(oe.y) && std::isfinite(oe.z));
    const skinkit_two_bone_ik_params p =
        use_params ? params[i] : skinkit_two_bone_ik_params{0.0, 1.0, 1.0, 0.0};
    const double l1 = norm(m - r), l2 = norm(e - m), chain = l1 + l2;
    const double size = 1.0 + norm(r) + norm(t) + norm(m) + norm(e);
    const double tol = 1e-7 * chain + 1e-13 * size;
    // Both bones scaled by one stretch in [1, max_stretch] (the reported
    // one, where asked for).
    // (Measured on the longer bone: the shorter may be 1e-9 of the chain.)
    const double s = l1 >= l2 ? norm(om - r) / l1 : norm(oe - om) / l2;
    const double slack = 2.0 * tol / chain;
    FUZZ_TRACE("  chain %zu: l1 %.17g l2 %.17g stretch %.17g -> %.17g, %.17g\n", i, l1, l2, s,
               norm(om - r), norm(oe - om));
    FUZZ_TRACE("    root %a %a %a mid %a %a %a end %a %a %a\n    target %a %a %a pole %a %a %a\n"
               "    bend %a %a %a (used %d) params %a %a %a %a (used %d)\n",
               r.x, r.y, r.z, m.x, m.y, m.z, e.x, e.y, e.z, t.x, t.y, t.z, pole[3 * i],
               pole[3 * i + 1], pole[3 * i + 2], bend[3 * i], bend[3 * i + 1], bend[3 * i + 2],
               int(use_bend), p.soften, p.max_stretch, p.weight, p.twist, int(use_params));
    FUZZ_CHECK(s >= 1.0 - slack && s <= p.max_stretch * (1.0 + 1e-12) + slack);
    FUZZ_CHECK(std::fabs(norm(om - r) - s * l1) <= 2 * s * tol);
    FUZZ_CHECK(std::fabs(norm(oe - om) - s * l2) <= 2 * s * tol);
    if (want_extra) {
      FUZZ_CHECK(stretch[i] >= 1.0 && stretch[i] <= p.max_stretch * (1.0 + 1e-12));
      FUZZ_CHECK(std::fabs(stretch[i] - s) <= slack);
      FUZZ_CHECK(reached[i] == 0 || reached[i] == 1);
      if (reached[i]) FUZZ_CHECK(norm(oe - t) <= 2e-9 * s * chain + 2e-15 * size);
    }
    if (p.weight == 0.0) {
      FUZZ_CHECK(norm(om - m) == 0.0 && norm(oe - e) == 0.0);
    }
    if (want_rot) {
      const double* qr = &root_rot[4 * i];
      const double* qm = &mid_rot[4 * i];
      check_unit_quaternion(qr);
      check_unit_quaternion(qm);
      FUZZ_CHECK(norm((om - r) - s * rotate(qr, m - r)) <= 4 * s * tol);
      FUZZ_CHECK(norm((oe - om) - s * rotate(qm, e - m)) <= 4 * s * tol);
    }
  }

  // One entry alone gives what the batch gave it, bit for bit.
  const size_t one = in.ConsumeIntegralInRange<size_t>(0, n - 1);
  double om1[3], oe1[3], rr1[4], mr1[4], s1;
  int32_t re1;
  FUZZ_CHECK(call(1, one, om1, oe1, want_rot ? rr1 : nullptr, want_rot ? mr1 : nullptr,
                  want_extra ? &s1 : nullptr, want_extra ? &re1 : nullptr) == SKINKIT_OK);
  FUZZ_CHECK(std::memcmp(om1, &out_mid[3 * one], sizeof om1) == 0);
  FUZZ_CHECK(std::memcmp(oe1, &out_end[3 * one], sizeof oe1) == 0);
  if (want_rot) FUZZ_CHECK(std::memcmp(rr1, &root_rot[4 * one], sizeof rr1) == 0);
  if (want_extra) FUZZ_CHECK(s1 == stretch[one] && re1 == reached[one]);

  // In place: the solved joints written over the input ones.
  Block<double> mid_in_place{3 * n}, end_in_place{3 * n};
  std::copy(mid.get(), mid.get() + 3 * n, mid_in_place.get());
  std::copy(end.get(), end.get() + 3 * n, end_in_place.get());
  FUZZ_CHECK(fuzz::status(skinkit_two_bone_ik(
                 count, root.get(), mid_in_place.get(), end_in_place.get(), target.get(),
                 pole.get(), use_bend ? bend.get() : nullptr, use_params ? params.get() : nullptr,
                 mid_in_place.get(), end_in_place.get(), nullptr, nullptr, nullptr, nullptr)) ==
             SKINKIT_OK);
  FUZZ_CHECK(std::memcmp(mid_in_place.get(), out_mid.get(), 3 * n * sizeof(double)) == 0);
  FUZZ_CHECK(std::memcmp(end_in_place.get(), out_end.get(), 3 * n * sizeof(double)) == 0);
}

void aim(FuzzedDataProvider& in) {
  const int32_t count = in.ConsumeIntegralInRange<int32_t>(0, 12);
  const int extent = in.ConsumeIntegralInRange(0, 3);
  const size_t n = size_t(count);
  Block<double> joint(3 * n), rotation(4 * n), target(3 * n), forward(3 * n), up(3 * n),
      pole(3 * n), offset(3 * n), weight(n);
  Expect expect = Expect::kOk;
  for (size_t i = 0; i < n; ++i) {
    const V3 j = point(in, extent);
    store(joint.get(), i, j);
    double q[4];
    for (double& x : q) x = real(in, -1.0, 1.0);
    double qn = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
    if (qn < 1e-3) q[0] = qn = 1.0;
    for (int c = 0; c < 4; ++c) rotation[4 * i + c] = q[c] / qn;
    store(target.get(), i, in.ConsumeIntegralInRange(0, 7) == 0 ? j : point(in, extent));
    V3 f{0, 1, 0}, u{0, 0, 1};
    if (in.ConsumeBool()) {
      f = point(in, 0);
      u = point(in, 0);
      const double nf = norm(f), nu = norm(u);
      // Clearly apart passes; nearly parallel, the contract's test decides.
      if (!(nf > 1e-3 && nu > 1e-3 && norm(cross((1.0 / nf) * f, (1.0 / nu) * u)) > 1e-3))
        expect = Expect::kAny;
    }
    store(forward.get(), i, f);
    store(up.get(), i, u);
    store(pole.get(), i, in.ConsumeIntegralInRange(0, 7) == 0 ? V3{0, 0, 0} : point(in, 0));
    store(offset.get(), i, in.ConsumeBool() ? V3{0, 0, 0} : point(in, 0));
    weight[i] = in.ConsumeBool() ? 1.0 : real(in, 0.0, 1.0);
  }
  if (extent == 3) expect = Expect::kAny;
  const bool clean = expect == Expect::kOk;  // every entry clearly valid so far
  const bool use_rotation = in.ConsumeBool(), use_offset = in.ConsumeBool(),
             use_weight = in.ConsumeBool();
  int32_t bad = -1, call_count = count, null_which = -1;
  switch (in.ConsumeIntegralInRange(0, 15)) {
    case 0:
      if (count > 0) {
        bad = in.ConsumeIntegralInRange<int32_t>(0, count - 1);
        Block<double>* arrays[] = {&joint, &target, &forward, &up, &pole, &offset, &rotation};
        const int which = in.ConsumeIntegralInRange(0, 4 + int(use_offset) + int(use_rotation));
        Block<double>* a = which == 5 && !use_offset ? &rotation : arrays[which];
        const size_t width = a == &rotation ? 4 : 3;
        (*a)[width * size_t(bad) + in.ConsumeIntegralInRange<size_t>(0, width - 1)] =
            fuzz::non_finite<double>(in);
      }
      break;
    case 1:
      if (count > 0 && use_rotation) {  // not unit within 1e-3
        bad = in.ConsumeIntegralInRange<int32_t>(0, count - 1);
        const double s = in.ConsumeBool() ? real(in, 1.01, 10.0)
                                          : real(in, 0.0, 0.99);
        for (int c = 0; c < 4; ++c) rotation[4 * size_t(bad) + c] *= s;
      }
      break;
    case 2:
      if (count > 0) {  // zero or parallel axes
        bad = in.ConsumeIntegralInRange<int32_t>(0, count - 1);
        double* f = &forward[3 * size_t(bad)];
        double* u = &up[3 * size_t(bad)];
        switch (in.ConsumeIntegralInRange(0, 2)) {
          case 0: std::fill(f, f + 3, 0.0); break;
          case 1: std::fill(u, u + 3, 0.0); break;
          default: {
            const double k = in.ConsumeBool() ? 2.0 : -0.5;
            for (int c = 0; c < 3; ++c) u[c] = k * f[c];
          }
        }
      }
      break;
    case 3:
      if (count > 0 && use_weight) {
        bad = in.ConsumeIntegralInRange<int32_t>(0, count - 1);
        weight[size_t(bad)] = in.ConsumeBool()   ? -real(in, 1e-9, 1.0)
                              : in.ConsumeBool() ? 1.0 + real(in, 1e-9, 1.0)
                                                 : std::numeric_limits<double>::quiet_NaN();
      }
      break;
    case 4:
      call_count = fuzz::at_most(in, -1);
      expect = Expect::kInvalid;
      break;
    case 5:
      if (count > 0) {
        null_which = in.ConsumeIntegralInRange(0, 5);  // joint target forward up pole out
        expect = Expect::kInvalid;
      }
      break;
    default:
      break;
  }
  if (bad >= 0) expect = Expect::kInvalid;
  constexpr double kSentinel = -12345.0;
  Block<double> out{4 * n};
  Block<int32_t> reached{n};
  std::fill(out.get(), out.get() + out.size(), kSentinel);
  std::fill(reached.get(), reached.get() + n, -1);
  const bool want_reached = in.ConsumeBool();
  auto call = [&](int32_t c, size_t first, const double* rot, double* o, int32_t* re) {
    const size_t a3 = 3 * first;
    return fuzz::status(skinkit_aim(
        c, null_which == 0 ? nullptr : joint.get() + a3, rot,
        null_which == 1 ? nullptr : target.get() + a3,
        null_which == 2 ? nullptr : forward.get() + a3,
        null_which == 3 ? nullptr : up.get() + a3, null_which == 4 ? nullptr : pole.get() + a3,
        use_offset ? offset.get() + a3 : nullptr, use_weight ? weight.get() + first : nullptr,
        null_which == 5 ? nullptr : o, re));
  };
  const int32_t rc = call(call_count, 0, use_rotation ? rotation.get() : nullptr, out.get(),
                          want_reached ? reached.get() : nullptr);
  FUZZ_TRACE("aim: %d joints, extent %d, bad entry %d -> %d (%s)\n", call_count, extent, bad, rc,
             skinkit_last_error());
  fuzz::expect(rc, expect);
  if (rc != SKINKIT_OK) {
    if (bad >= 0 && clean) check_names_entry(bad);
    for (size_t i = 0; i < out.size(); ++i) FUZZ_CHECK(out[i] == kSentinel);
    for (size_t i = 0; i < n; ++i) FUZZ_CHECK(reached[i] == -1);
    return;
  }
  if (count == 0 || extent == 3) return;
  for (size_t i = 0; i < n; ++i) {
    const double* q = &out[4 * i];
    check_unit_quaternion(q);
    const double w = use_weight ? weight[i] : 1.0;
    if (w == 0.0) FUZZ_CHECK(q[0] == 1.0 && q[1] == 0.0 && q[2] == 0.0 && q[3] == 0.0);
    if (!want_reached) continue;
    FUZZ_CHECK(reached[i] == 0 || reached[i] == 1);
    if (reached[i] && w == 1.0) {
      // The forward ray from the offset point passes through the target.
      double r[4] = {1, 0, 0, 0};
      if (use_rotation) {
        double q0[4];
        const double* in_q = &rotation[4 * i];
        const double qn = std::sqrt(dot({in_q[0], in_q[1], in_q[2]}, {in_q[0], in_q[1], in_q[2]}) +
                                    in_q[3] * in_q[3]);
        for (int c = 0; c < 4; ++c) q0[c] = in_q[c] / qn;
        mul_quat(q, q0, r);
      } else {
        std::copy(q, q + 4, r);
      }
      const V3 j = load(joint.get(), i), t = load(target.get(), i);
      const V3 o = j + rotate(r, use_offset ? load(offset.get(), i) : V3{0, 0, 0});
      const V3 f = load(forward.get(), i);
      const V3 d = (1.0 / norm(f)) * rotate(r, f);
      const V3 to = t - o;
      const double size =
          1.0 + norm(j) + norm(t) + (use_offset ? norm(load(offset.get(), i)) : 0.0);
      FUZZ_CHECK(norm(cross(to, d)) <= 1e-7 * size);
      FUZZ_CHECK(dot(to, d) >= -1e-7 * size);
    }
  }
  // In place: the correction written over the input rotations (count by 4).
  if (use_rotation) {
    Block<double> in_place{4 * n};
    std::copy(rotation.get(), rotation.get() + 4 * n, in_place.get());
    FUZZ_CHECK(call(count, 0, in_place.get(), in_place.get(), nullptr) == SKINKIT_OK);
    FUZZ_CHECK(std::memcmp(in_place.get(), out.get(), 4 * n * sizeof(double)) == 0);
  }
  // One joint alone gives what the batch gave it.
  const size_t one = in.ConsumeIntegralInRange<size_t>(0, n - 1);
  double o1[4];
  FUZZ_CHECK(call(1, one, use_rotation ? rotation.get() + 4 * one : nullptr, o1, nullptr) ==
             SKINKIT_OK);
  FUZZ_CHECK(std::memcmp(o1, &out[4 * one], sizeof o1) == 0);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  FuzzedDataProvider in(data, size);
  for (int i = 0; i < 3 && in.remaining_bytes() > 0; ++i) {
    if (in.ConsumeBool())
      two_bone(in);
    else
      aim(in);
  }
  return 0;
}
