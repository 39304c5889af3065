#pragma once
// `segsweep accuracy SPEC`: the accuracy-cost study of the integrators and time
// steps (see AccuracyStudy.h).

#include <CLI/CLI.hpp>

namespace segsweep::cli {

void add_accuracy_command(CLI::App& app);

}  // namespace segsweep::cli
