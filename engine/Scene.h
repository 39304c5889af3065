#pragma once
// What a simulation is: physics, container, bed and numerics, all in SI units.
// Defaults are the paper's scene (Gallas, Herrmann, Poeschel, Sokolowski 1996);
// see DESIGN.md for the readings of values the paper leaves ambiguous.

#include <cstdint>
#include <vector>

namespace segsweep {

// One contact material. The wall material belongs to the smeared wall grains.
struct Material {
  double modulus = 1e7;    // the paper's "Young modulus" 𝒴 [Pa]; Y = 𝒴·sqrt(R_eff)
  double gamma_n = 2500;   // normal damping [1/s], multiplies the reduced mass
  double gamma_s = 1000;   // shear damping [1/s], multiplies the reduced mass
  double friction = 0.2;   // Coulomb coefficient μ
};

enum class ContainerKind { cylinder, periodic_box, open };

struct Container {
  ContainerKind kind = ContainerKind::cylinder;
  double radius = 0.01;       // cylinder inner radius [m]
  double side = 0.0177;       // periodic box side in x and y [m], same area as the cylinder
  double wall_radius = 1e-3;  // radius R_w of the smeared wall grains [m]
};

// z_bottom(t) = amplitude · sin(2π · frequency · t)
struct Vibration {
  double amplitude = 2e-3;
  double frequency = 30;
};

struct Intruder {
  double radius = 2.5e-3;
  double density = 2000;
};

// The granular bed before settling: small grains, intruders and how to settle them.
struct Bed {
  int grain_count = 1000;
  double radius_min = 5e-4;
  double radius_max = 1e-3;
  double density = 2000;
  std::vector<Intruder> intruders = std::vector<Intruder>(1);  // one, of the paper's size
  std::uint64_t seed = 1;
  double settle_time = 0.5;                // upper bound on settling [s]
  double settle_kinetic_energy = 1e-11;    // settled when kinetic energy per grain is below [J]

  // Radii are uniform in [radius_min, radius_max]; heights in layers are height / this.
  double mean_small_radius() const { return 0.5 * (radius_min + radius_max); }
};

enum class IntegratorKind { gear, verlet };

// Which corrector coefficient c0 Gear's 5-value scheme uses on the position.
// Allen & Tildesley's 19/120 assumes position-only forces; 19/90 is Gear's value
// for forces that depend on velocity too.
enum class GearPositionCorrector { position_forces, velocity_forces };

// Effects a scene names. Container effects (lateral wall, periodic sides) follow
// from the container kind and the intruder effect from the particles; these are the
// switches that have no other home. Each selects a compile-time instantiation.
struct Switches {
  bool gravity = true;
  bool vibration = true;
  bool rotation = true;
  bool grain_friction = true;  // shear force at grain-grain contacts
  bool wall_friction = true;   // shear force at the lateral wall (the floor always has it)
};

struct Scene {
  Material grain;
  Material wall{4e7, 1e4, 4e3, 0.2};
  Container container;
  Vibration vibration;
  Bed bed;
  Switches switches;
  double gravity = 10;                  // along −z [m/s²]
  bool clamp_attractive_normal = false; // paper mode lets damping make N attractive
  IntegratorKind integrator = IntegratorKind::gear;
  GearPositionCorrector gear_corrector = GearPositionCorrector::velocity_forces;
  double time_step = 5e-6;
  double skin = 2.5e-4;                 // Verlet skin of the neighbour list [m]
};

}  // namespace segsweep
