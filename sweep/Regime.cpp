#include "Regime.h"

#include <algorithm>
#include <stdexcept>

namespace segsweep {

std::string to_string(Regime regime) {
  switch (regime) {
    case Regime::bottom: return "bottom";
    case Regime::segregated: return "segregated";
    case Regime::whale: return "whale";
    case Regime::intermediate: return "intermediate";
  }
  return "?";
}

namespace {

double least_squares_drift(const std::vector<const Observation*>& window) {
  const double n = double(window.size());
  double t_mean = 0, p_mean = 0;
  for (const Observation* o : window) t_mean += o->time / n, p_mean += o->rank / n;
  double covariance = 0, variance = 0;
  for (const Observation* o : window) {
    covariance += (o->time - t_mean) * (o->rank - p_mean);
    variance += (o->time - t_mean) * (o->time - t_mean);
  }
  const double span = window.back()->time - window.front()->time;
  return variance > 0 ? covariance / variance * span : 0.0;
}

}  // namespace

Verdict judge(const std::vector<Observation>& series, const AnalysisSettings& a) {
  if (series.size() < 2) throw std::invalid_argument("a regime needs at least two samples");
  const double end = series.back().time, start = series.front().time;
  const double from = end - a.window * (end - start);
  std::vector<const Observation*> window;
  for (const Observation& o : series)
    if (o.time >= from) window.push_back(&o);

  Verdict v;
  v.min_rank = v.min_z_big = INFINITY;
  v.max_rank = v.max_z_big = -INFINITY;
  double z_ave = 0;
  for (const Observation* o : window) {
    const double height = o->z_top > 0 ? o->z_big / o->z_top : 0.0;
    v.mean_rank += o->rank / double(window.size());
    v.mean_z_big += height / double(window.size());
    z_ave += o->z_ave / double(window.size());
    v.min_rank = std::min(v.min_rank, o->rank), v.max_rank = std::max(v.max_rank, o->rank);
    v.min_z_big = std::min(v.min_z_big, height), v.max_z_big = std::max(v.max_z_big, height);
  }
  if (v.max_rank < a.bottom_max_rank) v.regime = Regime::bottom;
  else if (v.mean_rank >= a.segregated_mean_rank && v.min_rank >= a.segregated_min_rank) v.regime = Regime::segregated;
  else if (v.max_rank >= a.whale_max_rank && v.min_rank <= a.whale_min_rank) v.regime = Regime::whale;
  else v.regime = Regime::intermediate;

  for (const Observation& o : series)
    if (o.rank >= a.segregated_mean_rank) {
      v.rise_time = o.time - start;
      break;
    }
  v.swelling = series.front().z_ave > 0 ? z_ave / series.front().z_ave : 1.0;
  v.not_steady = std::abs(least_squares_drift(window)) > steady_rank_drift;
  return v;
}

}  // namespace segsweep
