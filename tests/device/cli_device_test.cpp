// The device commands end to end: `record` and `calibrate` against the emulator on a
// real pty, with a take fitted to real CMU motion and the scripted calibration
// performance; and their usage errors.
#include <gtest/gtest.h>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "cli/run_cli.hpp"
#include "core/file.hpp"
#include "device/device_test_util.hpp"
#include "io/motion_file.hpp"
#include "puppet/retarget.hpp"
#include "support/data.hpp"

namespace ps {
namespace {

using test::RunningEmulator;
using test::temp_link;

std::filesystem::path temp_file(const std::string& name) {
  return std::filesystem::temp_directory_path() / (std::to_string(::getpid()) + "_" + name);
}

// Two seconds of CMU subject 2's walk, fitted onto the puppet.
Take walk_take() {
  auto clip = read_motion(test::cmu("asf-amc/02/02_01.amc"));
  EXPECT_TRUE(clip) << clip.error().describe();
  if (!clip) return {};
  auto take = take_from_human_clip(*clip);
  EXPECT_TRUE(take) << take.error().describe();
  if (!take) return {};
  Take cut;
  for (int k = 0; k < take->samples() && take->times_s[k] <= 2.0; ++k) {
    cut.times_s.push_back(take->times_s[k]);
    cut.poses.push_back(take->poses[k]);
  }
  return cut;
}

TEST(DeviceCli, UsageErrors) {
  EXPECT_EQ(run("record --calib x.json -o out.take.csv").status, 2);  // no --device
  EXPECT_EQ(run("emulate").status, 2);                                  // neither --take nor --script
  auto r = run("emulate --take no-such.take.csv");
  EXPECT_EQ(r.status, 4) << r.err;
  EXPECT_NE(r.err.find("no-such.take.csv"), std::string::npos) << r.err;
  r = run("record --device " + temp_link("absent_") + " --calib no-such-calib.json -o x.take.csv --auto");
  EXPECT_EQ(r.status, 4) << r.err;
  EXPECT_NE(r.err.find("no-such-calib.json"), std::string::npos) << r.err;
  r = run("query --db x.db --device /dev/null");
  EXPECT_EQ(r.status, 2) << r.err;
  EXPECT_NE(r.err.find("--calib"), std::string::npos) << r.err;
}

TEST(DeviceCli, RecordNoDeviceIsAClearIoError) {
  const auto calib = temp_file("calib_nodevice.json");
  ASSERT_TRUE(write_calibration(test::test_calibration(), calib));
  const auto r = run("record --device " + temp_link("absent_") + " --calib " + calib.string() +
                     " -o x.take.csv --auto --timeout 0.5 </dev/null");
  EXPECT_EQ(r.status, 4) << r.err;
  EXPECT_NE(r.err.find("no HELLO"), std::string::npos) << r.err;
  std::filesystem::remove(calib);
}

TEST(DeviceCli, RecordFromTheEmulatorGivesBackTheTake) {
  const Take source = walk_take();
  ASSERT_GT(source.samples(), 100);
  EmulatorOptions o;
  o.take = source;
  o.calibration = test::test_calibration();
  o.lead_in_s = 0.5;
  o.link = temp_link("ps_record_");
  RunningEmulator emu(o);
  ASSERT_TRUE(emu.emulator);
  const auto calib = temp_file("calib_record.json");
  const auto out = temp_file("recorded.take.csv");
  ASSERT_TRUE(write_calibration(o.calibration, calib));
  const auto r = run("record --device " + o.link + " --calib " + calib.string() + " -o " + out.string() +
                     " --auto </dev/null");
  ASSERT_EQ(r.status, 0) << r.err;
  auto recorded = read_take(out);
  ASSERT_TRUE(recorded) << recorded.error().describe();
  // It holds the whole walk (2 s at 60 Hz), plus short still ends.
  EXPECT_GE(recorded->samples(), 115);
  EXPECT_LE(recorded->samples(), 200);
  const double duration = recorded->times_s.back();
  EXPECT_GT(duration, recorded->samples() / 60.0 * 0.5);
  EXPECT_LT(duration, recorded->samples() / 60.0 * 2.0);
  // Frame k of the stream is the source at k / 60 - lead-in: find the offset and
  // compare every sample, within the calibration's quantisation.
  const Calibration& c = o.calibration;
  auto expected = [&](int frame) { return take_pose_at(source, frame / 60.0 - o.lead_in_s); };
  int best = -1;
  double best_error = 1e9;
  for (int offset = 0; offset < 120; ++offset) {
    double worst = 0;
    for (int i = 0; i < recorded->samples() && worst < best_error; ++i) {
      const PuppetPose want = expected(i + offset);
      for (int a = 0; a < kPotCount; ++a) {
        worst = std::max(worst, std::abs(puppet_angle(recorded->poses[i], a) - puppet_angle(want, a)) /
                                    c.pots[a].gain_deg_per_count);
      }
    }
    if (worst < best_error) best_error = worst, best = offset;
  }
  EXPECT_LE(best_error, 0.5 + 1e-6) << "in counts, at offset " << best;  // rounding to a count
  double torso_error = 0;
  for (int i = 0; i < recorded->samples(); ++i) {
    torso_error = std::max(torso_error, recorded->poses[i].torso.angularDistance(expected(i + best).torso));
  }
  EXPECT_LT(torso_error, 4.0 / PUPPET_QUAT_SCALE);
  std::filesystem::remove(calib);
  std::filesystem::remove(out);
}

// The puppet unplugged for a while during `record`: the take keeps what came before
// and after, the stretch without samples is marked in the file, and the user is told.
TEST(DeviceCli, RecordMarksADisconnectAsAGapAndSaysSo) {
  EmulatorOptions o;
  o.take = walk_take();
  o.calibration = test::test_calibration();
  o.loop = true;  // keeps moving, so only --max-seconds ends the recording
  o.lead_in_s = 0.3;
  o.disconnect_after_s = 1.2;
  o.reconnect_after_s = 0.6;
  o.link = temp_link("ps_record_gap_");
  RunningEmulator emu(o);
  ASSERT_TRUE(emu.emulator);
  const auto calib = temp_file("calib_record_gap.json");
  const auto out = temp_file("recorded_gap.take.csv");
  ASSERT_TRUE(write_calibration(o.calibration, calib));
  const auto r = run("record --device " + o.link + " --calib " + calib.string() + " -o " + out.string() +
                     " --auto --max-seconds 3 </dev/null");
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(emu.emulator->stats().disconnects, 1);
  EXPECT_NE(r.err.find("warning: the take has 1 gap"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("the device was disconnected 1 time"), std::string::npos) << r.err;
  auto recorded = read_take(out);
  ASSERT_TRUE(recorded) << recorded.error().describe();
  // The longest step between samples is the disconnect (at least the time away).
  double longest = 0, at = 0;
  for (int i = 1; i < recorded->samples(); ++i) {
    const double step = recorded->times_s[i] - recorded->times_s[i - 1];
    if (step > longest) longest = step, at = recorded->times_s[i - 1];
  }
  EXPECT_GE(longest, o.reconnect_after_s);
  auto file = read_file(out);
  ASSERT_TRUE(file) << file.error().describe();
  const std::string& text = *file;
  const std::string mark = fmt::format("# gap: no samples for {:.3f} s, from {:.3f} s", longest, at);
  EXPECT_NE(text.find(mark), std::string::npos) << text.substr(0, 2000);
  std::filesystem::remove(calib);
  std::filesystem::remove(out);
}

TEST(DeviceCli, CalibrateAgainstTheEmulatorFindsItsCalibration) {
  EmulatorOptions o;
  o.take = calibration_performance(0.7, 0.3);
  o.calibration = test::test_calibration();
  o.speed = 10;
  o.link = temp_link("ps_calibrate_");
  RunningEmulator emu(o);
  ASSERT_TRUE(emu.emulator);
  const auto out = temp_file("calibrated.json");
  const auto r = run("calibrate --device " + o.link + " -o " + out.string() + " --still 0.4 </dev/null");
  ASSERT_EQ(r.status, 0) << r.err;
  auto got = read_calibration(out);
  ASSERT_TRUE(got) << got.error().describe();
  for (int i = 0; i < kPotCount; ++i) {
    EXPECT_NEAR(got->pots[i].offset_raw, o.calibration.pots[i].offset_raw, 1.0) << i;
    EXPECT_EQ(got->pots[i].sign, o.calibration.pots[i].sign) << i;
    EXPECT_NEAR(got->pots[i].gain_deg_per_count / o.calibration.pots[i].gain_deg_per_count, 1.0, 5e-3) << i;
  }
  EXPECT_LT(got->orientation_offset.angularDistance(o.calibration.orientation_offset), 2e-3);
  EXPECT_EQ(got->device_name, "emulated puppet");
  // The reversed pots (sign -1) were pointed out, and nothing was called dead or saturated.
  EXPECT_NE(r.err.find("r_knee_flex: the reading fell"), std::string::npos) << r.err;
  EXPECT_EQ(r.err.find("did not move"), std::string::npos) << r.err;
  EXPECT_EQ(r.err.find("saturated"), std::string::npos) << r.err;
  std::filesystem::remove(out);
}

}  // namespace
}  // namespace ps

namespace ps {
namespace {

// query --device: one performance recorded from the emulator (CMU 02_01's walk,
// fitted onto the puppet) and ranked against an index of subject 2's clips.
TEST(DeviceCli, QueryFromTheEmulatorRanksTheIndex) {
  const auto dir = temp_file("query_index");
  std::filesystem::create_directories(dir);
  const std::string db = (dir / "index.db").string();
  const CliRun import = run("import --db " + db + " " + test::cmu("asf-amc/02").string() + " -j 2");
  ASSERT_EQ(import.status, 0) << import.err;
  EmulatorOptions o;
  o.take = walk_take();
  o.calibration = test::test_calibration();
  o.lead_in_s = 0.3;
  o.link = temp_link("ps_query_");
  RunningEmulator emu(o);
  ASSERT_TRUE(emu.emulator);
  const auto calib = dir / "calib.json";
  const auto saved = dir / "performance.take.csv";
  ASSERT_TRUE(write_calibration(o.calibration, calib));
  const CliRun r = run("query --db " + db + " --device " + o.link + " --calib " + calib.string() +
                       " --auto --json --top 3 --save " + saved.string() + " </dev/null");
  ASSERT_EQ(r.status, 0) << r.err;
  const auto hits = nlohmann::json::parse(r.out);
  ASSERT_EQ(hits.size(), 3u);
  EXPECT_EQ(hits[0]["rank"], 1);
  // The walk it was fitted from is among the best matches.
  bool found = false;
  for (const auto& hit : hits) found |= hit["clip"].get<std::string>().find("02_01.amc") != std::string::npos;
  EXPECT_TRUE(found) << r.out;
  auto take = read_take(saved);
  ASSERT_TRUE(take) << take.error().describe();
  EXPECT_GE(take->samples(), 115);
  std::printf("query --device: top hit %s frames %d-%d (%s)\n", hits[0]["clip"].get<std::string>().c_str(),
              hits[0]["start_frame"].get<int>(), hits[0]["end_frame"].get<int>(),
              hits[0]["description"].get<std::string>().c_str());
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace ps
