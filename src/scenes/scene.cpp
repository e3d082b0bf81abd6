#include "scenes/scene.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>

#include "core/step_count.hpp"

namespace seeddem {

namespace {
unsigned char uc(char c) { return static_cast<unsigned char>(c); }

std::map<std::string, SceneFactory>& registry() {
  static std::map<std::string, SceneFactory> r;
  return r;
}
}  // namespace

void register_scene(const std::string& type, SceneFactory factory) {
  registry()[type] = std::move(factory);
}

std::vector<std::string> scene_types() {
  std::vector<std::string> t;
  for (const auto& kv : registry()) t.push_back(kv.first);
  return t;
}

void register_builtin_scenes();  // scene_registry.cpp

namespace {
// `guards` and `soft_start` (both optional; docs/input.md).
void parse_guards(const InputNode& root, RunPlan& plan) {
  if (auto g = root.optional_child("guards")) {
    StabilityLimits& l = plan.guards;
    l.enabled = g->boolean("enabled", true);
    l.interval = g->integer_in("interval", l.interval, 1, kNeverSteps);  // steps between checks
    l.overlap_warn = g->positive("overlap_warn", l.overlap_warn);
    l.overlap_stop = g->positive("overlap_stop", l.overlap_stop);
    if (l.overlap_warn > l.overlap_stop)
      g->fail("overlap_warn", "must not exceed guards.overlap_stop");
    l.lost_stop = g->positive("lost_stop", l.lost_stop);
    l.energy_warn = g->number("energy_warn", l.energy_warn);
    if (l.energy_warn < 0)
      g->fail("energy_warn", "must be >= 0 (0: the energy ledger is not checked)");
    l.speed_warn = g->positive("speed_warn", 0.0);
    l.speed_stop = g->positive("speed_max", 0.0);
    if (l.speed_warn > 0 && l.speed_stop > 0 && l.speed_warn > l.speed_stop)
      g->fail("speed_warn", "must not exceed guards.speed_max");
    g->finish();
  }
  if (auto s = root.optional_child("soft_start")) {
    SoftStartPlan& p = plan.soft_start;
    p.enabled = s->boolean("enabled", true);
    p.speed_limit = s->positive("speed_limit", p.speed_limit);
    p.overlap_end = s->positive("overlap_end", p.overlap_end);
    p.max_duration = s->positive("max_duration", p.max_duration);
    s->finish();
  }
}
}  // namespace

std::unique_ptr<Scene> build_scene(const InputNode& root, MPI_Comm comm) {
  register_builtin_scenes();
  const InputNode sc = root.child("scene");
  const std::string name = sc.string("name");
  // The name becomes file and folder names (out/<name>/, the tray's files):
  // "../x" or "/tmp/x" wrote results, and deleted old checkpoints, outside
  // the output folder (issue 23). Letters, digits, '_', '-', '.', not first.
  const bool plain = !name.empty() && name.size() <= 100 && std::isalnum(uc(name[0])) &&
                     std::all_of(name.begin(), name.end(), [](char c) {
                       return std::isalnum(uc(c)) || c == '_' || c == '-' || c == '.';
                     });
  if (!plain)
    sc.fail("name", "'" + name +
                        "' is not a plain name: up to 100 letters, digits, '_', '-' "
                        "or '.', starting with a letter or digit (it names files and folders)");
  const std::string type = sc.choice("type", scene_types(), "generic");
  const double settled_at = sc.number("settled_at", -1.0);
  const double average_from = sc.number("average_from", 0.0);
  const double thermo = sc.positive("thermo_interval", 0.01);
  sc.finish();
  std::unique_ptr<Scene> scene = registry()[type](root, comm);
  scene->plan.name = name;
  scene->plan.type = type;
  scene->plan.settled_at = settled_at;
  scene->plan.average_from = average_from;
  scene->plan.thermo_every = interval_steps(thermo, scene->plan.dt);
  scene->plan.output = parse_output_plan(root, scene->plan.dt, scene->default_vtk_interval);
  parse_guards(root, scene->plan);
  root.finish();
  return scene;
}

void Scene::sample() {
  Simulation& s = *sim;
  ThermoSample t;
  t.time = s.time();
  t.kinetic_energy = s.kinetic_energy();
  t.contacts = s.contact_count();
  t.max_overlap_ratio = s.max_overlap_ratio();
  double z = 0;
  for (std::size_t i = 0; i < s.particles.n_local; ++i) z += s.particles.x[i].z();
  const long long n = s.global_count();
  t.mean_height = n > 0 ? s.decomposition().sum(z) / n : 0.0;
  t.wall_force = s.wall_forces();
  t.wall_torque = s.wall_torques();
  t.wall_power = s.wall_powers();
  t.load_imbalance = s.decomposition().imbalance(s.particles);
  if (plan.settled_at >= 0 && settled_height_ < 0 && t.time >= plan.settled_at - 0.5 * plan.dt)
    settled_height_ = t.mean_height;
  series.push_back(std::move(t));
}

SeriesTable Scene::signal_table() const {
  SeriesTable sig;
  sig.name = "signals";
  if (signal_time.empty()) return sig;
  sig.columns.push_back({"time", "s", 1, signal_time});
  for (const auto& [name, values] : signals) {
    const auto u = signal_units.find(name);
    sig.columns.push_back({name, u == signal_units.end() ? "" : u->second, 1, values});
  }
  return sig;
}

void Scene::save_state(State& state) const {
  state["scene.settled_height"] = {settled_height_};
  if (factories) factories->save_state(state);
}

void Scene::load_state(const State& state) {
  const auto it = state.find("scene.settled_height");
  if (it != state.end() && !it->second.empty()) settled_height_ = it->second.front();
  if (factories) factories->load_state(state);
}

std::map<std::string, double> Scene::metrics() const {
  std::map<std::string, double> m;
  if (series.empty()) return m;
  const ThermoSample& last = series.back();
  m["final_kinetic_energy_J"] = last.kinetic_energy;
  m["final_contacts"] = static_cast<double>(last.contacts);
  if (factories) factories->add_metrics(m);
  m["final_mean_height_m"] = last.mean_height;
  double max_ov = 0;
  for (const auto& t : series) max_ov = std::max(max_ov, t.max_overlap_ratio);
  m["max_overlap_ratio"] = max_ov;
  double imb = 0, imb_mean = 0;
  for (const auto& t : series) imb = std::max(imb, t.load_imbalance), imb_mean += t.load_imbalance;
  m["max_load_imbalance"] = imb;
  m["mean_load_imbalance"] = imb_mean / series.size();
  if (settled_height_ >= 0) m["settled_mean_height_m"] = settled_height_;
  // Averages over the window [average_from, end].
  double ke = 0, h = 0;
  std::vector<double> fw(last.wall_force.size(), 0.0);
  int n = 0;
  for (const auto& t : series) {
    if (t.time < plan.average_from) continue;
    ke += t.kinetic_energy;
    h += t.mean_height;
    for (std::size_t w = 0; w < fw.size(); ++w) fw[w] += t.wall_force[w].z();
    ++n;
  }
  const long long np = sim->global_count();
  if (n > 0) {
    m["mean_kinetic_energy_per_particle_J"] = ke / n / std::max<long long>(np, 1);
    m["mean_height_m"] = h / n;
    for (std::size_t w = 0; w < fw.size(); ++w)
      m["mean_force_z_" + sim->walls[w].name + "_N"] = fw[w] / n;
  }
  // The energy ledger (Simulation::energy_balance): what went in, out and
  // where, and the balance error as a measure of numerical error.
  const EnergyBalance e = sim->energy_balance();
  m["energy_kinetic_J"] = e.kinetic;
  m["energy_potential_change_J"] = e.potential_change;
  m["energy_elastic_J"] = e.elastic;
  m["energy_dissipated_J"] = e.dissipated;
  m["energy_wall_work_J"] = e.wall_work;
  m["energy_scene_force_work_J"] = e.fix_work;
  m["energy_spring_stiffness_work_J"] = e.spring_work;
  m["energy_removed_J"] = e.removed;
  m["energy_inserted_J"] = e.inserted;  // by factories (0 without)
  m["energy_balance_error_J"] = e.error;
  m["energy_balance_error_relative"] = e.relative_error;
  m["particles"] = static_cast<double>(np);
  m["total_mass_kg"] = sim->global_mass();
  m["lost_particles"] = static_cast<double>(
      sim->decomposition().sum(static_cast<long long>(sim->counters().lost_particles)));
  return m;
}

}  // namespace seeddem
