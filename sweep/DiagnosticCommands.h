#pragma once
// `segsweep contact` and `segsweep bench`: the engine measured on its own.

#include <CLI/CLI.hpp>

namespace segsweep::cli {

void add_contact_command(CLI::App& app);
void add_bench_command(CLI::App& app);

}  // namespace segsweep::cli
