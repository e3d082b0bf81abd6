#include "io/input_tree.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <map>
#include <sstream>

namespace seeddem {

namespace {
std::size_t edit_distance(const std::string& a, const std::string& b) {
  std::vector<std::size_t> prev(b.size() + 1), cur(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) prev[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    cur[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j)
      cur[j] = std::min({prev[j] + 1, cur[j - 1] + 1, prev[j - 1] + (a[i - 1] != b[j - 1])});
    prev.swap(cur);
  }
  return prev[b.size()];
}

std::vector<std::string> split(const std::string& s, char sep) {
  std::vector<std::string> out;
  std::string cur;
  for (char c : s) {
    if (c == sep) {
      out.push_back(cur);
      cur.clear();
    } else {
      cur += c;
    }
  }
  out.push_back(cur);
  return out;
}

// At most nine digits: std::stoul cannot overflow, and no list is that long.
bool is_index(const std::string& s) {
  return !s.empty() && s.size() <= 9 &&
         std::all_of(s.begin(), s.end(), [](char c) { return std::isdigit(c); });
}

// Limits on what an input may make the parser do (issue 23). A scene is a
// few kB; yaml-cpp needs ~90 bytes of memory per input byte of a long list,
// so 4 MiB bounds the parse at a few hundred MB. Aliases share nodes, so a
// small file can name 10^8 nodes ("billion laughs"): every tree is walked
// once with a budget before anything copies or reads it.
constexpr std::uintmax_t kMaxSceneBytes = 4u << 20;
constexpr std::size_t kMaxOverrideBytes = 64u << 10;
constexpr long kMaxNodes = 1000000;

// Walks `n` as a reader would (aliases expanded), failing past kMaxNodes
// visits and on any mapping key that is not a plain scalar (`? [a, b]`).
void check_tree(const YAML::Node& n, const std::string& where_file, long& visits) {
  if (++visits > kMaxNodes)
    throw InputError(where_file + ": the input expands to more than " + std::to_string(kMaxNodes) +
                     " YAML nodes (nested aliases?); a scene needs a few hundred");
  if (n.IsSequence()) {
    for (const auto& e : n) check_tree(e, where_file, visits);
  } else if (n.IsMap()) {
    for (const auto& kv : n) {
      if (!kv.first.IsScalar()) {
        const auto m = kv.first.Mark();
        throw InputError(where_file + (m.line >= 0 ? ":" + std::to_string(m.line + 1) : "") +
                         ": a mapping key must be a plain name, not a list or mapping");
      }
      check_tree(kv.second, where_file, visits);
    }
  }
}

// A copy of n without source marks. A `--set` value is parsed from its own
// one-line string, so its marks would claim line 1 of the scene file; without
// marks, where() says "(from --set)" instead of a wrong line.
YAML::Node without_marks(const YAML::Node& n) {
  switch (n.Type()) {
    case YAML::NodeType::Scalar:
      return YAML::Node(n.Scalar());
    case YAML::NodeType::Sequence: {
      YAML::Node s(YAML::NodeType::Sequence);
      for (const auto& e : n) s.push_back(without_marks(e));
      return s;
    }
    case YAML::NodeType::Map: {
      YAML::Node m(YAML::NodeType::Map);
      for (const auto& kv : n) m[kv.first.Scalar()] = without_marks(kv.second);
      return m;
    }
    default:
      return YAML::Node(YAML::NodeType::Null);
  }
}

InputError override_error(const std::string& file, const std::string& key,
                          const std::string& message) {
  return InputError(file + " (from --set): key '" + key + "': " + message);
}

YAML::Node override_value(const std::string& file, const std::string& key,
                          const std::string& value) {
  if (value.empty()) throw override_error(file, key, "the value is empty");
  if (value.size() > kMaxOverrideBytes)
    throw override_error(file, key,
                         "the value is " + std::to_string(value.size()) + " bytes, more than " +
                             std::to_string(kMaxOverrideBytes));
  YAML::Node parsed;
  try {
    parsed = YAML::Load(value);
  } catch (const YAML::Exception&) {
    throw override_error(file, key, "malformed value '" + value + "'");
  }
  long visits = 0;
  check_tree(parsed, file + " (from --set): key '" + key + "'", visits);
  return without_marks(parsed);
}

// A near-miss spelling of `key` (not just any short key a few edits away:
// 'min' and 'max' are three edits apart).
bool near_miss(const std::string& k, const std::string& key) {
  const std::size_t d = edit_distance(k, key);
  return d > 0 && d <= 3 && 2 * d < key.size();
}
}  // namespace

InputNode::InputNode(YAML::Node node, std::string path, std::shared_ptr<const std::string> file)
    : node_(std::move(node)),
      path_(std::move(path)),
      file_(std::move(file)),
      used_(std::make_shared<std::set<std::string>>()) {}

InputNode InputNode::load(const std::string& file, const std::vector<std::string>& overrides) {
  auto fname = std::make_shared<const std::string>(file);
  // A directory, FIFO or device (/dev/zero) is refused before reading: they
  // would fail deep in the stream, block or never end.
  std::error_code ec;
  const auto st = std::filesystem::status(file, ec);
  if (ec || !std::filesystem::exists(st)) throw InputError(file + ": cannot open the scene file");
  if (std::filesystem::is_directory(st))
    throw InputError(file + ": is a directory, not a scene file");
  if (!std::filesystem::is_regular_file(st))
    throw InputError(file + ": not a regular file (a scene is a YAML file)");
  const std::uintmax_t bytes = std::filesystem::file_size(file, ec);
  if (ec || bytes > kMaxSceneBytes)
    throw InputError(file + ": " +
                     (ec ? std::string("cannot read its size")
                         : std::to_string(bytes) + " bytes, more than the " +
                               std::to_string(kMaxSceneBytes) + " a scene file may have"));
  std::ifstream in(file, std::ios::binary);
  if (!in) throw InputError(file + ": cannot open the scene file");
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) throw InputError(file + ": cannot read the scene file");
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    std::ostringstream o;
    o << file << ":" << e.mark.line + 1 << ": malformed YAML: " << e.msg;
    throw InputError(o.str());
  }
  if (!root.IsMap()) throw InputError(file + ": the scene must be a YAML mapping");
  long visits = 0;
  check_tree(root, file, visits);
  for (const std::string& ov : overrides) {
    const auto eq = ov.find('=');
    if (eq == std::string::npos || eq == 0)
      throw InputError(file + " (from --set): '" + ov + "': expected key.path=value");
    const std::string key = ov.substr(0, eq), value = ov.substr(eq + 1);
    const auto parts = split(key, '.');
    YAML::Node cur = root;
    for (std::size_t k = 0; k < parts.size(); ++k) {
      const std::string& part = parts[k];
      const bool last = k + 1 == parts.size();
      if (cur.IsSequence()) {
        if (!is_index(part) || std::stoul(part) >= cur.size())
          throw override_error(file, key, "'" + part + "' is not an index of the list");
        if (last) {
          cur[std::stoul(part)] = override_value(file, key, value);
        } else {
          cur.reset(cur[std::stoul(part)]);
        }
        continue;
      }
      if (!cur.IsMap() && !cur.IsNull())
        throw override_error(file, key, "'" + part + "' is below a value, not a mapping");
      if (last) {
        cur[part] = override_value(file, key, value);
      } else {
        if (!cur[part]) cur[part] = YAML::Node(YAML::NodeType::Map);
        YAML::Node next = cur[part];
        cur.reset(next);
      }
    }
  }
  return InputNode(root, "", fname);
}

int InputNode::line() const {
  const auto m = node_.Mark();
  return m.line >= 0 ? m.line + 1 : 0;
}

int InputNode::line_of(const std::string& key) const {
  if (node_.IsMap())
    for (const auto& kv : node_)
      if (kv.first.as<std::string>() == key) {
        const auto m = kv.first.Mark();
        return m.line >= 0 ? m.line + 1 : 0;  // no mark: the key came from --set
      }
  return line();
}

std::string InputNode::key_path(const std::string& key) const {
  if (key.empty()) return path_;
  return path_.empty() ? key : path_ + "." + key;
}

std::string InputNode::where(const std::string& key) const {
  std::ostringstream o;
  const int l = key.empty() ? line() : line_of(key);
  o << *file_;
  if (l > 0)
    o << ":" << l;
  else
    o << " (from --set)";
  const std::string kp = key_path(key);
  if (!kp.empty()) o << ": key '" << kp << "'";
  // The key is in the file but its value was replaced by --set.
  if (l > 0 && !key.empty() && node_.IsMap() && node_[key] && node_[key].Mark().line < 0)
    o << " (value from --set)";
  return o.str();
}

void InputNode::fail(const std::string& key, const std::string& message) const {
  throw InputError(where(key) + ": " + message);
}

bool InputNode::has(const std::string& key) const {
  return node_.IsMap() && node_[key] && !node_[key].IsNull();
}

YAML::Node InputNode::get(const std::string& key) const {
  if (!node_.IsMap()) fail("", "expected a mapping with key '" + key + "'");
  used_->insert(key);
  YAML::Node n = node_[key];
  if (!n || n.IsNull()) {
    // A misspelt required key: name the misspelling and its line, not just
    // the missing key at the mapping's line.
    for (const auto& kv : node_) {
      const std::string k = kv.first.as<std::string>();
      if (!used_->count(k) && near_miss(k, key))
        throw InputError(where(k) + ": unknown key (did you mean '" + key + "'?)");
    }
    fail(key, "required key is missing");
  }
  return n;
}

InputNode InputNode::child(const std::string& key) const {
  YAML::Node n = get(key);
  if (!n.IsMap()) fail(key, "expected a mapping");
  return InputNode(n, key_path(key), file_);
}

std::optional<InputNode> InputNode::optional_child(const std::string& key) const {
  if (!has(key)) {
    used_->insert(key);
    return std::nullopt;
  }
  return child(key);
}

std::vector<InputNode> InputNode::list(const std::string& key) const {
  YAML::Node n = get(key);
  if (!n.IsSequence()) fail(key, "expected a list");
  std::vector<InputNode> out;
  for (std::size_t i = 0; i < n.size(); ++i)
    out.emplace_back(n[i], key_path(key) + "." + std::to_string(i), file_);
  return out;
}

std::vector<InputNode> InputNode::optional_list(const std::string& key) const {
  if (!has(key)) {
    used_->insert(key);
    return {};
  }
  return list(key);
}

double InputNode::number(const std::string& key) const {
  YAML::Node n = get(key);
  double v = 0;
  if (!n.IsScalar() || !YAML::convert<double>::decode(n, v))
    fail(key, "expected a number, got '" +
                  (n.IsScalar() ? n.Scalar()
                                : std::string("<") + (n.IsMap() ? "mapping" : "list") + ">") +
                  "'");
  if (!std::isfinite(v)) fail(key, "expected a finite number");
  return v;
}

double InputNode::number(const std::string& key, double fallback) const {
  if (!has(key)) {
    used_->insert(key);
    return fallback;
  }
  return number(key);
}

long long InputNode::integer(const std::string& key) const {
  YAML::Node n = get(key);
  long long v = 0;
  if (!n.IsScalar() || !YAML::convert<long long>::decode(n, v))
    fail(key, "expected an integer, got '" + (n.IsScalar() ? n.Scalar() : "?") + "'");
  return v;
}

long long InputNode::integer(const std::string& key, long long fallback) const {
  if (!has(key)) {
    used_->insert(key);
    return fallback;
  }
  return integer(key);
}

long long InputNode::integer_in(const std::string& key, long long lo, long long hi) const {
  const long long v = integer(key);
  if (v < lo || v > hi)
    fail(key, "value " + std::to_string(v) + " is outside [" + std::to_string(lo) + ", " +
                  std::to_string(hi) + "]");
  return v;
}

long long InputNode::integer_in(const std::string& key, long long fallback, long long lo,
                                long long hi) const {
  if (!has(key)) {
    used_->insert(key);
    return fallback;
  }
  return integer_in(key, lo, hi);
}

bool InputNode::boolean(const std::string& key, bool fallback) const {
  if (!has(key)) {
    used_->insert(key);
    return fallback;
  }
  YAML::Node n = get(key);
  bool v = false;
  if (!n.IsScalar() || !YAML::convert<bool>::decode(n, v))
    fail(key, "expected true or false, got '" + (n.IsScalar() ? n.Scalar() : "?") + "'");
  return v;
}

std::string InputNode::string(const std::string& key) const {
  YAML::Node n = get(key);
  if (!n.IsScalar()) fail(key, "expected a string");
  return n.Scalar();
}

std::string InputNode::string(const std::string& key, const std::string& fallback) const {
  if (!has(key)) {
    used_->insert(key);
    return fallback;
  }
  return string(key);
}

std::string InputNode::choice(const std::string& key, const std::vector<std::string>& options,
                              const std::string& fallback) const {
  const std::string v = fallback.empty() ? string(key) : string(key, fallback);
  if (std::find(options.begin(), options.end(), v) == options.end()) {
    std::string all;
    for (const auto& o : options) all += (all.empty() ? "" : ", ") + o;
    fail(key, "'" + v + "' is not one of: " + all);
  }
  return v;
}

Vec3 InputNode::vec3(const std::string& key) const {
  YAML::Node n = get(key);
  if (!n.IsSequence() || n.size() != 3) fail(key, "expected a list of three numbers [x, y, z]");
  Vec3 v;
  for (int d = 0; d < 3; ++d) {
    double c = 0;
    if (!n[d].IsScalar() || !YAML::convert<double>::decode(n[d], c) || !std::isfinite(c))
      fail(key, "expected a list of three numbers [x, y, z]");
    v[d] = c;
  }
  return v;
}

Vec3 InputNode::vec3(const std::string& key, const Vec3& fallback) const {
  if (!has(key)) {
    used_->insert(key);
    return fallback;
  }
  return vec3(key);
}

std::vector<std::string> InputNode::strings(const std::string& key) const {
  YAML::Node n = get(key);
  if (!n.IsSequence()) fail(key, "expected a list of names");
  std::vector<std::string> out;
  for (const auto& e : n) {
    if (!e.IsScalar()) fail(key, "expected a list of names");
    out.push_back(e.Scalar());
  }
  return out;
}

void InputNode::check_range(const std::string& key, double v, double lo, double hi, bool lo_open,
                            bool hi_open) const {
  const bool ok_lo = lo_open ? v > lo : v >= lo;
  const bool ok_hi = hi_open ? v < hi : v <= hi;
  if (ok_lo && ok_hi) return;
  std::ostringstream o;
  o << "value " << v << " is outside " << (lo_open ? "(" : "[") << lo << ", " << hi
    << (hi_open ? ")" : "]");
  fail(key, o.str());
}

double InputNode::positive(const std::string& key) const {
  const double v = number(key);
  if (!(v > 0)) {
    std::ostringstream o;
    o << "must be > 0, got " << v;
    fail(key, o.str());
  }
  return v;
}

double InputNode::positive(const std::string& key, double fallback) const {
  if (!has(key)) {
    used_->insert(key);
    return fallback;
  }
  return positive(key);
}

double InputNode::in_range(const std::string& key, double lo, double hi, bool lo_open,
                           bool hi_open) const {
  const double v = number(key);
  check_range(key, v, lo, hi, lo_open, hi_open);
  return v;
}

double InputNode::in_range(const std::string& key, double fallback, double lo, double hi,
                           bool lo_open, bool hi_open) const {
  if (!has(key)) {
    used_->insert(key);
    return fallback;
  }
  return in_range(key, lo, hi, lo_open, hi_open);
}

void InputNode::finish() const {
  if (!node_.IsMap()) return;
  std::vector<std::string> known(used_->begin(), used_->end());
  // yaml-cpp keeps both entries of a duplicated key and node[key] returns the
  // first: the second would be silently ignored.
  std::map<std::string, int> first_line;
  for (const auto& kv : node_) {
    const std::string k = kv.first.as<std::string>();
    const int l = kv.first.Mark().line + 1;
    const auto [it, fresh] = first_line.emplace(k, l);
    if (!fresh) {
      std::ostringstream o;
      o << *file_ << ":" << l << ": key '" << key_path(k) << "': given twice (first at line "
        << it->second << ")";
      throw InputError(o.str());
    }
  }
  for (const auto& kv : node_) {
    const std::string k = kv.first.as<std::string>();
    if (used_->count(k)) continue;
    std::string hint;
    std::size_t best = std::numeric_limits<std::size_t>::max();
    for (const auto& c : known) {
      const std::size_t d = edit_distance(k, c);
      if (d < best && d <= 3) best = d, hint = c;
    }
    std::ostringstream o;
    o << where(k) << ": unknown key";
    if (!hint.empty()) o << " (did you mean '" << hint << "'?)";
    throw InputError(o.str());
  }
}

}  // namespace seeddem
