#include "facelight/render/find_placement.hpp"

#include <toml++/toml.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>

namespace facelight::prt {

Eigen::Affine3d FindPlacement::transform() const {
  Eigen::Affine3d T = Eigen::Affine3d::Identity();
  T.linear() = rotation.normalized().toRotationMatrix() * scale;
  T.translation() = translation_m;
  return T;
}

namespace {

std::string fmt(const char* f, double a) {
  char b[64];
  std::snprintf(b, sizeof b, f, a);
  return b;
}

}  // namespace

Result<FindPlacement> parsePlacement(std::string_view text, std::string_view source,
                                     const std::filesystem::path& baseDir) {
  const std::string src(source);
  toml::table root;
  try {
    root = toml::parse(text, src);
  } catch (const toml::parse_error& e) {
    return makeError(src + ":" + std::to_string(e.source().begin.line) + ": " + std::string(e.description()));
  }
  auto at = [&](const toml::node& n, const std::string& key) {
    return src + ":" + std::to_string(n.source().begin.line) + ": '" + key + "'";
  };
  FindPlacement p;
  for (const auto& [k, v] : root) {
    const std::string key(k.str());
    if (key != "name" && key != "asset" && key != "pose")
      return makeError(at(v, key) + " is not a key of a find placement (name, asset, [pose])");
  }
  if (const toml::node* n = root.get("name")) {
    if (!n->is_string()) return makeError(at(*n, "name") + " must be a string");
    p.name = n->value_or(std::string());
  }
  const toml::node* asset = root.get("asset");
  if (asset == nullptr) return makeError(src + ": 'asset' is missing (the .flprt file, relative to this file)");
  if (!asset->is_string() || asset->value_or(std::string()).empty())
    return makeError(at(*asset, "asset") + " must be a non-empty string");
  p.asset = asset->value_or(std::string());
  if (p.asset.is_relative() && !baseDir.empty()) p.asset = baseDir / p.asset;
  if (const toml::node* pn = root.get("pose")) {
    const toml::table* pose = pn->as_table();
    if (pose == nullptr) return makeError(at(*pn, "pose") + " must be a table ([pose])");
    for (const auto& [k, v] : *pose) {
      const std::string key(k.str());
      if (key != "translation_m" && key != "rotation_rpy_deg" && key != "quaternion_wxyz" && key != "scale")
        return makeError(at(v, "pose." + key) +
                         " is not a key of [pose] (translation_m, rotation_rpy_deg, quaternion_wxyz, scale)");
    }
    auto numbers = [&](const char* key, std::size_t count, std::vector<double>& out) -> Status {
      const toml::node* v = pose->get(key);
      if (v == nullptr) return {};
      const toml::array* a = v->as_array();
      if (a == nullptr || a->size() != count)
        return makeError(at(*v, std::string("pose.") + key) + " must be an array of " + std::to_string(count) +
                         " numbers");
      for (const toml::node& e : *a) {
        if (!(e.is_floating_point() || e.is_integer()))
          return makeError(at(*v, std::string("pose.") + key) + " must hold numbers");
        const double d = e.value_or(0.0);
        if (!std::isfinite(d)) return makeError(at(*v, std::string("pose.") + key) + " must be finite");
        out.push_back(d);
      }
      return {};
    };
    std::vector<double> t, rpy, q;
    if (Status s = numbers("translation_m", 3, t); !s) return s.error();
    if (Status s = numbers("rotation_rpy_deg", 3, rpy); !s) return s.error();
    if (Status s = numbers("quaternion_wxyz", 4, q); !s) return s.error();
    if (!rpy.empty() && !q.empty())
      return makeError(at(*pose->get("quaternion_wxyz"), "pose.quaternion_wxyz") +
                       ": give rotation_rpy_deg or quaternion_wxyz, not both");
    if (!t.empty()) p.translation_m = Vec3(t[0], t[1], t[2]);
    if (!rpy.empty()) {
      p.rotation =
          Quat(Eigen::AngleAxisd(degToRad(rpy[2]), Vec3::UnitZ()) * Eigen::AngleAxisd(degToRad(rpy[1]), Vec3::UnitY()) *
               Eigen::AngleAxisd(degToRad(rpy[0]), Vec3::UnitX()));
    }
    if (!q.empty()) {
      const Quat qq(q[0], q[1], q[2], q[3]);
      if (!(qq.norm() > 1e-9)) return makeError(at(*pose->get("quaternion_wxyz"), "pose.quaternion_wxyz") + " is zero");
      p.rotation = qq.normalized();
    }
    if (const toml::node* s = pose->get("scale")) {
      if (!(s->is_floating_point() || s->is_integer())) return makeError(at(*s, "pose.scale") + " must be a number");
      p.scale = s->value_or(1.0);
      if (!(p.scale > 0) || !std::isfinite(p.scale)) return makeError(at(*s, "pose.scale") + " must be > 0");
    }
  }
  return p;
}

Result<FindPlacement> readPlacement(const std::filesystem::path& path) {
  std::ifstream f(path);
  if (!f) return makeError("find placement '" + path.string() + "': cannot open");
  std::stringstream ss;
  ss << f.rdbuf();
  return parsePlacement(ss.str(), path.string(), path.parent_path());
}

std::string placementToml(const FindPlacement& p) {
  const Vec3 rpy = [&] {
    // Inverse of R = Rz(y)·Ry(p)·Rx(r).
    const Eigen::Matrix3d R = p.rotation.normalized().toRotationMatrix();
    const double pitch = std::asin(std::clamp(-R(2, 0), -1.0, 1.0));
    return Vec3(radToDeg(std::atan2(R(2, 1), R(2, 2))), radToDeg(pitch), radToDeg(std::atan2(R(1, 0), R(0, 0))));
  }();
  auto num = [](double d) { return fmt("%.6g", d == 0.0 ? 0.0 : d); };  // no "-0"
  std::string s;
  s += "# facelight find placement: the find's pose in the marker layout's frame (metres, z up, ground z = 0)\n";
  s += "name = \"" + p.name + "\"\n";
  s += "asset = \"" + p.asset.generic_string() + "\"\n\n[pose]\n";
  s += "translation_m = [" + num(p.translation_m.x()) + ", " + num(p.translation_m.y()) + ", " +
       num(p.translation_m.z()) + "]\n";
  s += "rotation_rpy_deg = [" + num(rpy.x()) + ", " + num(rpy.y()) + ", " + num(rpy.z()) +
       "]  # R = Rz(yaw)·Ry(pitch)·Rx(roll)\n";
  s += "scale = " + num(p.scale) + "\n";
  return s;
}

std::vector<PlacementIssue> checkPlacement(const FindPlacement& p, const mesh::Mesh& model) {
  std::vector<PlacementIssue> out;
  if (model.positions.empty()) return out;
  const std::string who = "find '" + (p.name.empty() ? model.name : p.name) + "': ";
  const Eigen::Affine3d T = p.transform();
  double zMin = std::numeric_limits<double>::infinity();
  Vec3 lo = Vec3::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
  for (const auto& x : model.positions) {
    const Vec3 q = T * x.cast<double>();
    zMin = std::min(zMin, q.z());
    lo = lo.cwiseMin(q);
    hi = hi.cwiseMax(q);
  }
  if (zMin < -0.01) {
    out.push_back({PlacementIssue::Kind::BelowGround,
                   who + "reaches " + fmt("%.3f", -zMin) + " m below the ground (its lowest point at z = " +
                       fmt("%.3f", zMin) + " m in the marker frame): raise pose.translation_m's z by " +
                       fmt("%.3f", -zMin) + " (to " + fmt("%.3f", p.translation_m.z() - zMin) + ")"});
  }
  const Vec3 up = p.rotation.normalized() * Vec3::UnitZ();
  const double tilt = radToDeg(std::acos(std::clamp(up.z(), -1.0, 1.0)));
  if (tilt > 30.0) {
    out.push_back({PlacementIssue::Kind::OnItsSide,
                   who + "lies on its side: the rotation tilts its up axis " + fmt("%.0f", tilt) +
                       "° from the ground's normal; set pose.rotation_rpy_deg = [0, 0, yaw] (roll and pitch 0) if "
                       "it stands upright, or re-bake with the scan's other up axis (--up y or --up z)"});
  }
  const mesh::Bounds b = mesh::bounds(model);
  const Vec3f ext = b.max - b.min;
  if (ext.y() > 1.2f * ext.x() && ext.y() > 1.2f * ext.z()) {  // a square tile (x ≈ y, flat) is not lying
    out.push_back({PlacementIssue::Kind::LongestAxisHorizontal,
                   who + "its longest extent (" + fmt("%.3f", ext.y()) + " m) lies along its y while it is " +
                       fmt("%.3f", ext.z()) +
                       " m tall: a scan exported y up read as z up (or the reverse) lies "
                       "like that; if it should stand, re-bake with the other --up (y or z)"});
  }
  const double largest = (hi - lo).maxCoeff();
  // The units it would be plausible in (5 mm .. 50 m), with the flag that fixes it.
  auto plausible = [](double e) { return e >= 0.005 && e <= 50.0; };
  auto hints = [&](double metres, std::initializer_list<std::pair<double, const char*>> units) {
    std::string h;
    for (const auto& [factor, flag] : units) {
      if (!plausible(metres * factor)) continue;
      h += std::string(h.empty() ? "" : ", or ") + "--unit " + flag + " (" + fmt("%.3g", metres * factor) + " m)";
    }
    return h;
  };
  if (largest > 50.0) {
    const std::string h = hints(largest, {{0.001, "mm"}, {0.01, "cm"}});
    out.push_back(
        {PlacementIssue::Kind::TooLarge, who + "is " + fmt("%.4g", largest) + " m across: " +
                                             (h.empty() ? "check the scan's unit (--unit m|cm|mm) and pose.scale"
                                                        : "is it in millimetres or centimetres? re-bake with " + h)});
  } else if (largest < 0.005) {
    const std::string h = hints(largest, {{1000.0, "m"}, {100.0, "m"}, {10.0, "cm"}});
    out.push_back(
        {PlacementIssue::Kind::TooSmall, who + "is " + fmt("%.3g", largest * 1000) + " mm across: " +
                                             (h.empty() ? "check the scan's unit (--unit m|cm|mm) and pose.scale"
                                                        : "was it baked with too small a --unit? re-bake with " + h)});
  }
  return out;
}

Result<PlacedFind> loadFind(const std::filesystem::path& toml) {
  auto p = readPlacement(toml);
  if (!p) return p.error();
  auto a = readAsset(p->asset);
  if (!a) return makeError("find placement '" + toml.string() + "': " + a.error().message);
  PlacedFind f{std::move(p.value()), std::move(a.value()), {}};
  if (f.placement.name.empty()) f.placement.name = f.asset.mesh.name;
  f.issues = checkPlacement(f.placement, f.asset.mesh);
  return f;
}

}  // namespace facelight::prt
