// ftnav scenarios | show SCENARIO | validate FILE | controllers
#include <iostream>
#include <memory>

#include "commands.hpp"
#include "ftnav/builtin.hpp"
#include "ftnav/controller_registry.hpp"
#include "ftnav/model.hpp"
#include "ftnav/output.hpp"
#include "ftnav/summary.hpp"
#include "ftnav/scenario_io.hpp"

namespace ftnav::cli {

namespace {
struct ShowArgs {
  std::string scenario;
  Overrides overrides;
};

struct ControllersArgs {
  bool options = false, counters = false;
};

const char* type_name(OptionSpec::Type t) {
  switch (t) {
    case OptionSpec::Type::number: return "number";
    case OptionSpec::Type::choice: return "choice";
    case OptionSpec::Type::boolean: return "boolean";
  }
  return "";
}

// "name<TAB>summary", and with --options each option on a line of its own
void print_controllers(const ControllersArgs& a) {
  if (a.counters) return (void)(std::cout << counters_markdown());
  for (const auto& c : controllers()) {
    std::cout << c.name << "\t" << c.summary << "\n";
    if (!a.options) continue;
    for (const OptionSpec& o : c.options) {
      std::cout << "    " << o.key << " (" << type_name(o.type) << ", default " << o.default_text;
      if (o.type == OptionSpec::Type::number) std::cout << ", in " << o.range_text();
      if (o.type == OptionSpec::Type::choice) {
        std::cout << ", one of";
        for (const auto& x : o.choices) std::cout << " " << x;
      }
      std::cout << "): " << o.doc << "\n";
    }
  }
}
}  // namespace

void add_scenario_commands(CLI::App& app) {
  app.add_subcommand("scenarios", "list the built-in scenarios")->callback([] {
    for (const auto& b : builtin_scenarios()) std::cout << b.name << "\t" << b.summary << "\n";
  });

  auto ctrl = std::make_shared<ControllersArgs>();
  CLI::App* c = app.add_subcommand("controllers", "list the controllers");
  c->add_flag("--options", ctrl->options, "also each controller's options: type, default, range, meaning");
  c->add_flag("--counters", ctrl->counters, "print the table of summary.json's counters instead (docs/outputs.md)");
  c->callback([ctrl] { print_controllers(*ctrl); });

  auto show = std::make_shared<ShowArgs>();
  CLI::App* s = app.add_subcommand(
      "show", "print the fully resolved scenario as JSON (a starting point for your own file)");
  s->add_option("SCENARIO", show->scenario, "a scenario file or a built-in name")->required();
  add_override_options(*s, show->overrides);
  s->callback([show] {
    std::cout << to_json(resolve_scenario(show->scenario, show->overrides)).dump(2) << "\n";
  });

  auto file = std::make_shared<std::string>();
  CLI::App* v = app.add_subcommand("validate", "check a scenario file; prints what it resolves to");
  v->add_option("FILE", *file, "a scenario file (or a built-in name)")->required();
  v->callback([file] {
    const Model model(resolve_scenario(*file));  // the scenario's controller and its options too
    const Scenario& sc = model.scenario();
    std::cout << sc.source << ": ok: " << sc.N() << " agents, " << sc.M() << " static agents, "
              << sc.dimension << "D, controller " << sc.controller << "\n";
  });
}

}  // namespace ftnav::cli
