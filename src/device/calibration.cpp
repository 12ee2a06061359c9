// Calibration: the maths, the JSON file and the computation from the guided
// procedure's readings (see calibration.hpp).
#include "device/calibration.hpp"

#include <algorithm>
#include <cmath>

#include <nlohmann/json.hpp>

#include "core/file.hpp"
#include "puppet/take_file.hpp"
#include "core/json_text.hpp"

namespace ps {

namespace {

constexpr const char* kFormat = "puppetsearch-calibration";
// A pot that moves less than this while its joint turns is taken as not moving.
constexpr double kMinTurnDeg = 15.0;

std::string_view pot_name(int pot) { return kTakeColumns[static_cast<std::size_t>(5 + pot)]; }

}  // namespace

Status Calibration::validate() const {
  for (int i = 0; i < kPotCount; ++i) {
    const PotCalibration& p = pots[static_cast<std::size_t>(i)];
    if (!std::isfinite(p.offset_raw) || !std::isfinite(p.gain_deg_per_count) ||
        p.gain_deg_per_count <= 0 || (p.sign != 1 && p.sign != -1)) {
      return make_error(ErrorKind::bad_input,
                        "pot {} ({}): offset_raw must be finite, gain_deg_per_count > 0 and sign "
                        "+1 or -1",
                        i, pot_name(i));
    }
  }
  const Quat& q = orientation_offset;
  if (!std::isfinite(q.norm()) || std::abs(q.norm() - 1.0) > 1e-3) {
    return make_error(ErrorKind::bad_input, "orientation_offset must be a unit quaternion");
  }
  return ok();
}

double Calibration::angle_deg(int pot, double raw_value) const {
  const PotCalibration& p = pots[static_cast<std::size_t>(pot)];
  return p.sign * p.gain_deg_per_count * (raw_value - p.offset_raw);
}

double Calibration::raw(int pot, double angle) const {
  const PotCalibration& p = pots[static_cast<std::size_t>(pot)];
  return p.offset_raw + p.sign * angle / p.gain_deg_per_count;
}

std::uint16_t Calibration::raw_counts(int pot, double angle) const {
  const double r = std::clamp(std::round(raw(pot, angle)), 0.0, double{PUPPET_POT_FULL_SCALE});
  return static_cast<std::uint16_t>(r);
}

Quat Calibration::torso(const Quat& sensor_q) const { return (sensor_q * orientation_offset).normalized(); }
Quat Calibration::sensor(const Quat& torso_q) const {
  return (torso_q * orientation_offset.conjugate()).normalized();
}

Quat sample_quaternion(const puppet_sample& s) {
  return Quat(s.quat[0] / PUPPET_QUAT_SCALE, s.quat[1] / PUPPET_QUAT_SCALE,
              s.quat[2] / PUPPET_QUAT_SCALE, s.quat[3] / PUPPET_QUAT_SCALE);
}

void set_sample_quaternion(puppet_sample& s, const Quat& q) {
  const double c[4] = {q.w(), q.x(), q.y(), q.z()};
  for (int i = 0; i < 4; ++i) {
    s.quat[i] = static_cast<std::int16_t>(std::clamp(std::round(c[i] * PUPPET_QUAT_SCALE), -32768.0, 32767.0));
  }
}

PuppetPose Calibration::pose(const puppet_sample& s) const {
  PuppetPose pose;
  for (int i = 0; i < kPotCount; ++i) puppet_angle(pose, i) = angle_deg(i, s.pots[i]);
  const Quat q = sample_quaternion(s);
  const bool usable = (s.flags & PUPPET_FLAG_IMU_PRESENT) != 0 && (s.flags & PUPPET_FLAG_IMU_ERROR) == 0 &&
                      q.norm() > 0.5;
  pose.torso = usable ? torso(q) : Quat::Identity();
  return pose;
}

puppet_sample Calibration::sample(const PuppetPose& pose, std::uint32_t time_us) const {
  puppet_sample s{};
  s.time_us = time_us;
  s.flags = PUPPET_FLAG_IMU_PRESENT;
  for (int i = 0; i < kPotCount; ++i) {
    s.pots[i] = raw_counts(i, puppet_angle(pose, i));
    if (s.pots[i] == 0 || s.pots[i] == PUPPET_POT_FULL_SCALE) s.flags |= PUPPET_FLAG_ADC_SATURATED;
  }
  set_sample_quaternion(s, sensor(pose.torso));
  return s;
}

std::string format_calibration(const Calibration& c) {
  nlohmann::ordered_json pots = nlohmann::ordered_json::array();
  for (int i = 0; i < kPotCount; ++i) {
    const PotCalibration& p = c.pots[static_cast<std::size_t>(i)];
    pots.push_back({{"name", std::string(pot_name(i))},
                    {"offset_raw", p.offset_raw},
                    {"gain_deg_per_count", p.gain_deg_per_count},
                    {"sign", p.sign}});
  }
  const Quat& q = c.orientation_offset;
  nlohmann::ordered_json out = {{"format", kFormat},
                                {"version", kCalibrationVersion},
                                {"device", {{"name", c.device_name}, {"id", c.device_id}}},
                                {"pots", pots},
                                {"orientation_offset", {{"w", q.w()}, {"x", q.x()}, {"y", q.y()}, {"z", q.z()}}}};
  return json_text(out, 2) + "\n";
}

Expected<Calibration> parse_calibration(std::string_view text, const std::string& file) {
  const auto json = nlohmann::json::parse(text, nullptr, false);
  auto bad = [&](const std::string& what) { return input_error(file, 0, 0, "{}", what); };
  if (json.is_discarded()) return bad("not valid JSON");
  if (!json.is_object() || json.value("format", std::string()) != kFormat) {
    return bad(fmt::format("not a calibration file (\"format\" must be \"{}\")", kFormat));
  }
  if (!json.contains("version") || !json["version"].is_number_integer()) return bad("no integer \"version\"");
  const int version = json["version"].get<int>();
  if (version < 1 || version > kCalibrationVersion) {
    return bad(fmt::format("calibration version {} is not supported (this program reads 1..{})", version,
                           kCalibrationVersion));
  }
  auto number = [](const nlohmann::json& j, const char* key) -> std::optional<double> {
    if (!j.is_object() || !j.contains(key) || !j[key].is_number()) return std::nullopt;
    return j[key].get<double>();
  };
  Calibration c;
  if (json.contains("device") && json["device"].is_object()) {
    const auto& d = json["device"];
    if (d.contains("name") && d["name"].is_string()) c.device_name = d["name"].get<std::string>();
    if (d.contains("id") && d["id"].is_number_unsigned()) c.device_id = d["id"].get<std::uint32_t>();
  }
  if (!json.contains("pots") || !json["pots"].is_array() || json["pots"].size() != PUPPET_POT_COUNT) {
    return bad(fmt::format("\"pots\" must be an array of {} entries", kPotCount));
  }
  for (int i = 0; i < kPotCount; ++i) {
    const auto& p = json["pots"][static_cast<std::size_t>(i)];
    const std::string where = fmt::format("pots[{}]", i);
    if (!p.is_object() || p.value("name", std::string()) != pot_name(i)) {
      return bad(fmt::format("{}: \"name\" must be \"{}\" (pots are in take-column order)", where, pot_name(i)));
    }
    const auto offset = number(p, "offset_raw");
    const auto gain = number(p, "gain_deg_per_count");
    const auto sign = number(p, "sign");
    if (!offset || !gain || !sign) {
      return bad(fmt::format("{} ({}): needs numbers offset_raw, gain_deg_per_count and sign", where, pot_name(i)));
    }
    c.pots[static_cast<std::size_t>(i)] = {*offset, *gain, static_cast<int>(*sign)};
    if (*sign != 1.0 && *sign != -1.0) c.pots[static_cast<std::size_t>(i)].sign = 0;  // rejected below
  }
  const auto& o = json.contains("orientation_offset") ? json["orientation_offset"] : nlohmann::json();
  const auto w = number(o, "w"), x = number(o, "x"), y = number(o, "y"), z = number(o, "z");
  if (!w || !x || !y || !z) return bad("\"orientation_offset\" needs numbers w, x, y, z");
  c.orientation_offset = Quat(*w, *x, *y, *z);
  if (auto valid = c.validate(); !valid) return bad(valid.error().message);
  c.orientation_offset.normalize();
  return c;
}

Expected<Calibration> read_calibration(const std::filesystem::path& path) {
  auto text = read_file(path);
  if (!text) return text.take_error();
  return parse_calibration(*text, path.string());
}

Status write_calibration(const Calibration& c, const std::filesystem::path& path) {
  if (auto valid = c.validate(); !valid) return valid;
  return write_file_atomic(path, format_calibration(c));
}

Quat heading_of(const Quat& q) {
  const double norm = std::hypot(q.w(), q.y());
  if (norm < 1e-9) return Quat::Identity();  // a half turn about a horizontal axis
  return Quat(q.w() / norm, 0.0, q.y() / norm, 0.0);
}

CalibrationResult compute_calibration(const CalibrationReadings& r) {
  CalibrationResult result;
  Calibration& c = result.calibration;
  auto warn = [&](std::string line) { result.warnings.push_back(std::move(line)); };
  const double full = PUPPET_POT_FULL_SCALE;
  for (int i = 0; i < kPotCount; ++i) {
    const auto ui = static_cast<std::size_t>(i);
    const double t = r.tpose_raw[ui];
    const double turned = r.turned_raw[ui][ui];
    PotCalibration& p = c.pots[ui];
    p.offset_raw = t;
    const double delta = turned - t;
    for (const double v : {t, turned}) {
      if (v <= 0.5 || v >= full - 0.5) {
        warn(fmt::format("{}: the pot reads {} (the end of its range): it is saturated, so its "
                         "calibration is unreliable; re-seat the pot so both poses are inside its range",
                         pot_name(i), v));
        break;
      }
    }
    if (std::abs(delta) * kNominalGainDegPerCount < kMinTurnDeg) {
      warn(fmt::format("{}: the pot did not move when its joint turned ({:+.0f} counts): check its "
                       "wiring; keeping the nominal gain",
                       pot_name(i), delta));
      continue;
    }
    p.sign = delta > 0 ? 1 : -1;
    p.gain_deg_per_count = r.turn_deg / std::abs(delta);
    if (p.sign < 0) {
      warn(fmt::format("{}: the reading fell when the joint turned the positive way: the pot is "
                       "mounted reversed (or the joint was turned the wrong way); sign -1 stored",
                       pot_name(i)));
    }
    // Another pot moving more than this one means the wrong joint was turned.
    int most = i;
    for (int j = 0; j < kPotCount; ++j) {
      const auto uj = static_cast<std::size_t>(j);
      if (std::abs(r.turned_raw[ui][uj] - r.tpose_raw[uj]) > std::abs(r.turned_raw[ui][most] - r.tpose_raw[static_cast<std::size_t>(most)])) most = j;
    }
    if (most != i) {
      warn(fmt::format("{}: while it was turned, {} moved more: were the right joint and pot used?",
                       pot_name(i), pot_name(most)));
    }
  }
  if (r.saturated) warn("some captured samples were flagged ADC_SATURATED by the device");
  const Quat t = r.tpose_sensor.normalized();
  c.orientation_offset = (t.conjugate() * heading_of(t)).normalized();
  return result;
}

}  // namespace ps
