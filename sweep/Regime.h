#pragma once
// The segregation regime of one job (DESIGN §2), judged on the intruder's rank
// p over the analysis window: the last `window` fraction of the shaking time.

#include <optional>
#include <string>
#include <vector>

#include "Observables.h"
#include "Spec.h"

namespace segsweep {

enum class Regime { bottom, segregated, whale, intermediate };
std::string to_string(Regime regime);

struct Verdict {
  Regime regime = Regime::intermediate;
  double mean_rank = 0, min_rank = 0, max_rank = 0;  // over the window
  double mean_z_big = 0, min_z_big = 0, max_z_big = 0;  // z_big / z_top over the window
  std::optional<double> rise_time;  // first time p ≥ segregated_mean_rank [s]
  double swelling = 1;              // window mean of z_ave / z_ave at the start of shaking
  bool not_steady = false;          // the rank still drifts across the window
};

// Drift of the window's least-squares line over the window's length, in rank
// units, above which a run is flagged not steady.
inline constexpr double steady_rank_drift = 0.15;

Verdict judge(const std::vector<Observation>& series, const AnalysisSettings& analysis);

}  // namespace segsweep
