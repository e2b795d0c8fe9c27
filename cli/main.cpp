// teamgrasp-offline: every subcommand of the teamgrasp tool, one per stage of
// the pipeline. `teamgrasp` (cli/front.cpp) runs `plan` itself, without this
// executable's libraries, and hands every other command line to this one.
#include <CLI/CLI.hpp>
#include <iostream>

#include "cli/commands.hpp"
#include "cli/guard.hpp"

int main(int argc, char** argv) {
  using namespace teamgrasp::cli;
  CLI::App app{"teamgrasp: multi-robot grasp planning for sequential assembly operations"};
  app.require_subcommand(1);
  app.set_version_flag("--version", std::string("teamgrasp 0.1.0"));
  const auto run_check = add_check(app);
  const auto run_precompute = add_precompute(app);
  const auto run_merge = add_merge(app);
  const auto run_inspect = add_inspect(app);
  const auto run_plan = add_plan(app);
  const auto run_validate = add_validate(app);
  const auto run_export = add_export(app);
  const auto run_render = add_render(app);
  const auto run_view = add_view(app);
  const auto run_serve = add_serve(app);
  const auto run_motion = add_motion(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);
    return rc == 0 ? 0 : kBadInput;
  }
  return run_guarded([&]() -> int {
    if (app.got_subcommand("check")) return run_check();
    if (app.got_subcommand("precompute")) return run_precompute();
    if (app.got_subcommand("merge")) return run_merge();
    if (app.got_subcommand("inspect")) return run_inspect();
    if (app.got_subcommand("plan")) return run_plan();
    if (app.got_subcommand("validate")) return run_validate();
    if (app.got_subcommand("export")) return run_export();
    if (app.got_subcommand("render")) return run_render();
    if (app.got_subcommand("view")) return run_view();
    if (app.got_subcommand("serve")) return run_serve();
    if (app.got_subcommand("motion")) return run_motion();
    return kInternal;
  });
}
