// The glossary of frames used in names across Decant, following Drake's monogram notation:
// `X_AB` is the pose of frame B in frame A, `p_AQ` the position of point Q in frame A,
// `R_AB` the rotation of B in A. All frames are right-handed, metres, and +Z up where a frame
// has an up.
//
//   W  world: on the table top, +Z up.
//   T  table: its top surface; z = 0 is the surface.
//   B  Baxter's base.
//   G  the right gripper.
//   S  the source cup held in G: origin at the lowest point of its mesh, +Z along its axis.
//   R  the receiving (target) container: origin at the lowest point of its mesh, +Z up when it
//      stands on the table; x and y as in its mesh file (generated meshes: on the axis of
//      revolution, the handle toward +X unless its definition says otherwise).
//   C  the RGB camera (OpenCV convention: +Z forward, +X right, +Y down in the image).
//   D  the depth camera (same convention as C).
//   H  the thermal camera (same convention as C).
//
// Volume is the one quantity not in SI units: millilitres, named `*_ml`.
#pragma once

namespace decant::geometry {

inline constexpr double kCubicMetresToMl = 1.0e6;
inline constexpr double kMlToCubicMetres = 1.0e-6;

}  // namespace decant::geometry
