// The `output:` mapping: defaults, intervals to steps, strict keys.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "io/output_plan.hpp"

namespace seeddem {
namespace {

InputNode parse(const std::string& yaml) {
  const auto path = std::filesystem::temp_directory_path() /
                    ("seeddem_output_plan_" + std::to_string(::getpid()) + ".yaml");
  std::ofstream(path) << yaml;
  InputNode root = InputNode::load(path.string(), {});
  std::filesystem::remove(path);
  return root;
}

TEST(OutputPlan, DefaultsWithoutAnOutputBlock) {
  const InputNode root = parse("scene: {name: x}\n");
  const OutputPlan p = parse_output_plan(root, 1e-4);
  EXPECT_TRUE(p.hdf5);
  EXPECT_TRUE(p.vtk);
  EXPECT_EQ(p.snapshot_every, 500);  // 0.05 s / 1e-4 s
  EXPECT_EQ(p.vtk_every, 500);
  EXPECT_EQ(p.checkpoint_every, 1000);  // 0.1 s
  EXPECT_EQ(p.checkpoints_kept, 2);
}

TEST(OutputPlan, ReadsEveryKey) {
  const InputNode root = parse(
      "output:\n  snapshot_interval: 0.01\n  compression: 0\n  snapshots: false\n"
      "  vtk: {enabled: false, interval: 0.02, fields: [id, force]}\n"
      "  checkpoint: {interval: 0.0, keep: 3}\n");
  const OutputPlan p = parse_output_plan(root, 1e-3);
  root.finish();
  EXPECT_FALSE(p.hdf5);
  EXPECT_FALSE(p.vtk);
  EXPECT_EQ(p.snapshot_every, 10);
  EXPECT_EQ(p.vtk_every, 20);
  EXPECT_EQ(p.vtk_fields, (std::vector<std::string>{"id", "force"}));
  EXPECT_EQ(p.checkpoint_every, 0);  // only at the end
  EXPECT_EQ(p.checkpoints_kept, 3);
  EXPECT_EQ(p.compression, 0);
}

TEST(OutputPlan, VtkIntervalDefaultsToTheSnapshotInterval) {
  const InputNode root = parse("output: {snapshot_interval: 0.2, vtk: {enabled: true}}\n");
  EXPECT_EQ(parse_output_plan(root, 0.1).vtk_every, 2);
}

TEST(OutputPlan, AScenesVtkDefaultAppliesOnlyWhereTheInputIsSilent) {
  // The tray's vibration period (11 Hz: 0.0909 s) at dt = 1e-4 s: 909 steps.
  const double period = 1.0 / 11.0;
  EXPECT_EQ(parse_output_plan(parse("scene: {name: x}\n"), 1e-4, period).vtk_every, 909);
  EXPECT_EQ(parse_output_plan(parse("scene: {name: x}\n"), 1e-4, period).snapshot_every, 500);
  EXPECT_EQ(parse_output_plan(parse("output: {compression: 1}\n"), 1e-4, period).vtk_every, 909);
  EXPECT_EQ(parse_output_plan(parse("output: {vtk: {enabled: true}}\n"), 1e-4, period).vtk_every,
            909);
  // The input's intervals win.
  EXPECT_EQ(parse_output_plan(parse("output: {snapshot_interval: 0.02}\n"), 1e-4, period).vtk_every,
            200);
  EXPECT_EQ(parse_output_plan(parse("output: {vtk: {interval: 0.01}}\n"), 1e-4, period).vtk_every,
            100);
  // No scene default: the snapshot interval.
  EXPECT_EQ(parse_output_plan(parse("output: {compression: 1}\n"), 1e-4).vtk_every, 500);
}

TEST(OutputPlan, RejectsUnknownKeysFieldsAndRanges) {
  EXPECT_THROW(parse_output_plan(parse("output: {snapshot_intervall: 0.1}\n"), 1e-3), InputError);
  EXPECT_THROW(parse_output_plan(parse("output: {vtk: {fields: [speed]}}\n"), 1e-3), InputError);
  EXPECT_THROW(parse_output_plan(parse("output: {compression: 12}\n"), 1e-3), InputError);
  EXPECT_THROW(parse_output_plan(parse("output: {checkpoint: {keep: 0}}\n"), 1e-3), InputError);
  EXPECT_THROW(parse_output_plan(parse("output: {snapshot_interval: -1}\n"), 1e-3), InputError);
}

}  // namespace
}  // namespace seeddem
