// The live session against the emulator on real pseudo-terminals: clean streams,
// fault injection (garbage, corrupted and dropped frames), unplug and re-plug, and
// no trust before the HELLO. Every accepted frame is checked against what the
// emulator must have sent for that device time, so a corrupted frame that got
// through would show. Short real-time runs; time bounds are generous.
#include "device/device_session.hpp"

#include <fcntl.h>
#include <poll.h>
#include <termios.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <condition_variable>
#include <filesystem>
#include <thread>

#include "device/device_test_util.hpp"
#include "device/emulator.hpp"

using ps::test::RunningEmulator;
using ps::test::temp_link;

namespace ps {
namespace {

using namespace std::chrono_literals;

// A take that keeps every pot moving, so each frame differs from its neighbours.
Take moving_take() {
  Take take;
  for (int k = 0; k < 240; ++k) {
    const double t = k / 60.0;
    PuppetPose pose;
    for (int i = 0; i < kPotCount; ++i) puppet_angle(pose, i) = 60 * std::sin(t * (1 + 0.3 * i) + i);
    pose.torso = Quat(Eigen::AngleAxisd(0.5 * std::sin(t), Vec3(0.3, 1, 0.2).normalized()));
    take.times_s.push_back(t);
    take.poses.push_back(pose);
  }
  return take;
}

// Collects what a session delivers.
struct Collector {
  std::mutex mutex;
  std::condition_variable changed;
  std::vector<DeviceFrame> frames;
  std::vector<DeviceStatus> statuses;
  void attach(DeviceSession& session) {
    session.subscribe([this](const DeviceFrame& f) {
      std::lock_guard lock(mutex);
      frames.push_back(f);
      changed.notify_all();
    });
    session.on_status([this](const DeviceStatus& s) {
      std::lock_guard lock(mutex);
      statuses.push_back(s);
      changed.notify_all();
    });
  }
  bool wait_frames(std::size_t count, std::chrono::milliseconds timeout) {
    std::unique_lock lock(mutex);
    return changed.wait_for(lock, timeout, [&] { return frames.size() >= count; });
  }
};

// The sample the emulator sends at device time t_us, from the take it plays.
puppet_sample expected_sample(const EmulatorOptions& o, std::uint32_t time_us) {
  const double frame = std::round(time_us * o.rate_hz / 1e6);
  return o.calibration.sample(take_pose_at(o.take, frame / o.rate_hz - o.lead_in_s), time_us);
}

void expect_true_frames(const std::vector<DeviceFrame>& frames, const EmulatorOptions& o) {
  for (const DeviceFrame& f : frames) {
    const puppet_sample want = expected_sample(o, f.device_time_us);
    ASSERT_EQ(0, std::memcmp(want.pots, f.raw.pots, sizeof want.pots)) << "frame at " << f.device_time_us;
    ASSERT_EQ(0, std::memcmp(want.quat, f.raw.quat, sizeof want.quat)) << "frame at " << f.device_time_us;
  }
}

EmulatorOptions base_options(const char* link) {
  EmulatorOptions o;
  o.take = moving_take();
  o.calibration = test::test_calibration();
  o.rate_hz = 200;  // more frames in less time
  o.link = temp_link(link);
  return o;
}

TEST(DeviceSession, ANonexistentPortIsReportedAndRetried) {
  SessionOptions options;
  options.port = temp_link("no_such_port");
  options.min_backoff = 20ms;
  options.max_backoff = 40ms;
  DeviceSession session(options);
  Collector c;
  c.attach(session);
  session.start();
  std::this_thread::sleep_for(200ms);
  session.stop();
  std::lock_guard lock(c.mutex);
  int refused = 0;
  for (const auto& s : c.statuses) {
    if (s.state == DeviceState::disconnected && s.message.find("cannot open") != std::string::npos) ++refused;
  }
  EXPECT_GE(refused, 2);
  EXPECT_EQ(c.statuses.back().state, DeviceState::stopped);
}

TEST(DeviceSession, CleanStreamDeliversCalibratedFramesInOrder) {
  const EmulatorOptions o = base_options("ps_clean_");
  RunningEmulator emu(o);
  ASSERT_TRUE(emu.emulator);
  DeviceSession session({.port = o.link, .calibration = o.calibration});
  Collector c;
  c.attach(session);
  session.start();
  ASSERT_TRUE(c.wait_frames(150, 5s));
  session.stop();
  std::lock_guard lock(c.mutex);
  expect_true_frames(c.frames, o);
  for (std::size_t k = 1; k < c.frames.size(); ++k) {
    EXPECT_EQ(c.frames[k].sequence, static_cast<std::uint16_t>(c.frames[k - 1].sequence + 1));
    EXPECT_GE(c.frames[k].host_time, c.frames[k - 1].host_time);
  }
  // Calibrated angles are those of the take (within one count).
  const DeviceFrame& f = c.frames[100];
  const PuppetPose want = take_pose_at(o.take, f.device_time_us / 1e6);
  for (int i = 0; i < kPotCount; ++i) {
    EXPECT_NEAR(puppet_angle(f.pose, i), puppet_angle(want, i), o.calibration.pots[i].gain_deg_per_count);
  }
  EXPECT_LT(f.pose.torso.angularDistance(want.torso), 1e-3);
  const DeviceStatus s = session.status();
  EXPECT_EQ(s.decoder.dropped_frames, 0u);
  EXPECT_EQ(s.decoder.bad_frames, 0u);
  bool connected = false;
  for (const auto& st : c.statuses) {
    if (st.state == DeviceState::connected && st.hello) {
      connected = true;
      EXPECT_EQ(hello_name(*st.hello), "emulated puppet");
    }
  }
  EXPECT_TRUE(connected);
}

TEST(DeviceSession, FaultsNeverLetACorruptedFrameThrough) {
  EmulatorOptions o = base_options("ps_faults_");
  o.garbage_rate = 0.1;
  o.corrupt_rate = 0.1;
  o.drop_rate = 0.05;
  o.seed = 42;
  RunningEmulator emu(o);
  ASSERT_TRUE(emu.emulator);
  DeviceSession session({.port = o.link, .calibration = o.calibration});
  Collector c;
  c.attach(session);
  session.start();
  ASSERT_TRUE(c.wait_frames(300, 8s));
  session.stop();
  std::lock_guard lock(c.mutex);
  expect_true_frames(c.frames, o);
  const DeviceStatus s = session.status();
  EXPECT_GT(s.decoder.bad_frames, 10u);
  EXPECT_GT(s.decoder.dropped_frames, 10u);
  // Every frame lost is accounted for by a gap in the sequence numbers.
  std::uint64_t gaps = 0;
  for (std::size_t k = 1; k < c.frames.size(); ++k) {
    gaps += static_cast<std::uint16_t>(c.frames[k].sequence - c.frames[k - 1].sequence - 1);
  }
  EXPECT_LE(gaps, s.decoder.dropped_frames);
  // Nearly all frames that were neither dropped nor spoiled arrive.
  const double kept = static_cast<double>(c.frames.size()) / static_cast<double>(c.frames.size() + gaps);
  EXPECT_GT(kept, 0.7);
  std::printf("faults: %zu frames accepted, %llu bad frames, %llu dropped, %.1f%% kept\n", c.frames.size(),
              static_cast<unsigned long long>(s.decoder.bad_frames),
              static_cast<unsigned long long>(s.decoder.dropped_frames), 100 * kept);
}

// A frame whose CRC is sound but whose pot reads above full scale (no sound firmware
// sends one) is rejected, counted and reported, never turned into a 983-degree angle.
TEST(DeviceSession, PotsAboveFullScaleAreRejectedAndCounted) {
  EmulatorOptions o = base_options("ps_overscale_");
  o.over_scale_rate = 0.2;
  o.seed = 7;
  RunningEmulator emu(o);
  ASSERT_TRUE(emu.emulator);
  DeviceSession session({.port = o.link, .calibration = o.calibration});
  Collector c;
  c.attach(session);
  session.start();
  ASSERT_TRUE(c.wait_frames(300, 8s));
  session.stop();
  const std::uint64_t sent = emu.emulator->stats().over_scale;
  std::lock_guard lock(c.mutex);
  expect_true_frames(c.frames, o);  // an accepted over-scale frame would differ from the take
  for (const DeviceFrame& f : c.frames) {
    for (const std::uint16_t raw : f.raw.pots) ASSERT_LE(raw, PUPPET_POT_FULL_SCALE);
  }
  const DeviceStatus s = session.status();
  EXPECT_GT(s.out_of_range, c.frames.size() / 10);  // about 1 in 5 of all frames
  EXPECT_LE(s.out_of_range, sent);
  bool reported = false;
  for (const auto& status : c.statuses) reported |= status.message.find("above full scale") != std::string::npos;
  EXPECT_TRUE(reported);
}

TEST(DeviceSession, SurvivesUnplugAndReplug) {
  EmulatorOptions o = base_options("ps_replug_");
  o.disconnect_after_s = 0.4;
  o.reconnect_after_s = 0.3;
  RunningEmulator emu(o);
  ASSERT_TRUE(emu.emulator);
  SessionOptions options{.port = o.link, .calibration = o.calibration};
  options.min_backoff = 50ms;
  DeviceSession session(options);
  Collector c;
  c.attach(session);
  session.start();
  ASSERT_TRUE(c.wait_frames(20, 3s));
  // Wait for the loss and then for frames from the new device.
  std::size_t before = 0;
  {
    std::unique_lock lock(c.mutex);
    ASSERT_TRUE(c.changed.wait_for(lock, 3s, [&] {
      for (const auto& s : c.statuses) if (s.state == DeviceState::disconnected) return true;
      return false;
    }));
    before = c.frames.size();
  }
  ASSERT_TRUE(c.wait_frames(before + 60, 5s));
  session.stop();
  std::lock_guard lock(c.mutex);
  EXPECT_GE(session.status().reconnects, 1);
  EXPECT_EQ(emu.emulator->stats().disconnects, 1);
  // The device restarted: its clock and numbers start again, and every frame is true.
  bool restarted = false;
  for (std::size_t k = 1; k < c.frames.size(); ++k) restarted |= c.frames[k].device_time_us < c.frames[k - 1].device_time_us;
  EXPECT_TRUE(restarted);
  expect_true_frames(c.frames, o);
  std::vector<DeviceState> order;
  for (const auto& s : c.statuses) if (order.empty() || order.back() != s.state) order.push_back(s.state);
  const auto first_loss = std::find(order.begin(), order.end(), DeviceState::disconnected);
  ASSERT_NE(first_loss, order.end());
  EXPECT_NE(std::find(first_loss, order.end(), DeviceState::connected), order.end());
}

// A bare pty pair, the test playing the device: samples before the HELLO are ignored.
TEST(DeviceSession, NoSampleIsTrustedBeforeTheHello) {
  const int master = ::posix_openpt(O_RDWR | O_NOCTTY);
  ASSERT_GE(master, 0);
  ASSERT_EQ(::grantpt(master), 0);
  ASSERT_EQ(::unlockpt(master), 0);
  const std::string slave = ::ptsname(master);
  const int hold = ::open(slave.c_str(), O_RDWR | O_NOCTTY);  // keeps the master usable
  termios tio{};
  ::tcgetattr(hold, &tio);
  ::cfmakeraw(&tio);
  ::tcsetattr(hold, TCSANOW, &tio);
  DeviceSession session({.port = slave, .calibration = test::test_calibration(), .start_streaming = false});
  Collector c;
  c.attach(session);
  session.start();
  // Wait for the session's IDENTIFY: the port is open and flushed.
  FrameDecoder commands;
  bool identified = false;
  for (int tries = 0; tries < 100 && !identified; ++tries) {
    pollfd p{master, POLLIN, 0};
    if (::poll(&p, 1, 50) <= 0) continue;
    std::uint8_t buffer[256];
    const ssize_t got = ::read(master, buffer, sizeof buffer);
    if (got <= 0) continue;
    commands.feed(std::span(buffer, static_cast<std::size_t>(got)), [&](const DevicePacket& packet) {
      identified |= packet.type == PUPPET_CMD_IDENTIFY;
    });
  }
  ASSERT_TRUE(identified);
  std::vector<std::uint8_t> bytes;
  for (std::uint32_t n = 0; n < 5; ++n) test::append(bytes, encode_sample(static_cast<std::uint16_t>(n), test::numbered_sample(n)));
  puppet_hello h{};
  h.protocol_version = PUPPET_PROTOCOL_VERSION;
  h.pot_count = PUPPET_POT_COUNT;
  h.rate_hz = 60;
  test::append(bytes, encode_hello(5, h));
  for (std::uint32_t n = 6; n < 10; ++n) test::append(bytes, encode_sample(static_cast<std::uint16_t>(n), test::numbered_sample(n)));
  ASSERT_EQ(::write(master, bytes.data(), bytes.size()), static_cast<ssize_t>(bytes.size()));
  ASSERT_TRUE(c.wait_frames(4, 3s));
  std::this_thread::sleep_for(50ms);
  session.stop();
  ::close(hold);
  ::close(master);
  std::lock_guard lock(c.mutex);
  ASSERT_EQ(c.frames.size(), 4u);
  EXPECT_EQ(c.frames[0].sequence, 6);
  EXPECT_EQ(c.frames[0].device_time_us, test::numbered_sample(6).time_us);
  EXPECT_EQ(session.status().untrusted, 5u);
}

}  // namespace
}  // namespace ps
