#include "geometry_transform.hpp"

namespace cavemap::tools::geo {
namespace {

bool transform_curve(OGRSimpleCurve& c, const PointMap& f) {
  for (int i = 0; i < c.getNumPoints(); ++i) {
    const auto p = f({c.getX(i), c.getY(i), c.getZ(i)});
    if (!p) return false;
    c.setPoint(i, p->x, p->y, p->z);
  }
  return true;
}

bool transform_polygon(OGRPolygon& p, const PointMap& f) {
  if (p.getExteriorRing() != nullptr && !transform_curve(*p.getExteriorRing(), f)) return false;
  for (int i = 0; i < p.getNumInteriorRings(); ++i) {
    if (!transform_curve(*p.getInteriorRing(i), f)) return false;
  }
  return true;
}

}  // namespace

bool transform_points(OGRGeometry& g, const PointMap& f) {
  switch (wkbFlatten(g.getGeometryType())) {
    case wkbPoint: {
      auto& p = *g.toPoint();
      const auto q = f({p.getX(), p.getY(), p.getZ()});
      if (!q) return false;
      p.setX(q->x);
      p.setY(q->y);
      p.setZ(q->z);
      return true;
    }
    case wkbLineString:
      return transform_curve(*g.toLineString(), f);
    case wkbPolygon:
      return transform_polygon(*g.toPolygon(), f);
    case wkbMultiLineString:
    case wkbMultiPolygon:
    case wkbMultiPoint:
    case wkbGeometryCollection: {
      auto& c = *g.toGeometryCollection();
      for (int i = 0; i < c.getNumGeometries(); ++i) {
        if (!transform_points(*c.getGeometryRef(i), f)) return false;
      }
      return true;
    }
    default:
      return false;
  }
}

}  // namespace cavemap::tools::geo
