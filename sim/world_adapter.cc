// SimModel::FromWorld: the thin adapter from the worlds layer's geometry
// (SliceAtHeight for the 2D lasers and Box2D, BuildWorldMesh for Bullet).
#include "sim/sim_robot.h"
#include "worlds/world.h"
#include "worlds/world_mesh.h"

namespace omnimerge::sim {

Result<std::shared_ptr<const SimModel>> SimModel::FromWorld(const worlds::World& world,
                                                            const RobotDescription& description,
                                                            const SimOptions& options) {
  SimGeometry g;
  g.slice = [&world](double z) { return worlds::SliceAtHeight(world, z); };
  g.mesh = worlds::BuildWorldMesh(world);
  for (const worlds::Material& m : world.materials) g.reflectivity.push_back(m.reflectivity);
  Result<std::shared_ptr<const SimModel>> model = Create(g, description, options);
  if (!model.ok()) return model.status().WithContext("world '" + world.name + "'");
  return model;
}

}  // namespace omnimerge::sim
