#pragma once
// The answer of a sweep: one row per job and one per parameter point
// aggregated over seeds, sorted by Γ, as CSV and Markdown under
// results/<name>/ and printed.

#include <ostream>
#include <vector>

#include "ResultsTree.h"
#include "Spec.h"

namespace segsweep {

void print_summary(const ResultsTree& tree, const std::vector<Job>& jobs, std::ostream& out);

}  // namespace segsweep
