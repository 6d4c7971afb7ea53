#include "cavemap/mapping/placed_ray.hpp"

// The mapping library's first translation unit; the map core and the pose estimator add theirs.
static_assert(sizeof(cavemap::mapping::Vec3) == 3 * sizeof(double));
