// puppetsearch.Recorder: a take recorded from the puppet on a serial port, started
// and stopped from Python (app/device_recording.hpp).
#include "recorder.hpp"

#include <memory>
#include <optional>

#include "app/device_recording.hpp"
#include "convert.hpp"
#include "errors.hpp"

namespace ps::python {

namespace {

const char* state_name(Recorder::State state) {
  switch (state) {
    case Recorder::State::waiting: return "waiting";
    case Recorder::State::recording: return "recording";
    case Recorder::State::done: break;
  }
  return "done";
}

class PyRecorder {
 public:
  PyRecorder(const std::string& port, const py::object& calibration, bool stage, bool automatic,
             double max_seconds, double timeout) {
    DeviceRecordingOptions options;
    options.port = port;
    options.stage = stage;
    options.automatic = automatic;
    options.max_s = max_seconds;
    options.timeout_s = timeout;
    if (!calibration.is_none()) {
      const std::string path = py::str(calibration);
      std::optional<Expected<Calibration>> read;
      {
        py::gil_scoped_release release;
        read.emplace(read_calibration(path));
      }
      options.calibration = unwrap(std::move(*read));
    }
    recording_ = std::make_unique<DeviceRecording>(std::move(options));
  }

  void start() {
    std::optional<Status> started;
    {
      py::gil_scoped_release release;
      started.emplace(recording_->start());
    }
    check(*started);
  }

  bool wait(double timeout) {
    py::gil_scoped_release release;
    return recording_->wait(timeout);
  }

  py::dict stop() {
    std::optional<Expected<Take>> take;
    {
      py::gil_scoped_release release;
      take.emplace(recording_->stop());
    }
    take_ = unwrap(std::move(*take));
    return take_dict(*take_);
  }

  void write(const std::string& path) {
    if (!take_) raise(make_error(ErrorKind::usage, "nothing recorded yet: call stop() first"));
    std::optional<Status> written;
    {
      py::gil_scoped_release release;
      written.emplace(write_take(*take_, path));
    }
    check(*written);
  }

  py::dict status() const {
    const DeviceRecordingStatus s = recording_->status();
    py::dict out;
    out["device"] = to_string(s.device.state);
    out["message"] = s.device.message;
    out["state"] = state_name(s.state);
    out["samples"] = s.samples;
    out["seconds"] = s.seconds;
    out["frames"] = s.device.frames;
    out["dropped_frames"] = s.device.decoder.dropped_frames;
    out["bad_frames"] = s.device.decoder.bad_frames;
    out["reconnects"] = s.device.reconnects;
    return out;
  }

 private:
  std::unique_ptr<DeviceRecording> recording_;
  std::optional<Take> take_;
};

}  // namespace

void register_recorder(py::module_& m) {
  using namespace pybind11::literals;
  py::class_<PyRecorder>(m, "Recorder", "Records one take from the puppet on a serial port.")
      .def(py::init<const std::string&, const py::object&, bool, bool, double, double>(), "port"_a,
           "calibration"_a = py::none(), py::kw_only(), "stage"_a = false, "automatic"_a = false,
           "max_seconds"_a = 600.0, "timeout"_a = 10.0)
      .def("start", &PyRecorder::start, "Connects (waits for the puppet's HELLO) and starts recording.")
      .def("wait", &PyRecorder::wait, "timeout"_a, "Waits for an automatic recording to stop; whether it did.")
      .def("stop", &PyRecorder::stop, "Stops; returns the take as read_take's arrays.")
      .def("write", &PyRecorder::write, "path"_a, "Writes the take stop() returned as a take file.")
      .def_property_readonly("status", &PyRecorder::status);
}

}  // namespace ps::python
