// omnimerge world list | check FILE... | show NAME --out P.png | generate --seed N --out F.yaml
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>

#include "app/command.h"
#include "robot/file_io.h"
#include "worlds/generator.h"
#include "worlds/world_loader.h"
#include "worlds/world_mesh.h"
#include "worlds/world_picture.h"

namespace omnimerge::app {
namespace {

struct WorldArgs {
  std::vector<std::string> files;
  std::string name;
  std::string out;
  double px_per_m = 40;
  uint64_t seed = 0;
  int rooms = 0;
  bool json = false;
};

Status RunList(const WorldArgs& a) {
  nlohmann::json list = nlohmann::json::array();
  for (const std::string& n : worlds::BuiltinWorldNames()) {
    Result<worlds::World> w = worlds::LoadWorld(n);
    if (!w.ok()) return w.status();
    if (a.json) {
      nlohmann::json regions = nlohmann::json::array(), poses = nlohmann::json::array();
      for (const auto& r : w->regions) regions.push_back(r.name);
      for (const auto& p : w->start_poses) poses.push_back(p.name);
      list.push_back({{"name", n}, {"description", w->description}, {"file", w->source_path},
                      {"regions", regions}, {"start_poses", poses}});
    } else {
      std::cout << n << "  " << w->description << "\n";
    }
  }
  if (a.json) std::cout << list.dump(2) << "\n";
  std::cerr << "built-in worlds in " << worlds::BuiltinWorldDir() << "\n";
  return Status::Ok();
}

Status RunCheck(const WorldArgs& a) {
  int bad = 0;
  for (const std::string& f : a.files) {
    std::vector<std::string> defects;
    Result<worlds::World> w = worlds::LoadWorld(f, &defects);
    if (!w.ok()) {
      for (const std::string& d : defects) std::cerr << d << "\n";
      ++bad;
      continue;
    }
    const worlds::TriangleMesh m = worlds::BuildWorldMesh(*w);
    std::cout << f << ": ok (" << w->walls.size() << " walls, " << w->doors.size() << " doors, "
              << w->furniture.size() << " furniture, " << w->regions.size() << " regions, "
              << w->start_poses.size() << " start poses, " << m.NumTriangles() << " triangles)\n";
  }
  if (bad > 0) return InvalidArgument(std::to_string(bad) + " of " + std::to_string(a.files.size()) +
                                      " world file(s) have defects");
  return Status::Ok();
}

Status RunShow(const WorldArgs& a) {
  OM_ASSIGN_OR_RETURN(worlds::World w, worlds::LoadWorld(a.name));
  worlds::PictureOptions o;
  o.px_per_m = a.px_per_m;
  OM_ASSIGN_OR_RETURN(std::vector<uint8_t> png, worlds::RenderWorldPicture(w, o));
  OM_RETURN_IF_ERROR(WriteFileAtomically(a.out, png));
  std::cout << "wrote " << a.out << "\n";
  return Status::Ok();
}

Status RunGenerate(const WorldArgs& a) {
  worlds::GeneratorOptions o;
  if (a.rooms > 0) o.rooms = a.rooms;
  OM_RETURN_IF_ERROR(o.Validate());
  OM_ASSIGN_OR_RETURN(worlds::World w, worlds::GenerateFloor(o, a.seed));
  const std::string yaml = worlds::WorldToYaml(w);
  if (a.out.empty() || a.out == "-") {
    std::cout << yaml;
  } else {
    OM_RETURN_IF_ERROR(WriteFileAtomically(a.out, yaml));
    std::cerr << "wrote " << a.out << " (hash " << std::hex << worlds::WorldHash(w) << std::dec << ")\n";
  }
  return Status::Ok();
}

void AddWorld(CommandContext& ctx) {
  CLI::App* world = ctx.root.add_subcommand("world", "World files: list built-ins, check, draw, generate");
  world->require_subcommand(1);
  auto args = std::make_shared<WorldArgs>();

  CLI::App* list = world->add_subcommand("list", "List the built-in worlds");
  list->add_flag("--json", args->json, "print as JSON");
  ctx.OnRun(list, [args] { return RunList(*args); });

  CLI::App* check = world->add_subcommand(
      "check", "Check world files (or built-in names); prints file:line: message per defect");
  check->add_option("files", args->files, "world files or built-in names")->required();
  ctx.OnRun(check, [args] { return RunCheck(*args); });

  CLI::App* show = world->add_subcommand("show", "Draw a world from above as PNG");
  show->add_option("name", args->name, "built-in name or world file")->required();
  show->add_option("--out", args->out, "PNG file to write")->required();
  show->add_option("--px-per-m", args->px_per_m, "resolution (px per m)");
  ctx.OnRun(show, [args] { return RunShow(*args); });

  CLI::App* gen = world->add_subcommand("generate", "Write a procedural office/lab floor as a world file");
  gen->add_option("--seed", args->seed, "generator seed (same seed, same world)");
  gen->add_option("--rooms", args->rooms, "number of rooms (default: the generator's)");
  gen->add_option("--out", args->out, "world file to write (default: stdout)");
  ctx.OnRun(gen, [args] { return RunGenerate(*args); });
}

OMNIMERGE_COMMAND(world, AddWorld);

}  // namespace
}  // namespace omnimerge::app
