#include <sstream>

#include "cli/cli_support.h"
#include "cli/commands.h"
#include "decant/base/resources.h"
#include "decant/geometry/container.h"

namespace decant::cli {

void AddContainersCommand(CLI::App& app) {
  CLI::App* cmd = app.add_subcommand("containers", "List the built-in container definitions");
  Bind(cmd, []() {
    Output out;
    // Where they were read from: an installed program reads its own share/decant/resources.
    const auto resources = FindResourceDir();
    const auto root = resources / "containers";
    out.json["resources"] = resources.string();
    out.json["containers"] = nlohmann::json::array();
    std::ostringstream text;
    text << "id            capacity_ml  rim_height_m  role    name\n";
    for (auto& definition : geometry::ReadContainerCatalog(root)) {
      const geometry::Container container(definition);
      const auto& cavity = container.cavity();
      out.json["containers"].push_back({{"id", definition.id},
                                        {"name", definition.name},
                                        {"role", definition.role},
                                        {"capacity_ml", cavity.capacity_ml()},
                                        {"rim_height_m", cavity.rim_height_m()},
                                        {"mesh", definition.MeshDescription()}});
      char line[160];
      std::snprintf(line, sizeof line, "%-13s %11.1f  %12.4f  %-6s  %s\n", definition.id.c_str(),
                    cavity.capacity_ml(), cavity.rim_height_m(), definition.role.c_str(),
                    definition.name.c_str());
      text << line;
    }
    text << "(from " << root.string() << ")\n";
    out.text = text.str();
    return out;
  });
}

}  // namespace decant::cli
