#pragma once
// Moves every vertex of an OGR geometry (points, lines, polygons and their multi- forms) through
// a function: how local-frame geometry becomes WGS84 or grid geometry exactly, point by point.

#include <functional>
#include <optional>

#include <ogr_geometry.h>

#include "cavemap/mapping/vec3.hpp"

namespace cavemap::tools::geo {

using PointMap = std::function<std::optional<mapping::Vec3>(mapping::Vec3)>;

// False (the geometry partly moved) if `f` refused a vertex or the type is not handled.
[[nodiscard]] bool transform_points(OGRGeometry& geometry, const PointMap& f);

}  // namespace cavemap::tools::geo
