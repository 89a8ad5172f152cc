// src/cli/experiment.cpp — `horizon experiment`: the paper's experiments and the latency question.
//
// Subcommands: rmse-speed, step, bode, inertia, thrust-map, latency, all, accuracy (see
// docs/experiments.md). Each lives in its own experiment_*.cpp; this file only
// registers the parent command. Every subcommand runs in cli::on_run() (guarded.hpp).
#include "command.hpp"
#include "experiment_common.hpp"

namespace {

void setup_experiment(CLI::App& app, int& exit_code) {
  CLI::App* e = app.add_subcommand("experiment",
                                   "reproduce the paper's experiments (RMSE vs speed, step, Bode, inertia, thrust map, "
                                   "latency budget) in simulation or on logs");
  e->require_subcommand(1);
  using namespace horizon::cli::exp;
  setup_rmse_speed(e, exit_code);
  setup_step(e, exit_code);
  setup_bode(e, exit_code);
  setup_inertia(e, exit_code);
  setup_thrust_map(e, exit_code);
  setup_latency(e, exit_code);
  setup_all(e, exit_code);
  setup_accuracy(e, exit_code);
}

}  // namespace

HORIZON_REGISTER_COMMAND(setup_experiment);
