// DESIGN §3: a job's trajectory is bitwise identical for any OpenMP thread
// count, and a job resumed from its state ends bitwise identical to one never
// interrupted.

#include <gtest/gtest.h>
#include <omp.h>

#include <algorithm>
#include <bit>
#include <cstdint>
#include <cmath>
#include <map>
#include <set>
#include <string>
#include <vector>

#if defined(__SSE2__)
#include <xmmintrin.h>
#endif

#include "FlushDenormals.h"
#include "Lanes.h"
#include "NeighborList.h"
#include "Observables.h"
#include "PeriodicImage.h"
#include "Random.h"
#include "Settling.h"
#include "Simulation.h"
#include "TestSupport.h"

namespace segsweep {
namespace {

using test::first_difference;

struct Case {
  const char* name;
  ContainerKind container;
  IntegratorKind integrator;
};

// The beds every test here shakes; landed_bed() lands each once, by name.
constexpr Case cylinder_gear{"cylinder_gear", ContainerKind::cylinder, IntegratorKind::gear};
constexpr Case periodic_verlet{"periodic_verlet", ContainerKind::periodic_box, IntegratorKind::verlet};

// A shaken bed of `grains` grains with the 2.5 mm intruder, in a container
// whose cross-section is scaled to the grain count (1000 grains in the
// paper's).
Scene shaken_scene(const Case& c, int grains = 250) {
  Scene scene;
  scene.container.kind = c.container;
  scene.container.radius = 0.01 * std::sqrt(grains / 1000.0);
  scene.container.side = 0.0177 * std::sqrt(grains / 1000.0);
  scene.bed.grain_count = grains;
  scene.bed.settle_time = 0.08;  // the bed has landed; it need not be quiet
  scene.integrator = c.integrator;
  scene.vibration = {2e-3, 40};  // Γ ≈ 12.9: grains fly and collide
  return scene;
}

class Determinism : public ::testing::TestWithParam<Case> {
 protected:
  static constexpr std::int64_t steps = 2000;
  void TearDown() override { omp_set_num_threads(2); }
  // The run never interrupted, from the landed bed, on one thread.
  static Simulation uninterrupted(const Scene& scene, const Particles& bed) {
    omp_set_num_threads(1);
    Simulation whole(scene, bed);
    whole.advance(steps);
    return whole;
  }
};

const Particles& landed_bed(const Case& c) {
  static std::map<std::string, Particles> beds;
  auto found = beds.find(c.name);
  if (found == beds.end()) {
    const int threads = omp_get_max_threads();
    omp_set_num_threads(1);  // the landed bed is only the starting point
    found = beds.emplace(c.name, settle(shaken_scene(c)).particles).first;
    omp_set_num_threads(threads);
  }
  return found->second;
}

// Each listed pair once, whichever way the lists were built.
std::set<std::pair<int, int>> half_list_pairs(const NeighborList& list) {
  std::set<std::pair<int, int>> pairs;
  for (std::size_t i = 0; i + 1 < list.offsets().size(); ++i)
    for (int e = list.offsets()[i]; e < list.offsets()[i + 1]; ++e)
      EXPECT_TRUE(pairs.insert(std::minmax(int(i), list.partners()[e])).second) << i << " " << list.partners()[e];
  return pairs;
}

// Three threads give a domain with ghosts on both sides, and more threads
// than cores: the barrier must then yield its core. The domains are slabs
// (DomainPartition) whose members interleave in the bed's index, numbered by
// layer as the bed settled, so particles next to a slab's faces sum their
// contacts by list entry. The slabs are cut anew, in the domains, every
// eighth build and as the threads' measured speeds change (BlockBalance), so
// the bits are also shown not to depend on the cut. Between cuts the
// domains build their lists themselves: the skins, reference positions and
// lists they end with are those of one thread's builds on the whole bed.
TEST_P(Determinism, SameBitsForOneTwoAndThreeThreads) {
  const Scene scene = shaken_scene(GetParam());
  const Particles& bed = landed_bed(GetParam());
  omp_set_num_threads(1);
  Simulation one(scene, bed);
  one.advance(steps);
  // The run was not trivial: the lists were rebuilt and the bed moved.
  EXPECT_GT(one.neighbors().builds(), 2);
  EXPECT_NE(one.particles().position.z, bed.position.z);
  for (int threads : {2, 3}) {
    omp_set_num_threads(threads);
    ASSERT_EQ(omp_get_max_threads(), threads);
    Simulation many(scene, bed);
    many.advance(steps);
    EXPECT_EQ(first_difference(one.particles(), many.particles()), "") << threads << " threads";
    EXPECT_TRUE(one.particles() == many.particles()) << threads << " threads";
    EXPECT_EQ(one.neighbors().builds(), many.neighbors().builds()) << threads << " threads";
    EXPECT_TRUE(one.neighbors().skins() == many.neighbors().skins()) << threads << " threads";
    EXPECT_TRUE(one.neighbors().reference() == many.neighbors().reference()) << threads << " threads";
    EXPECT_TRUE(one.neighbors().neighbor_offsets() == many.neighbors().neighbor_offsets()) << threads << " threads";
    EXPECT_TRUE(one.neighbors().neighbors() == many.neighbors().neighbors()) << threads << " threads";
    EXPECT_TRUE(half_list_pairs(one.neighbors()) == half_list_pairs(many.neighbors())) << threads << " threads";
  }
}

// A job advances from one sample to the next, and a team of threads goes on
// in the domains it ended with (Simulation::run): the first step of each
// advance is predicted there. Advances of one step and of a few, across
// rebuilds in the domains and, past the 64th build, on the whole bed, and a
// change of team halfway, give at every sample the bits, the displacements'
// centre and the lists of one thread advanced alike (itself the same as
// one advance: ResumedEveryFewStepsKeepsTheRebuildSchedule).
TEST_P(Determinism, SameBitsAdvancedInPieces) {
  const Scene scene = shaken_scene(GetParam());
  const Particles& bed = landed_bed(GetParam());
  constexpr std::int64_t run = 3 * steps;
  omp_set_num_threads(1);
  Simulation whole(scene, bed);
  whole.advance(run);
  for (int threads : {2, 3}) {
    omp_set_num_threads(1);
    Simulation one(scene, bed);
    Simulation pieces(scene, bed);
    for (std::int64_t k = 0; pieces.step() < run; ++k) {
      const std::int64_t piece = std::min<std::int64_t>(k % 3 == 0 ? 1 : 1 + k % 29, run - pieces.step());
      omp_set_num_threads(1);
      one.advance(piece);
      omp_set_num_threads(pieces.step() < run / 2 ? threads : 5 - threads);  // 2 and 3 swap halfway
      pieces.advance(piece);
      ASSERT_EQ(first_difference(one.particles(), pieces.particles()), "") << threads << " threads first, step "
                                                                         << pieces.step();
      ASSERT_EQ(one.state().neighbor_centre, pieces.state().neighbor_centre) << "step " << pieces.step();
    }
    EXPECT_EQ(first_difference(whole.particles(), one.particles()), "");
    EXPECT_GT(one.neighbors().builds(), 64);
    EXPECT_EQ(one.neighbors().builds(), pieces.neighbors().builds()) << threads << " threads first";
    EXPECT_TRUE(one.neighbors().skins() == pieces.neighbors().skins()) << threads << " threads first";
    EXPECT_TRUE(one.neighbors().reference() == pieces.neighbors().reference()) << threads << " threads first";
    EXPECT_TRUE(one.neighbors().neighbors() == pieces.neighbors().neighbors()) << threads << " threads first";
  }
}

// A job samples between advances. After a team's advance the lists are the
// domains' until something reads the whole bed's (Simulation::neighbors());
// the sample's largest overlap visits the domains' instead: every listed
// pair once, the pairs of one thread's lists at that step, and the same
// largest overlap to the bit. An advance that cuts the bed anew at its start
// (as the threads' measured speeds ask, so not at every run) assembles the
// lists first; a first version assembled them from reference positions
// that run() had zeroed by then (Vec3Array::resize did), and the next builds
// fell at other steps. So does a new team, here of three threads and
// then of two again, which drops a domain.
TEST_P(Determinism, SamplesVisitTheDomainsListedPairsOnce) {
  const Scene scene = shaken_scene(GetParam());
  const Particles& bed = landed_bed(GetParam());
  omp_set_num_threads(1);
  Simulation one(scene, bed);
  omp_set_num_threads(2);
  Simulation team(scene, bed);
  for (int sample = 0; sample < 40; ++sample) {
    omp_set_num_threads(1);
    one.advance(steps / 40);
    omp_set_num_threads(sample / 13 == 1 ? 3 : 2);
    team.advance(steps / 40);
    ASSERT_EQ(first_difference(one.particles(), team.particles()), "") << "step " << team.step();
    std::vector<std::pair<int, int>> visited;
    team.for_each_listed_pair([&](int i, int j) { visited.push_back(std::minmax(i, j)); });
    std::sort(visited.begin(), visited.end());
    ASSERT_EQ(std::adjacent_find(visited.begin(), visited.end()), visited.end()) << "step " << team.step();
    const std::set<std::pair<int, int>> pairs(visited.begin(), visited.end());
    const auto expected = half_list_pairs(one.neighbors());
    ASSERT_TRUE(pairs == expected) << "step " << team.step();
    ASSERT_EQ(std::bit_cast<std::uint64_t>(observe(one).max_overlap),
              std::bit_cast<std::uint64_t>(observe(team).max_overlap))
        << "step " << team.step();
  }
  EXPECT_GT(team.neighbors().builds(), 2);
  EXPECT_TRUE(one.neighbors().neighbors() == team.neighbors().neighbors());
}

// Fewer grains than threads leaves some threads an empty block, and one
// thread's block may hold every grain while the others still start.
TEST(FewGrains, SameBitsWhenThreadsOutnumberGrains) {
  Scene scene;
  scene.bed.intruders.clear();
  for (int grains : {1, 2}) {
    Particles p;
    for (int k = 0; k < grains; ++k) p.add(7.5e-4, 2000, 1.2e-3 * k, 0, 1e-3 + 1.6e-3 * k);
    p.grain_count = p.size();
    p.velocity.x[0] = 0.2;
    omp_set_num_threads(1);
    Simulation one(scene, p);
    one.advance(3000);  // 15 ms: the grains fall, meet the floor and each other
    EXPECT_NE(one.particles().position.x, p.position.x);
    for (int threads : {2, 3}) {
      omp_set_num_threads(threads);
      Simulation many(scene, p);
      many.advance(3000);
      EXPECT_EQ(first_difference(one.particles(), many.particles()), "") << grains << " grains, " << threads
                                                                          << " threads";
    }
  }
  omp_set_num_threads(2);
}

// A 5 mm intruder straddles the cut between two domains, hit on each side of
// it, along each axis, by a grain 5.85 mm from its centre: far beyond a
// grain's reach of the cut, so the halo must reach as far as the intruder.
// Two grains flying apart make the lists rebuild every few dozen steps, in
// the domains.
TEST(LargeIntruder, SameBitsWhenItStraddlesTheCut) {
  Scene scene;
  scene.container.kind = ContainerKind::open;
  scene.switches.gravity = false;
  scene.switches.vibration = false;
  const double radius = 7.5e-4, intruder = 5e-3, start = intruder + radius + 1e-4;
  Particles p;
  for (int axis = 0; axis < 3; ++axis)
    for (const double side : {-1.0, 1.0}) {
      double at[3] = {0, 0, 0.1};
      at[axis] += side * start;
      p.add(radius, 2000, at[0], at[1], at[2]);
      // Towards the intruder, faster from below: it is pushed up every axis.
      AlignedArray<double>& velocity = axis == 0 ? p.velocity.x : axis == 1 ? p.velocity.y : p.velocity.z;
      velocity.back() = side > 0 ? -0.1 : 0.2;
    }
  for (const double side : {-1.0, 1.0}) {
    p.add(radius, 2000, 0.02, 0.02, 0.1 + side * 0.02);
    p.velocity.z.back() = side;
  }
  p.grain_count = p.size();
  p.add(intruder, 2000, 0, 0, 0.1);
  omp_set_num_threads(1);
  Simulation one(scene, p);
  one.advance(600);  // 3 ms: every grain meets the intruder and leaves it
  EXPECT_GT(one.neighbors().builds(), 10);
  for (const auto* v : {&one.particles().velocity.x, &one.particles().velocity.y, &one.particles().velocity.z})
    EXPECT_GT(v->back(), 0);
  omp_set_num_threads(2);
  Simulation two(scene, p);
  two.advance(600);
  EXPECT_EQ(first_difference(one.particles(), two.particles()), "");
}

// A bed of two and a half tiles (Simulation::correction_tile): one thread
// sums and corrects it in three tiles, with the hand-written lanes or
// without, two and three threads, whose domains publish, their shares at
// once; the displacement of every tile decides the rebuilds, and the
// trajectory and the rebuild schedule are the same.
TEST(LargeBed, SameBitsCorrectedInTilesOrAtOnce) {
  Case c{"cylinder, Gear, large", ContainerKind::cylinder, IntegratorKind::gear};
  Scene scene = shaken_scene(c, 5 * Simulation::correction_tile / 2);
  scene.bed.settle_time = 0.05;
  omp_set_num_threads(1);
  const Particles bed = settle(scene).particles;
  constexpr std::int64_t steps = 1000;
  Simulation one(scene, bed);
  one.advance(steps);
  ASSERT_GT(int(one.particles().size()), 2 * Simulation::correction_tile);
  EXPECT_GT(one.neighbors().builds(), 2);
  for (int threads : {2, 3}) {
    omp_set_num_threads(threads);
    Simulation many(scene, bed);
    many.advance(steps);
    EXPECT_EQ(first_difference(one.particles(), many.particles()), "") << threads << " threads";
    EXPECT_EQ(one.neighbors().builds(), many.neighbors().builds()) << threads << " threads";
    EXPECT_TRUE(one.neighbors().reference() == many.neighbors().reference()) << threads << " threads";
  }
  if (lanes::use(true)) {  // a CPU with them: the scalar compactions in tiles
    lanes::use(false);
    omp_set_num_threads(1);
    Simulation scalar(scene, bed);
    scalar.advance(steps);
    EXPECT_EQ(first_difference(one.particles(), scalar.particles()), "") << "without lanes";
    lanes::use(true);
  }
  omp_set_num_threads(2);
}

// Run on one thread: the bits do not depend on the thread count (above), and a
// second thread's barriers are expensive on a shared machine.
TEST_P(Determinism, ResumedRunEndsBitwiseEqual) {
  const Scene scene = shaken_scene(GetParam());
  const Particles& bed = landed_bed(GetParam());
  const Simulation whole = uninterrupted(scene, bed);

  Simulation first(scene, bed);
  first.advance(steps / 2 + 37);  // an odd split, likely between two rebuilds
  const long builds_before = first.neighbors().builds();
  const SimulationState saved = first.state();
  Simulation resumed(scene, saved);
  EXPECT_EQ(resumed.step(), first.step());
  resumed.advance(steps - (steps / 2 + 37));
  EXPECT_EQ(resumed.step(), whole.step());
  EXPECT_EQ(first_difference(whole.particles(), resumed.particles()), "");
  EXPECT_TRUE(whole.particles() == resumed.particles());
  EXPECT_GT(resumed.neighbors().builds(), 2);  // the second half rebuilt its lists
  EXPECT_GT(builds_before, 1);
}

// Killed and resumed every few steps, a run keeps its rebuild schedule (which
// decides, in a periodic box, when positions are wrapped) and its bits.
TEST_P(Determinism, ResumedEveryFewStepsKeepsTheRebuildSchedule) {
  const Scene scene = shaken_scene(GetParam());
  const Particles& bed = landed_bed(GetParam());
  const Simulation whole = uninterrupted(scene, bed);

  SimulationState state = Simulation(scene, bed).state();
  long rebuilds = 0;  // a restored simulation builds its lists once from the saved reference
  while (state.step < steps) {
    Simulation part(scene, state);
    part.advance(std::min<std::int64_t>(7, steps - state.step));
    rebuilds += part.neighbors().builds() - 1;
    state = part.state();
  }
  EXPECT_EQ(rebuilds, whole.neighbors().builds() - 1);
  EXPECT_EQ(first_difference(whole.particles(), state.particles), "");
}

// The hand-written SIMD lanes (Lanes.h: the neighbour scan, the sum pass's
// compactions) do what the scalar loops do: without them, on one thread and
// on two (lists built in the domains), the bits and lists are those of one
// thread with them.
TEST_P(Determinism, SameBitsWithAndWithoutHandWrittenLanes) {
  if (!lanes::use(true)) GTEST_SKIP() << "this CPU has no AVX-512: only the scalar loops run";
  const Scene scene = shaken_scene(GetParam());
  const Particles& bed = landed_bed(GetParam());
  const Simulation with = uninterrupted(scene, bed);
  EXPECT_GT(with.neighbors().builds(), 2);
  lanes::use(false);
  for (int threads : {1, 2}) {
    omp_set_num_threads(threads);
    Simulation without(scene, bed);
    without.advance(steps);
    EXPECT_EQ(first_difference(with.particles(), without.particles()), "") << threads << " threads";
    EXPECT_TRUE(with.neighbors().neighbors() == without.neighbors().neighbors()) << threads << " threads";
  }
  lanes::use(true);
}

#if defined(__SSE2__)
// In free flight Gear's higher derivatives decay through the subnormal
// range, and the engine flushes them on every thread it computes on
// (FlushDenormals.h): the bits do not depend on the mode the calling thread
// runs in, and that mode comes back.
TEST(SubnormalMode, SameBitsWhicheverModeTheCallerRuns) {
  const Scene scene = shaken_scene(cylinder_gear);
  const Particles& bed = landed_bed(cylinder_gear);
  const unsigned caller = _mm_getcsr();
  const unsigned flush = FlushDenormals::flush_to_zero | FlushDenormals::denormals_are_zero;
  auto run = [&](unsigned mode, int threads) {
    omp_set_num_threads(threads);
    _mm_setcsr(mode);
    Simulation simulation(scene, bed);
    simulation.advance(6000);
    EXPECT_EQ(_mm_getcsr(), mode) << threads << " threads";
    _mm_setcsr(caller);
    return simulation.particles();
  };
  const Particles plain = run(caller & ~flush, 1);
  long subnormal = 0;
  for (const auto& [name, values] : plain.arrays())
    for (double v : *values) subnormal += std::fpclassify(v) == FP_SUBNORMAL;
  EXPECT_EQ(subnormal, 0);
  for (int threads : {1, 2}) {
    const Particles flushed = run(caller | flush, threads);
    EXPECT_EQ(first_difference(plain, flushed), "") << threads << " threads";
  }
  omp_set_num_threads(2);
}
#endif

INSTANTIATE_TEST_SUITE_P(Beds, Determinism,
                         ::testing::Values(cylinder_gear, periodic_verlet),
                         [](const auto& info) { return std::string(info.param.name); });

// The neighbour lists are bookkeeping: a grain's force sums its contacts in
// ascending index whatever was listed, so the skin and the rebuild schedule
// change the cost, never the trajectory.
class NeighborLists : public ::testing::Test {
 protected:
  void SetUp() override { omp_set_num_threads(1); }
  void TearDown() override { omp_set_num_threads(2); }
};

TEST_F(NeighborLists, TrajectoryDoesNotDependOnTheSkin) {
  const Case& c = cylinder_gear;
  const Scene narrow = shaken_scene(c);
  Scene wide = narrow;
  wide.skin = 2.4 * narrow.skin;
  const Particles& bed = landed_bed(c);
  Simulation a(narrow, bed), b(wide, bed);
  a.advance(2000), b.advance(2000);
  EXPECT_EQ(first_difference(a.particles(), b.particles()), "");
  EXPECT_GT(a.neighbors().builds(), b.neighbors().builds() + 2);  // the schedules did differ
}

// Every pair closer than R_i + R_j + (s_i + s_j)/2 is listed once, across
// periodic sides too, and each particle's neighbours come in ascending index:
// the force loop can miss no contact, and sums in a fixed order. Brute force
// on grains scattered through boxes three and five cells across (where the
// rows of cells a grain scans wrap), with an intruder reaching across the
// box; every skin the base one, or each grain's anywhere in the room its cell
// leaves it (NeighborList::skins_for); candidates tested one at a time, and
// eight at a time in SIMD lanes where the CPU has them.
void expect_every_pair_listed(double cells_across, bool periodic, bool varied) {
  const double skin = 2.5e-4, radius_max = 1e-3;
  const double side = cells_across * (2 * radius_max + skin);
  Random random(17);
  Particles p;
  for (int k = 0; k < int(45 * cells_across * cells_across); ++k)  // the same density in each box
    p.add(random.uniform(0.5e-3, radius_max), 2500, random.uniform(-side / 2, side / 2),
          random.uniform(-side / 2, side / 2), random.uniform(0, 0.027));
  p.grain_count = p.size();
  p.add(2.5e-3, 2500, 0, 0, side);
  p.radius[0] = radius_max;  // the largest grain the room is measured from
  NeighborList list(skin, periodic ? side : 0.0);
  AlignedArray<double> skins = list.base_skins(p.size());
  if (varied)  // a third of the grains take all their room (a box three cells across must still hold three)
    for (std::size_t i = 0; i < p.grain_count; ++i)
      skins[i] += (i % 3 ? random.uniform() : 1.0) * 2 * (radius_max - p.radius[i]);
  list.build(p, p.position, skins);

  const int n = int(p.size());
  std::vector<std::vector<int>> expected(n);
  for (int i = 0; i < n; ++i)
    for (int j = i + 1; j < n; ++j) {
      double dx = p.position.x[i] - p.position.x[j], dy = p.position.y[i] - p.position.y[j];
      if (periodic) dx = minimum_image(dx, side), dy = minimum_image(dy, side);
      const double dz = p.position.z[i] - p.position.z[j];
      const double reach = (p.radius[i] + 0.5 * skins[i]) + (p.radius[j] + 0.5 * skins[j]);
      if (dx * dx + dy * dy + dz * dz < reach * reach) expected[i].push_back(j), expected[j].push_back(i);
    }
  for (auto& neighbours : expected) std::sort(neighbours.begin(), neighbours.end());

  std::set<std::pair<int, int>> listed;
  for (int i = 0; i < n; ++i)
    for (int e = list.offsets()[i]; e < list.offsets()[i + 1]; ++e)
      EXPECT_TRUE(listed.insert(std::minmax(i, list.partners()[e])).second) << i << " " << list.partners()[e];
  std::size_t expected_pairs = 0;
  for (int i = 0; i < n; ++i) {
    const std::vector<int> full(list.neighbors().begin() + list.neighbor_offsets()[i],
                                list.neighbors().begin() + list.neighbor_offsets()[i + 1]);
    EXPECT_EQ(full, expected[i]) << "particle " << i;
    expected_pairs += expected[i].size();
  }
  EXPECT_EQ(2 * listed.size(), expected_pairs);
  EXPECT_GT(expected_pairs, std::size_t(4 * n));  // a dense enough scatter to test anything
}

TEST_F(NeighborLists, ListEveryPairWithinReachOnceInAscendingOrder) {
  for (const bool in_lanes : {false, true}) {
    if (lanes::use(in_lanes) != in_lanes) continue;  // a CPU without them
    for (const double cells_across : {3.0, 5.0})
      for (const bool periodic : {true, false})
        for (const bool varied : {false, true}) {
          SCOPED_TRACE(std::to_string(cells_across) + " cells across, periodic " + std::to_string(periodic) +
                       ", varied skins " + std::to_string(varied) + ", lanes " + std::to_string(in_lanes));
          expect_every_pair_listed(cells_across, periodic, varied);
        }
  }
  lanes::use(true);
}

// No gravity, no walls, no shaking: grains in free flight.
Scene free_flight() {
  Scene scene;
  scene.container.kind = ContainerKind::open;
  scene.switches.gravity = false;
  scene.switches.vibration = false;
  scene.bed.intruders.clear();
  return scene;
}

// 64 grains of 1 mm radius at rest, 2.5 mm apart, 0.1 m up.
Particles cube_of_grains() {
  Particles cube;
  for (int ix = 0; ix < 4; ++ix)
    for (int iy = 0; iy < 4; ++iy)
      for (int iz = 0; iz < 4; ++iz) cube.add(1e-3, 2000, 2.5e-3 * ix, 2.5e-3 * iy, 0.1 + 2.5e-3 * iz);
  cube.grain_count = cube.size();
  return cube;
}

// A small grain flying past a bed takes, among the fastest tenth, the
// widest skin its cell allows, s + 2 (R_max − R) = 5 s: it crosses 20 base
// skins in seven builds, where the base skin would take forty. The bed at
// rest or flying as one body alike: the lists' common displacement is the
// bed's, which the grain's wide range does not pull its way (the middle of
// the displacements' bounding box did: the flying bed then took 21 builds).
TEST_F(NeighborLists, FastGrainTakesAWiderSkin) {
  const Scene scene = free_flight();
  const std::int64_t steps = std::llround(20 * scene.skin / scene.time_step);
  const double room = scene.skin + 2 * (1e-3 - 0.5e-3);
  for (const std::array<double, 3> bed_velocity : {std::array<double, 3>{0, 0, 0}, {0.6, -0.3, 1.5}}) {
    SCOPED_TRACE("bed velocity " + std::to_string(bed_velocity[0]) + ", " + std::to_string(bed_velocity[1]) +
                 ", " + std::to_string(bed_velocity[2]));
    Particles bed = cube_of_grains();
    bed.add(0.5e-3, 2000, -5e-3, 0, 0.1);
    bed.grain_count = bed.size();
    for (std::size_t i = 0; i < bed.size(); ++i)
      bed.velocity.x[i] = bed_velocity[0], bed.velocity.y[i] = bed_velocity[1], bed.velocity.z[i] = bed_velocity[2];
    bed.velocity.x.back() -= 1.0;  // away from the bed

    Simulation flight(scene, bed);
    EXPECT_EQ(flight.neighbors().skins().back(), room);
    flight.advance(steps);
    const double crossed = (bed.position.x.back() - flight.particles().position.x.back()) -
                           (bed.position.x[0] - flight.particles().position.x[0]);
    EXPECT_LT(crossed, 20.01 * scene.skin);
    EXPECT_GT(crossed, 19.99 * scene.skin);
    EXPECT_LE(flight.neighbors().builds(), 1 + 20 * scene.skin / (room / 2) + 1);
  }
}

// A cube of grains in free flight, 2.5 mm apart, crossing 40 skins: moving as
// one body it keeps its first lists; with one grain sent towards its
// neighbour it must rebuild before they can meet.
TEST_F(NeighborLists, BodyMovingAsOneKeepsItsLists) {
  const Scene scene = free_flight();
  Particles cube = cube_of_grains();
  for (std::size_t i = 0; i < cube.size(); ++i)
    cube.velocity.x[i] = 0.6, cube.velocity.y[i] = -0.3, cube.velocity.z[i] = 1.5;
  const std::int64_t steps = std::int64_t(41 * scene.skin / (1.5 * scene.time_step));

  Simulation together(scene, cube);
  together.advance(steps);
  EXPECT_GT(together.particles().position.z[0] - cube.position.z[0], 40 * scene.skin);
  EXPECT_EQ(together.neighbors().builds(), 1);

  cube.velocity.x[0] += 0.05;  // towards the grain at x = 2.5 mm
  Simulation apart(scene, cube);
  apart.advance(steps);
  EXPECT_GT(apart.neighbors().builds(), 1);
}

}  // namespace
}  // namespace segsweep
