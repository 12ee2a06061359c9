// A serial port for the puppet (POSIX termios): opened raw at PUPPET_BAUD, 8N1, no
// flow control, non-blocking, with its input flushed (the board's reset chatter and
// anything stale), and read with poll() so waiting costs no CPU. Works the same on a
// USB serial device (/dev/ttyACM0) and on a pseudo-terminal (the emulator).
#pragma once

#include <chrono>
#include <cstdint>
#include <span>
#include <string>

#include "core/error.hpp"

namespace ps {

class SerialPort {
 public:
  static Expected<SerialPort> open(const std::string& path);

  SerialPort(SerialPort&& other) noexcept;
  SerialPort& operator=(SerialPort&& other) noexcept;
  SerialPort(const SerialPort&) = delete;
  SerialPort& operator=(const SerialPort&) = delete;
  ~SerialPort();

  // Waits up to `timeout` for bytes and reads what is there: the count, 0 when none
  // came. An error (kind io) means the device went away (EIO, ENXIO, hang-up): close
  // the port and open it again.
  Expected<std::size_t> read(std::span<std::uint8_t> buffer, std::chrono::milliseconds timeout);
  // Writes all bytes, waiting at most 100 ms for room.
  Status write(std::span<const std::uint8_t> bytes);

  const std::string& path() const { return path_; }

 private:
  SerialPort(int fd, std::string path) : fd_(fd), path_(std::move(path)) {}
  void close();

  int fd_ = -1;
  std::string path_;
};

}  // namespace ps
