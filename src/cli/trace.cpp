// src/cli/trace.cpp — `horizon trace FILE`: latency budget of a daemon trace.
#include <cstdio>

#include "command.hpp"
#include "guarded.hpp"
#include "horizon/error.hpp"
#include "horizon/runtime/trace_export.hpp"
#include "json_out.hpp"

namespace horizon::cli {
namespace {

void setup_trace(CLI::App& app, int& exit_code) {
  struct Opts {
    std::string file, json;
  };
  auto o = std::make_shared<Opts>();
  CLI::App* cmd =
      app.add_subcommand("trace", "Latency budget (per stage and end to end) of a `horizon run --trace` file");
  cmd->add_option("file", o->file, "Chrome Trace Event JSON written by horizon run --trace")
      ->required()
      ->each(input_path);
  add_json_option(cmd, o->json, "the budget");
  on_run(cmd, exit_code, [o] {
    using namespace horizon::runtime;
    TraceMeta meta;
    const auto spans = read_chrome_trace(o->file, &meta);
    // A trace without one horizon span holds nothing to report: not a success with empty rows.
    if (spans.empty())
      throw InputError(o->file +
                       ": no horizon stage spans or counters in the trace (expected a file written by "
                       "`horizon run --trace`)");
    const LatencyBudget b = compute_budget(spans);
    write_json(o->json, budget_json(b));
    if (!json_to_stdout(o->json)) {
      std::printf("horizon trace %s: %zu spans (backend %s, trigger %s, camera %s%s)\n\n", o->file.c_str(),
                  spans.size(), meta.backend.c_str(), meta.trigger.c_str(), meta.camera.c_str(),
                  meta.overwritten ? ", ring wrapped: oldest spans lost" : "");
      std::fputs(format_budget(b).c_str(), stdout);
    }
    return 0;
  });
}

}  // namespace

HORIZON_REGISTER_COMMAND(setup_trace);

}  // namespace horizon::cli
