#include "PeriodicImage.h"
#include "Settling.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <numeric>
#include <stdexcept>
#include <string>
#include <tuple>
#include <unordered_map>
#include <array>

#include "Observables.h"
#include "Random.h"
#include "Simulation.h"

namespace segsweep {

namespace {

// Loose enough that random sequential insertion finds room quickly.
constexpr double insertion_volume_fraction = 0.25;
constexpr int attempts_per_grain = 2000;

struct CrossSection {
  ContainerKind kind;
  double size;  // cylinder radius or box side

  // A uniform point where a sphere of `radius` fits inside the walls.
  std::pair<double, double> sample(Random& random, double radius) const {
    if (kind == ContainerKind::periodic_box)
      return {random.uniform(-size / 2, size / 2), random.uniform(-size / 2, size / 2)};
    const double reach = size - radius;
    while (true) {
      const double x = random.uniform(-reach, reach), y = random.uniform(-reach, reach);
      if (x * x + y * y <= reach * reach) return {x, y};
    }
  }
  double area() const {
    return kind == ContainerKind::periodic_box ? size * size : std::numbers::pi * size * size;
  }
};

class OverlapGrid {
 public:
  OverlapGrid(double cell, double periodic_side) : cell_(cell), side_(periodic_side) {}

  bool fits(const Particles& p, double x, double y, double z, double radius) const {
    const long ix = index(x), iy = index(y), iz = index(z);
    for (long dz = -1; dz <= 1; ++dz)
      for (long dy = -1; dy <= 1; ++dy)
        for (long dx = -1; dx <= 1; ++dx) {
          const auto found = cells_.find(key(wrap(ix + dx), wrap(iy + dy), iz + dz));
          if (found == cells_.end()) continue;
          for (int j : found->second) {
            const double ddx = image(x - p.position.x[j]), ddy = image(y - p.position.y[j]);
            const double ddz = z - p.position.z[j];
            const double reach = radius + p.radius[j];
            if (ddx * ddx + ddy * ddy + ddz * ddz < reach * reach) return false;
          }
        }
    return true;
  }
  void add(int i, double x, double y, double z) {
    cells_[key(wrap(index(x)), wrap(index(y)), index(z))].push_back(i);
  }

 private:
  long index(double c) const { return long(std::floor(c / cell_)); }
  long wrap(long k) const {
    if (side_ <= 0) return k;
    const long n = long(std::floor(side_ / cell_));
    const long shifted = k + n / 2;
    return ((shifted % n) + n) % n;
  }
  double image(double d) const { return side_ > 0 ? minimum_image(d, side_) : d; }
  static long key(long x, long y, long z) { return (z * 4096 + y) * 4096 + x; }

  double cell_, side_;
  std::unordered_map<long, std::vector<int>> cells_;
};

void place_grains(const Scene& scene, const CrossSection& section, double floor_gap, Particles& p) {
  const Bed& bed = scene.bed;
  Random random(bed.seed);
  const double a = bed.radius_min, b = bed.radius_max;
  const double mean_cube = a == b ? a * a * a : (b * b * b * b - a * a * a * a) / (4 * (b - a));
  const double grain_volume = 4.0 / 3.0 * std::numbers::pi * mean_cube;
  double height = bed.grain_count * grain_volume / (insertion_volume_fraction * section.area());
  const double periodic = scene.container.kind == ContainerKind::periodic_box ? section.size : 0.0;
  // The periodic overlap grid needs whole cells across the side.
  const double cell = periodic > 0 ? periodic / std::floor(periodic / (2 * b)) : 2 * b;
  OverlapGrid grid(cell, periodic);
  for (int i = 0; i < bed.grain_count; ++i) {
    const double radius = random.uniform(a, b);
    for (int attempt = 0;; ++attempt) {
      if (attempt == attempts_per_grain) height *= 1.1, attempt = 0;
      const auto [x, y] = section.sample(random, radius);
      const double z = floor_gap + b + random.uniform() * height;
      if (grid.fits(p, x, y, z, radius)) {
        p.add(radius, bed.density, x, y, z);
        grid.add(i, x, y, z);
        break;
      }
    }
  }
}

// Neighbours in space become neighbours in memory: the force loop then reads
// its partners from nearby cache lines, whatever the bed's size. Grains are
// put in order of layer, row and x; every array of the state moves with them.
void sort_by_layer(Particles& p, double cell) {
  const std::size_t n = p.grain_count;
  std::vector<std::size_t> order(n);
  std::iota(order.begin(), order.end(), 0);
  auto key = [&](std::size_t i) {
    return std::tuple(long(std::floor(p.position.z[i] / cell)), long(std::floor(p.position.y[i] / cell)),
                      p.position.x[i]);
  };
  std::sort(order.begin(), order.end(), [&](std::size_t l, std::size_t r) { return key(l) < key(r); });
  AlignedArray<double> moved(n);
  for (const auto& named : p.arrays()) {
    AlignedArray<double>& a = *named.second;
    for (std::size_t k = 0; k < n; ++k) moved[k] = a[order[k]];
    std::copy(moved.begin(), moved.end(), a.begin());
  }
}

}  // namespace

Particles insert_bed(const Scene& scene) {
  const Container& c = scene.container;
  const CrossSection section{c.kind, c.kind == ContainerKind::periodic_box ? c.side : c.radius};
  Particles p;
  double row = 0;
  for (const Intruder& big : scene.bed.intruders) row += 2.1 * big.radius;
  double floor_gap = 0;
  double x = -row / 2;
  std::vector<std::array<double, 3>> intruders;
  for (const Intruder& big : scene.bed.intruders) {
    intruders.push_back({x + 1.05 * big.radius, 0.0, big.radius});
    x += 2.1 * big.radius;
    floor_gap = std::max(floor_gap, 2 * big.radius);
  }
  const double half_width = c.kind == ContainerKind::periodic_box ? c.side / 2 : c.radius;
  if (row / 2 > half_width)
    throw std::invalid_argument("the intruders, side by side on the floor, need " +
                                std::to_string(row) + " m; the container is " +
                                std::to_string(2 * half_width) + " m wide");
  place_grains(scene, section, floor_gap, p);
  p.grain_count = p.size();
  sort_by_layer(p, 2 * scene.bed.radius_max);
  for (std::size_t k = 0; k < intruders.size(); ++k)
    p.add(scene.bed.intruders[k].radius, scene.bed.intruders[k].density, intruders[k][0],
          intruders[k][1], intruders[k][2]);
  return p;
}

SettledBed settle(const Scene& scene) {
  Scene still = scene;
  still.switches.vibration = false;
  Particles bed = insert_bed(scene);
  const double top = bed.size() ? *std::max_element(bed.position.z.begin(), bed.position.z.end()) : 0;
  const double fall_time = scene.gravity > 0 ? std::sqrt(2 * top / scene.gravity) : 0.0;
  Simulation sim(still, std::move(bed));
  const auto chunk = std::max<std::int64_t>(1, std::llround(1e-3 / scene.time_step));
  const double grains = double(std::max<std::size_t>(1, sim.particles().grain_count));
  SettledBed result;
  while (sim.time() < scene.bed.settle_time) {
    sim.advance(chunk);
    result.kinetic_energy_per_grain = kinetic_energy(sim.particles()) / grains;
    if (sim.time() >= fall_time && result.kinetic_energy_per_grain < scene.bed.settle_kinetic_energy) {
      result.quiet = true;
      break;
    }
  }
  result.time = sim.time();
  result.particles = sim.particles();
  // Settling moves grains out of the layers they were poured in.
  sort_by_layer(result.particles, 2 * scene.bed.radius_max);
  return result;
}

}  // namespace segsweep
