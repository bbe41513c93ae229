#include <cmath>
#include <filesystem>
#include <memory>
#include <optional>
#include <sstream>

#include "cli/cli_support.h"
#include "cli/commands.h"
#include "decant/base/error.h"
#include "decant/base/number_format.h"
#include "decant/base/resources.h"
#include "decant/geometry/container.h"
#include "decant/geometry/mesh.h"
#include "decant/geometry/mesh_io.h"

namespace decant::cli {
namespace {

// --container ID | --mesh FILE [--scale S] [--up z|y], shared by the geometry subcommands.
struct ContainerChoice {
  std::string id;
  std::string mesh;
  double scale = 1.0;
  std::string up = "z";

  void AddTo(CLI::App* cmd) {
    auto* c = cmd->add_option(
        "--container", id,
        "Built-in container id (see `decant-cli containers`), or a path to a folder "
        "holding a container.json of your own (./my_cup)");
    auto* m = cmd->add_option("--mesh", mesh, "A closed solid container mesh (OBJ, STL, PLY)");
    c->excludes(m);
    cmd->add_option("--scale", scale, "Multiply the mesh's coordinates (0.001 for millimetres)")
        ->needs(m);
    cmd->add_option("--up", up, "The mesh's up axis")
        ->check(CLI::IsMember({"z", "y", "Z", "Y"}))
        ->needs(m);
  }

  geometry::Container Load() const {
    if (id.empty() == mesh.empty())
      throw CLI::ValidationError("give one of --container and --mesh");
    if (!mesh.empty()) {
      geometry::MeshLoadOptions load;
      load.scale = scale;
      load.up = geometry::ParseUpAxis(up);
      return geometry::Container::FromMeshFile(mesh, load);
    }
    // A definition of one's own (a profile to export as a mesh, say): a folder, as in the
    // catalogue. An id never holds a '/', so a path does ("./cylinder").
    if (id.find('/') != std::string::npos)
      return geometry::Container(geometry::ReadContainerDefinition(id));
    return BuiltinContainer(id);
  }
};

void AddFill(CLI::App* geometry) {
  CLI::App* cmd = geometry->add_subcommand(
      "fill", "Volume for a fill height, or fill height for a volume, of an upright container");
  auto choice = std::make_shared<ContainerChoice>();
  auto volume_ml = std::make_shared<std::optional<double>>();
  auto height_m = std::make_shared<std::optional<double>>();
  choice->AddTo(cmd);
  auto* v = cmd->add_option("--volume-ml", *volume_ml, "Liquid volume, ml");
  auto* h =
      cmd->add_option("--height-m", *height_m, "Fill height above the mesh's lowest point, m");
  v->excludes(h);
  Bind(cmd, [choice, volume_ml, height_m]() {
    if (volume_ml->has_value() == height_m->has_value()) {
      throw CLI::ValidationError("give one of --volume-ml and --height-m");
    }
    const geometry::Container container = choice->Load();
    const geometry::Cavity& cavity = container.cavity();
    double volume = 0.0;
    double height = 0.0;
    if (volume_ml->has_value()) {
      volume = **volume_ml;
      if (!std::isfinite(volume) || volume < 0.0) {
        throw InputError("--volume-ml " + Fixed(volume, 1) + ": expected a volume >= 0");
      }
      if (volume > cavity.capacity_ml()) {
        throw InputError("--volume-ml " + Fixed(volume, 1) + ": more than the capacity of '" +
                         container.definition().id + "', " + Fixed(cavity.capacity_ml(), 1) +
                         " ml (to the lowest rim point, " + Fixed(cavity.rim_height_m(), 4) +
                         " m)");
      }
      height = cavity.HeightForVolumeM(volume);
    } else {
      height = **height_m;
      if (!std::isfinite(height) || height < 0.0) {
        throw InputError("--height-m " + Fixed(height, 4) + ": expected a height >= 0");
      }
      if (height > cavity.rim_height_m()) {
        throw InputError("--height-m " + Fixed(height, 4) + ": above the lowest rim point of '" +
                         container.definition().id + "' at " + Fixed(cavity.rim_height_m(), 4) +
                         " m; the liquid would spill");
      }
      volume = cavity.VolumeAtHeightMl(height);
    }
    Output out;
    out.json = {{"container", container.definition().id},
                {"volume_ml", volume},
                {"height_m", height},
                {"capacity_ml", cavity.capacity_ml()},
                {"rim_height_m", cavity.rim_height_m()},
                {"floor_height_m", cavity.floor_height_m()},
                {"repairs", container.repairs()}};
    out.text = container.definition().id + ": " + Fixed(volume, 2) + " ml at " +
               Fixed(height * 1000.0, 2) + " mm (capacity " + Fixed(cavity.capacity_ml(), 1) +
               " ml, rim at " + Fixed(cavity.rim_height_m() * 1000.0, 1) + " mm)\n";
    for (const auto& r : container.repairs())
      out.text += "  repaired: " + r + "\n";
    return out;
  });
}

void AddTilt(CLI::App* geometry) {
  CLI::App* cmd = geometry->add_subcommand(
      "tilt", "What a container holds when tilted, or the tilt at which a volume starts to pour");
  auto choice = std::make_shared<ContainerChoice>();
  auto tilt_deg = std::make_shared<std::optional<double>>();
  auto volume_ml = std::make_shared<std::optional<double>>();
  choice->AddTo(cmd);
  auto* t = cmd->add_option("--tilt-deg", *tilt_deg, "Tilt from vertical, degrees");
  auto* v = cmd->add_option("--volume-ml", *volume_ml, "Liquid volume, ml");
  t->excludes(v);
  Bind(cmd, [choice, tilt_deg, volume_ml]() {
    if (tilt_deg->has_value() == volume_ml->has_value()) {
      throw CLI::ValidationError("give one of --tilt-deg and --volume-ml");
    }
    const geometry::Container container = choice->Load();
    const geometry::Cavity& cavity = container.cavity();
    Output out;
    out.json = {{"container", container.definition().id},
                {"upright_capacity_ml", cavity.capacity_ml()}};
    if (tilt_deg->has_value()) {
      const double deg = **tilt_deg;
      if (!(deg >= 0.0 && deg <= 180.0))
        throw InputError("--tilt-deg " + Fixed(deg, 1) + ": expected 0..180");
      const double held = cavity.CapacityWhenTiltedMl(geometry::UpWhenTilted(deg * M_PI / 180.0));
      out.json["tilt_deg"] = deg;
      out.json["capacity_ml"] = held;
      out.text = container.definition().id + " tilted " + Fixed(deg, 1) + " deg holds " +
                 Fixed(held, 1) + " ml\n";
    } else {
      const double volume = **volume_ml;
      if (!(volume >= 0.0 && volume <= cavity.capacity_ml())) {
        throw InputError("--volume-ml " + Fixed(volume, 1) + ": expected 0.." +
                         Fixed(cavity.capacity_ml(), 1));
      }
      const double deg = cavity.LipTiltRad(volume) * 180.0 / M_PI;
      out.json["volume_ml"] = volume;
      out.json["lip_tilt_deg"] = deg;
      out.text = Fixed(volume, 1) + " ml in " + container.definition().id + " reaches the lip at " +
                 Fixed(deg, 1) + " deg\n";
    }
    return out;
  });
}

void AddExport(CLI::App* geometry) {
  CLI::App* cmd = geometry->add_subcommand(
      "export", "Write a container's solid mesh (and optionally its cavity) to OBJ, STL or PLY");
  auto choice = std::make_shared<ContainerChoice>();
  auto out_path = std::make_shared<std::string>();
  auto cavity_path = std::make_shared<std::string>();
  choice->AddTo(cmd);
  cmd->add_option("--out", *out_path, "Output file for the solid (.obj, .stl, .ply)")->required();
  auto* cavity =
      cmd->add_option("--cavity-out", *cavity_path, "Output file for the closed cavity surface");
  auto roughen_mm = std::make_shared<std::optional<double>>();
  auto roughen = std::make_shared<geometry::RoughenOptions>();
  auto* rough = cmd->add_option("--roughen-mm", *roughen_mm,
                                "A scan-like surface: subdivide, then move each vertex along its "
                                "normal by Gaussian noise of this sigma, mm (0 to 2; for training "
                                "detectors)");
  rough->excludes(cavity);
  cmd->add_option("--roughen-seed", roughen->seed, "Seeds --roughen-mm's noise")->needs(rough);
  Bind(cmd, [choice, out_path, cavity_path, roughen_mm, roughen]() {
    const geometry::Container container = choice->Load();
    geometry::TriangleMesh solid = container.solid();
    if (roughen_mm->has_value()) {
      roughen->sigma_m = **roughen_mm / 1000.0;
      solid = geometry::Roughened(solid, *roughen);
    }
    geometry::SaveMesh(*out_path, solid);
    double capacity_ml = container.cavity().capacity_ml();
    if (roughen_mm->has_value()) {
      // Noise on a rim can leave no cavity that closes; a file that cannot be poured into is
      // not written. What it holds is the roughened cavity's.
      try {
        capacity_ml = geometry::Container::FromMeshFile(*out_path, {}).cavity().capacity_ml();
      } catch (const InputError& e) {
        std::filesystem::remove(*out_path);
        throw InputError("the roughened mesh is no container (" + std::string(e.what()) +
                         "): try another --roughen-seed or a smaller --roughen-mm");
      }
    }
    if (!cavity_path->empty()) geometry::SaveMesh(*cavity_path, container.cavity().surface());
    Output out;
    out.json = {{"container", container.definition().id},
                {"solid", *out_path},
                {"triangles", solid.triangles.size()},
                {"capacity_ml", capacity_ml}};
    if (!cavity_path->empty()) out.json["cavity"] = *cavity_path;
    if (roughen_mm->has_value()) {
      out.json["roughened"] = {{"sigma_mm", **roughen_mm}, {"seed", roughen->seed}};
    }
    out.text =
        "wrote " + *out_path + " (" + std::to_string(solid.triangles.size()) + " triangles)\n";
    return out;
  });
}

}  // namespace

void AddGeometryCommand(CLI::App& app) {
  CLI::App* geometry = app.add_subcommand("geometry", "Container geometry: fill heights, meshes");
  geometry->require_subcommand(1);
  AddFill(geometry);
  AddTilt(geometry);
  AddExport(geometry);
}

}  // namespace decant::cli
