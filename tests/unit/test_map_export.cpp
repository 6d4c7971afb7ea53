// Map exports (mapping/map_export.hpp): OctoMap .bt and .ot loaded back with OctoMap's own reader
// (liboctomap-dev) and compared cell by cell, the anchors' worked example byte for byte, and the
// PLY and XYZ contents parsed back.

#include <cstring>
#include <random>
#include <sstream>

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <octomap/AbstractOcTree.h>
#include <octomap/OcTree.h>

#include "cavemap/mapping/map_export.hpp"

namespace cavemap::mapping {
namespace {

OctreeMap random_export_map(unsigned seed) {
  OctreeMap m;
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> coord(-40, 39), value(0, 255);
  for (int i = 0; i < 6000; ++i) {
    m.set({coord(rng), coord(rng), coord(rng)}, static_cast<std::uint8_t>(value(rng)));
  }
  // A solid free block and a solid occupied block: eight agreeing siblings, pruned in .bt.
  for (int z = 100; z < 116; ++z) {
    for (int y = 0; y < 16; ++y) {
      for (int x = 0; x < 16; ++x) m.set({x, y, z}, x < 8 ? 20 : 230);
    }
  }
  return m;
}

std::string export_octomap(const MapSnapshot& s, OctomapFormat f, ExportResult* result = nullptr) {
  std::ostringstream out;
  auto r = write_octomap(s, out, f);
  EXPECT_TRUE(r) << r.error();
  if (result != nullptr && r) *result = *r;
  return out.str();
}

octomap::OcTreeKey octo_key(CellKey k) {
  std::uint16_t key[3];
  EXPECT_TRUE(octomap_key_of(k, key));
  return {key[0], key[1], key[2]};
}

TEST(OctomapExport, BinaryBtLoadsInOctomapCellForCell) {
  OctreeMap m = random_export_map(3);
  const MapSnapshot snap = m.snapshot();
  ExportResult r;
  std::istringstream in(export_octomap(snap, OctomapFormat::binary_bt, &r));
  octomap::OcTree tree(0.1);
  ASSERT_TRUE(tree.readBinary(in));  // false if "size" were not the node count exactly
  EXPECT_EQ(tree.size(), r.nodes);
  EXPECT_DOUBLE_EQ(tree.getResolution(), snap.resolution());
  std::uint64_t checked = 0;
  snap.for_each_brick([&](const BrickView<3>& b) {
    for (int i = 0; i < 512; ++i) {
      const CellKey k = MapSnapshot::Geometry::cell_at(b.key, i);
      const octomap::OcTreeNode* n = tree.search(octo_key(k));
      const std::uint8_t v = b.cells[i];
      if (v == kUnknownCell) {
        ASSERT_EQ(n, nullptr) << "unknown cells are omitted";
        continue;
      }
      ASSERT_NE(n, nullptr);
      // .bt stores the maximum-likelihood state: OctoMap's clamps, by the side of 0.5.
      EXPECT_EQ(tree.isNodeOccupied(n), v > kUnknownCell);
      EXPECT_FLOAT_EQ(n->getLogOdds(), v > kUnknownCell ? tree.getClampingThresMaxLog()
                                                        : tree.getClampingThresMinLog());
      ++checked;
    }
  });
  EXPECT_EQ(checked, snap.stats(true).known_cells);
  // The uniform blocks were pruned, as OctoMap's own writer would have: the unpruned .ot tree
  // has every one of their 4096 leaves (and the inner nodes above them).
  ExportResult full;
  (void)export_octomap(snap, OctomapFormat::full_ot, &full);
  EXPECT_LT(r.nodes + 4096, full.nodes);
}

TEST(OctomapExport, FullOtLoadsInOctomapWithEveryLogOdds) {
  OctreeMap m = random_export_map(4);
  const MapSnapshot snap = m.snapshot();
  std::istringstream in(export_octomap(snap, OctomapFormat::full_ot));
  std::unique_ptr<octomap::AbstractOcTree> base(octomap::AbstractOcTree::read(in));
  ASSERT_NE(base, nullptr);
  auto* tree = dynamic_cast<octomap::OcTree*>(base.get());
  ASSERT_NE(tree, nullptr);
  std::uint64_t checked = 0;
  snap.for_each_brick([&](const BrickView<3>& b) {
    for (int i = 0; i < 512; ++i) {
      const CellKey k = MapSnapshot::Geometry::cell_at(b.key, i);
      const octomap::OcTreeNode* n = tree->search(octo_key(k));
      if (b.cells[i] == kUnknownCell) {
        ASSERT_EQ(n, nullptr);
        continue;
      }
      ASSERT_NE(n, nullptr);
      EXPECT_FLOAT_EQ(n->getLogOdds(), static_cast<float>(snap.scale().log_odds(b.cells[i])));
      ++checked;
    }
  });
  EXPECT_EQ(checked, snap.stats(true).known_cells);
  // Inner nodes hold the maximum of their children (what updateInnerOccupancy computes).
  const octomap::OcTreeNode* root = tree->getRoot();
  ASSERT_NE(root, nullptr);
  float best = -1e9F;
  for (auto it = tree->begin_leafs(); it != tree->end_leafs(); ++it)
    best = std::max(best, it->getLogOdds());
  EXPECT_FLOAT_EQ(root->getLogOdds(), best);
}

TEST(OctomapExport, TheAnchorsWorkedExampleByteForByte) {
  // docs/method.md, "OctoMap's lattice and files": one occupied voxel at key (32768, 32768, 32768)
  // = cavemap cell 0.
  OctreeMap m;
  m.set({0, 0, 0}, 240);
  const MapSnapshot snap = m.snapshot();
  const std::string header =
      "# Octomap OcTree binary file\n"
      "# (feel free to add / change comments, but leave the first line as it is!)\n#\n"
      "id OcTree\nsize 17\nres 0.1\ndata\n";
  std::string bt(header);
  bt += std::string("\x00\xC0", 2);
  for (int i = 0; i < 14; ++i) bt += std::string("\x03\x00", 2);
  bt += std::string("\x02\x00", 2);
  EXPECT_EQ(export_octomap(snap, OctomapFormat::binary_bt), bt);

  m.set({0, 0, 0}, 20);  // a free voxel ends in 01 00
  const std::string free_bt = export_octomap(m.snapshot(), OctomapFormat::binary_bt);
  EXPECT_EQ(free_bt.substr(free_bt.size() - 2), std::string("\x01\x00", 2));

  // .ot: 17 × (float + bitmask); the root's mask 0x80, the inner ones 0x01, the leaf 0x00.
  const std::string ot = export_octomap(snap, OctomapFormat::full_ot);
  const std::string ot_header = "# Octomap OcTree file\n";
  ASSERT_EQ(ot.rfind(ot_header, 0), 0U);
  const std::string data = ot.substr(ot.find("data\n") + 5);
  ASSERT_EQ(data.size(), 85U);
  EXPECT_EQ(static_cast<unsigned char>(data[4]), 0x80);
  for (std::size_t i = 1; i < 16; ++i)
    EXPECT_EQ(static_cast<unsigned char>(data[i * 5 + 4]), 0x01) << i;
  EXPECT_EQ(static_cast<unsigned char>(data[84]), 0x00);
  float leaf;
  std::memcpy(&leaf, data.data() + 80, 4);
  EXPECT_FLOAT_EQ(leaf, static_cast<float>(snap.scale().log_odds(240)));
}

TEST(OctomapExport, CellsOutsideOctomapsCubeAreCountedNotWrapped) {
  OctreeMap m;
  m.set({0, 0, 0}, 200);
  m.set({40000, 0, 0}, 200);  // beyond +32767
  m.set({0, -32769, 0}, 10);  // beyond −32768
  ExportResult r;
  std::istringstream in(export_octomap(m.snapshot(), OctomapFormat::binary_bt, &r));
  EXPECT_EQ(r.outside_octomap, 2U);
  EXPECT_EQ(r.cells, 1U);
  octomap::OcTree tree(0.1);
  ASSERT_TRUE(tree.readBinary(in));
  EXPECT_EQ(tree.getNumLeafNodes(), 1U);
}

TEST(OctomapExport, AnEmptyMapIsAnEmptyTree) {
  OctreeMap m;
  std::istringstream in(export_octomap(m.snapshot(), OctomapFormat::binary_bt));
  octomap::OcTree tree(0.1);
  EXPECT_TRUE(tree.readBinary(in));
  EXPECT_EQ(tree.size(), 0U);
}

struct PlyVertex {
  float x, y, z;
  std::uint8_t r, g, b;
  float p;
  std::uint8_t value;
};

TEST(PointExport, PlyHoldsEveryOccupiedCellWithItsColourAndValue) {
  OctreeMap m;
  m.set({1, 2, 3}, 200);
  m.set({-5, 0, 7}, 129);
  m.set({0, 0, 0}, 100);  // free: not written
  m.set_anchor(GeoAnchor{45.5, -73.25, 12.0});
  const MapSnapshot snap = m.snapshot();
  std::ostringstream out;
  auto r = write_ply(snap, out);
  ASSERT_TRUE(r) << r.error();
  EXPECT_EQ(r->cells, 2U);
  const std::string file = out.str();
  const std::size_t end = file.find("end_header\n");
  ASSERT_NE(end, std::string::npos);
  const std::string header = file.substr(0, end);
  EXPECT_NE(header.find("format binary_little_endian 1.0\n"), std::string::npos);
  EXPECT_NE(header.find("element vertex 2\n"), std::string::npos);
  EXPECT_NE(header.find("lat 45.500000000 lon -73.250000000"), std::string::npos);
  const std::string body = file.substr(end + 11);
  constexpr std::size_t kVertex = 4 * 3 + 3 + 4 + 1;
  ASSERT_EQ(body.size(), 2 * kVertex);
  std::vector<PlyVertex> v(2);
  for (std::size_t i = 0; i < 2; ++i) {
    const char* p = body.data() + i * kVertex;
    std::memcpy(&v[i].x, p, 4);
    std::memcpy(&v[i].y, p + 4, 4);
    std::memcpy(&v[i].z, p + 8, 4);
    v[i].r = static_cast<std::uint8_t>(p[12]);
    v[i].g = static_cast<std::uint8_t>(p[13]);
    v[i].b = static_cast<std::uint8_t>(p[14]);
    std::memcpy(&v[i].p, p + 15, 4);
    v[i].value = static_cast<std::uint8_t>(p[19]);
  }
  std::sort(v.begin(), v.end(), [](const PlyVertex& a, const PlyVertex& b) { return a.x < b.x; });
  EXPECT_FLOAT_EQ(v[0].x, -0.45F);
  EXPECT_FLOAT_EQ(v[0].z, 0.75F);
  EXPECT_EQ(v[0].value, 129);
  EXPECT_FLOAT_EQ(v[1].x, 0.15F);
  EXPECT_FLOAT_EQ(v[1].y, 0.25F);
  EXPECT_FLOAT_EQ(v[1].z, 0.35F);
  EXPECT_EQ(v[1].value, 200);
  EXPECT_FLOAT_EQ(v[1].p, static_cast<float>(snap.scale().probability(200)));
  const Rgb c = probability_colour(snap.scale().probability(200));
  EXPECT_EQ(v[1].r, c.r);
  EXPECT_EQ(v[1].g, c.g);
  EXPECT_EQ(v[1].b, c.b);
}

TEST(PointExport, XyzHasOneLinePerOccupiedCellAboveTheThreshold) {
  OctreeMap m;
  m.set({1, 2, 3}, 200);
  m.set({4, 5, 6}, 140);
  m.set({0, 0, 0}, 100);
  const MapSnapshot snap = m.snapshot();
  std::ostringstream out;
  PointExportOptions o;
  o.threshold = 0.6;  // keeps 200 (p 0.90), drops 140 (p 0.59)
  auto r = write_xyz(snap, out, o);
  ASSERT_TRUE(r) << r.error();
  EXPECT_EQ(out.str(), fmt::format("0.150 0.250 0.350 {:.4f}\n", snap.scale().probability(200)));
}

TEST(ColourMap, IsMonotoneInBrightnessFromFreeToOccupied) {
  int last = -1;
  for (int i = 0; i <= 100; ++i) {
    const Rgb c = probability_colour(i / 100.0);
    const int lum = 299 * c.r + 587 * c.g + 114 * c.b;
    EXPECT_GT(lum, last) << i;
    last = lum;
  }
}

}  // namespace
}  // namespace cavemap::mapping
