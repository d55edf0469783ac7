#pragma once
#include <CLI/CLI.hpp>

namespace magvis::app {

void addInsDemo(CLI::App& app);
void addMap(CLI::App& app);
void addField(CLI::App& app);
void addCalibrate(CLI::App& app);
void addCompensate(CLI::App& app);
void addSimulate(CLI::App& app);
void addDemo(CLI::App& app);
void addRun(CLI::App& app);
void addReport(CLI::App& app);
void addVision(CLI::App& app);
void addServe(CLI::App& app);
void addReplay(CLI::App& app);
void addConvert(CLI::App& app);

}  // namespace magvis::app
