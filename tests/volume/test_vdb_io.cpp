// Round trips and bad-input handling of .vdb volumes.

#include <gtest/gtest.h>

#include <openvdb/openvdb.h>

#include <fstream>
#include <string>

#include "Expect.h"
#include "TempDir.h"
#include "base/Error.h"
#include "volume/VdbIO.h"

namespace simulcap {
namespace {

using test::expectInputError;
using test::readBytes;
using test::TempDir;
using test::writeBytes;
namespace fs = std::filesystem;

/// @brief A small TSDF-like narrow band: value(i, j, k) = 0.001 * (i - 2j + 3k).
openvdb::FloatGrid::Ptr makeTsdf() {
  auto grid = openvdb::FloatGrid::create(/*background=*/0.03f);
  grid->setName("tsdf");
  grid->setTransform(openvdb::math::Transform::createLinearTransform(0.005));
  auto acc = grid->getAccessor();
  for (int i = -5; i < 20; ++i) {
    for (int j = 0; j < 9; ++j) {
      for (int k = 100; k < 104; ++k) acc.setValue({i, j, k}, 0.001f * (i - 2 * j + 3 * k));
    }
  }
  return grid;
}

openvdb::Vec3SGrid::Ptr makeColour() {
  auto grid = openvdb::Vec3SGrid::create(openvdb::Vec3s(0, 0, 0));
  grid->setName("colour");
  grid->tree().setValue({1, 2, 3}, openvdb::Vec3s(0.25f, 0.5f, 1.0f));
  return grid;
}

openvdb::MetaMap makeMetadata() {
  openvdb::MetaMap meta;
  meta.insertMeta("stage", openvdb::StringMetadata("fuse"));
  meta.insertMeta("voxel_size", openvdb::FloatMetadata(0.005f));
  meta.insertMeta("frames", openvdb::Int32Metadata(120));
  return meta;
}

TEST(VdbIO, GridsAndMetadataRoundTrip) {
  TempDir dir;
  const auto tsdf = makeTsdf();
  writeVdb(dir / "tsdf.vdb", {tsdf, makeColour()}, makeMetadata());
  const VdbGrids file = readVdb(dir / "tsdf.vdb");
  ASSERT_EQ(file.grids.size(), 2u);

  const auto back = requireGrid<openvdb::FloatGrid>(file, "tsdf");
  EXPECT_EQ(back->background(), 0.03f);
  EXPECT_EQ(back->voxelSize(), openvdb::Vec3d(0.005));
  EXPECT_EQ(back->activeVoxelCount(), tsdf->activeVoxelCount());
  auto acc = back->getConstAccessor();
  for (auto it = tsdf->cbeginValueOn(); it; ++it) {
    EXPECT_EQ(acc.getValue(it.getCoord()), *it) << it.getCoord();
    EXPECT_TRUE(acc.isValueOn(it.getCoord()));
  }
  EXPECT_EQ(acc.getValue({1000, 0, 0}), 0.03f);
  const auto colour = requireGrid<openvdb::Vec3SGrid>(file, "colour");
  EXPECT_EQ(colour->tree().getValue({1, 2, 3}), openvdb::Vec3s(0.25f, 0.5f, 1.0f));

  EXPECT_EQ(requireMetadata<std::string>(file, "stage"), "fuse");
  EXPECT_EQ(requireMetadata<float>(file, "voxel_size"), 0.005f);
  EXPECT_EQ(requireMetadata<int32_t>(file, "frames"), 120);
}

TEST(VdbIO, ReadsOneNamedGrid) {
  TempDir dir;
  writeVdb(dir / "parsing.vdb", {makeTsdf(), makeColour()});
  const auto colour = readVdbGrid<openvdb::Vec3SGrid>(dir / "parsing.vdb", "colour");
  EXPECT_EQ(colour->tree().getValue({1, 2, 3}), openvdb::Vec3s(0.25f, 0.5f, 1.0f));
  expectInputError([&] { readVdbGrid<openvdb::FloatGrid>(dir / "parsing.vdb", "labels"); },
                   dir / "parsing.vdb", "grid 'labels' is missing (grids: colour, tsdf)");
}

TEST(VdbIO, MissingOrMistypedGridAndMetadataNameTheFile) {
  TempDir dir;
  writeVdb(dir / "tsdf.vdb", {makeTsdf()}, makeMetadata());
  const VdbGrids file = readVdb(dir / "tsdf.vdb");
  expectInputError([&] { requireGrid<openvdb::FloatGrid>(file, "weight"); }, dir / "tsdf.vdb",
                   "grid 'weight' is missing (grids: tsdf)");
  expectInputError([&] { requireGrid<openvdb::Vec3SGrid>(file, "tsdf"); }, dir / "tsdf.vdb",
                   "grid 'tsdf' is of type float, expected vec3s");
  expectInputError([&] { requireMetadata<float>(file, "stage"); }, dir / "tsdf.vdb",
                   "metadata 'stage' is of type string, expected float");
  expectInputError([&] { requireMetadata<float>(file, "nothing"); }, dir / "tsdf.vdb",
                   "metadata 'nothing' is missing");
}

TEST(VdbIO, WritesAreDeterministic) {
  TempDir dir;
  writeVdb(dir / "a.vdb", {makeTsdf(), makeColour()}, makeMetadata());
  writeVdb(dir / "b.vdb", {makeTsdf(), makeColour()}, makeMetadata());
  EXPECT_TRUE(readBytes(dir / "a.vdb") == readBytes(dir / "b.vdb")) << "same grids, other bytes";
  writeVdb(dir / "c.vdb", {makeTsdf()}, makeMetadata());  // other content, other UUID
  EXPECT_NE(readBytes(dir / "a.vdb").substr(21, 36), readBytes(dir / "c.vdb").substr(21, 36));
  EXPECT_EQ(std::distance(fs::directory_iterator(dir.path()), fs::directory_iterator()), 3);
}

TEST(VdbIO, RejectsMissingCorruptAndTruncatedFiles) {
  TempDir dir;
  expectInputError([&] { readVdb(dir / "missing.vdb"); }, dir / "missing.vdb", "missing");
  writeBytes(dir / "garbage.vdb", std::string(200, 'x'));
  expectInputError([&] { readVdb(dir / "garbage.vdb"); }, dir / "garbage.vdb", "not a VDB file");
  writeVdb(dir / "good.vdb", {makeTsdf(), makeColour()}, makeMetadata());
  const std::string bytes = readBytes(dir / "good.vdb");
  // Cut inside the header, the file metadata, a grid descriptor, and each grid's data.
  for (std::size_t keep : {std::size_t(30), std::size_t(70), std::size_t(200), bytes.size() / 3,
                           bytes.size() - 50, bytes.size() - 1}) {
    writeBytes(dir / "truncated.vdb", bytes.substr(0, keep));
    expectInputError([&] { readVdb(dir / "truncated.vdb"); }, dir / "truncated.vdb",
                     "truncated VDB file");
  }
}

TEST(VdbIO, WriterRejectsUnnamedOrDuplicateGrids) {
  TempDir dir;
  auto unnamed = openvdb::FloatGrid::create();
  EXPECT_THROW(writeVdb(dir / "a.vdb", {unnamed}), std::invalid_argument);
  EXPECT_THROW(writeVdb(dir / "b.vdb", {makeTsdf(), makeTsdf()}), std::invalid_argument);
  EXPECT_FALSE(fs::exists(dir / "a.vdb"));
}

}  // namespace
}  // namespace simulcap
