#include "app/run_output.hpp"

#include <sys/statvfs.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "seeddem/version.hpp"

namespace seeddem {

namespace fs = std::filesystem;

namespace {

using Clock = std::chrono::steady_clock;
double since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

const SeriesColumn* column(const SeriesTable& t, const std::string& name) {
  for (const SeriesColumn& c : t.columns)
    if (c.name == name) return &c;
  return nullptr;
}

const SeriesTable* table(const std::vector<SeriesTable>& tables, const std::string& name) {
  for (const SeriesTable& t : tables)
    if (t.name == name) return &t;
  return nullptr;
}

std::string checkpoint_name(long long step) {
  char buf[48];
  std::snprintf(buf, sizeof buf, "checkpoint_%010lld.h5", step);
  return buf;
}

// Bytes a checkpoint takes per particle (11 fields, 21 doubles + 2 ints)
// plus ~6 contacts of 5 values each: for the free-space check.
constexpr double kCheckpointBytesPerParticle = 8.0 * 21 + 8 + 6 * 5 * 8;
constexpr double kSnapshotBytesPerParticle = 8.0 * 16;
// Rigid bodies add q (4), L (3), inverse inertia (3) and the shape index to
// a checkpoint, q, L and the shape index to a snapshot.
constexpr double kCheckpointBytesPerBody = 8.0 * 10 + 4;
constexpr double kSnapshotBytesPerBody = 8.0 * 7 + 4;

}  // namespace

RunInfo make_run_info(Scene& scene, const std::string& input_file,
                      const std::vector<std::string>& overrides) {
  RunInfo info;
  info.scene_name = scene.plan.name;
  info.scene_type = scene.plan.type;
  info.input_file = input_file;
  std::ifstream in(input_file, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  info.input_text = text.str();
  info.overrides = overrides;
  info.code_version = kVersion;
  info.git = kGitDescribe;
  MPI_Comm_size(scene.sim->decomposition().comm(), &info.ranks);
  for (int m = 0; m < scene.sim->materials().size(); ++m)
    info.materials.push_back(scene.sim->materials().material(m));
  info.particles = scene.sim->global_count();
  {
    const Particles& p = scene.sim->particles;
    long long local = -1;
    for (std::size_t i = 0; i < p.n_local; ++i) local = std::max<long long>(local, p.gid[i]);
    MPI_Allreduce(&local, &info.gid_limit, 1, MPI_LONG_LONG, MPI_MAX,
                  scene.sim->decomposition().comm());
    info.gid_limit += 1;
    // Factories hand out ids from their base on (every id below the limit).
    if (scene.factories)
      info.gid_limit = std::max<long long>(info.gid_limit, scene.factories->gid_base() +
                                                               scene.factories->capacity());
  }
  info.dt = scene.plan.dt;
  info.shapes = scene.sim->shapes;
  info.gravity = scene.sim->config().gravity;
  info.domain_lo = scene.sim->config().domain.lo;
  info.domain_hi = scene.sim->config().domain.hi;
  for (const Wall& w : scene.sim->walls) {
    info.wall_names.push_back(w.name);
    for (const WallRegion& r : w.regions) info.region_names.push_back(w.name + "/" + r.name);
  }
  return info;
}

RunState restore_run(Scene& scene, const RunInfo& info, const std::string& checkpoint) {
  Simulation& sim = *scene.sim;
  MPI_Comm comm = sim.decomposition().comm();
  const CheckpointHeader h = read_checkpoint_header(comm, checkpoint);
  const std::string why = checkpoint_incompatibility(h, info);
  if (!why.empty())
    throw InputError("cannot restart from " + checkpoint + ": it does not match the input: " + why);
  RunState state = read_checkpoint(comm, checkpoint, sim);
  int rank = 0;
  MPI_Comm_rank(comm, &rank);

  // The thermo rows back into ThermoSample (every rank holds the series).
  scene.series.clear();
  if (const SeriesTable* t = table(state.series, "thermo")) {
    const SeriesColumn* time = column(*t, "time");
    const SeriesColumn* ke = column(*t, "kinetic_energy");
    const SeriesColumn* contacts = column(*t, "contacts");
    const SeriesColumn* overlap = column(*t, "max_overlap_ratio");
    const SeriesColumn* height = column(*t, "mean_height");
    const SeriesColumn* wf = column(*t, "wall_force");
    const SeriesColumn* imbalance = column(*t, "load_imbalance");
    // (absent from checkpoints written before they were recorded: zeros)
    const SeriesColumn* wt = column(*t, "wall_torque");
    const SeriesColumn* wp = column(*t, "wall_power");
    if (!time || !ke || !contacts || !overlap || !height || !wf)
      throw InputError("cannot restart from " + checkpoint + ": its thermo series is incomplete");
    const std::size_t nw = sim.walls.size();
    for (std::size_t r = 0; r < time->rows(); ++r) {
      ThermoSample s{};  // value-initialised: fields not in the table are 0
      s.time = time->values[r];
      s.kinetic_energy = ke->values[r];
      s.contacts = static_cast<long long>(contacts->values[r]);
      s.max_overlap_ratio = overlap->values[r];
      s.mean_height = height->values[r];
      s.load_imbalance = imbalance ? imbalance->values[r] : 1.0;
      for (std::size_t w = 0; w < nw; ++w) {
        s.wall_force.emplace_back(wf->values[3 * (r * nw + w)], wf->values[3 * (r * nw + w) + 1],
                                  wf->values[3 * (r * nw + w) + 2]);
        s.wall_torque.push_back(wt ? Vec3(wt->values[3 * (r * nw + w)],
                                          wt->values[3 * (r * nw + w) + 1],
                                          wt->values[3 * (r * nw + w) + 2])
                                   : Vec3::Zero());
        s.wall_power.push_back(wp ? wp->values[r * nw + w] : 0.0);
      }
      scene.series.push_back(std::move(s));
    }
  }
  // Signals are recorded on rank 0 only.
  scene.signal_time.clear();
  scene.signals.clear();
  if (const SeriesTable* t = table(state.series, "signals"); t && rank == 0)
    for (const SeriesColumn& c : t->columns) {
      if (c.name == "time")
        scene.signal_time = c.values;
      else
        scene.signals[c.name] = c.values;
    }
  scene.load_state(state.scene_state);
  if (const auto it = state.output_state.find("ledger"); it != state.output_state.end())
    sim.continue_ledger(it->second);
  return state;
}

RunOutput::RunOutput(MPI_Comm comm, std::string out_dir, Scene& scene, RunInfo info,
                     const RunState* resume)
    : comm_(comm),
      out_dir_(std::move(out_dir)),
      scene_(scene),
      info_(std::move(info)),
      plan_(scene.plan.output) {
  const auto t0 = Clock::now();
  MPI_Comm_rank(comm_, &rank_);
  const Simulation& sim = *scene_.sim;
  const long long resume_step = resume ? sim.step_count() : -1;
  if (resume)
    if (const SeriesTable* t = table(resume->series, "thermo")) {
      if (const SeriesColumn* c = column(*t, "wall_position")) wall_position_ = c->values;
      if (const SeriesColumn* c = column(*t, "wall_rotation")) wall_rotation_ = c->values;
      if (const SeriesColumn* c = column(*t, "region_force")) region_force_ = c->values;
    }
  std::string error;
  if (rank_ == 0) {
    std::error_code ec;
    fs::create_directories(fs::path(out_dir_) / "checkpoints", ec);
    if (ec) error = "cannot create " + out_dir_ + "/checkpoints: " + ec.message();
  }
  throw_if_any_failed(comm_, error);
  results_path_ = (fs::path(out_dir_) / "results.h5").string();
  results_ =
      std::make_unique<ResultsFile>(comm_, results_path_, info_, plan_.compression, resume_step);
  results_->set_contacts(plan_.contacts);
  if (plan_.vtk) {
    vtk_ = std::make_unique<VtkSeries>(comm_, out_dir_, plan_.vtk_fields, sim.config().domain);
    if (resume) {
      const auto it = resume->output_state.find("vtk.entries");
      if (it != resume->output_state.end()) vtk_->restore(it->second, resume_step);
    }
  }
  seconds_ += since(t0);
}

void RunOutput::record_sample() {
  const auto t0 = Clock::now();
  Simulation& sim = *scene_.sim;
  // region_forces() is collective: every rank calls it, rank 0 keeps rows.
  std::vector<Vec3> regions;
  for (int w = 0; w < static_cast<int>(sim.walls.size()); ++w)
    for (const Vec3& f : sim.region_forces(w)) regions.push_back(f);
  if (rank_ != 0) {
    seconds_ += since(t0);
    return;
  }
  for (const Wall& w : sim.walls) {
    for (int c = 0; c < 3; ++c) wall_position_.push_back(w.pose.c[c]);
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) wall_rotation_.push_back(w.pose.R(r, c));
  }
  for (const Vec3& f : regions)
    for (int c = 0; c < 3; ++c) region_force_.push_back(f[c]);
  seconds_ += since(t0);
}

std::vector<SeriesTable> RunOutput::tables() const {
  const Simulation& sim = *scene_.sim;
  const int nw = static_cast<int>(sim.walls.size());
  int nreg = 0;
  for (const Wall& w : sim.walls) nreg += static_cast<int>(w.regions.size());
  SeriesTable thermo;
  thermo.name = "thermo";
  SeriesColumn time{"time", "s", 1, {}}, ke{"kinetic_energy", "J", 1, {}},
      contacts{"contacts", "-", 1, {}}, overlap{"max_overlap_ratio", "-", 1, {}},
      height{"mean_height", "m", 1, {}}, imbalance{"load_imbalance", "-", 1, {}},
      wf{"wall_force", "N", 3 * nw, {}}, wt{"wall_torque", "N m", 3 * nw, {}},
      wp{"wall_power", "W", nw, {}};
  for (const ThermoSample& s : scene_.series) {
    time.values.push_back(s.time);
    ke.values.push_back(s.kinetic_energy);
    contacts.values.push_back(static_cast<double>(s.contacts));
    overlap.values.push_back(s.max_overlap_ratio);
    height.values.push_back(s.mean_height);
    imbalance.values.push_back(s.load_imbalance);
    for (const Vec3& f : s.wall_force)
      for (int c = 0; c < 3; ++c) wf.values.push_back(f[c]);
    for (const Vec3& m : s.wall_torque)
      for (int c = 0; c < 3; ++c) wt.values.push_back(m[c]);
    for (double p : s.wall_power) wp.values.push_back(p);
  }
  const std::size_t rows = time.values.size();
  thermo.columns = {time, ke, contacts, overlap, height, imbalance};
  if (nw > 0) {
    thermo.columns.push_back(wf);
    thermo.columns.push_back(wt);
    thermo.columns.push_back(wp);
    // The pose rows are recorded with the samples; cut to the sample count
    // so every column of the table has the same length.
    auto cut = [&](const std::vector<double>& v, std::size_t width) {
      return std::vector<double>(v.begin(), v.begin() + std::min(v.size(), rows * width));
    };
    thermo.columns.push_back({"wall_position", "m", 3 * nw, cut(wall_position_, 3 * nw)});
    thermo.columns.push_back({"wall_rotation", "-", 9 * nw, cut(wall_rotation_, 9 * nw)});
  }
  if (nreg > 0)
    thermo.columns.push_back(
        {"region_force", "N", 3 * nreg,
         std::vector<double>(
             region_force_.begin(),
             region_force_.begin() + std::min(region_force_.size(), rows * 3 * nreg))});
  std::vector<SeriesTable> out{thermo};
  if (!scene_.signal_time.empty()) out.push_back(scene_.signal_table());
  return out;
}

void RunOutput::check_free_space(double bytes_needed, const char* what) const {
  // statvfs on rank 0 (one shared output folder), verdict shared, so that
  // a nearly full disk stops every rank cleanly before a write fails.
  int ok = 1;
  double free_bytes = 0;
  if (rank_ == 0) {
    struct statvfs s {};
    if (::statvfs(out_dir_.c_str(), &s) == 0) {
      free_bytes = static_cast<double>(s.f_bavail) * static_cast<double>(s.f_frsize);
      // Headroom for HDF5 metadata and the other files of the step.
      ok = free_bytes >= 1.5 * bytes_needed + (256 << 10);
    }
  }
  MPI_Bcast(&ok, 1, MPI_INT, 0, comm_);
  MPI_Bcast(&free_bytes, 1, MPI_DOUBLE, 0, comm_);
  if (ok) return;
  std::ostringstream o;
  o.precision(3);
  o << "the disk holding " << out_dir_ << " is nearly full (" << free_bytes / 1048576.0
    << " MiB free, the next " << what << " needs about " << bytes_needed / 1048576.0
    << " MiB); stopping at step " << scene_.sim->step_count()
    << (last_checkpoint_.empty() ? std::string(" (no checkpoint written yet)")
                                 : "; the last complete checkpoint is " + last_checkpoint_);
  throw OutputStop(o.str());
}

void RunOutput::write_checkpoint_now() {
  const Simulation& sim = *scene_.sim;
  const double per =
      kCheckpointBytesPerParticle + (sim.shapes.empty() ? 0 : kCheckpointBytesPerBody);
  check_free_space(per * static_cast<double>(info_.particles), "checkpoint");
  RunState state;
  state.series = tables();
  scene_.save_state(state.scene_state);
  if (vtk_) state.output_state["vtk.entries"] = vtk_->entries();
  // The energy ledger and the run's totals continue in a restarted run.
  state.output_state["ledger"] = sim.ledger_state();
  if (run_totals) state.output_state["run.totals"] = run_totals();
  const fs::path dir = fs::path(out_dir_) / "checkpoints";
  const std::string path = (dir / checkpoint_name(sim.step_count())).string();
  seeddem::write_checkpoint(comm_, path, sim, info_, state, &checkpoint_cost_);
  last_checkpoint_ = path;
  // Keep the newest ones; never the one just written.
  std::string error;
  if (rank_ == 0) {
    std::vector<std::string> names;
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(dir, ec)) {
      const std::string n = e.path().filename().string();
      if (n.rfind("checkpoint_", 0) == 0 && e.path().extension() == ".h5") names.push_back(n);
    }
    std::sort(names.begin(), names.end());  // zero-padded steps: name order is step order
    for (std::size_t k = 0; k + plan_.checkpoints_kept < names.size(); ++k)
      if (dir / names[k] != fs::path(path)) fs::remove(dir / names[k], ec);
  }
  throw_if_any_failed(comm_, error);
}

void RunOutput::after_step(long long step, bool last) { write_due(step, last, true); }

double RunOutput::stop_at(long long step) {
  const auto t0 = Clock::now();
  if (step > 0) write_checkpoint_now();
  const double took = since(t0);
  seconds_ += took;
  write_due(step, true, false);
  return took;
}

void RunOutput::write_due(long long step, bool last, bool checkpoint) {
  const auto t0 = Clock::now();
  const Simulation& sim = *scene_.sim;
  auto due = [&](long long every) { return last || step == 0 || (every > 0 && step % every == 0); };
  bool wrote = false;
  if (plan_.hdf5 && due(plan_.snapshot_every)) {
    const double per = kSnapshotBytesPerParticle + (sim.shapes.empty() ? 0 : kSnapshotBytesPerBody);
    check_free_space(per * static_cast<double>(info_.particles), "snapshot");
    results_->write_snapshot(sim);
    wrote = true;
  }
  if (vtk_ && due(plan_.vtk_every)) {
    vtk_->write(sim);
    wrote = true;
  }
  // The time series follows every snapshot, so a killed run's results.h5
  // has the series up to its last snapshot.
  if (wrote || last || (plan_.checkpoint_every > 0 && step % plan_.checkpoint_every == 0))
    results_->write_series(tables());
  // The scene's end-of-run results (the tray's Table 1, ...) after its
  // last step; empty (nothing written) for a run stopped early.
  if (last) results_->write_results(scene_.plan.type, scene_.result_tables());
  if (checkpoint && step > 0 &&
      (last || (plan_.checkpoint_every > 0 && step % plan_.checkpoint_every == 0)))
    write_checkpoint_now();
  seconds_ += since(t0);
}

OutputCost RunOutput::total_cost() const {
  OutputCost local;
  local.bytes = results_->cost().bytes + (vtk_ ? vtk_->cost().bytes : 0.0);
  OutputCost total;
  MPI_Allreduce(&local.bytes, &total.bytes, 1, MPI_DOUBLE, MPI_SUM, comm_);
  total.bytes += checkpoint_cost_.bytes;  // already summed over ranks
  // Rank 0's clock: every output call is collective, so it waits for all.
  total.seconds = seconds_;
  MPI_Bcast(&total.seconds, 1, MPI_DOUBLE, 0, comm_);
  return total;
}

}  // namespace seeddem
