// magvis — command line. Each subcommand lives in its own file; this file only
// registers them.
#include <CLI/CLI.hpp>

#include "subcommands.hpp"

int main(int argc, char** argv) {
  CLI::App app{"magvis — magnetic anomaly and vision-aided inertial navigation"};
  app.require_subcommand(1);
  magvis::app::addInsDemo(app);
  magvis::app::addMap(app);
  magvis::app::addField(app);
  magvis::app::addCalibrate(app);
  magvis::app::addCompensate(app);
  magvis::app::addSimulate(app);
  magvis::app::addDemo(app);
  magvis::app::addRun(app);
  magvis::app::addReport(app);
  magvis::app::addVision(app);
  magvis::app::addServe(app);
  magvis::app::addReplay(app);
  magvis::app::addConvert(app);
  CLI11_PARSE(app, argc, argv);
  return 0;
}
