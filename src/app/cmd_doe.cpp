// `seeddem doe ...`: designs, campaign runs, response-surface fits and
// optimisation (paper 001 section 3.2; issue 8).
#include "app/cmd_doe.hpp"

#include <fcntl.h>
#include <mpi.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <sstream>

#include "analysis/doe_design.hpp"
#include "analysis/doe_optimize.hpp"
#include "analysis/response_surface.hpp"
#include "io/input_tree.hpp"
#include "scenes/scene.hpp"

extern char** environ;

namespace {

namespace fs = std::filesystem;
namespace sa = seeddem::analysis;
using Json = nlohmann::json;

int world_rank() {
  int initialized = 0;
  MPI_Initialized(&initialized);
  int rank = 0;
  if (initialized) MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  return rank;
}

// Runs a subcommand body; bad input becomes exit code 2 (via main's
// CLI::ParseError handler), other failures exit code 1.
template <typename Body>
void guarded(const char* command, Body&& body) {
  try {
    body();
  } catch (const sa::DoeInputError& error) {
    if (world_rank() == 0)
      std::cerr << "seeddem doe " << command << ": error: " << error.what() << "\n";
    throw CLI::RuntimeError(2);
  } catch (const CLI::Error&) {
    throw;
  } catch (const std::exception& error) {
    if (world_rank() == 0)
      std::cerr << "seeddem doe " << command << ": failed: " << error.what() << "\n";
    throw CLI::RuntimeError(1);
  }
}

void write_text(const std::string& path, const std::string& text) {
  if (path.empty() || path == "-") {
    std::cout << text;
    return;
  }
  const std::string temporary = path + ".tmp";
  {
    std::ofstream out(temporary);
    if (!out) throw sa::DoeInputError("cannot write '" + path + "'");
    out << text;
  }
  fs::rename(temporary, path);
}

std::string read_text(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw sa::DoeInputError("cannot open '" + path + "'");
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

std::vector<sa::DoeFactor> parse_factor_specs(const std::vector<std::string>& specs) {
  std::vector<sa::DoeFactor> factors;
  for (const auto& spec : specs) factors.push_back(sa::parse_factor_spec(spec));
  return factors;
}

std::pair<std::string, std::string> split_assignment(const std::string& text,
                                                     const std::string& option) {
  const auto equals = text.find('=');
  if (equals == std::string::npos || equals == 0 || equals + 1 == text.size())
    throw sa::DoeInputError(option + " '" + text + "': expected NAME=VALUE");
  return {text.substr(0, equals), text.substr(equals + 1)};
}

double parse_double(const std::string& text, const std::string& what) {
  std::size_t used = 0;
  double value = 0.0;
  try {
    value = std::stod(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used != text.size() || !std::isfinite(value))
    throw sa::DoeInputError(what + ": '" + text + "' is not a finite number");
  return value;
}

// ---------------------------------------------------------------- design

struct DesignArgs {
  std::vector<std::string> factors;
  std::string type = "ccf";
  std::optional<double> alpha;
  int center = 6;
  bool randomize = false;
  std::uint64_t seed = 1;
  std::string out;
};

void design_command(const DesignArgs& args) {
  sa::DesignOptions options;
  options.kind = sa::parse_design_kind(args.type);
  options.alpha = args.alpha;
  options.center_points = args.center;
  options.randomize = args.randomize;
  options.seed = args.seed;
  const auto design = sa::make_design(parse_factor_specs(args.factors), options);
  std::ostringstream text;
  sa::write_doe_table(sa::design_to_table(design), text);
  write_text(args.out, text.str());
  if (!args.out.empty() && args.out != "-")
    std::cerr << "wrote " << design.points.size() << " runs (" << sa::design_kind_name(design.kind)
              << ", alpha " << sa::format_number(design.alpha) << ") to " << args.out << "\n";
}

// ---------------------------------------------------------------- run

struct RunArgs {
  std::string design;
  std::string scene;
  std::vector<std::string> maps;
  std::vector<std::string> sets;
  std::vector<std::string> factors;
  std::string out = "doe_runs";
  std::string results;
  std::string seed_key = "simulation.seed";
  std::uint64_t base_seed = 1000;
  std::vector<std::string> responses;
  std::string launcher;
  std::string executable;
  std::string slurm;
  std::vector<std::string> slurm_options;
  int point = 0;
  bool collect_only = false;
  bool dry_run = false;
  std::vector<std::string> original_args;  // to write the SLURM script
};

struct FactorMap {
  std::string key;
  double scale = 1.0;
};

struct CampaignPoint {
  std::size_t row = 0;
  fs::path dir;
  std::vector<std::string> overrides;
};

std::vector<std::string> split_words(const std::string& text) {
  std::istringstream stream(text);
  std::vector<std::string> words;
  std::string word;
  while (stream >> word) words.push_back(word);
  return words;
}

// A run is done when its summary.json holds a "metrics" object.
std::optional<Json> finished_metrics(const fs::path& dir) {
  const fs::path summary = dir / "summary.json";
  if (!fs::exists(summary)) return std::nullopt;
  try {
    const Json json = Json::parse(read_text(summary.string()));
    if (json.contains("metrics") && json["metrics"].is_object()) return json["metrics"];
  } catch (const std::exception&) {
  }
  return std::nullopt;
}

// The child must not inherit the parent's Open MPI / PMIx job identity, or
// its MPI_Init would try to join our job instead of starting its own.
std::vector<std::string> child_environment() {
  std::vector<std::string> kept;
  for (char** entry = environ; *entry != nullptr; ++entry) {
    const std::string variable = *entry;
    const bool mpi_job = (variable.starts_with("OMPI_") && !variable.starts_with("OMPI_ALLOW_") &&
                          !variable.starts_with("OMPI_MCA_rmaps_base_oversubscribe")) ||
                         variable.starts_with("PMIX_") || variable.starts_with("PMI_") ||
                         variable.starts_with("OPAL_");
    if (!mpi_job) kept.push_back(variable);
  }
  return kept;
}

int run_process(const std::vector<std::string>& command, const fs::path& log_path) {
  std::vector<char*> argv;
  for (const auto& word : command) argv.push_back(const_cast<char*>(word.c_str()));
  argv.push_back(nullptr);
  const auto environment = child_environment();
  std::vector<char*> envp;
  for (const auto& variable : environment) envp.push_back(const_cast<char*>(variable.c_str()));
  envp.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, log_path.c_str(),
                                   O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_adddup2(&actions, STDOUT_FILENO, STDERR_FILENO);
  pid_t pid = 0;
  const int spawn_error = posix_spawnp(&pid, argv[0], &actions, nullptr, argv.data(), envp.data());
  posix_spawn_file_actions_destroy(&actions);
  if (spawn_error != 0)
    throw std::runtime_error("cannot start '" + command[0] + "': " + std::strerror(spawn_error));
  int status = 0;
  while (waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) throw std::runtime_error("waitpid failed");
  }
  if (WIFEXITED(status)) return WEXITSTATUS(status);
  return 128 + (WIFSIGNALED(status) ? WTERMSIG(status) : 0);
}

std::string shell_quote(const std::string& word) {
  if (!word.empty() && word.find_first_not_of("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ"
                                              "0123456789_-+=./:,@%^") == std::string::npos)
    return word;
  std::string quoted = "'";
  for (char c : word) quoted += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return quoted + "'";
}

void collect_results(const sa::DoeTable& design, const std::vector<CampaignPoint>& points,
                     const RunArgs& args, const std::string& results_path) {
  sa::DoeTable results = design;
  results.comments.push_back("responses collected by seeddem doe run from " + args.out +
                             "/point_*/summary.json");
  std::vector<std::optional<Json>> metrics(points.size());
  std::vector<std::string> names = args.responses;
  std::set<std::string> seen(names.begin(), names.end());
  std::size_t done = 0;
  for (std::size_t p = 0; p < points.size(); ++p) {
    metrics[p] = finished_metrics(points[p].dir);
    if (!metrics[p]) continue;
    ++done;
    if (!args.responses.empty()) continue;
    for (const auto& [name, value] : metrics[p]->items())
      if (value.is_number() && seen.insert(name).second) names.push_back(name);
  }
  for (const auto& name : names) {
    if (design.has_column(name))
      throw sa::DoeInputError("metric '" + name + "' has the name of a design column");
    const int column = results.ensure_column(name);
    for (std::size_t p = 0; p < points.size(); ++p) {
      if (!metrics[p] || !metrics[p]->contains(name)) continue;
      const auto& value = (*metrics[p])[name];
      if (value.is_number() && std::isfinite(value.get<double>()))
        results.cells[points[p].row][column] = sa::format_number(value.get<double>());
    }
  }
  sa::write_doe_table_file(results, results_path);
  std::cout << "results: " << results_path << " (" << done << " of " << points.size()
            << " points done, " << names.size() << " responses)\n";
}

void run_command(const RunArgs& args) {
  const int rank = world_rank();
  int ranks = 1;
  int mpi_up = 0;
  MPI_Initialized(&mpi_up);
  if (mpi_up) MPI_Comm_size(MPI_COMM_WORLD, &ranks);

  const sa::DoeTable design = sa::read_doe_table(args.design);
  const auto factors = sa::resolve_factors(design, parse_factor_specs(args.factors));
  const Eigen::MatrixXd coded = sa::coded_factor_matrix(design, factors);
  if (design.cells.empty()) throw sa::DoeInputError(args.design + ": the design has no rows");
  if (args.scene.empty() && !args.collect_only)
    throw sa::DoeInputError("--scene SCENE.yaml is required");

  std::map<std::string, FactorMap> maps;
  for (const auto& text : args.maps) {
    auto [name, target] = split_assignment(text, "--map");
    FactorMap map;
    const auto star = target.find('*');
    map.key = target.substr(0, star);
    if (star != std::string::npos)
      map.scale = parse_double(target.substr(star + 1), "--map " + text + " scale");
    if (std::none_of(factors.begin(), factors.end(),
                     [&](const sa::DoeFactor& f) { return f.name == name; }))
      throw sa::DoeInputError("--map " + text + ": '" + name + "' is not a design factor");
    maps[name] = map;
  }
  for (const auto& factor : factors)
    if (!maps.count(factor.name) && !args.collect_only)
      throw sa::DoeInputError("factor '" + factor.name + "' has no --map " + factor.name +
                              "=scene.key (every design factor must reach the scene)");
  for (const auto& text : args.sets) split_assignment(text, "--set");

  // One point per design row, its folder named by the row (stable on resume).
  std::vector<CampaignPoint> points;
  for (std::size_t i = 0; i < design.cells.size(); ++i) {
    CampaignPoint point;
    point.row = i;
    char name[32];
    std::snprintf(name, sizeof(name), "point_%03zu", i + 1);
    point.dir = fs::path(args.out) / name;
    point.overrides = args.sets;
    for (std::size_t j = 0; j < factors.size(); ++j) {
      const auto it = maps.find(factors[j].name);
      if (it == maps.end()) continue;
      const double actual = factors[j].to_actual(coded(i, j)) * it->second.scale;
      point.overrides.push_back(it->second.key + "=" + sa::format_number(actual));
    }
    // Every run, replicates included, gets its own random seed.
    if (!args.seed_key.empty())
      point.overrides.push_back(args.seed_key + "=" + std::to_string(args.base_seed + i));
    points.push_back(point);
  }
  const std::string results_path =
      args.results.empty() ? (fs::path(args.out) / "results.csv").string() : args.results;

  std::string executable = args.executable;
  if (executable.empty()) executable = fs::read_symlink("/proc/self/exe").string();
  const auto command_for = [&](const CampaignPoint& point) {
    std::vector<std::string> command = split_words(args.launcher);
    command.push_back(executable);
    command.push_back("run");
    command.push_back(args.scene);
    for (const auto& override_text : point.overrides) {
      command.push_back("--set");
      command.push_back(override_text);
    }
    command.push_back("--out");
    command.push_back(point.dir.string());
    return command;
  };

  std::vector<std::size_t> pending;
  for (std::size_t p = 0; p < points.size(); ++p)
    if (!finished_metrics(points[p].dir)) pending.push_back(p);

  // Every point to run is validated as `seeddem check` would, before
  // anything is launched or a SLURM array written (issue 25: a --map to a
  // key that does not exist launched all 16 points to fail, and --slurm
  // wrote the array with exit 0). Every rank checks the same points, so all
  // reach the same verdict; MPI_COMM_SELF: no collective.
  if (!args.collect_only)
    for (std::size_t p : pending) {
      if (args.point > 0 && p + 1 != static_cast<std::size_t>(args.point)) continue;
      try {
        const seeddem::InputNode root = seeddem::InputNode::load(args.scene, points[p].overrides);
        (void)seeddem::build_scene(root, MPI_COMM_SELF);
      } catch (const seeddem::InputError& e) {
        throw sa::DoeInputError(
            "design point " + std::to_string(p + 1) +
            " is not a valid scene (check the --map keys and ranges): " + e.what());
      } catch (const std::invalid_argument& e) {
        throw sa::DoeInputError("design point " + std::to_string(p + 1) +
                                " is not a valid scene: " + args.scene + ": " + e.what());
      }
    }

  if (!args.slurm.empty()) {
    if (rank != 0) return;
    if (pending.empty()) {
      std::cout << "all " << points.size() << " points are done; nothing to submit\n";
      collect_results(design, points, args, results_path);
      return;
    }
    // Pending rows as SLURM ranges, e.g. 1-5,7,9-11.
    std::string array;
    for (std::size_t q = 0; q < pending.size();) {
      std::size_t last = q;
      while (last + 1 < pending.size() && pending[last + 1] == pending[last] + 1) ++last;
      array += (array.empty() ? "" : ",") + std::to_string(pending[q] + 1);
      if (last > q) array += "-" + std::to_string(pending[last] + 1);
      q = last + 1;
    }
    // The array task re-enters this seeddem's `doe run --point N` with the
    // same arguments.
    const std::string self = fs::read_symlink("/proc/self/exe").string();
    std::string rerun = shell_quote(self) + " doe run";
    for (const auto& word : args.original_args) rerun += " " + shell_quote(word);
    std::ostringstream script;
    script << "#!/bin/bash\n"
           << "# SeedDEM design-of-experiments campaign: one array task per design point.\n"
           << "# Submit: sbatch " << args.slurm << "\n"
           << "# Then, when the array is finished, collect the responses:\n"
           << "#   " << rerun << " --collect-only\n"
           << "#SBATCH --job-name=seeddem-doe\n"
           << "#SBATCH --array=" << array << "\n"
           << "#SBATCH --output=" << (fs::path(args.out) / "slurm-%A_%a.log").string() << "\n";
    for (const auto& option : args.slurm_options) script << "#SBATCH " << option << "\n";
    script << "set -euo pipefail\n"
           << "mkdir -p " << shell_quote(args.out) << "\n"
           << "exec " << rerun << " --point \"${SLURM_ARRAY_TASK_ID}\"\n";
    write_text(args.slurm, script.str());
    fs::permissions(args.slurm, fs::perms::owner_exec | fs::perms::group_exec,
                    fs::perm_options::add);
    std::cout << "wrote " << args.slurm << ": " << pending.size() << " array tasks (of "
              << points.size() << " points)\n";
    return;
  }

  std::vector<std::size_t> mine;
  if (args.point > 0) {
    if (static_cast<std::size_t>(args.point) > points.size())
      throw sa::DoeInputError("--point " + std::to_string(args.point) + ": the design has " +
                              std::to_string(points.size()) + " points");
    if (rank == 0) mine.push_back(args.point - 1);  // a SLURM task is one process
  } else if (!args.collect_only) {
    // Points split round-robin over the ranks; each rank runs its share in
    // sequence (each simulation a separate process).
    for (std::size_t q = rank; q < pending.size(); q += ranks) mine.push_back(pending[q]);
  }
  if (rank == 0 && !args.collect_only && args.point == 0)
    std::cout << "campaign: " << points.size() << " points, " << points.size() - pending.size()
              << " already done, " << pending.size() << " to run on " << ranks << " rank(s)\n";

  int failures = 0;
  for (std::size_t p : mine) {
    const auto& point = points[p];
    const auto command = command_for(point);
    std::string printable;
    for (const auto& word : command)
      printable += (printable.empty() ? "" : " ") + shell_quote(word);
    if (args.dry_run) {
      std::cout << printable << "\n";
      continue;
    }
    if (finished_metrics(point.dir)) {
      std::cout << "[rank " << rank << "] point " << p + 1 << ": done already\n";
      continue;
    }
    fs::create_directories(point.dir);
    std::cout << "[rank " << rank << "] point " << p + 1 << "/" << points.size() << ": "
              << printable << std::endl;
    const int code = run_process(command, point.dir / "log.txt");
    if (code != 0 || !finished_metrics(point.dir)) {
      ++failures;
      std::cerr << "[rank " << rank << "] point " << p + 1 << " FAILED (exit code " << code
                << ", log " << (point.dir / "log.txt").string() << ")\n";
    }
  }
  int total_failures = failures;
  if (mpi_up && ranks > 1)
    MPI_Allreduce(&failures, &total_failures, 1, MPI_INT, MPI_SUM, MPI_COMM_WORLD);
  if (rank == 0 && !args.dry_run && args.point == 0)
    collect_results(design, points, args, results_path);
  if (total_failures > 0)
    throw std::runtime_error(std::to_string(total_failures) +
                             " point(s) failed; rerun the same command to retry them");
}

// ---------------------------------------------------------------- fit

struct FitArgs {
  std::string results;
  std::vector<std::string> responses;
  std::vector<std::string> factors;
  std::string model = "quadratic";
  std::vector<std::string> terms;
  std::optional<double> reduce;
  std::string reduce_method = "all";
  bool hierarchy = false;
  std::string format = "table";
  std::string out;
  std::string out_dir;
};

void fit_command(const FitArgs& args) {
  if (world_rank() != 0) return;
  if (args.format != "table" && args.format != "json" && args.format != "csv")
    throw sa::DoeInputError("--format '" + args.format + "': expected table, json or csv");
  const sa::DoeTable table = sa::read_doe_table(args.results);
  const auto factors = sa::resolve_factors(table, parse_factor_specs(args.factors));
  sa::FitOptions options;
  options.order = sa::parse_model_order(args.model);
  options.explicit_terms = args.terms;
  options.reduce_alpha = args.reduce;
  options.keep_hierarchy = args.hierarchy;
  if (args.reduce_method == "all")
    options.reduction = sa::FitOptions::ReductionMethod::kAllAtOnce;
  else if (args.reduce_method == "stepwise")
    options.reduction = sa::FitOptions::ReductionMethod::kStepwise;
  else
    throw sa::DoeInputError("--reduce-method '" + args.reduce_method +
                            "': expected all or stepwise");
  if (args.responses.size() > 1 && !args.out.empty())
    throw sa::DoeInputError("--out takes one response; use --out-dir for several");
  std::vector<std::string> texts;
  for (const auto& response : args.responses) {
    const auto fit = sa::fit_response_surface(table, factors, response, options);
    std::string text = args.format == "json"  ? sa::fit_to_json(fit)
                       : args.format == "csv" ? sa::format_fit_csv(fit)
                                              : sa::format_fit_table(fit);
    if (!args.out_dir.empty()) {
      fs::create_directories(args.out_dir);
      const std::string extension = args.format == "table" ? "txt" : args.format;
      const std::string path =
          (fs::path(args.out_dir) / ("fit_" + response + "." + extension)).string();
      write_text(path, text);
      std::cerr << "wrote " << path << "\n";
    } else {
      texts.push_back(text);
    }
  }
  if (texts.empty()) return;
  if (args.format == "json" && texts.size() > 1) {
    // Several responses on one stream: a JSON array of fit objects.
    Json array = Json::array();
    for (const auto& text : texts) array.push_back(Json::parse(text));
    write_text(args.out, array.dump(2) + "\n");
    return;
  }
  std::string joined;
  for (const auto& text : texts) joined += (joined.empty() ? "" : "\n") + text;
  write_text(args.out, joined);
}

// ---------------------------------------------------------------- optimize

struct OptimizeArgs {
  std::vector<std::string> fits;
  std::vector<std::string> constraints;
  std::vector<std::string> fixed;
  std::vector<std::string> ranges;
  std::vector<std::string> goals;
  int grid = 0;  // automatic (OptimizeOptions::grid_points)
  std::string format = "table";
  std::string out;
  std::string grid_out;
};

void optimize_command(const OptimizeArgs& args) {
  if (world_rank() != 0) return;
  if (args.format != "table" && args.format != "json")
    throw sa::DoeInputError("--format '" + args.format + "': expected table or json");
  std::vector<sa::ResponseSurfaceFit> fits;
  for (const auto& path : args.fits) {
    const std::string text = read_text(path);
    Json json;
    try {
      json = Json::parse(text);
    } catch (const std::exception& error) {
      throw sa::DoeInputError(path + ": not valid JSON: " + error.what());
    }
    if (json.is_array()) {  // `doe fit --format json` with several responses
      for (const auto& entry : json) fits.push_back(sa::fit_from_json(entry.dump(), path));
    } else {
      fits.push_back(sa::fit_from_json(text, path));
    }
  }
  sa::OptimizeOptions options;
  options.grid_points = args.grid;
  for (const auto& text : args.constraints)
    options.constraints.push_back(sa::parse_constraint(text));
  for (const auto& text : args.fixed) {
    const auto [name, value] = split_assignment(text, "--fix");
    options.fixed[name] = parse_double(value, "--fix " + text);
  }
  for (const auto& text : args.ranges) {
    const auto factor = sa::parse_factor_spec(text);  // same NAME=LOW:HIGH syntax
    options.ranges[factor.name] = {factor.low, factor.high};
  }
  for (const auto& text : args.goals) {
    const auto [name, goal] = split_assignment(text, "--goal");
    options.goals[name] = sa::parse_goal(goal);
  }
  const auto result = sa::optimize_response_surfaces(fits, options);
  if (!args.grid_out.empty()) write_text(args.grid_out, sa::optimize_to_json(result, true));
  write_text(args.out, args.format == "json" ? sa::optimize_to_json(result, false)
                                             : sa::format_optimize_report(result));
}

}  // namespace

void add_doe_commands(CLI::App& app) {
  auto* doe = app.add_subcommand(
      "doe",
      "Design of experiments: CCD/Box-Behnken designs, campaign runs, response-surface "
      "fits with ANOVA, optimisation (paper 001 section 3.2)");
  doe->require_subcommand(1);

  auto design_args = std::make_shared<DesignArgs>();
  auto* design = doe->add_subcommand("design", "Write a design as CSV (coded and actual units)");
  design->add_option("--factor", design_args->factors, "NAME=LOW:HIGH[:UNIT], repeatable")
      ->required();
  design
      ->add_option("--type", design_args->type,
                   "ccf (face-centred, paper 001 Table 3), ccc (circumscribed/rotatable), "
                   "cci (inscribed), bbd (Box-Behnken)")
      ->capture_default_str();
  design->add_option("--alpha", design_args->alpha,
                     "axial distance for ccc/cci (default rotatable (2^k)^(1/4))");
  design->add_option("--center", design_args->center, "number of centre points")
      ->capture_default_str();
  design->add_flag("--randomize", design_args->randomize, "randomise the run order");
  design->add_option("--seed", design_args->seed, "run-order seed")->capture_default_str();
  design->add_option("--out", design_args->out, "output CSV (default stdout)");
  design->callback([design_args] { guarded("design", [&] { design_command(*design_args); }); });

  auto run_args = std::make_shared<RunArgs>();
  auto* run = doe->add_subcommand(
      "run", "Run every design point as a simulation and collect summary.json metrics");
  run->add_option("design", run_args->design, "design CSV (from doe design)")->required();
  run->add_option("--scene", run_args->scene, "scene YAML file");
  run->add_option(
      "--map", run_args->maps,
      "FACTOR=scene.key[*SCALE]: the scene value set from the factor's actual "
      "value (times SCALE, e.g. NP=metering.vacuum.negative_pressure*1000 for kPa -> Pa)");
  run->add_option("--set", run_args->sets, "key=value passed to every run");
  run->add_option("--factor", run_args->factors, "NAME=LOW:HIGH: override the design's ranges");
  run->add_option("--out", run_args->out, "campaign folder (point_NNN/ per design row)")
      ->capture_default_str();
  run->add_option("--results", run_args->results, "results CSV (default OUT/results.csv)");
  run->add_option("--seed-key", run_args->seed_key,
                  "scene key of the random seed, set to BASE+row per run ('' to leave alone)")
      ->capture_default_str();
  run->add_option("--base-seed", run_args->base_seed, "seed of the first row")
      ->capture_default_str();
  run->add_option("--responses", run_args->responses,
                  "metrics to collect (default all numeric metrics)")
      ->delimiter(',');
  run->add_option("--launcher", run_args->launcher,
                  "prefix for each simulation, e.g. \"mpiexec -n 2\"");
  run->add_option("--exe", run_args->executable, "simulator executable (default this seeddem)");
  run->add_option("--slurm", run_args->slurm,
                  "write a SLURM array script (one task per pending point) instead of running");
  run->add_option("--slurm-option", run_args->slurm_options,
                  "extra #SBATCH line, e.g. --slurm-option=--time=02:00:00");
  run->add_option("--point", run_args->point, "run only this design row (1-based; SLURM tasks)");
  run->add_flag("--collect-only", run_args->collect_only, "only collect finished runs");
  run->add_flag("--dry-run", run_args->dry_run, "print the commands instead of running them");
  run->callback([run, run_args] {
    // The arguments as given, minus the ones the SLURM task sets itself.
    run_args->original_args.clear();
    for (const auto* option : run->get_options()) {
      const std::string name = option->get_name();
      if (name == "--help" || name == "--slurm" || name == "--slurm-option" || name == "--point" ||
          name == "--collect-only" || name == "--dry-run" || option->count() == 0)
        continue;
      for (const auto& value : option->results()) {
        if (option->get_positional()) {
          run_args->original_args.push_back(fs::absolute(value).string());
        } else {
          run_args->original_args.push_back(name);  // e.g. "--map"
          run_args->original_args.push_back(value);
        }
      }
    }
    guarded("run", [&] { run_command(*run_args); });
  });

  auto fit_args = std::make_shared<FitArgs>();
  auto* fit = doe->add_subcommand(
      "fit", "Least-squares response-surface fit with Design-Expert ANOVA (coded factors)");
  fit->add_option("results", fit_args->results, "results CSV")->required();
  fit->add_option("--response", fit_args->responses, "response column, repeatable")->required();
  fit->add_option("--factor", fit_args->factors,
                  "NAME=LOW:HIGH: factor and range (default the CSV's '# factor' lines)");
  fit->add_option("--model", fit_args->model, "linear, 2fi or quadratic")->capture_default_str();
  fit->add_option("--terms", fit_args->terms, "explicit terms, e.g. NP,AV,NP*AV,NP^2")
      ->delimiter(',');
  fit->add_option("--reduce", fit_args->reduce, "drop terms with p > ALPHA and refit (e.g. 0.05)");
  fit->add_option("--reduce-method", fit_args->reduce_method,
                  "all (at once on the full-model p, as paper 001) or stepwise (backward)")
      ->capture_default_str();
  fit->add_flag("--hierarchy", fit_args->hierarchy, "keep the model hierarchical when reducing");
  fit->add_option("--format", fit_args->format, "table, json or csv")->capture_default_str();
  fit->add_option("--out", fit_args->out, "output file (default stdout)");
  fit->add_option("--out-dir", fit_args->out_dir, "write fit_<RESPONSE>.<ext> per response");
  fit->callback([fit_args] { guarded("fit", [&] { fit_command(*fit_args); }); });

  auto optimize_args = std::make_shared<OptimizeArgs>();
  auto* optimize = doe->add_subcommand(
      "optimize", "Feasible region and desirability optimum from fitted models (fit JSON)");
  optimize->add_option("fits", optimize_args->fits, "fit JSON files from doe fit --format json")
      ->required();
  optimize->add_option("--constraint", optimize_args->constraints,
                       "e.g. \"QI_O>=94\", \"MI_O<=2.5\", \"94<=QI_I<=100\"");
  optimize->add_option("--fix", optimize_args->fixed, "FACTOR=VALUE (actual units), e.g. CA=60");
  optimize->add_option("--range", optimize_args->ranges,
                       "FACTOR=LOW:HIGH search range (default the design range)");
  optimize->add_option("--goal", optimize_args->goals,
                       "RESPONSE=max|min|target=V|range|none (default from the constraints)");
  optimize
      ->add_option("--grid", optimize_args->grid,
                   "grid points per free factor (0: automatic, 201 up to two free factors, fewer "
                   "so that the grid stays within 1e6 points for more)")
      ->capture_default_str();
  optimize->add_option("--format", optimize_args->format, "table or json")->capture_default_str();
  optimize->add_option("--out", optimize_args->out, "output file (default stdout)");
  optimize->add_option("--grid-out", optimize_args->grid_out,
                       "write the grid with predictions and feasibility as JSON (for plots)");
  optimize->callback(
      [optimize_args] { guarded("optimize", [&] { optimize_command(*optimize_args); }); });
}
