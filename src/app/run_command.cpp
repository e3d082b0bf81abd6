#include "app/run_command.hpp"

#include <mpi.h>

#include <algorithm>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "app/run_output.hpp"
#include "app/stop_signal.hpp"
#include "app/thermo_csv.hpp"
#include "engine/soft_start.hpp"
#include "engine/stability_monitor.hpp"
#include "io/output_plan.hpp"
#include "io/restart_identity.hpp"
#include "scenes/scene.hpp"
#include "seeddem/version.hpp"

namespace seeddem {

namespace fs = std::filesystem;

namespace {
int rank_of(MPI_Comm c) {
  int r = 0;
  MPI_Comm_rank(c, &r);
  return r;
}

// Every rank parses the same input, so every rank reaches the same verdict;
// only rank 0 prints it. `overrides`: the --set arguments in effect (a
// restart without --set: the checkpoint's).
std::unique_ptr<Scene> load_scene(const RunOptions& opt, const std::vector<std::string>& overrides,
                                  MPI_Comm comm, int& exit_code);
std::unique_ptr<Scene> load_scene(const RunOptions& opt, MPI_Comm comm, int& exit_code) {
  return load_scene(opt, opt.overrides, comm, exit_code);
}
std::unique_ptr<Scene> load_scene(const RunOptions& opt, const std::vector<std::string>& overrides,
                                  MPI_Comm comm, int& exit_code) {
  try {
    const InputNode root = InputNode::load(opt.scene_file, overrides);
    return build_scene(root, comm);
  } catch (const InputError& e) {
    if (rank_of(comm) == 0) std::cerr << "seeddem: error: " << e.what() << "\n";
    exit_code = 2;
  } catch (const std::invalid_argument& e) {
    if (rank_of(comm) == 0)
      std::cerr << "seeddem: error: " << opt.scene_file << ": " << e.what() << "\n";
    exit_code = 2;
  }
  return nullptr;
}

// Writes `text` to `path` atomically (temporary name, then rename), so a
// killed run never leaves a half-written file that looks like a result.
void write_atomically(const fs::path& path, const std::string& text) {
  const fs::path tmp = path.string() + ".tmp";
  {
    std::ofstream o(tmp);
    if (!o) throw std::runtime_error("cannot create " + tmp.string());
    o << text;
    o.flush();
    if (!o) throw std::runtime_error("cannot write " + tmp.string());
  }
  std::error_code ec;
  fs::rename(tmp, path, ec);
  if (ec)
    throw std::runtime_error("cannot rename " + tmp.string() + " to " + path.string() + ": " +
                             ec.message());
}

std::string human_time(double s) {
  std::ostringstream o;
  if (s < 120)
    o << std::fixed << std::setprecision(0) << s << " s";
  else
    o << std::fixed << std::setprecision(1) << s / 60 << " min";
  return o.str();
}
}  // namespace

int check_command(const RunOptions& opt) {
  MPI_Comm comm = MPI_COMM_WORLD;
  int code = 0;
  auto scene = load_scene(opt, comm, code);
  if (!scene) return code;
  if (rank_of(comm) == 0) {
    std::cout << opt.scene_file << ": valid scene '" << scene->plan.name << "' (type "
              << scene->plan.type << ")\n";
    for (const auto& [k, v] : scene->derived)
      std::cout << "  " << std::left << std::setw(20) << k << " " << v << "\n";
    std::cout << "  " << std::left << std::setw(20) << "duration"
              << " " << scene->plan.duration << " s\n";
    // Bodies x steps x the measured cost of a body-step of each shape
    // (core/measured_rates.hpp); one line per insertion when there are several.
    const CostEstimate cost = estimate_cost(scene->plan.body_groups, scene->plan.steps);
    std::cout << "  " << std::left << std::setw(20) << "expected cost"
              << " " << cost.summary_line(opt.ranks) << "\n";
    if (cost.parts.size() > 1)
      for (std::size_t i = 0; i < cost.parts.size(); ++i)
        std::cout << "    " << std::left << std::setw(18) << "insertion " + std::to_string(i) << " "
                  << cost.part_line(i) << "\n";
    // What the run will write (output_plan.hpp): before a long run fills a disk.
    double bodies = 0, subs = 0;
    for (const BodyGroup& g : scene->plan.body_groups) {
      bodies += static_cast<double>(g.bodies);
      if (g.shape == measured::RateShape::multisphere)
        subs += static_cast<double>(g.bodies) * g.spheres;
    }
    const OutputVolume vol =
        estimate_output_volume(scene->plan.output, scene->plan.steps, bodies, subs);
    auto mb = [](double b) {
      std::ostringstream o;
      o << std::setprecision(3) << b / 1e6 << " MB";
      return o.str();
    };
    std::cout << "  " << std::left << std::setw(20) << "expected output"
              << " about " << mb(vol.total()) << ": results.h5 " << mb(vol.results_bytes) << " ("
              << vol.snapshots << " snapshots, before compression), VTK " << mb(vol.vtk_bytes)
              << " (" << vol.vtk_frames << " frames), checkpoints " << mb(vol.checkpoint_bytes)
              << " ("
              << std::min<long long>(vol.checkpoints_written, scene->plan.output.checkpoints_kept)
              << " kept of " << vol.checkpoints_written << ")\n";
  }
  return 0;
}

namespace {

// A fresh run into a folder that holds an earlier run's outputs moves them
// into <folder>/earlier_run_<N>/ (the smallest unused N; nothing is
// deleted), so that the folder holds one run: a later `--restart <folder>`
// could otherwise continue the earlier run's newest checkpoint into this
// run's results.h5 (issue 25). Returns the folder they went to, or "" if
// there was none. Rank 0; throws std::filesystem::filesystem_error.
std::string set_aside_earlier_run(const fs::path& out) {
  static const char* const kOutputs[] = {
      "results.h5",     "results.h5.writing", "results.h5.damaged", "results.xdmf",
      "summary.json",   "thermo.csv",         "series.pvd",         "vtk",
      "checkpoints",    "tray_signals.csv",   "tray_areas.csv",     "tray_meta.json",
      "tray_table1.txt"};
  const bool earlier =
      fs::exists(out / "results.h5") || fs::exists(out / "summary.json") ||
      (fs::is_directory(out / "checkpoints") && !fs::is_empty(out / "checkpoints"));
  if (!earlier) return "";
  int n = 1;
  while (fs::exists(out / ("earlier_run_" + std::to_string(n)))) ++n;
  const fs::path dest = out / ("earlier_run_" + std::to_string(n));
  fs::create_directory(dest);
  for (const char* name : kOutputs)
    if (fs::exists(out / name)) fs::rename(out / name, dest / name);
  return dest.string();
}

// `s` as one shell word: unchanged if it is plain, else in single quotes.
std::string shell_quote(const std::string& s) {
  const bool plain = !s.empty() && s.find_first_not_of(
                                       "abcdefghijklmnopqrstuvwxyz"
                                       "ABCDEFGHIJKLMNOPQRSTUVWXYZ"
                                       "0123456789_-+=.,/:@%") == std::string::npos;
  if (plain) return s;
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

}  // namespace

int run_command(const RunOptions& opt) {
  MPI_Comm comm = MPI_COMM_WORLD;
  const int rank = rank_of(comm);
  int nranks = 1;
  MPI_Comm_size(comm, &nranks);
  int code = 0;
  // A restart: the checkpoint is found and validated before anything is
  // built from it (issue 23), and its --set overrides are those of the run
  // unless the command gives its own.
  std::string checkpoint;
  CheckpointHeader header;
  std::vector<std::string> overrides = opt.overrides;
  if (!opt.restart.empty()) {
    try {  // every rank resolves the same files; rank 0 validates for all
      checkpoint = resolve_restart(opt.restart);
      validate_checkpoint(comm, checkpoint);
      header = read_checkpoint_header(comm, checkpoint);
    } catch (const std::runtime_error& e) {  // OutputError, CheckpointInvalid
      if (rank == 0) std::cerr << "seeddem: error: " << e.what() << "\n";
      return 2;
    }
    if (opt.overrides.empty() && !header.overrides.empty()) {
      overrides = header.overrides;
      if (rank == 0) {
        std::cerr << "seeddem: note: applying the --set overrides of the checkpoint's run:";
        for (const std::string& o : overrides) std::cerr << " --set " << shell_quote(o);
        std::cerr << "\n";
      }
    }
  }
  auto scene = load_scene(opt, overrides, comm, code);
  if (!scene) return code;

  // The output folder must be writable before any work starts.
  const fs::path out =
      opt.out_dir.empty() ? fs::path("out") / scene->plan.name : fs::path(opt.out_dir);
  scene->set_run_folder(out.string());
  int ok = 1;
  std::string why;
  if (rank == 0) {
    std::error_code ec;
    fs::create_directories(out, ec);
    const fs::path probe = out / ".seeddem_write_test";
    std::ofstream t(probe);
    if (ec || !t) {
      ok = 0;
      why = "output folder '" + out.string() + "' cannot be written" +
            (ec ? ": " + ec.message() : "");
    } else {
      t.close();
      fs::remove(probe, ec);
    }
    if (ok && opt.restart.empty()) {
      try {
        const std::string moved = set_aside_earlier_run(out);
        if (!moved.empty())
          std::cerr << "seeddem: note: " << out.string()
                    << " held an earlier run; its outputs are now in " << moved << "\n";
      } catch (const fs::filesystem_error& e) {
        ok = 0;
        why = "output folder '" + out.string() +
              "' holds an earlier run that cannot be moved "
              "aside: " +
              e.what();
      }
    }
  }
  MPI_Bcast(&ok, 1, MPI_INT, 0, comm);
  if (!ok) {
    if (rank == 0) std::cerr << "seeddem: error: " << why << "\n";
    return 2;
  }

  Simulation& sim = *scene->sim;
  const RunInfo info = make_run_info(*scene, opt.scene_file, overrides);
  RunState resumed;
  if (!checkpoint.empty()) {
    // Every rank compares the same header with the same input: all agree.
    const RestartComparison cmp = compare_with_checkpoint(header, info);
    auto list = [](const std::vector<std::string>& v) {
      std::string s;
      for (const std::string& d : v) s += "\n  " + d;
      return s;
    };
    if (!cmp.refused.empty()) {
      if (rank == 0)
        std::cerr << "seeddem: error: cannot restart from " << checkpoint
                  << ": it does not match the input (not even with --restart-anyway):"
                  << list(cmp.refused) << list(cmp.changed) << "\n";
      return 2;
    }
    if (!cmp.changed.empty() && !opt.restart_anyway) {
      if (rank == 0)
        std::cerr << "seeddem: error: cannot restart from " << checkpoint
                  << ": it was written by another scene or other --set overrides:"
                  << list(cmp.changed)
                  << "\n  (run the scene and overrides of the checkpoint's run, or add "
                     "--restart-anyway to continue it with these changes)\n";
      return 2;
    }
    if (rank == 0) {
      if (!cmp.changed.empty())
        std::cerr << "seeddem: warning: --restart-anyway: continuing " << checkpoint
                  << " with another scene or other overrides:" << list(cmp.changed) << "\n";
      if (!cmp.allowed.empty() && !opt.quiet)
        std::cout << "  changed since the checkpoint's run:" << list(cmp.allowed) << "\n";
    }
    // A failure on some ranks only (e.g. a scene's state kept on rank 0) is
    // everyone's: no rank goes on into setup() alone.
    std::string error;
    try {
      resumed = restore_run(*scene, info, checkpoint);
    } catch (const std::runtime_error& e) {  // InputError, OutputError, a scene's state
      error = *e.what() ? e.what() : "cannot restart from " + checkpoint;
    }
    try {
      throw_if_any_failed(comm, error);
    } catch (const OutputError& e) {
      if (rank == 0) std::cerr << "seeddem: error: " << e.what() << "\n";
      return 2;
    }
  }
  // output.contacts: the pair forces of the snapshot steps are kept (the
  // step-0 snapshot of a new run: setup's forces).
  sim.set_record_contacts(scene->plan.output.contacts && checkpoint.empty());
  try {
    sim.setup();
  } catch (const std::invalid_argument& e) {
    if (rank == 0) std::cerr << "seeddem: error: " << opt.scene_file << ": " << e.what() << "\n";
    return 2;
  }
  const RunPlan& plan = scene->plan;
  const long long nparticles = sim.global_count();
  if (rank == 0 && !opt.quiet)
    std::cout << "seeddem " << kVersion << " (" << kGitDescribe << "): scene '" << plan.name
              << "', " << nparticles << " particles, " << nranks << " rank(s), dt = " << plan.dt
              << " s (" << plan.dt / plan.rayleigh_dt << " x Rayleigh), " << plan.steps
              << " steps\n  decomposition: " << sim.decomposition().describe() << "\n";

  if (rank == 0 && !opt.quiet && !checkpoint.empty())
    std::cout << "  continuing from " << checkpoint
              << (checkpoint == opt.restart ? std::string()
                  : opt.restart.find(':') != std::string::npos && !fs::exists(opt.restart)
                      ? " (the checkpoint of that step in " + opt.restart + ")"
                      : " (the newest complete checkpoint of " + opt.restart + ")")
              << " at step " << sim.step_count() << ", t = " << sim.time() << " s\n";

  using clock = std::chrono::steady_clock;
  const auto t0 = clock::now();
  auto last_print = t0;
  long long particle_steps = 0;
  const long long first_step = sim.step_count() + 1;
  // The run's totals before this segment (a restarted run: from its
  // checkpoint): wall time, particle-steps, the guards' largest overlap and
  // speed, segments. The summary covers the whole run (issue 25: after a
  // restart, steps were the total but the wall time the last segment's).
  std::vector<double> before{0.0, 0.0, 0.0, 0.0, 0.0};
  if (const auto it = resumed.output_state.find("run.totals");
      it != resumed.output_state.end() && it->second.size() == before.size())
    before = it->second;
  double guard_max_overlap = before[2], guard_max_speed = before[3];
  std::unique_ptr<RunOutput> output;
  // An output failure on one rank may leave the others inside a collective
  // HDF5 call: that rank reports and aborts them all (finished checkpoints
  // are complete files, untouched). A nearly full disk is seen by all
  // ranks at once and stops the run normally (exit code 3).
  auto output_failed = [&](const std::exception& e) {
    std::cerr << "seeddem: rank " << rank << ": error: writing output: " << e.what()
              << (output && !output->last_checkpoint().empty()
                      ? "; the last complete checkpoint is " + output->last_checkpoint()
                      : std::string())
              << std::endl;
    MPI_Abort(comm, 3);
  };
  try {
    output = std::make_unique<RunOutput>(comm, out.string(), *scene, info,
                                         checkpoint.empty() ? nullptr : &resumed);
    output->run_totals = [&] {  // collective (the particle-step sum)
      const double w = std::chrono::duration<double>(clock::now() - t0).count();
      const double ps = static_cast<double>(sim.decomposition().sum(particle_steps));
      return std::vector<double>{before[0] + w, before[1] + ps, guard_max_overlap, guard_max_speed,
                                 before[4] + 1};
    };
    if (checkpoint.empty()) {
      scene->sample();
      output->record_sample();
      output->after_step(0, plan.steps == 0);
    }
  } catch (const OutputError& e) {
    output_failed(e);
  }
  // thermo.csv as the run goes (rank 0): the restored rows of a restart,
  // then one flushed line per sample; rewritten whole at the end.
  ThermoCsvLive thermo_live;
  std::vector<std::string> wall_names;
  for (const Wall& w : sim.walls) wall_names.push_back(w.name);
  if (rank == 0 && !thermo_live.open((out / "thermo.csv").string(), wall_names, scene->series))
    std::cerr << "seeddem: warning: cannot write " << (out / "thermo.csv").string()
              << " during the run (it is written at the end)" << std::endl;
  // Test hook for the failure path: SEEDDEM_FAULT=RANK:STEP throws on that
  // rank at that step, as a file error or a bad state would (tests/e2e).
  long long fault_step = -1;
  if (const char* f = std::getenv("SEEDDEM_FAULT")) {
    int fault_rank = -1;
    if (std::sscanf(f, "%d:%lld", &fault_rank, &fault_step) != 2 || fault_rank != rank)
      fault_step = -1;
  }
  // SEEDDEM_FAULT=io:STEP makes the output layer fail at that step on
  // rank 0 as a failed write would (tests/e2e/signal_checkpoint.sh).
  long long io_fault_step = -1;
  if (const char* f = std::getenv("SEEDDEM_FAULT"))
    if (std::sscanf(f, "io:%lld", &io_fault_step) != 1) io_fault_step = -1;
  // SEEDDEM_FAULT=term:STEP: every rank raises SIGTERM on itself at that
  // step, so a stop lands at a known step (the next signal check) without
  // racing a kill from outside (tests/e2e/continue_line.sh).
  long long term_step = -1;
  if (const char* f = std::getenv("SEEDDEM_FAULT"))
    if (std::sscanf(f, "term:%lld", &term_step) != 1) term_step = -1;

  // Guards, soft start and the stop signals (issue 10): checked together
  // every guards.interval steps and at the last step, with one reduction.
  install_stop_handlers();
  StabilityMonitor monitor(comm, plan.guards);
  monitor.derive_speed_limits(sim, plan.max_insertion_speed);
  monitor.begin(sim);
  SoftStartFix soft(plan.soft_start.speed_limit);
  struct FixGuard {  // the fix lives on this stack frame only
    Simulation& sim;
    Fix* fix;
    ~FixGuard() { std::erase(sim.fixes, fix); }
  } fix_guard{sim, &soft};
  double soft_overlap0 = 0;
  if (plan.soft_start.enabled) {
    soft_overlap0 = sim.max_overlap_ratio();
    if (soft_overlap0 > plan.soft_start.overlap_end && sim.time() < plan.soft_start.max_duration) {
      soft.active = true;
      sim.fixes.push_back(&soft);
      if (rank == 0 && !opt.quiet)
        std::cout << "  soft start: largest overlap " << 100 * soft_overlap0
                  << " % of the radius; speeds capped at " << plan.soft_start.speed_limit
                  << " m/s until it is below " << 100 * plan.soft_start.overlap_end << " %\n";
    }
  }
  if (rank == 0 && !opt.quiet && plan.guards.enabled)
    std::cout << "  guards: every " << monitor.limits().interval << " steps; overlap warn "
              << 100 * monitor.limits().overlap_warn << " %, stop "
              << 100 * monitor.limits().overlap_stop << " %; speed warn "
              << monitor.limits().speed_warn << " m/s, stop " << monitor.limits().speed_stop
              << " m/s; energy balance error warn " << 100 * monitor.limits().energy_warn
              << (monitor.limits().energy_warn > 0 ? " %" : " (off)") << "\n";
  // A stop signal is also looked for between the guards' checks (issue 23:
  // with a large guards.interval a SIGTERM waited for the end of the run,
  // past any batch system's grace): one integer max-reduction every
  // `signal_every` steps, about 0.1 s of wall time by the measured cost
  // of a body-step (core/measured_rates.hpp), so a signal is acted on
  // within a bounded time at no measurable cost. Every rank computes the
  // same number from the input, so the reductions match.
  const double step_seconds =
      estimate_cost(plan.body_groups, 1).core_seconds / static_cast<double>(nranks);
  const long long signal_every =
      std::clamp<long long>(step_seconds > 0 ? static_cast<long long>(0.1 / step_seconds) : 1, 1,
                            std::max<long long>(1, monitor.limits().interval));
  auto signal_stop_message = [&](int request, long long s) {
    std::ostringstream o;
    o << "seeddem: stopped by signal " << request
      << (request == SIGTERM  ? " (SIGTERM)"
          : request == SIGINT ? " (SIGINT)"
                              : "")
      << " at step " << s << " of " << plan.steps << ", t = " << sim.time() << " s";
    return o.str();
  };
  for (long long s = first_step; s <= plan.steps; ++s) {
    if (fault_step >= 0 && s == fault_step)
      throw std::runtime_error("injected fault (SEEDDEM_FAULT) at step " + std::to_string(s));
    if (term_step >= 0 && s == term_step) std::raise(SIGTERM);
    if (plan.output.contacts)  // the steps RunOutput will write a snapshot of
      sim.set_record_contacts(s == plan.steps || (plan.output.snapshot_every > 0 &&
                                                   s % plan.output.snapshot_every == 0));
    try {
      sim.step();
    } catch (const NonFiniteState& e) {
      // Collective: every rank is here at the same step. No checkpoint of a
      // broken state: the last periodic one and results.h5 (closed between
      // writes) stay as they were.
      if (e.here()) std::cerr << "seeddem: rank " << rank << ": error: " << e.what() << std::endl;
      MPI_Barrier(comm);
      if (rank == 0)
        std::cerr << "seeddem: error: unstable run stopped at step " << s
                  << " (non-finite state)\n  results up to the last sample: "
                  << output->results_path() << "\n  last complete checkpoint: "
                  << (output->last_checkpoint().empty() ? std::string("none")
                                                        : output->last_checkpoint())
                  << "\n  exit code 4" << std::endl;
      return 4;
    }
    scene->after_step();
    particle_steps += static_cast<long long>(sim.particles.n_local);
    const bool last = s == plan.steps;
    int stop_code = 0;  // 4: a guard stopped the run; 128 + signal: a stop signal
    double stop_checkpoint_seconds = 0;
    std::string stop_message;
    if (monitor.due(s) || last) {
      const StabilityVerdict v = monitor.check(sim, stop_signal_received());
      guard_max_overlap = std::max(guard_max_overlap, v.max_overlap);
      guard_max_speed = std::max(guard_max_speed, v.max_speed);
      if (v.level == StabilityVerdict::Level::warn && rank == 0)
        std::cerr << "seeddem: warning: " << v.message << std::endl;
      if (soft.active) {
        const double ov = plan.guards.enabled ? v.max_overlap : sim.max_overlap_ratio();
        if (ov < plan.soft_start.overlap_end || sim.time() >= plan.soft_start.max_duration) {
          soft.active = false;
          if (rank == 0 && !opt.quiet)
            std::cout << "  soft start ended at step " << s << ", t = " << sim.time()
                      << " s: largest overlap " << 100 * ov << " % of the radius\n";
        }
      }
      if (v.level == StabilityVerdict::Level::stop) {
        stop_code = 4;
        stop_message = "seeddem: error: unstable run stopped at " + v.message;
      } else if (v.stop_requested && !last) {
        stop_code = 128 + v.request;
        stop_message = signal_stop_message(v.request, s);
      }
    } else if (s % signal_every == 0) {
      int request = stop_signal_received();
      MPI_Allreduce(MPI_IN_PLACE, &request, 1, MPI_INT, MPI_MAX, comm);
      if (request != 0) {
        stop_code = 128 + request;
        stop_message = signal_stop_message(request, s);
      }
    }
    const bool sampled = s % plan.thermo_every == 0 || last;
    if (sampled) {
      scene->sample();
      if (rank == 0 && !scene->series.empty()) thermo_live.append(scene->series.back());
      // The energy ledger at the thermo samples only (it is ~7 reductions
      // and loops over particles and contacts): a warning, printed once.
      const std::string w = monitor.check_energy(sim);
      if (!w.empty() && rank == 0) std::cerr << "seeddem: warning: " << w << std::endl;
    }
    try {
      if (io_fault_step >= 0 && s == io_fault_step) {
        std::string e;
        if (rank == 0)
          e = "injected output fault (SEEDDEM_FAULT=io:" + std::to_string(s) + ") writing " +
              output->results_path();
        throw_if_any_failed(comm, e);
      }
      if (sampled) output->record_sample();
      if (stop_code != 0) {
        // Said before any writing: if the output is slow and mpirun's grace
        // runs out, the log still tells why the run ended.
        if (rank == 0) std::cerr << stop_message << "; writing the final checkpoint" << std::endl;
        // A stop writes everything a last step writes (snapshot, series,
        // VTK), the final checkpoint of this step first.
        stop_checkpoint_seconds = output->stop_at(s);
      } else {
        output->after_step(s, last);
      }
    } catch (const OutputStop& e) {
      if (rank == 0) std::cerr << "seeddem: error: " << e.what() << "\n";
      return 3;
    } catch (const OutputError& e) {
      output_failed(e);
    }
    if (stop_code != 0) {
      if (rank == 0) {
        // The command that continues this run: the same input and --set
        // overrides (issue 25: they were dropped), quoted for the shell.
        std::string cont = "seeddem run " + shell_quote(opt.scene_file);
        for (const std::string& o : overrides) cont += " --set " + shell_quote(o);
        cont += " --out " + shell_quote(out.string()) + " --restart " + shell_quote(out.string());
        std::cerr << "  final checkpoint: " << output->last_checkpoint() << " (written in "
                  << std::setprecision(3) << stop_checkpoint_seconds << " s)"
                  << "\n  results up to this step: " << output->results_path();
        if (stop_code == 4)
          // A restart refuses another time step or material (they must be
          // the checkpoint's), so only the guards can change on the way.
          std::cerr << "\n  to continue past it with other guard limits (guards in the input or "
                       "--set guards.KEY=VALUE): "
                    << cont
                    << "\n  a smaller time step or other materials need a new run from the "
                       "start (a restart refuses them)";
        else
          std::cerr << "\n  continue with: " << cont;
        std::cerr << "\n  exit code " << stop_code << std::endl;
      }
      return stop_code;
    }
    if (sampled) {
      const auto now = clock::now();
      const double since = std::chrono::duration<double>(now - last_print).count();
      if (rank == 0 && !opt.quiet && (since > 2.0 || s == plan.steps)) {
        last_print = now;
        const double el = std::chrono::duration<double>(now - t0).count();
        const double sps = (s - first_step + 1) / el;
        // The state a DEM user watches (issue 25): kinetic energy, contacts
        // and the largest overlap of the sample just taken.
        const ThermoSample& now_t = scene->series.back();
        std::cout << "  t = " << std::fixed << std::setprecision(4) << sim.time() << " / "
                  << plan.duration << " s  step " << s << "/" << plan.steps << "  "
                  << std::scientific << std::setprecision(2) << sps << " steps/s  "
                  << sps * nparticles << " particle-steps/s  KE " << now_t.kinetic_energy
                  << " J  contacts " << now_t.contacts << "  max overlap " << std::fixed
                  << std::setprecision(2) << 100 * now_t.max_overlap_ratio << " %  ETA "
                  << std::defaultfloat << human_time((plan.steps - s) / sps) << "\n"
                  << std::flush;
      }
    }
  }
  if (first_step > plan.steps) {  // restarted at (or past) the last step: just the outputs
    try {
      output->after_step(sim.step_count(), true);
    } catch (const OutputStop& e) {
      if (rank == 0) std::cerr << "seeddem: error: " << e.what() << "\n";
      return 3;
    } catch (const OutputError& e) {
      output_failed(e);
    }
  }
  const double wall = std::chrono::duration<double>(clock::now() - t0).count();
  const long long total_ps = sim.decomposition().sum(particle_steps);
  const OutputCost out_cost = output->total_cost();
  double guard_seconds = monitor.seconds();  // rank 0's: every check is collective
  MPI_Bcast(&guard_seconds, 1, MPI_DOUBLE, 0, comm);
  const long long soft_capped = sim.decomposition().sum(soft.capped);
  const StepCounters& sc = sim.counters();
  const long long ell_listed = sim.decomposition().sum(sc.ellipsoid_listed_pairs),
                  ell_certificates = sim.decomposition().sum(sc.ellipsoid_certificates),
                  ell_skipped = sim.decomposition().sum(sc.ellipsoid_certificates_skipped),
                  ell_searches = sim.decomposition().sum(sc.ellipsoid_searches),
                  ell_steps = sim.decomposition().sum(sc.ellipsoid_newton_steps),
                  ell_failures = sim.decomposition().sum(sc.ellipsoid_search_failures);
  const auto metrics = scene->metrics();

  // Rank 0 writes thermo.csv and summary.json; a failure there (disk full,
  // folder made read-only) is an output failure, exit 3 on every rank
  // (docs/output.md), not an internal error (issue 23).
  int final_code = 0;
  auto write_result = [&](const fs::path& path, const std::string& text) {
    try {
      write_atomically(path, text);
    } catch (const std::exception& e) {
      std::cerr << "seeddem: error: the run finished but its results could not be written: "
                << e.what() << " (results.h5 and the checkpoints are complete)" << std::endl;
      final_code = 3;
    }
  };
  if (rank == 0) {
    std::string csv = thermo_csv_header(wall_names);
    for (const ThermoSample& t : scene->series) csv += thermo_csv_row(t);
    write_result(out / "thermo.csv", csv);

    nlohmann::json j;
    j["scene"] = plan.name;
    j["scene_type"] = plan.type;
    j["input_file"] = opt.scene_file;
    j["overrides"] = overrides;
    j["code_version"] = kVersion;
    j["git"] = kGitDescribe;
    j["metrics"] = metrics;
    // Whole-run figures (every segment since step 0), then this segment's.
    const double run_wall = before[0] + wall;
    const double run_ps = before[1] + static_cast<double>(total_ps);
    j["cost"] = {
        {"wall_time_s", run_wall},
        {"steps", plan.steps},
        {"simulated_time_s", sim.time()},
        {"dt_s", plan.dt},
        {"particles", nparticles},
        {"particle_steps_per_s", run_wall > 0 ? run_ps / run_wall : 0.0},
        {"segments", static_cast<long long>(before[4]) + 1},
        {"segment_wall_time_s", wall},
        {"segment_steps", std::max(0LL, plan.steps - first_step + 1)},
        {"ranks", nranks},
        {"rebuilds", sim.counters().rebuilds},
        {"output_time_s", out_cost.seconds},
        {"output_share", wall > 0 ? out_cost.seconds / wall : 0.0},
        {"output_bytes", out_cost.bytes},
        {"output_MB_per_s", out_cost.seconds > 0 ? out_cost.bytes / 1e6 / out_cost.seconds : 0.0},
        {"guard_checks", monitor.checks()},
        {"guard_time_s", guard_seconds},
        {"guard_share", wall > 0 ? guard_seconds / wall : 0.0}};
    if (sim.shapes.has_ellipsoid()) {
      // This run's (since its start or restart) ellipsoid contact searches.
      j["cost"]["ellipsoid_listed_pair_evaluations"] = ell_listed;
      j["cost"]["ellipsoid_pairs_proved_apart_by_last_normal"] = ell_certificates;
      j["cost"]["ellipsoid_certificates_skipped_by_motion_bound"] = ell_skipped;
      j["cost"]["ellipsoid_contact_searches"] = ell_searches;
      j["cost"]["ellipsoid_newton_steps_per_search"] =
          ell_searches > 0 ? static_cast<double>(ell_steps) / ell_searches : 0.0;
      j["cost"]["ellipsoid_search_failures"] = ell_failures;
    }
    const EnergyWatch& ew = monitor.energy_watch();
    j["guards"] = {{"max_overlap_ratio", guard_max_overlap},
                   {"max_speed_m_s", guard_max_speed},
                   {"speed_warn_m_s", monitor.limits().speed_warn},
                   {"speed_max_m_s", monitor.limits().speed_stop},
                   {"energy_warn", monitor.limits().energy_warn},
                   {"energy_checks", ew.checks},
                   {"energy_max_balance_error_relative", ew.max_relative_error}};
    j["guards"]["energy_warning"] =
        ew.warned_step < 0 ? nlohmann::json(nullptr)
                           : nlohmann::json{{"step", ew.warned_step},
                                            {"time_s", ew.warned_time},
                                            {"balance_error_relative", ew.warned_relative_error}};
    if (plan.soft_start.enabled)
      j["soft_start"] = {{"initial_max_overlap_ratio", soft_overlap0},
                         {"capped_particle_steps", soft_capped}};
    if (!checkpoint.empty()) j["restarted_from"] = checkpoint;
    write_result(out / "summary.json", j.dump(2) + "\n");
    if (!opt.quiet) {
      std::cout << "done in " << human_time(wall) << " (" << std::scientific << std::setprecision(3)
                << total_ps / wall << " particle-steps/s)\n"
                << std::defaultfloat << std::setprecision(6);
      for (const auto& [k, v] : metrics)
        std::cout << "  " << std::left << std::setw(40) << k << " " << v << "\n";
      std::cout << "output: " << std::setprecision(3) << out_cost.bytes / 1e6 << " MB in "
                << out_cost.seconds << " s (" << 100.0 * out_cost.seconds / wall
                << " % of the run, "
                << (out_cost.seconds > 0 ? out_cost.bytes / 1e6 / out_cost.seconds : 0.0)
                << " MB/s)\n"
                << std::setprecision(6);
      std::cout << "results: " << (out / "summary.json").string() << ", "
                << (out / "thermo.csv").string() << ", " << output->results_path()
                << (plan.output.vtk ? ", " + (out / "series.pvd").string() : std::string()) << "\n";
    }
  }
  MPI_Bcast(&final_code, 1, MPI_INT, 0, comm);
  return final_code;
}

}  // namespace seeddem
