#include "Particles.h"

#include <cmath>
#include <numbers>

namespace segsweep {

void Particles::add(double radius_value, double density, double x, double y, double z) {
  const double mass = density * 4.0 / 3.0 * std::numbers::pi * std::pow(radius_value, 3);
  radius.push_back(radius_value);
  inv_mass.push_back(1.0 / mass);
  inv_inertia.push_back(1.0 / (0.4 * mass * radius_value * radius_value));
  position.x.push_back(x), position.y.push_back(y), position.z.push_back(z);
  velocity.x.push_back(0), velocity.y.push_back(0), velocity.z.push_back(0);
}

namespace {
template <class Self, class Out>
void collect(Self& p, Out& out) {
  out.emplace_back("radius", &p.radius);
  out.emplace_back("inv_mass", &p.inv_mass);
  out.emplace_back("inv_inertia", &p.inv_inertia);
  auto vec3 = [&](const std::string& name, auto& a) {
    out.emplace_back(name + "_x", &a.x);
    out.emplace_back(name + "_y", &a.y);
    out.emplace_back(name + "_z", &a.z);
  };
  vec3("position", p.position);
  vec3("velocity", p.velocity);
  for (std::size_t k = 0; k < p.position_derivatives.size(); ++k)
    vec3("position_d" + std::to_string(k + 2), p.position_derivatives[k]);
  if (p.rotating()) vec3("omega", p.omega);
  for (std::size_t k = 0; k < p.omega_derivatives.size(); ++k)
    vec3("omega_d" + std::to_string(k + 1), p.omega_derivatives[k]);
}
}  // namespace

std::vector<std::pair<std::string, AlignedArray<double>*>> Particles::arrays() {
  std::vector<std::pair<std::string, AlignedArray<double>*>> out;
  collect(*this, out);
  return out;
}

std::vector<std::pair<std::string, const AlignedArray<double>*>> Particles::arrays() const {
  std::vector<std::pair<std::string, const AlignedArray<double>*>> out;
  collect(*this, out);
  return out;
}

}  // namespace segsweep
