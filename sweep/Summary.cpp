#include "Summary.h"

#include <algorithm>
#include <cstdio>
#include <map>
#include <sstream>

#include "JobFile.h"
#include "Regime.h"

namespace segsweep {

namespace {

struct Row {
  const Job* job;
  JobState state;
  std::optional<Verdict> verdict;
};

std::string number(double value, const char* format = "%.4g") {
  char text[64];
  std::snprintf(text, sizeof text, format, value);
  return text;
}

const char* container_name(ContainerKind kind) {
  return kind == ContainerKind::cylinder ? "cylinder" : kind == ContainerKind::periodic_box ? "periodic_box" : "open";
}

// The columns that say where a job sits in parameter space, seed excluded.
std::vector<std::string> point(const Job& job) {
  const Scene& s = job.scene;
  const double big = s.bed.intruders.empty() ? 0.0 : s.bed.intruders.front().radius;
  return {number(s.vibration.frequency), number(s.vibration.amplitude), number(job.gamma, "%.3f"),
          number(s.grain.gamma_n), number(s.grain.gamma_s), number(big), container_name(s.container.kind),
          s.switches.wall_friction ? "on" : "off"};
}
const std::vector<std::string> point_columns{"f [Hz]", "A [m]", "Gamma", "gamma_n [1/s]", "gamma_s [1/s]",
                                            "R_big [m]", "container", "wall friction"};

struct Table {
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;

  std::string csv() const {
    std::ostringstream out;
    auto line = [&](const std::vector<std::string>& cells) {
      for (std::size_t k = 0; k < cells.size(); ++k) out << (k ? "," : "") << cells[k];
      out << "\n";
    };
    line(header);
    for (const auto& row : rows) line(row);
    return out.str();
  }
  std::string markdown() const {
    std::ostringstream out;
    auto line = [&](const std::vector<std::string>& cells) {
      out << "|";
      for (const std::string& cell : cells) out << " " << cell << " |";
      out << "\n";
    };
    line(header);
    out << "|";
    for (std::size_t k = 0; k < header.size(); ++k) out << "---|";
    out << "\n";
    for (const auto& row : rows) line(row);
    return out.str();
  }
};

Table job_table(const std::vector<Row>& rows) {
  Table t;
  t.header = point_columns;
  for (const char* c : {"seed", "state", "regime", "mean p", "min p", "max p", "mean z_big/z_top",
                        "min z_big/z_top", "max z_big/z_top", "rise time [s]", "swelling", "not steady", "job"})
    t.header.push_back(c);
  for (const Row& r : rows) {
    std::vector<std::string> cells = point(*r.job);
    cells.push_back(std::to_string(r.job->scene.bed.seed));
    cells.push_back(to_string(r.state));
    if (r.verdict) {
      const Verdict& v = *r.verdict;
      for (const std::string& c :
           {to_string(v.regime), number(v.mean_rank, "%.3f"), number(v.min_rank, "%.3f"), number(v.max_rank, "%.3f"),
            number(v.mean_z_big, "%.3f"), number(v.min_z_big, "%.3f"), number(v.max_z_big, "%.3f"),
            v.rise_time ? number(*v.rise_time, "%.3f") : std::string("-"), number(v.swelling, "%.3f"),
            std::string(v.not_steady ? "yes" : "no")})
        cells.push_back(c);
    } else {
      for (int k = 0; k < 10; ++k) cells.push_back("");
    }
    cells.push_back(r.job->label);
    t.rows.push_back(cells);
  }
  return t;
}

// One row per parameter point: regimes counted over the seeds that finished.
Table point_table(const std::vector<Row>& rows) {
  Table t;
  t.header = point_columns;
  for (const char* c : {"seeds", "bottom", "segregated", "whale", "intermediate", "not steady", "mean p",
                        "mean rise time [s]", "mean swelling"})
    t.header.push_back(c);
  std::map<std::vector<std::string>, std::vector<const Row*>> groups;
  std::vector<std::vector<std::string>> order;
  for (const Row& r : rows) {
    const auto key = point(*r.job);
    if (!groups.count(key)) order.push_back(key);
    groups[key].push_back(&r);
  }
  for (const auto& key : order) {
    std::map<Regime, int> counts;
    int seeds = 0, unsteady = 0, risen = 0;
    double rank = 0, rise = 0, swelling = 0;
    for (const Row* r : groups[key]) {
      if (!r->verdict) continue;
      ++seeds, ++counts[r->verdict->regime];
      unsteady += r->verdict->not_steady;
      rank += r->verdict->mean_rank, swelling += r->verdict->swelling;
      if (r->verdict->rise_time) ++risen, rise += *r->verdict->rise_time;
    }
    std::vector<std::string> cells = key;
    cells.push_back(std::to_string(seeds) + "/" + std::to_string(groups[key].size()));
    for (Regime g : {Regime::bottom, Regime::segregated, Regime::whale, Regime::intermediate})
      cells.push_back(std::to_string(counts[g]));
    cells.push_back(std::to_string(unsteady));
    cells.push_back(seeds ? number(rank / seeds, "%.3f") : "");
    cells.push_back(risen ? number(rise / risen, "%.3f") : "-");
    cells.push_back(seeds ? number(swelling / seeds, "%.3f") : "");
    t.rows.push_back(cells);
  }
  return t;
}

}  // namespace

void print_summary(const ResultsTree& tree, const std::vector<Job>& jobs, std::ostream& out) {
  std::vector<Row> rows;
  for (const Job& job : jobs) {
    Row row{&job, tree.status(job).state, std::nullopt};
    if (row.state == JobState::done) row.verdict = judge(read_job_file(tree.job_file(job)).series, job.analysis);
    rows.push_back(row);
  }
  std::stable_sort(rows.begin(), rows.end(), [](const Row& a, const Row& b) { return a.job->gamma < b.job->gamma; });
  const Table per_job = job_table(rows), per_point = point_table(rows);
  const AnalysisSettings& a = jobs.front().analysis;
  std::ostringstream thresholds;
  thresholds << "Regimes on the last " << number(a.window, "%.3g") << " of the shaking time: bottom if max p < "
             << a.bottom_max_rank << "; segregated if mean p >= " << a.segregated_mean_rank << " and min p >= "
             << a.segregated_min_rank << "; whale if max p >= " << a.whale_max_rank << " and min p <= "
             << a.whale_min_rank << "; intermediate otherwise. p: fraction of small grains below the intruder.\n";
  write_file_atomically(tree.root() / "summary_jobs.csv", per_job.csv());
  write_file_atomically(tree.root() / "summary.csv", per_point.csv());
  const std::string markdown = "# " + tree.root().filename().string() + "\n\n" + thresholds.str() +
                               "\n## Parameter points (regimes counted over seeds)\n\n" + per_point.markdown() +
                               "\n## Jobs\n\n" + per_job.markdown();
  write_file_atomically(tree.root() / "summary.md", markdown);
  out << thresholds.str() << "\n" << per_point.markdown() << "\n(written: " << (tree.root() / "summary.md").string()
      << ", summary.csv, summary_jobs.csv)\n";
}

}  // namespace segsweep
