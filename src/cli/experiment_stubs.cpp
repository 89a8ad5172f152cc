// src/cli/experiment_stubs.cpp — temporary: subcommands not written yet.
#include "experiment_common.hpp"

namespace horizon::cli::exp {
void setup_rmse_speed(CLI::App*, int&) {}
void setup_step(CLI::App*, int&) {}
void setup_bode(CLI::App*, int&) {}
void setup_inertia(CLI::App*, int&) {}
void setup_latency(CLI::App*, int&) {}
void setup_all(CLI::App*, int&) {}
}  // namespace horizon::cli::exp
