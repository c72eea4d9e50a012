// ftnav's public API in one include. Its parts, from the bottom up:
//   scenario.hpp     Scenario, Params: what a run is about (constant)
//   scenario_io.hpp  resolve_scenario (the one way in), JSON in and out, Overrides
//   builtin.hpp      the built-in scenarios; generators.hpp the random ones
//   state.hpp        State: the mutable data of a run
//   counters.hpp     the counters of a run, declared once
//   controller.hpp   the controller interface; controller_registry.hpp the table of them
//   model.hpp        Model: a scenario and its controller
//   step.hpp         init / step / summarize: the step as functions of (model, state, workspace)
//   simulation.hpp   Simulation: the three together, with the run loop and recorders
//   summary.hpp      Summary, summary.json
//   output.hpp       run directories: atomic files, trajectory recorders
//   run_dir.hpp      a run directory as a whole: its lock, its manifest run.json
//   suite.hpp        suites of cases; verify.hpp the independent check of a recorded run
//   barrier.hpp      the paper's barrier B_i (eq. 4) and its gradients; vec.hpp its array views
//   error.hpp        InputError, IoError
#pragma once

#include "ftnav/barrier.hpp"
#include "ftnav/builtin.hpp"
#include "ftnav/controller.hpp"
#include "ftnav/controller_registry.hpp"
#include "ftnav/counters.hpp"
#include "ftnav/edit.hpp"
#include "ftnav/error.hpp"
#include "ftnav/events.hpp"
#include "ftnav/generators.hpp"
#include "ftnav/model.hpp"
#include "ftnav/output.hpp"
#include "ftnav/run_dir.hpp"
#include "ftnav/run_writer.hpp"
#include "ftnav/scenario.hpp"
#include "ftnav/scenario_io.hpp"
#include "ftnav/simulation.hpp"
#include "ftnav/state.hpp"
#include "ftnav/step.hpp"
#include "ftnav/suite.hpp"
#include "ftnav/summary.hpp"
#include "ftnav/vec.hpp"
#include "ftnav/verify.hpp"
