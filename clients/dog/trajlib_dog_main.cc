// trajlib-dog: the robot-side LittleDog client. `walk` executes a footstep sequence on a terrain
// in the MuJoCo world (appendix A step execution); no server needed. `run` crosses a stored
// terrain through the server.
#include <CLI/CLI.hpp>

#include "clients/common/command_line.h"
#include "clients/dog/demo_command.h"
#include "clients/dog/run_command.h"
#include "clients/dog/walk_command.h"

int main(int argc, char** argv) {
  CLI::App app{
      "trajlib-dog: the LittleDog client.\n"
      "`walk` executes footsteps on a terrain in the MuJoCo LittleDog world with the step "
      "execution of thesis appendix A (no server needed). `run` crosses a terrain stored on the "
      "server with a step library or a single replanned plan (thesis 3.4). Exit status 0 when "
      "the walk ran (whether or not it arrived: see \"reached\"); 1 and one line on stderr on "
      "an error (with --json also {\"error\": {\"code\", \"message\"}} on stdout)."};
  app.require_subcommand(1);
  trajlib::dog::RunCommandArgs run_args;
  CLI::App* run = trajlib::dog::AddRunCommand(app, &run_args);
  trajlib::dog::WalkCommandArgs walk_args;
  trajlib::dog::AddWalkCommand(app, &walk_args);
  trajlib::dog::DemoCommandArgs demo_args;
  CLI::App* demo = trajlib::dog::AddDemoCommand(app, &demo_args);
  if (const auto exit = trajlib::client::ParseCommandLine(app, argc, argv, "trajlib-dog")) {
    return *exit;
  }
  if (*run) return trajlib::dog::RunRunCommand(run_args);
  if (*demo) return trajlib::dog::RunDemoCommand(demo_args);
  return trajlib::dog::RunWalkCommand(walk_args);
}
