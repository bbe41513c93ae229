// What a camera sees of a posed container: one ray per pixel, cast at the container's solid and
// at its closed cavity surface. A ray looks into the container when it enters the cavity (through
// its opening) no later than it meets the solid; that is where liquid could be seen. The
// simulator's truth, the locator's region labels and the model-based observation all ask this.
#pragma once

#include <span>
#include <vector>

#include "decant/geometry/container.h"
#include "decant/raycast/scene.h"
#include "decant/sensors/camera.h"

namespace decant::raycast {

// One ray per pixel, row-major, from the camera's centre through the pixel centre, in W.
std::vector<Ray> CameraRays(const sensors::Camera& camera);

struct ContainerHits {
  std::vector<Hit> solid;
  std::vector<Hit> cavity;
};

// Casts `rays` (in W) at the container placed at X_WR.
ContainerHits CastAtContainer(const geometry::Container& container, const Eigen::Isometry3d& X_WR,
                              std::span<const Ray> rays);

// The ray enters the cavity no later than it meets `solid` (any nearest hit on the container).
inline bool LooksInside(const Ray& ray, const Hit& solid, const Hit& cavity) {
  return solid.hit() && cavity.hit() && cavity.normal.dot(ray.direction) < 0.0f &&
         cavity.t <= solid.t + 1e-4f;
}

}  // namespace decant::raycast
