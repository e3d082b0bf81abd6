#pragma once
// Strict, position-aware access to a YAML scene file.
//
// Every value is read through an InputNode, which remembers which keys of a
// mapping were read; finish() then rejects any key nobody asked for, so a
// misspelt key is never silently ignored. Errors carry the file, line and
// full key path, and map to exit code 2 in the command line.
#include <yaml-cpp/yaml.h>

#include <memory>
#include <optional>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/vec.hpp"

namespace seeddem {

class InputError : public std::runtime_error {
 public:
  explicit InputError(const std::string& what) : std::runtime_error(what) {}
};

class InputNode {
 public:
  InputNode(YAML::Node node, std::string path, std::shared_ptr<const std::string> file);

  // Loads a file and applies `--set key.path=value` overrides.
  static InputNode load(const std::string& file, const std::vector<std::string>& overrides);

  const std::string& path() const { return path_; }
  const std::string& file() const { return *file_; }
  int line() const;                                      // 1-based; 0 if unknown (e.g. from --set)
  std::string where(const std::string& key = "") const;  // "file:line: key 'a.b'"
  [[noreturn]] void fail(const std::string& key, const std::string& message) const;

  bool has(const std::string& key) const;
  InputNode child(const std::string& key) const;  // required mapping
  std::optional<InputNode> optional_child(const std::string& key) const;
  std::vector<InputNode> list(const std::string& key) const;  // required sequence
  std::vector<InputNode> optional_list(const std::string& key) const;

  double number(const std::string& key) const;
  double number(const std::string& key, double fallback) const;
  long long integer(const std::string& key) const;
  long long integer(const std::string& key, long long fallback) const;
  // Checked integers: fail unless lo <= v <= hi (every count that sizes an
  // allocation or a loop has one, so no input wraps or exhausts memory).
  long long integer_in(const std::string& key, long long lo, long long hi) const;
  long long integer_in(const std::string& key, long long fallback, long long lo,
                       long long hi) const;
  bool boolean(const std::string& key, bool fallback) const;
  std::string string(const std::string& key) const;
  std::string string(const std::string& key, const std::string& fallback) const;
  std::string choice(const std::string& key, const std::vector<std::string>& options,
                     const std::string& fallback = "") const;
  Vec3 vec3(const std::string& key) const;
  Vec3 vec3(const std::string& key, const Vec3& fallback) const;
  std::vector<std::string> strings(const std::string& key) const;

  // Checked numbers: fail unless lo < v (or <=), v < hi (or <=).
  double positive(const std::string& key) const;
  double positive(const std::string& key, double fallback) const;
  double in_range(const std::string& key, double lo, double hi, bool lo_open, bool hi_open) const;
  double in_range(const std::string& key, double fallback, double lo, double hi, bool lo_open,
                  bool hi_open) const;

  // Rejects every key of this mapping that was not read (with a suggestion).
  void finish() const;
  // The raw node (for embedding the scene in outputs).
  const YAML::Node& raw() const { return node_; }

 private:
  YAML::Node node_;
  std::string path_;
  std::shared_ptr<const std::string> file_;
  std::shared_ptr<std::set<std::string>> used_;
  YAML::Node get(const std::string& key) const;  // marks used
  std::string key_path(const std::string& key) const;
  int line_of(const std::string& key) const;
  void check_range(const std::string& key, double v, double lo, double hi, bool lo_open,
                   bool hi_open) const;
};

}  // namespace seeddem
