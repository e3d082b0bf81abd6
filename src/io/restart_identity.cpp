#include "io/restart_identity.hpp"

#include <unistd.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <atomic>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <sstream>

#include "io/input_tree.hpp"

namespace seeddem {

namespace {

namespace fs = std::filesystem;

std::string shorten(std::string s, std::size_t n = 80) {
  for (char& c : s)
    if (c == '\n') c = ' ';
  if (s.size() > n) s = s.substr(0, n - 3) + "...";
  return s;
}

std::string text_of(const YAML::Node& n) {
  if (!n.IsDefined() || n.IsNull()) return "(absent)";
  if (n.IsScalar()) return "'" + shorten(n.Scalar()) + "'";
  YAML::Emitter e;
  e << YAML::Flow << n;
  return shorten(e.c_str());
}

bool same_scalar(const std::string& a, const std::string& b) {
  if (a == b) return true;
  // 0.01 and 1e-2 are one value.
  char *ea = nullptr, *eb = nullptr;
  const double x = std::strtod(a.c_str(), &ea), y = std::strtod(b.c_str(), &eb);
  return !a.empty() && !b.empty() && *ea == '\0' && *eb == '\0' && x == y;
}

bool all_scalars(const YAML::Node& n) {
  for (const auto& e : n)
    if (!e.IsScalar()) return false;
  return true;
}

// Every differing leaf of two input trees, as "path: A in the checkpoint, B now".
void tree_diff(const YAML::Node& a, const YAML::Node& b, const std::string& path,
               std::vector<std::pair<std::string, std::string>>& out) {
  auto report = [&] {
    out.emplace_back(path, (path.empty() ? std::string("the scene") : path) + ": " + text_of(a) +
                               " in the checkpoint's run, " + text_of(b) + " now");
  };
  const bool da = a.IsDefined() && !a.IsNull(), db = b.IsDefined() && !b.IsNull();
  if (!da && !db) return;
  if (!da || !db || a.Type() != b.Type()) return report();
  if (a.IsScalar()) {
    if (!same_scalar(a.Scalar(), b.Scalar())) report();
    return;
  }
  const std::string prefix = path.empty() ? "" : path + ".";
  if (a.IsSequence()) {
    if (a.size() != b.size() || (all_scalars(a) && all_scalars(b))) {
      bool differ = a.size() != b.size();
      for (std::size_t k = 0; !differ && k < a.size(); ++k)
        differ = !same_scalar(a[k].Scalar(), b[k].Scalar());
      if (differ) report();
      return;
    }
    for (std::size_t k = 0; k < a.size(); ++k)
      tree_diff(a[k], b[k], prefix + std::to_string(k), out);
    return;
  }
  if (a.IsMap()) {
    std::vector<std::string> keys;
    for (const auto& kv : a) keys.push_back(kv.first.as<std::string>());
    for (const auto& kv : b) {
      const std::string k = kv.first.as<std::string>();
      if (std::find(keys.begin(), keys.end(), k) == keys.end()) keys.push_back(k);
    }
    for (const std::string& k : keys) tree_diff(a[k], b[k], prefix + k, out);
  }
}

// The scene tree of the checkpoint's run: its input text with its
// overrides (through InputNode::load, as the run had them).
YAML::Node checkpoint_tree(const CheckpointHeader& h) {
  static std::atomic<int> counter{0};
  const fs::path tmp =
      fs::temp_directory_path() / ("seeddem_checkpoint_scene_" + std::to_string(::getpid()) + "_" +
                                   std::to_string(counter++) + ".yaml");
  {
    std::ofstream o(tmp, std::ios::binary);
    o << h.input_scene;
    if (!o) throw InputError("cannot write " + tmp.string());
  }
  struct Remove {
    fs::path p;
    ~Remove() {
      std::error_code ec;
      fs::remove(p, ec);
    }
  } remove{tmp};
  return YAML::Clone(InputNode::load(tmp.string(), h.overrides).raw());
}

std::string vec_text(const Vec3& v) {
  std::ostringstream o;
  o.precision(10);
  o << "(" << v.x() << ", " << v.y() << ", " << v.z() << ")";
  return o.str();
}

std::map<std::string, std::string> override_map(const std::vector<std::string>& v) {
  std::map<std::string, std::string> m;
  for (const std::string& o : v) {
    const auto eq = o.find('=');
    m[o.substr(0, eq)] = eq == std::string::npos ? "" : o.substr(eq + 1);
  }
  return m;
}

std::string join_names(const std::vector<std::string>& v) {
  std::string s;
  for (const std::string& x : v) s += (s.empty() ? "" : ", ") + x;
  return s;
}

bool starts_with_key(const std::string& path, const std::string& key) {
  return path == key || path.rfind(key + ".", 0) == 0;
}

}  // namespace

bool restart_may_change(const std::string& key) {
  // How long the run goes on, its stability guards, what it writes and
  // where: none of these is part of the state the checkpoint continues.
  if (key == "simulation.duration") return true;
  if (starts_with_key(key, "guards") || starts_with_key(key, "output")) return true;
  const std::string tail = ".output_dir";
  return key.size() >= tail.size() && key.compare(key.size() - tail.size(), tail.size(), tail) == 0;
}

std::vector<std::string> override_differences(const std::vector<std::string>& before,
                                              const std::vector<std::string>& now) {
  const auto a = override_map(before), b = override_map(now);
  std::vector<std::string> out;
  auto line = [&](const std::string& k) {
    const auto ia = a.find(k), ib = b.find(k);
    if (ia != a.end() && ib != b.end() && ia->second == ib->second) return;
    if (restart_may_change(k)) return;
    out.push_back(
        "--set " + k + ": " + (ia == a.end() ? std::string("not given") : "'" + ia->second + "'") +
        " in the checkpoint's run, " +
        (ib == b.end() ? std::string("not given") : "'" + ib->second + "'") + " in this command");
  };
  for (const auto& kv : a) line(kv.first);
  for (const auto& kv : b)
    if (!a.count(kv.first)) line(kv.first);
  return out;
}

RestartComparison compare_with_checkpoint(const CheckpointHeader& h, const RunInfo& info) {
  RestartComparison c;
  c.refused = checkpoint_incompatibilities(h, info);
  if (h.layout != kCheckpointLayout) return c;

  // Walls and regions: the series and poses are laid out by them.
  if (h.wall_names != info.wall_names)
    c.refused.push_back("walls [" + shorten(join_names(h.wall_names)) + "] in the checkpoint, [" +
                        shorten(join_names(info.wall_names)) + "] in the input");
  if (h.region_names != info.region_names)
    c.refused.push_back("wall regions [" + shorten(join_names(h.region_names)) +
                        "] in the checkpoint, [" + shorten(join_names(info.region_names)) +
                        "] in the input");

  // The overrides, then the whole scene tree (file + overrides) key by key.
  for (const std::string& d : override_differences(h.overrides, info.overrides))
    c.changed.push_back(d);
  std::vector<std::pair<std::string, std::string>> diffs;
  bool have_tree = false;
  if (!h.input_scene.empty()) {
    try {
      const YAML::Node before = checkpoint_tree(h);
      const YAML::Node now = YAML::Clone(InputNode::load(info.input_file, info.overrides).raw());
      tree_diff(before, now, "", diffs);
      have_tree = true;
    } catch (const std::exception& e) {
      c.changed.push_back(std::string("the checkpoint's input_scene cannot be compared: ") +
                          e.what());
    }
  } else if (!info.input_text.empty()) {
    c.changed.push_back("the checkpoint records no scene file text to compare with");
  }
  bool tree_has_name = false, tree_has_gravity = false, tree_has_domain = false;
  for (const auto& [path, text] : diffs) {
    (restart_may_change(path) ? c.allowed : c.changed).push_back(text);
    tree_has_name |= path.empty() || path == "scene" || path == "scene.name";
    tree_has_gravity |= starts_with_key(path, "simulation.gravity");
    tree_has_domain |= starts_with_key(path, "simulation.domain");
  }
  (void)have_tree;
  // What the checkpoint records of the built scene (defaults included).
  if (h.scene_name != info.scene_name && !tree_has_name)
    c.changed.push_back("scene name '" + h.scene_name + "' in the checkpoint, '" + info.scene_name +
                        "' in the input");
  if (h.has_gravity && h.gravity != info.gravity && !tree_has_gravity)
    c.changed.push_back("gravity " + vec_text(h.gravity) + " m/s^2 in the checkpoint, " +
                        vec_text(info.gravity) + " in the input");
  if (h.has_domain && (h.domain_lo != info.domain_lo || h.domain_hi != info.domain_hi) &&
      !tree_has_domain)
    c.changed.push_back("domain " + vec_text(h.domain_lo) + " - " + vec_text(h.domain_hi) +
                        " m in the checkpoint, " + vec_text(info.domain_lo) + " - " +
                        vec_text(info.domain_hi) + " in the input");
  return c;
}

}  // namespace seeddem
