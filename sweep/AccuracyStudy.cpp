#include "PeriodicImage.h"
#include "AccuracyStudy.h"

#include <omp.h>
#include <sys/utsname.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <ctime>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <numbers>
#include <sstream>
#include <stdexcept>

#include "Collision.h"
#include "ContactLaw.h"
#include "HealthCheck.h"
#include "Observables.h"
#include "SceneJson.h"
#include "Settling.h"
#include "Simulation.h"
#include "Spec.h"
#include "SpecError.h"

namespace segsweep::accuracy {

using json = nlohmann::json;

namespace {

using Clock = std::chrono::steady_clock;

// ---------------------------------------------------------------- spec

void reject_unknown(const json& object, const std::vector<std::string>& valid, const std::string& path,
                    std::vector<std::string>& problems) {
  for (const auto& [key, value] : object.items())
    if (std::find(valid.begin(), valid.end(), key) == valid.end())
      problems.push_back(unknown_key(path, key, valid));
}

template <class T>
void read(const json& object, const std::string& key, T& target, const std::string& path,
          std::vector<std::string>& problems) {
  if (!object.contains(key)) return;
  try {
    target = object.at(key).get<T>();
  } catch (const json::exception&) {
    problems.push_back(path + "/" + key + " = " + brief(object.at(key)) + ": wrong type");
  }
}

void require_positive(double value, const std::string& path, std::vector<std::string>& problems) {
  if (!(value > 0) || !std::isfinite(value))
    problems.push_back(path + " = " + std::to_string(value) + ": expected a positive number");
}

json object_at(const json& document, const std::string& key, const std::string& path,
               std::vector<std::string>& problems) {
  if (!document.contains(key)) return json::object();
  if (!document.at(key).is_object()) {
    problems.push_back(path + "/" + key + ": expected an object, not " + brief(document.at(key)));
    return json::object();
  }
  return document.at(key);
}

}  // namespace

StudySpec parse_study(const json& document, const std::string& origin) {
  std::vector<std::string> problems;
  if (!document.is_object()) throw SpecError(origin, {"expected a JSON object, not " + brief(document)});
  reject_unknown(document,
                 {"name", "description", "scene", "integrators", "time_steps", "paper_time_step", "collisions",
                  "elastic_box", "shaken", "tradeoffs", "tolerance"},
                 "", problems);
  StudySpec spec;
  if (document.contains("scene")) {
    try {
      spec.scene = scene_from_json(document.at("scene"), "/scene");
    } catch (const SpecError& e) {
      problems.insert(problems.end(), e.problems().begin(), e.problems().end());
    }
  }
  if (document.contains("integrators")) {
    spec.integrators.clear();
    const json& list = document.at("integrators");
    if (!list.is_array() || list.empty()) problems.push_back("/integrators: expected a non-empty array");
    for (std::size_t i = 0; list.is_array() && i < list.size(); ++i) {
      if (list[i] == "gear") spec.integrators.push_back(IntegratorKind::gear);
      else if (list[i] == "verlet") spec.integrators.push_back(IntegratorKind::verlet);
      else problems.push_back("/integrators/" + std::to_string(i) + " = " + brief(list[i]) +
                              ": expected \"gear\" or \"verlet\"");
    }
  }
  read(document, "time_steps", spec.time_steps, "", problems);
  if (spec.time_steps.empty()) problems.push_back("/time_steps: expected at least one time step");
  for (std::size_t i = 0; i < spec.time_steps.size(); ++i)
    require_positive(spec.time_steps[i], "/time_steps/" + std::to_string(i), problems);
  std::sort(spec.time_steps.begin(), spec.time_steps.end());
  read(document, "paper_time_step", spec.paper_time_step, "", problems);
  require_positive(spec.paper_time_step, "/paper_time_step", problems);

  const json collisions = object_at(document, "collisions", "", problems);
  reject_unknown(collisions, {"pairs", "speeds", "reference_steps_per_contact"}, "/collisions", problems);
  if (collisions.contains("pairs")) {
    spec.pairs.clear();
    const json& pairs = collisions.at("pairs");
    for (std::size_t i = 0; pairs.is_array() && i < pairs.size(); ++i) {
      const std::string path = "/collisions/pairs/" + std::to_string(i);
      if (!pairs[i].is_object()) {
        problems.push_back(path + ": expected an object");
        continue;
      }
      reject_unknown(pairs[i], {"name", "radius_a", "radius_b", "wall"}, path, problems);
      CollisionPair pair;
      read(pairs[i], "name", pair.name, path, problems);
      read(pairs[i], "radius_a", pair.radius_a, path, problems);
      read(pairs[i], "radius_b", pair.radius_b, path, problems);
      read(pairs[i], "wall", pair.wall, path, problems);
      require_positive(pair.radius_a, path + "/radius_a", problems);
      require_positive(pair.radius_b, path + "/radius_b", problems);
      if (pair.name.empty()) pair.name = "pair" + std::to_string(i);
      spec.pairs.push_back(pair);
    }
  }
  read(collisions, "speeds", spec.speeds, "/collisions", problems);
  for (std::size_t i = 0; i < spec.speeds.size(); ++i)
    require_positive(spec.speeds[i], "/collisions/speeds/" + std::to_string(i), problems);
  read(collisions, "reference_steps_per_contact", spec.reference_steps_per_contact, "/collisions", problems);
  if (spec.reference_steps_per_contact < 1000)
    problems.push_back("/collisions/reference_steps_per_contact: expected at least 1000");

  const json elastic = object_at(document, "elastic_box", "", problems);
  reject_unknown(elastic, {"enabled", "grains", "container_radius", "settle_time", "run_time", "speed",
                           "sample_interval"},
                 "/elastic_box", problems);
  ElasticBoxSettings& e = spec.elastic;
  read(elastic, "enabled", e.enabled, "/elastic_box", problems);
  read(elastic, "grains", e.grains, "/elastic_box", problems);
  read(elastic, "container_radius", e.container_radius, "/elastic_box", problems);
  read(elastic, "settle_time", e.settle_time, "/elastic_box", problems);
  read(elastic, "run_time", e.run_time, "/elastic_box", problems);
  read(elastic, "speed", e.speed, "/elastic_box", problems);
  read(elastic, "sample_interval", e.sample_interval, "/elastic_box", problems);
  for (auto [value, key] : {std::pair{double(e.grains), "grains"}, {e.container_radius, "container_radius"},
                            {e.settle_time, "settle_time"}, {e.run_time, "run_time"}, {e.speed, "speed"},
                            {e.sample_interval, "sample_interval"}})
    require_positive(value, std::string("/elastic_box/") + key, problems);

  const json shaken = object_at(document, "shaken", "", problems);
  reject_unknown(shaken, {"enabled", "grains", "settle_time", "settle_time_step", "shake_time",
                          "reference_time_step", "sample_interval", "short_time", "chaos_floor"},
                 "/shaken", problems);
  ShakenSettings& s = spec.shaken;
  read(shaken, "enabled", s.enabled, "/shaken", problems);
  read(shaken, "grains", s.grains, "/shaken", problems);
  read(shaken, "settle_time", s.settle_time, "/shaken", problems);
  read(shaken, "settle_time_step", s.settle_time_step, "/shaken", problems);
  read(shaken, "shake_time", s.shake_time, "/shaken", problems);
  read(shaken, "reference_time_step", s.reference_time_step, "/shaken", problems);
  read(shaken, "sample_interval", s.sample_interval, "/shaken", problems);
  read(shaken, "short_time", s.short_time, "/shaken", problems);
  read(shaken, "chaos_floor", s.chaos_floor, "/shaken", problems);
  if (!(s.short_time > 0 && s.short_time <= s.shake_time))
    problems.push_back("/shaken/short_time: expected a positive time no longer than /shaken/shake_time");
  for (auto [value, key] : {std::pair{double(s.grains), "grains"}, {s.settle_time, "settle_time"},
                            {s.settle_time_step, "settle_time_step"}, {s.shake_time, "shake_time"},
                            {s.reference_time_step, "reference_time_step"}, {s.sample_interval, "sample_interval"}})
    require_positive(value, std::string("/shaken/") + key, problems);
  if (!spec.time_steps.empty() && s.reference_time_step >= spec.time_steps.front())
    problems.push_back("/shaken/reference_time_step = " + std::to_string(s.reference_time_step) +
                       ": expected a step below the finest of /time_steps");
  // Samples fall on whole steps of every time step.
  auto divides = [](double interval, double dt) {
    const double ratio = interval / dt;
    return std::abs(ratio - std::round(ratio)) < 1e-6 * ratio && std::round(ratio) >= 1;
  };
  for (double dt : spec.time_steps) {
    if (s.enabled && !divides(s.sample_interval, dt))
      problems.push_back("/shaken/sample_interval: expected a whole multiple of every time step (" +
                         std::to_string(dt) + " s is not a divisor)");
    if (e.enabled && !divides(e.sample_interval, dt))
      problems.push_back("/elastic_box/sample_interval: expected a whole multiple of every time step (" +
                         std::to_string(dt) + " s is not a divisor)");
  }
  if (s.enabled && !divides(s.sample_interval, s.reference_time_step))
    problems.push_back("/shaken/sample_interval: expected a whole multiple of /shaken/reference_time_step");

  const json tradeoffs = object_at(document, "tradeoffs", "", problems);
  reject_unknown(tradeoffs, {"threads", "skins", "shake_time"}, "/tradeoffs", problems);
  read(tradeoffs, "threads", spec.tradeoffs.threads, "/tradeoffs", problems);
  read(tradeoffs, "skins", spec.tradeoffs.skins, "/tradeoffs", problems);
  read(tradeoffs, "shake_time", spec.tradeoffs.shake_time, "/tradeoffs", problems);
  for (int t : spec.tradeoffs.threads)
    if (t < 1) problems.push_back("/tradeoffs/threads: expected positive thread counts");
  for (double skin : spec.tradeoffs.skins) require_positive(skin, "/tradeoffs/skins", problems);

  const json tolerance = object_at(document, "tolerance", "", problems);
  reject_unknown(tolerance, {"height", "restitution"}, "/tolerance", problems);
  read(tolerance, "height", spec.height_tolerance, "/tolerance", problems);
  read(tolerance, "restitution", spec.restitution_tolerance, "/tolerance", problems);
  if (!problems.empty()) throw SpecError(origin, problems);
  return spec;
}

StudySpec load_study(const std::filesystem::path& file) {
  std::ifstream in(file);
  if (!in) throw SpecError(file.string(), {"cannot open the accuracy spec for reading"});
  json document;
  try {
    document = json::parse(in, nullptr, true, true);
  } catch (const json::parse_error& e) {
    throw SpecError(file.string(), {std::string("not valid JSON: ") + e.what()});
  }
  return parse_study(document, file.string());
}

namespace {

// ---------------------------------------------------------------- collisions

struct NormalProblem {
  double stiffness, mass, gamma;
};

struct Reference {
  double contact_time, restitution, separation_time;
};

// Classical RK4 on ξ'' = −(Y/m) ξ^{3/2} − γ_n ξ' from ξ = 0, ξ' = v0; the end of
// contact (total normal force first ≤ 0) and the separation (ξ first ≤ 0) are
// located by bisection on the length of the last step.
Reference reference_collision(const NormalProblem& q, double v0, int steps) {
  const double k = q.stiffness / q.mass;
  auto acceleration = [&](double x, double u) { return -k * std::pow(std::max(x, 0.0), 1.5) - q.gamma * u; };
  auto force = [&](double x, double u) { return k * std::pow(std::max(x, 0.0), 1.5) + q.gamma * u; };
  auto rk4 = [&](double& x, double& u, double h) {
    const double x1 = u, u1 = acceleration(x, u);
    const double x2 = u + 0.5 * h * u1, u2 = acceleration(x + 0.5 * h * x1, u + 0.5 * h * u1);
    const double x3 = u + 0.5 * h * u2, u3 = acceleration(x + 0.5 * h * x2, u + 0.5 * h * u2);
    const double x4 = u + h * u3, u4 = acceleration(x + h * x3, u + h * u3);
    x += h / 6 * (x1 + 2 * x2 + 2 * x3 + x4);
    u += h / 6 * (u1 + 2 * u2 + 2 * u3 + u4);
  };
  const double elastic = contact::hertz_contact_time(q.stiffness, q.mass, v0);
  const double h = elastic / steps;
  double x = 0, u = v0, t = 0;
  auto until = [&](auto done) -> std::pair<double, double> {
    for (long s = 0; s < 100L * steps; ++s) {
      double x1 = x, u1 = u;
      rk4(x1, u1, h);
      if (done(x1, u1)) {
        double lo = 0, hi = h;
        for (int it = 0; it < 80; ++it) {
          const double mid = 0.5 * (lo + hi);
          double xm = x, um = u;
          rk4(xm, um, mid);
          (done(xm, um) ? hi : lo) = mid;
        }
        double xe = x, ue = u;
        rk4(xe, ue, hi);
        return {t + hi, ue};
      }
      x = x1, u = u1, t += h;
    }
    return {NAN, NAN};
  };
  const auto [end, end_speed] = until([&](double xi, double ui) { return force(xi, ui) <= 0; });
  const auto [separation, separation_speed] = until([](double xi, double) { return xi <= 0; });
  (void)separation_speed;
  return {end, -end_speed / v0, std::isnan(separation) ? end : separation};
}

double sphere_mass(double radius, double density) {
  return density * 4.0 / 3.0 * std::numbers::pi * radius * radius * radius;
}

NormalProblem normal_problem(const Scene& scene, const CollisionPair& p, double density) {
  const double ma = sphere_mass(p.radius_a, density);
  if (p.wall)
    return {contact::hertz_stiffness(scene.wall.modulus, 1 / p.radius_a, 1 / scene.container.wall_radius), ma,
            scene.wall.gamma_n};
  const double mb = sphere_mass(p.radius_b, density);
  return {contact::hertz_stiffness(scene.grain.modulus, 1 / p.radius_a, 1 / p.radius_b), ma * mb / (ma + mb),
          scene.grain.gamma_n};
}

// ---------------------------------------------------------------- bed helpers

double seconds_since(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

// Deterministic uniform numbers in [−1, 1) (splitmix64).
double hashed_uniform(std::uint64_t key) {
  std::uint64_t z = key + 0x9e3779b97f4a7c15ULL;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  z ^= z >> 31;
  return 2.0 * double(z >> 11) / 9007199254740992.0 - 1.0;
}

// Positions and velocities only: the next Simulation creates fresh derivatives.
Particles without_derivatives(Particles p) {
  p.position_derivatives.clear();
  p.omega_derivatives.clear();
  return p;
}

bool finite_state(const Particles& p) {
  for (std::size_t i = 0; i < p.size(); ++i)
    if (!std::isfinite(p.position.x[i]) || !std::isfinite(p.position.y[i]) || !std::isfinite(p.position.z[i]) ||
        !std::isfinite(p.velocity.x[i]) || !std::isfinite(p.velocity.y[i]) || !std::isfinite(p.velocity.z[i]) ||
        std::abs(p.velocity.x[i]) + std::abs(p.velocity.y[i]) + std::abs(p.velocity.z[i]) > 1e3)
      return false;
  return true;
}

// Advances in chunks of a few steps, so that a blow-up is caught while the state
// is still finite (a non-finite position would reach the neighbour grid).
// Returns the wall-clock seconds spent in advance(), or an error.
struct Advanced {
  double seconds = 0;
  std::optional<std::string> failure;
};

Advanced advance_guarded(Simulation& sim, std::int64_t steps) {
  Advanced result;
  constexpr std::int64_t chunk = 16;
  for (std::int64_t done = 0; done < steps;) {
    const std::int64_t n = std::min(chunk, steps - done);
    const auto start = Clock::now();
    try {
      sim.advance(n);
    } catch (const std::exception& e) {
      result.seconds += seconds_since(start);
      result.failure = std::string("engine threw: ") + e.what();
      return result;
    }
    result.seconds += seconds_since(start);
    done += n;
    if (!finite_state(sim.particles())) {
      result.failure = "state not finite (or a speed above 1 km/s) at step " + std::to_string(sim.step());
      return result;
    }
  }
  return result;
}

// Contacts per particle and the Hertz elastic energy, from the neighbour list
// (every touching pair is listed) and the walls.
struct ContactSummary {
  double contacts_per_particle = 0;
  double elastic_energy = 0;
};

ContactSummary contact_summary(const Simulation& sim) {
  const Particles& p = sim.particles();
  const Scene& scene = sim.scene();
  const NeighborList& list = sim.neighbors();
  // Each pair once, from its lower index, whichever way the lists were built.
  const auto& offsets = list.neighbor_offsets();
  const auto& partners = list.neighbors();
  const bool periodic = scene.container.kind == ContainerKind::periodic_box;
  const double side = scene.container.side;
  auto image = [&](double d) { return periodic ? minimum_image(d, side) : d; };
  ContactSummary out;
  long contacts = 0;
  const std::size_t n = p.size();
  for (std::size_t i = 0; i < n; ++i) {
    for (int k = offsets[i]; k < offsets[i + 1]; ++k) {
      const int j = partners[k];
      if (j < int(i)) continue;
      const double dx = image(p.position.x[i] - p.position.x[j]);
      const double dy = image(p.position.y[i] - p.position.y[j]);
      const double dz = p.position.z[i] - p.position.z[j];
      const double overlap = p.radius[i] + p.radius[j] - std::sqrt(dx * dx + dy * dy + dz * dz);
      if (overlap > 0) {
        ++contacts;
        out.elastic_energy += 0.4 * contact::hertz_stiffness(scene.grain.modulus, 1 / p.radius[i], 1 / p.radius[j]) *
                              overlap * overlap * std::sqrt(overlap);
      }
    }
    const double floor = sim.wall().z;
    const double wall_stiffness =
        contact::hertz_stiffness(scene.wall.modulus, 1 / p.radius[i], 1 / scene.container.wall_radius);
    const double floor_overlap = p.radius[i] - (p.position.z[i] - floor);
    if (floor_overlap > 0) out.elastic_energy += 0.4 * wall_stiffness * std::pow(floor_overlap, 2.5);
    if (scene.container.kind == ContainerKind::cylinder) {
      const double lateral =
          p.radius[i] - (scene.container.radius - std::hypot(p.position.x[i], p.position.y[i]));
      if (lateral > 0) out.elastic_energy += 0.4 * wall_stiffness * std::pow(lateral, 2.5);
    }
  }
  out.contacts_per_particle = n ? 2.0 * double(contacts) / double(n) : 0;
  return out;
}

double total_energy(const Simulation& sim, double kinetic) {
  const Particles& p = sim.particles();
  double potential = 0;
  if (sim.scene().switches.gravity)
    for (std::size_t i = 0; i < p.size(); ++i) potential += p.mass(i) * sim.scene().gravity * p.position.z[i];
  return kinetic + potential + contact_summary(sim).elastic_energy;
}

// ---------------------------------------------------------------- shaken runs

struct ShakenTrace {
  std::vector<double> z_ave, z_top, z_big, contacts, max_overlap;
  double seconds = 0;
  std::optional<std::string> failure;
  long builds = 0;
  std::int64_t steps = 0;
};

ShakenTrace shake(const Scene& scene, const Particles& settled, double shake_time, double sample_interval) {
  ShakenTrace trace;
  Simulation sim(scene, without_derivatives(settled));
  const long builds_before = sim.neighbors().builds();
  const auto per_sample = std::llround(sample_interval / scene.time_step);
  const auto samples = std::llround(shake_time / sample_interval);
  for (long long k = 0; k < samples; ++k) {
    const Advanced a = advance_guarded(sim, per_sample);
    trace.seconds += a.seconds;
    if (a.failure) {
      trace.failure = a.failure;
      break;
    }
    const Observation o = observe(sim);
    if (auto problem = check_health(sim, o)) {
      trace.failure = *problem;
      break;
    }
    trace.z_ave.push_back(o.z_ave);
    trace.z_top.push_back(o.z_top);
    trace.z_big.push_back(o.z_big);
    trace.max_overlap.push_back(o.max_overlap);
    trace.contacts.push_back(contact_summary(sim).contacts_per_particle);
  }
  trace.builds = sim.neighbors().builds() - builds_before;
  trace.steps = sim.step();
  return trace;
}

double rms_difference(const std::vector<double>& a, const std::vector<double>& b,
                      std::size_t limit = std::size_t(-1)) {
  double sum = 0;
  const std::size_t n = std::min({a.size(), b.size(), limit});
  for (std::size_t i = 0; i < n; ++i) sum += (a[i] - b[i]) * (a[i] - b[i]);
  return n ? std::sqrt(sum / double(n)) : NAN;
}

double mean(const std::vector<double>& a) {
  double sum = 0;
  for (double v : a) sum += v;
  return a.empty() ? NAN : sum / double(a.size());
}

double max_abs_difference(const std::vector<double>& a, const std::vector<double>& b) {
  double worst = 0;
  for (std::size_t i = 0; i < std::min(a.size(), b.size()); ++i) worst = std::max(worst, std::abs(a[i] - b[i]));
  return worst;
}

Scene shaken_scene(const StudySpec& spec) {
  Scene scene = spec.scene;
  scene.bed.grain_count = spec.shaken.grains;
  // Keep the paper's bed height when the grain count changes.
  scene.container.radius = spec.scene.container.radius * std::sqrt(spec.shaken.grains / 1000.0);
  scene.container.side = spec.scene.container.side * std::sqrt(spec.shaken.grains / 1000.0);
  scene.bed.settle_time = spec.shaken.settle_time;
  return scene;
}

// Largest time step check_scene accepts for `scene` (bisection on its verdict).
double validator_bound(Scene scene) {
  auto accepted = [&](double dt) {
    scene.time_step = dt;
    for (const std::string& problem : check_scene(scene))
      if (problem.find("/scene/time_step") != std::string::npos) return false;
    return true;
  };
  double lo = 1e-10, hi = 1e-2;
  if (accepted(hi)) return hi;
  for (int it = 0; it < 60; ++it) {
    const double mid = std::sqrt(lo * hi);
    (accepted(mid) ? lo : hi) = mid;
  }
  return lo;
}

std::string now_utc() {
  const std::time_t t = std::time(nullptr);
  char text[64];
  std::strftime(text, sizeof text, "%Y-%m-%d %H:%M:%S UTC", std::gmtime(&t));
  return text;
}

std::string machine_description() {
  std::ostringstream out;
  utsname u{};
  if (uname(&u) == 0) out << u.sysname << " " << u.release << " " << u.machine;
  std::ifstream cpu("/proc/cpuinfo");
  std::string line;
  while (std::getline(cpu, line))
    if (line.rfind("model name", 0) == 0) {
      out << ", " << line.substr(line.find(':') + 2);
      break;
    }
  out << ", " << sysconf(_SC_NPROCESSORS_ONLN) << " cores online";
  std::ifstream load("/proc/loadavg");
  std::string one;
  if (load >> one) out << ", load average " << one << " at start";
  return out.str();
}

}  // namespace

// ---------------------------------------------------------------- the study

StudyResult run_study(const StudySpec& spec, int threads, std::ostream& progress) {
  const auto study_start = Clock::now();
  StudyResult result;
  result.started = now_utc();
  result.machine = machine_description();
  result.mean_radius = spec.scene.bed.mean_small_radius();
  omp_set_num_threads(threads);

  const Scene paper = shaken_scene(spec);
  result.paper_stable_time_step = validator_bound(paper);
  progress << "accuracy: check_scene accepts time steps up to " << result.paper_stable_time_step
           << " s for the shaken paper scene\n";
  auto validator = [&](double dt) { return dt <= result.paper_stable_time_step; };

  // Collisions.
  const double density = spec.scene.bed.density;
  for (const CollisionPair& pair : spec.pairs)
    for (double speed : spec.speeds) {
      const NormalProblem q = normal_problem(spec.scene, pair, density);
      const Reference ref = reference_collision(q, speed, spec.reference_steps_per_contact);
      std::ostringstream name;
      name << pair.name << " v=" << speed;
      progress << "accuracy: collision " << name.str() << ": reference e = " << ref.restitution
               << ", t_c = " << ref.contact_time << " s\n";
      for (IntegratorKind integrator : spec.integrators)
        for (double dt : spec.time_steps) {
          CollisionSetup setup;
          setup.scene = spec.scene;
          setup.scene.integrator = integrator;
          setup.scene.time_step = dt;
          setup.radius_a = pair.radius_a;
          setup.radius_b = pair.wall ? pair.radius_a : pair.radius_b;
          setup.density = density;
          setup.speed = speed;
          setup.wall = pair.wall;
          Row row{"collision", name.str(), integrator_word(integrator), dt, {}, 0, true, validator(dt), ""};
          CollisionResult r;
          int repeats = 0;
          const auto start = Clock::now();
          try {
            do {
              r = collide(setup);
              ++repeats;
            } while (seconds_since(start) < 0.02 && repeats < 10000);
          } catch (const std::exception& e) {
            row.stable = false;
            row.note = std::string("engine threw: ") + e.what();
          }
          const double seconds = seconds_since(start) / repeats;
          // The run lasts until geometric separation: about the reference's separation time.
          row.cost_per_simulated_second = seconds / (ref.separation_time + dt);
          row.metrics["steps_per_contact"] = ref.contact_time / dt;
          if (row.stable && (!std::isfinite(r.restitution) || !std::isfinite(r.contact_time) ||
                             r.contact_time <= 0 || !r.separated)) {
            row.stable = false;
            row.note = r.separated ? "no end of contact found" : "never separated";
          }
          if (row.stable) {
            row.metrics["restitution"] = r.restitution;
            row.metrics["restitution_error"] = std::abs(r.restitution / ref.restitution - 1);
            row.metrics["contact_time_error"] = std::abs(r.contact_time / ref.contact_time - 1);
          }
          result.rows.push_back(row);
        }
    }

  // The elastic dense bed.
  if (spec.elastic.enabled) {
    Scene scene = spec.scene;
    scene.bed.grain_count = spec.elastic.grains;
    scene.container.radius = spec.elastic.container_radius;
    scene.bed.settle_time = spec.elastic.settle_time;
    scene.switches.vibration = false;
    scene.time_step = spec.paper_time_step;
    const auto settle_start = Clock::now();
    const SettledBed bed = settle(scene);
    progress << "accuracy: elastic bed of " << spec.elastic.grains << " grains settled in " << bed.time
             << " s simulated (" << seconds_since(settle_start) << " s wall)\n";
    Particles start = without_derivatives(bed.particles);
    double sum2 = 0;
    for (std::size_t i = 0; i < start.size(); ++i) {
      start.velocity.x[i] = hashed_uniform(3 * i);
      start.velocity.y[i] = hashed_uniform(3 * i + 1);
      start.velocity.z[i] = hashed_uniform(3 * i + 2);
      sum2 += start.velocity.x[i] * start.velocity.x[i] + start.velocity.y[i] * start.velocity.y[i] +
              start.velocity.z[i] * start.velocity.z[i];
    }
    const double scale = spec.elastic.speed / std::sqrt(sum2 / double(start.size()));
    for (std::size_t i = 0; i < start.size(); ++i) {
      start.velocity.x[i] *= scale, start.velocity.y[i] *= scale, start.velocity.z[i] *= scale;
      if (start.rotating()) start.omega.x[i] = start.omega.y[i] = start.omega.z[i] = 0;
    }
    Scene elastic = scene;
    elastic.grain.gamma_n = elastic.grain.gamma_s = 0;
    elastic.wall.gamma_n = elastic.wall.gamma_s = 0;
    elastic.switches.grain_friction = elastic.switches.wall_friction = false;
    for (IntegratorKind integrator : spec.integrators)
      for (double dt : spec.time_steps) {
        elastic.integrator = integrator;
        elastic.time_step = dt;
        Row row{"elastic_box", "elastic bed " + std::to_string(spec.elastic.grains) + " grains",
                integrator_word(integrator), dt, {}, 0, true, validator(dt), ""};
        Simulation sim(elastic, start);
        const double kinetic0 = kinetic_energy(sim.particles());
        const double energy0 = total_energy(sim, kinetic0);
        const auto per_sample = std::llround(spec.elastic.sample_interval / dt);
        const auto samples = std::llround(spec.elastic.run_time / spec.elastic.sample_interval);
        double seconds = 0, worst = 0, energy = energy0;
        for (long long k = 0; k < samples; ++k) {
          const Advanced a = advance_guarded(sim, per_sample);
          seconds += a.seconds;
          if (a.failure) {
            row.stable = false, row.note = *a.failure;
            break;
          }
          const Observation o = observe(sim);
          if (auto problem = check_health(sim, o)) {
            row.stable = false, row.note = *problem;
            break;
          }
          energy = total_energy(sim, o.kinetic_energy);
          worst = std::max(worst, std::abs(energy - energy0));
        }
        row.cost_per_simulated_second = seconds / std::max(sim.time(), dt);
        if (row.stable) {
          row.metrics["energy_drift_per_second"] = (energy - energy0) / (kinetic0 * spec.elastic.run_time);
          row.metrics["abs_energy_drift_per_second"] = std::abs(energy - energy0) / (kinetic0 * spec.elastic.run_time);
          row.metrics["max_energy_error"] = worst / kinetic0;
        }
        progress << "accuracy: elastic " << row.integrator << " dt=" << dt
                 << (row.stable ? "" : " unstable: " + row.note) << " (" << seconds << " s)\n";
        result.rows.push_back(row);
      }
  }

  // The shaken paper scene.
  if (spec.shaken.enabled) {
    Scene scene = paper;
    scene.time_step = spec.shaken.settle_time_step;
    scene.integrator = IntegratorKind::gear;
    const auto settle_start = Clock::now();
    const SettledBed bed = settle(scene);
    progress << "accuracy: shaken scene of " << spec.shaken.grains << " grains settled in " << bed.time
             << " s simulated (" << seconds_since(settle_start) << " s wall, quiet: " << bed.quiet << ")\n";
    Scene reference_scene = scene;
    reference_scene.time_step = spec.shaken.reference_time_step;
    const ShakenTrace reference =
        shake(reference_scene, bed.particles, spec.shaken.shake_time, spec.shaken.sample_interval);
    progress << "accuracy: shaken reference (gear, dt=" << spec.shaken.reference_time_step << ") "
             << reference.seconds << " s wall" << (reference.failure ? " FAILED: " + *reference.failure : "")
             << "\n";
    if (reference.failure) throw std::runtime_error("the shaken reference run failed: " + *reference.failure);
    const double ref_contacts = mean(reference.contacts), ref_overlap = mean(reference.max_overlap);
    const auto short_samples = std::size_t(std::llround(spec.shaken.short_time / spec.shaken.sample_interval));
    const double r = result.mean_radius;
    auto height_errors = [&](const ShakenTrace& t, Row& row) {
      row.metrics["z_ave_rms_error"] = rms_difference(t.z_ave, reference.z_ave) / r;
      row.metrics["z_top_rms_error"] = rms_difference(t.z_top, reference.z_top) / r;
      row.metrics["z_big_rms_error"] = rms_difference(t.z_big, reference.z_big) / r;
      row.metrics["z_ave_rms_error_short"] = rms_difference(t.z_ave, reference.z_ave, short_samples) / r;
      row.metrics["z_top_rms_error_short"] = rms_difference(t.z_top, reference.z_top, short_samples) / r;
      row.metrics["z_big_rms_error_short"] = rms_difference(t.z_big, reference.z_big, short_samples) / r;
      row.metrics["contacts_error"] = std::abs(mean(t.contacts) / ref_contacts - 1);
      row.metrics["max_overlap_error"] = std::abs(mean(t.max_overlap) / ref_overlap - 1);
      row.metrics["mean_contacts"] = mean(t.contacts);
      row.metrics["mean_max_overlap"] = mean(t.max_overlap);
    };
    if (spec.shaken.chaos_floor) {
      // The same reference run with one grain moved by 1e-9 m: how far two equally
      // accurate runs of this chaotic bed part over the horizon.
      Particles nudged = bed.particles;
      nudged.position.x[0] += 1e-9;
      const ShakenTrace t = shake(reference_scene, nudged, spec.shaken.shake_time, spec.shaken.sample_interval);
      Row row{"shaken_floor", "chaos floor: reference with one grain moved 1 nm", "gear",
              spec.shaken.reference_time_step, {}, 0, !t.failure, true, t.failure.value_or("")};
      row.cost_per_simulated_second = t.seconds / std::max(double(t.steps) * reference_scene.time_step, 1e-30);
      if (row.stable) height_errors(t, row);
      progress << "accuracy: chaos floor: z_big RMS " << row.metrics["z_big_rms_error"] << " mean radii ("
               << t.seconds << " s)\n";
      result.rows.push_back(row);
    }
    for (IntegratorKind integrator : spec.integrators)
      for (double dt : spec.time_steps) {
        Scene run = scene;
        run.integrator = integrator;
        run.time_step = dt;
        Row row{"shaken", "shaken " + std::to_string(spec.shaken.grains) + " grains", integrator_word(integrator),
                dt, {}, 0, true, validator(dt), ""};
        const ShakenTrace t = shake(run, bed.particles, spec.shaken.shake_time, spec.shaken.sample_interval);
        row.cost_per_simulated_second = t.seconds / std::max(double(t.steps) * dt, dt);
        if (t.failure) {
          row.stable = false, row.note = *t.failure;
        } else {
          height_errors(t, row);
        }
        progress << "accuracy: shaken " << row.integrator << " dt=" << dt
                 << (row.stable ? "" : " unstable: " + row.note) << " (" << t.seconds << " s)\n";
        result.rows.push_back(row);
      }

    // Trade-offs at the paper's step, Gear.
    Scene tradeoff = scene;
    tradeoff.time_step = spec.paper_time_step;
    double first = 0;
    for (int n : spec.tradeoffs.threads) {
      omp_set_num_threads(n);
      const ShakenTrace t = shake(tradeoff, bed.particles, spec.tradeoffs.shake_time, spec.shaken.sample_interval);
      const double cost = t.seconds / (double(t.steps) * tradeoff.time_step);
      if (first == 0) first = cost;
      result.threads.push_back({n, cost, first / cost});
      progress << "accuracy: threads " << n << ": " << cost << " s per simulated second\n";
    }
    omp_set_num_threads(1);
    const ShakenTrace baseline =
        shake(tradeoff, bed.particles, spec.tradeoffs.shake_time, spec.shaken.sample_interval);
    for (double skin : spec.tradeoffs.skins) {
      Scene s = tradeoff;
      s.skin = skin;
      const ShakenTrace t = shake(s, bed.particles, spec.tradeoffs.shake_time, spec.shaken.sample_interval);
      result.skins.push_back({skin, t.seconds / (double(t.steps) * s.time_step),
                              double(t.steps) / double(std::max(1L, t.builds)),
                              max_abs_difference(t.z_ave, baseline.z_ave)});
      progress << "accuracy: skin " << skin << ": " << result.skins.back().cost_per_simulated_second
               << " s per simulated second\n";
    }
    omp_set_num_threads(threads);
  }
  result.wall_seconds = seconds_since(study_start);
  return result;
}

std::optional<double> recommended_time_step(const StudySpec& spec, const StudyResult& result,
                                            const std::string& integrator, bool validated) {
  std::optional<double> best;
  for (double dt : spec.time_steps) {
    if (validated && dt > result.paper_stable_time_step) continue;
    bool ok = true, seen_shaken = false;
    for (const Row& row : result.rows) {
      if (row.integrator != integrator || row.time_step != dt) continue;
      if (row.kind == "elastic_box") continue;  // reported, not a criterion
      if (!row.stable) ok = false;
      else if (row.kind == "collision") ok = ok && row.metrics.at("restitution_error") < spec.restitution_tolerance;
      else if (row.kind == "shaken") {
        seen_shaken = true;
        ok = ok && row.metrics.at("z_ave_rms_error_short") < spec.height_tolerance &&
             row.metrics.at("z_big_rms_error_short") < spec.height_tolerance;
      }
    }
    if (ok && (seen_shaken || !spec.shaken.enabled)) best = dt;
  }
  return best;
}

namespace {

const std::vector<std::string> metric_columns{"steps_per_contact",  "restitution",        "restitution_error",
                                              "contact_time_error", "energy_drift_per_second",
                                              "abs_energy_drift_per_second", "max_energy_error",
                                              "z_ave_rms_error_short", "z_top_rms_error_short", "z_big_rms_error_short",
                                              "z_ave_rms_error",    "z_top_rms_error",    "z_big_rms_error",
                                              "contacts_error",     "max_overlap_error",  "mean_contacts",
                                              "mean_max_overlap"};

std::string number(double value, int digits = 4) {
  if (!std::isfinite(value)) return "nan";
  std::ostringstream out;
  out << std::setprecision(digits) << value;
  return out.str();
}

std::string metric(const Row& row, const std::string& key, int digits = 3) {
  if (!row.stable) return "unstable";
  const auto found = row.metrics.find(key);
  return found == row.metrics.end() ? "" : number(found->second, digits);
}

const Row* find_row(const StudyResult& result, const std::string& kind, const std::string& integrator, double dt,
                    const std::string& name = "") {
  for (const Row& row : result.rows)
    if (row.kind == kind && row.integrator == integrator && row.time_step == dt && (name.empty() || row.name == name))
      return &row;
  return nullptr;
}

// Worst restitution error over all collisions of an integrator at a step.
std::pair<double, bool> worst_collision(const StudyResult& result, const std::string& integrator, double dt) {
  double worst = 0;
  bool stable = true;
  for (const Row& row : result.rows)
    if (row.kind == "collision" && row.integrator == integrator && row.time_step == dt) {
      if (!row.stable) stable = false;
      else worst = std::max(worst, row.metrics.at("restitution_error"));
    }
  return {worst, stable};
}

}  // namespace

void write_study(const StudySpec& spec, const StudyResult& result, const std::filesystem::path& dir,
                 const std::string& command) {
  std::filesystem::create_directories(dir);
  {
    std::ofstream csv(dir / "accuracy.csv");
    csv << "case,name,integrator,dt";
    for (const std::string& c : metric_columns) csv << "," << c;
    csv << ",cost_per_simulated_second,stable,validator_accepts,note\n";
    for (const Row& row : result.rows) {
      csv << row.kind << ",\"" << row.name << "\"," << row.integrator << "," << number(row.time_step, 6);
      for (const std::string& c : metric_columns) {
        const auto found = row.metrics.find(c);
        csv << "," << (found == row.metrics.end() ? "" : number(found->second, 8));
      }
      std::string note = row.note;
      std::replace(note.begin(), note.end(), ',', ';');
      std::replace(note.begin(), note.end(), '\n', ' ');
      csv << "," << number(row.cost_per_simulated_second, 6) << "," << (row.stable ? "true" : "false") << ","
          << (row.validator_accepts ? "true" : "false") << ",\"" << note << "\"\n";
    }
  }
  {
    std::ofstream csv(dir / "tradeoffs.csv");
    csv << "tradeoff,value,cost_per_simulated_second,speedup,steps_per_neighbor_build,max_z_ave_difference_m\n";
    for (const ThreadsRow& t : result.threads)
      csv << "threads," << t.threads << "," << number(t.cost_per_simulated_second, 6) << ","
          << number(t.speedup, 4) << ",,\n";
    for (const SkinRow& s : result.skins)
      csv << "skin," << number(s.skin, 4) << "," << number(s.cost_per_simulated_second, 6) << ",,"
          << number(s.steps_per_build, 4) << "," << number(s.max_z_ave_difference, 4) << "\n";
  }

  std::ofstream md(dir / "accuracy.md");
  md << "# Accuracy against cost: Gear and Verlet on the paper's model\n\n"
     << "Generated by `" << command << "` on " << result.started << " (" << result.machine << "), "
     << number(result.wall_seconds, 3) << " s wall in all.\n\n"
     << "Costs are wall-clock seconds per simulated second, `steady_clock` around `Simulation::advance` only "
     << "(collisions: around `collide`, which includes its set-up), on one OpenMP thread unless stated, on a "
     << "shared machine: other jobs' load makes them uncertain to some ten percent.\n\n"
     << "`check_scene` (the spec validator) accepts time steps up to " << number(result.paper_stable_time_step, 3)
     << " s for the shaken paper scene; rows above it are marked `refused` in the validator column "
     << "(they run here anyway, to show what happens).\n\n";

  // Recommendation.
  md << "## Recommended time step\n\n"
     << "Criterion: every collision's restitution within " << number(100 * spec.restitution_tolerance)
     << " % of the reference, and the shaken scene's z_ave and z_big RMS errors over the first "
     << number(spec.shaken.short_time) << " s below " << number(spec.height_tolerance) << " mean grain radius (" << number(1e3 * result.mean_radius)
     << " mm), all runs stable, and the step accepted by `check_scene` (so that a sweep can use it). The largest "
     << "listed step that meets it:\n\n";
  for (IntegratorKind kind : spec.integrators) {
    const std::string name = integrator_word(kind);
    const auto dt = recommended_time_step(spec, result, name);
    md << "- **" << name << "**: ";
    if (!dt) {
      md << "none of the listed steps meets the criterion.\n";
      continue;
    }
    md << "dt = " << number(*dt) << " s";
    const Row* shaken = find_row(result, "shaken", name, *dt);
    const auto [worst, stable] = worst_collision(result, name, *dt);
    (void)stable;
    if (shaken && shaken->stable)
      md << ": z_ave RMS error " << metric(*shaken, "z_ave_rms_error_short") << ", z_big "
         << metric(*shaken, "z_big_rms_error_short") << ", z_top " << metric(*shaken, "z_top_rms_error_short")
         << " mean radii (short horizon); cost "
         << number(shaken->cost_per_simulated_second, 3) << " s per simulated second (1000-grain-scale bed)";
    md << "; worst collision restitution error " << number(100 * worst, 3) << " %.";
    const auto unvalidated = recommended_time_step(spec, result, name, false);
    if (unvalidated && *unvalidated > *dt) {
      const Row* coarse = find_row(result, "shaken", name, *unvalidated);
      const auto [coarse_worst, coarse_stable] = worst_collision(result, name, *unvalidated);
      (void)coarse_stable;
      md << " Accuracy alone would allow dt = " << number(*unvalidated) << " s (z_ave "
         << (coarse ? metric(*coarse, "z_ave_rms_error_short") : "") << ", z_big "
         << (coarse ? metric(*coarse, "z_big_rms_error_short") : "") << " mean radii, worst restitution error "
         << number(100 * coarse_worst, 3) << " %, cost "
         << (coarse ? number(coarse->cost_per_simulated_second, 3) : "") << " s/s), but the validator refuses it "
         << "(bound " << number(result.paper_stable_time_step, 3) << " s)";
      bool next_unstable = false;
      for (const Row& row : result.rows)
        if (row.integrator == name && row.kind == "shaken" && !row.stable && row.time_step > *unvalidated)
          next_unstable = true;
      md << (next_unstable ? " and the next listed step is unstable: no margin." : ".");
    }
    md << "\n";
  }
  md << "\n### What the paper's " << number(1e6 * spec.paper_time_step) << " µs costs and buys\n\n";
  for (IntegratorKind kind : spec.integrators) {
    const std::string name = integrator_word(kind);
    const Row* shaken = find_row(result, "shaken", name, spec.paper_time_step);
    const auto [worst, stable] = worst_collision(result, name, spec.paper_time_step);
    md << "- **" << name << "** at " << number(spec.paper_time_step) << " s: ";
    if (!shaken) {
      md << "not among the listed steps.\n";
      continue;
    }
    if (!shaken->stable) {
      md << "unstable (" << shaken->note << ").\n";
      continue;
    }
    md << "shaken-scene cost " << number(shaken->cost_per_simulated_second, 3) << " s per simulated second; z_ave "
       << metric(*shaken, "z_ave_rms_error_short") << ", z_top " << metric(*shaken, "z_top_rms_error_short") << ", z_big "
       << metric(*shaken, "z_big_rms_error_short") << " mean radii RMS over the short horizon (full horizon: "
       << metric(*shaken, "z_ave_rms_error") << ", " << metric(*shaken, "z_top_rms_error") << ", "
       << metric(*shaken, "z_big_rms_error") << "); mean contacts off by "
       << number(100 * shaken->metrics.at("contacts_error"), 2) << " %, mean largest overlap by "
       << number(100 * shaken->metrics.at("max_overlap_error"), 2) << " %; worst collision restitution error "
       << number(100 * worst, 3) << " %" << (stable ? "" : " (some collision unresolved)") << ".\n";
  }

  // Tables.
  md << "\n## Binary collisions\n\n"
     << "Reference: RK4 on the 1-D normal law with " << spec.reference_steps_per_contact
     << " steps per elastic contact time, end of contact and separation found by bisection (converged to 1e-7). "
     << "Errors are relative; restitution at the first zero of the total normal force. Collision costs are "
     << "those of a two-particle run (`collide` advances one step at a time and inspects the pair after each): "
     << "they are per-step overhead and rank the steps, not the cost of a bed.\n\n"
     << "| collision | integrator | dt [s] | steps/contact | e | e error | t_c error | cost [s/s] | validator |\n"
     << "|---|---|---|---|---|---|---|---|---|\n";
  for (const Row& row : result.rows)
    if (row.kind == "collision")
      md << "| " << row.name << " | " << row.integrator << " | " << number(row.time_step) << " | "
         << number(row.metrics.at("steps_per_contact"), 3) << " | " << metric(row, "restitution", 5) << " | "
         << metric(row, "restitution_error") << " | " << metric(row, "contact_time_error") << " | "
         << number(row.cost_per_simulated_second, 3) << " | " << (row.validator_accepts ? "ok" : "refused")
         << " |\n";
  if (spec.elastic.enabled) {
    md << "\n## Elastic dense bed\n\n"
       << spec.elastic.grains << " grains in a cylinder of radius " << number(1e3 * spec.elastic.container_radius)
       << " mm, settled with the paper's damping, then γ_n = γ_s = 0 (grains and walls), friction off, every "
       << "grain given a random velocity (rms " << number(spec.elastic.speed) << " m/s), run for "
       << number(spec.elastic.run_time) << " s. Energy = kinetic + m g z + Σ (2/5) Y ξ^{5/2} (pairs and walls); "
       << "drift = (E(T) − E(0)) / (E_kin(0) · T); max error = max |E(t) − E(0)| / E_kin(0) over 1 ms samples.\n\n"
       << "| integrator | dt [s] | drift [1/s] | max error | cost [s/s] | validator |\n|---|---|---|---|---|---|\n";
    for (const Row& row : result.rows)
      if (row.kind == "elastic_box")
        md << "| " << row.integrator << " | " << number(row.time_step) << " | "
           << metric(row, "energy_drift_per_second") << " | " << metric(row, "max_energy_error") << " | "
           << number(row.cost_per_simulated_second, 3) << " | " << (row.validator_accepts ? "ok" : "refused")
           << " |\n";
  }
  if (spec.shaken.enabled) {
    md << "\n## Shaken paper scene\n\n"
       << spec.shaken.grains << " grains and the intruder, f = " << number(spec.scene.vibration.frequency)
       << " Hz, A = " << number(1e3 * spec.scene.vibration.amplitude) << " mm; settled once (Gear, dt = "
       << number(spec.shaken.settle_time_step) << " s), then every run shakes for " << number(spec.shaken.shake_time)
       << " s from the same settled positions and velocities with fresh integrator derivatives. Reference: Gear at dt = "
       << number(spec.shaken.reference_time_step) << " s. Heights in mean grain radii, RMS over 1 ms samples, over the "
       << "first " << number(spec.shaken.short_time) << " s (*short*, the integration error) and over the whole "
       << number(spec.shaken.shake_time) << " s (*full*); contacts = mean contacts per particle, overlap = mean of "
       << "the largest overlap/R, relative errors over the full horizon.\n\n"
       << "The bed is chaotic: the *chaos floor* row is the reference itself rerun with one grain moved by 1 nm. "
       << "Over the full horizon every step's error sits at or near that floor, so only the short horizon ranks "
       << "the time steps; the full-horizon numbers say how far any single run's trajectory can be trusted.\n\n"
       << "| integrator | dt [s] | z_ave short | z_big short | z_top short | z_ave full | z_big full | z_top full | "
          "contacts | overlap | cost [s/s] | validator |\n"
       << "|---|---|---|---|---|---|---|---|---|---|---|---|\n";
    for (const Row& row : result.rows)
      if (row.kind == "shaken" || row.kind == "shaken_floor")
        md << "| " << (row.kind == "shaken_floor" ? "chaos floor (" + row.integrator + ")" : row.integrator) << " | "
           << number(row.time_step) << " | " << metric(row, "z_ave_rms_error_short") << " | "
           << metric(row, "z_big_rms_error_short") << " | " << metric(row, "z_top_rms_error_short") << " | "
           << metric(row, "z_ave_rms_error") << " | " << metric(row, "z_big_rms_error") << " | "
           << metric(row, "z_top_rms_error") << " | " << metric(row, "contacts_error") << " | "
           << metric(row, "max_overlap_error") << " | " << number(row.cost_per_simulated_second, 3) << " | "
           << (row.validator_accepts ? "ok" : "refused") << " |\n";
    std::vector<const Row*> unstable;
    for (const Row& row : result.rows)
      if (!row.stable) unstable.push_back(&row);
    if (!unstable.empty()) {
      md << "\nUnstable runs, and why:\n\n";
      for (const Row* row : unstable)
        md << "- " << row->name << ", " << row->integrator << ", dt = " << number(row->time_step) << ": "
           << row->note << "\n";
    }
    md << "\n## Trade-offs (shaken scene, Gear, dt = " << number(spec.paper_time_step) << " s, "
       << number(spec.tradeoffs.shake_time) << " s of shaking)\n\n"
       << "On a shared 2-core machine under load, a second thread can cost far more than it gains: the step "
       << "has two parallel regions, and each waits for a thread whose core another process holds.\n\n"
       << "| threads | cost [s/s] | speed-up |\n|---|---|---|\n";
    for (const ThreadsRow& t : result.threads)
      md << "| " << t.threads << " | " << number(t.cost_per_simulated_second, 3) << " | " << number(t.speedup, 3)
         << " |\n";
    md << "\nThe skin changes only which non-touching pairs are listed, so the trajectory must not depend on it "
       << "(last column, rounding only).\n\n"
       << "| skin [m] | cost [s/s] | steps per neighbour build | max abs z_ave difference vs default skin [m] |\n"
       << "|---|---|---|---|\n";
    for (const SkinRow& s : result.skins)
      md << "| " << number(s.skin) << " | " << number(s.cost_per_simulated_second, 3) << " | "
         << number(s.steps_per_build, 4) << " | " << number(s.max_z_ave_difference, 3) << " |\n";
  }
  md << "\n![error against cost](accuracy.png)\n";
}

}  // namespace segsweep::accuracy
