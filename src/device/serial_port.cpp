// The termios serial port (see serial_port.hpp).
#include "device/serial_port.hpp"

#include <fcntl.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <termios.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

namespace ps {

namespace {

Error port_error(const std::string& path, const char* what, int err) {
  return make_error(ErrorKind::io, "{}: {}: {}", path, what, std::strerror(err));
}

}  // namespace

Expected<SerialPort> SerialPort::open(const std::string& path) {
  const int fd = ::open(path.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) return port_error(path, "cannot open the port", errno);
  SerialPort port(fd, path);
  termios tio{};
  if (::tcgetattr(fd, &tio) != 0) return port_error(path, "not a serial port", errno);
  ::cfmakeraw(&tio);
  tio.c_cflag &= ~static_cast<tcflag_t>(CSTOPB | PARENB | CRTSCTS | CSIZE);
  tio.c_cflag |= CS8 | CLOCAL | CREAD;
  tio.c_cc[VMIN] = 0;
  tio.c_cc[VTIME] = 0;
  ::cfsetispeed(&tio, B115200);
  ::cfsetospeed(&tio, B115200);
  if (::tcsetattr(fd, TCSANOW, &tio) != 0) return port_error(path, "cannot configure the port", errno);
  ::ioctl(fd, TIOCEXCL);  // one reader at a time; refused on some ptys, which is fine
  ::tcflush(fd, TCIOFLUSH);
  return port;
}

SerialPort::SerialPort(SerialPort&& other) noexcept : fd_(other.fd_), path_(std::move(other.path_)) {
  other.fd_ = -1;
}

SerialPort& SerialPort::operator=(SerialPort&& other) noexcept {
  if (this != &other) {
    close();
    fd_ = other.fd_;
    path_ = std::move(other.path_);
    other.fd_ = -1;
  }
  return *this;
}

SerialPort::~SerialPort() { close(); }

void SerialPort::close() {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
}

Expected<std::size_t> SerialPort::read(std::span<std::uint8_t> buffer,
                                       std::chrono::milliseconds timeout) {
  if (fd_ < 0) return make_error(ErrorKind::io, "{}: the port is closed", path_);
  pollfd p{fd_, POLLIN, 0};
  const int ready = ::poll(&p, 1, static_cast<int>(timeout.count()));
  if (ready < 0) {
    if (errno == EINTR) return std::size_t{0};
    return port_error(path_, "poll failed", errno);
  }
  if (ready == 0) return std::size_t{0};
  if ((p.revents & (POLLERR | POLLNVAL)) != 0) {
    return make_error(ErrorKind::io, "{}: the device went away", path_);
  }
  const ssize_t got = ::read(fd_, buffer.data(), buffer.size());
  if (got > 0) return static_cast<std::size_t>(got);
  if (got < 0 && (errno == EAGAIN || errno == EINTR)) return std::size_t{0};
  // Readable but nothing to read (or EIO, ENXIO): the other end hung up.
  if (got < 0) return port_error(path_, "the device went away", errno);
  return make_error(ErrorKind::io, "{}: the device went away (hang-up)", path_);
}

Status SerialPort::write(std::span<const std::uint8_t> bytes) {
  std::size_t done = 0;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(100);
  while (done < bytes.size()) {
    const ssize_t put = ::write(fd_, bytes.data() + done, bytes.size() - done);
    if (put > 0) {
      done += static_cast<std::size_t>(put);
      continue;
    }
    if (put < 0 && errno != EAGAIN && errno != EINTR) return port_error(path_, "write failed", errno);
    if (std::chrono::steady_clock::now() > deadline) {
      return make_error(ErrorKind::io, "{}: write timed out (the device does not read)", path_);
    }
    pollfd p{fd_, POLLOUT, 0};
    ::poll(&p, 1, 10);
  }
  return ok();
}

}  // namespace ps
