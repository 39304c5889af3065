#pragma once
// The sweep subcommands: validate, plan, run, resume, status, run-job.

#include <CLI/CLI.hpp>

namespace segsweep::cli {

void add_sweep_commands(CLI::App& app);

}  // namespace segsweep::cli
