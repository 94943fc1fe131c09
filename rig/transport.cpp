#include "rig/transport.h"

#include <arpa/inet.h>
#include <fcntl.h>
#include <fmt/format.h>
#include <libserialport.h>
#include <netdb.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/sysmacros.h>
#include <termios.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <limits>

#include "core/error.h"
#include "rig/unique_fd.h"

namespace btf {

namespace {

using Clock = std::chrono::steady_clock;

int remaining_ms(Clock::time_point deadline) {
    auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now());
    if (left.count() <= 0) return 0;
    return static_cast<int>(std::min<long long>(left.count(), std::numeric_limits<int>::max()));
}

std::string errno_text() {
    return std::strerror(errno);
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// FdTransport

FdTransport::~FdTransport() {
    // Destructors must not throw; close() only releases the descriptor.
    FdTransport::close();
}

void FdTransport::release_fd() {
    if (fd_ >= 0) ::close(fd_);
    fd_ = -1;
}

void FdTransport::close() {
    if (fd_ >= 0) release_fd();
    fd_ = -1;
}

void FdTransport::write(std::string_view bytes) {
    if (fd_ < 0 || hung_up_) throw Error(fmt::format("{}: connection is closed", address_));
    auto deadline = Clock::now() + std::chrono::seconds(2);
    struct stat st {};
    bool socket = fstat(fd_, &st) == 0 && S_ISSOCK(st.st_mode);
    while (!bytes.empty()) {
        ssize_t n = socket ? ::send(fd_, bytes.data(), bytes.size(), MSG_NOSIGNAL)
                           : ::write(fd_, bytes.data(), bytes.size());
        if (n > 0) {
            bytes.remove_prefix(static_cast<size_t>(n));
            continue;
        }
        if (n < 0 && errno == EINTR) continue;
        if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) {
            pollfd p{fd_, POLLOUT, 0};
            int ms = remaining_ms(deadline);
            if (ms == 0 || ::poll(&p, 1, ms) == 0)
                throw Error(fmt::format("{}: write stalled for 2 s (link blocked?)", address_));
            continue;
        }
        hung_up_ = true;
        throw Error(fmt::format("{}: write failed: {} (connection lost)", address_,
                                n < 0 ? errno_text() : "no bytes written"));
    }
}

ReadStatus FdTransport::take_line(std::string& line) {
    for (;;) {
        size_t i = buffer_.find_first_of("\r\n");
        if (i == std::string::npos) {
            if (!buffer_.empty()) last_was_cr_ = false;
            if (buffer_.size() <= kMaxLineBytes) return ReadStatus::Timeout;  // no line yet
            // Reported once; the rest of the line is dropped as it comes, up to its end.
            bool first = !dropping_;
            buffer_.clear();
            dropping_ = true;
            if (first) return ReadStatus::Overlong;
            return ReadStatus::Timeout;
        }
        char c = buffer_[i];
        bool skip = (c == '\n' && last_was_cr_ && i == 0);  // the LF of a CRLF pair
        last_was_cr_ = (c == '\r');
        bool was_dropping = dropping_;
        dropping_ = false;
        if (skip || was_dropping) {  // an overlong line's tail goes with it
            buffer_.erase(0, i + 1);
            continue;
        }
        if (i > kMaxLineBytes) {
            buffer_.erase(0, i + 1);
            return ReadStatus::Overlong;
        }
        line = buffer_.substr(0, i);
        buffer_.erase(0, i + 1);
        return ReadStatus::Line;
    }
}

ReadResult FdTransport::read_line(std::chrono::milliseconds timeout) {
    ReadResult r;
    auto deadline = Clock::now() + timeout;
    for (;;) {
        ReadStatus taken = take_line(r.line);
        if (taken != ReadStatus::Timeout) {
            r.status = taken;
            return r;
        }
        if (fd_ < 0 || hung_up_) {
            r.status = ReadStatus::HangUp;
            return r;
        }
        pollfd p{fd_, POLLIN, 0};
        int rc = ::poll(&p, 1, remaining_ms(deadline));
        if (rc < 0 && errno == EINTR) continue;
        if (rc < 0) throw Error(fmt::format("{}: poll failed: {}", address_, errno_text()));
        if (rc == 0) {
            r.status = ReadStatus::Timeout;
            return r;
        }
        char buf[512];
        ssize_t n = ::read(fd_, buf, sizeof buf);
        if (n > 0) {
            buffer_.append(buf, static_cast<size_t>(n));
            // The deadline holds while bytes keep coming: a peer that never ends its line
            // (or a noisy serial line) cannot keep the reader here.
            if (Clock::now() >= deadline) {
                r.status = take_line(r.line);
                return r;
            }
            continue;
        }
        if (n < 0 && errno == EINTR) continue;
        if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK) && !(p.revents & POLLHUP)) continue;
        // EOF on a socket, EIO on a pty whose master went away, or POLLHUP: the peer is gone.
        hung_up_ = true;
    }
}

void FdTransport::flush_kernel_input() {
    if (::tcflush(fd_, TCIFLUSH) == 0) return;
    char buf[512];
    while (::recv(fd_, buf, sizeof buf, MSG_DONTWAIT) > 0) {
    }
}

void FdTransport::discard_input() {
    buffer_.clear();
    last_was_cr_ = false;
    dropping_ = false;
    if (fd_ >= 0) flush_kernel_input();
}

// ---------------------------------------------------------------------------------------------
// Addresses

bool is_pseudo_terminal(const std::string& path) {
    std::error_code ec;
    auto real = std::filesystem::canonical(path, ec);
    if (ec) return false;
    struct stat st {};
    if (::stat(real.c_str(), &st) != 0 || !S_ISCHR(st.st_mode)) return false;
    // UNIX98 pty slaves have majors 136..143 (Documentation/admin-guide/devices.txt).
    unsigned maj = major(st.st_rdev);
    return (maj >= 136 && maj <= 143) || real.string().starts_with("/dev/pts/");
}

ControllerAddress parse_controller_address(const std::string& address) {
    ControllerAddress a;
    if (address.starts_with("tcp:")) {
        std::string rest = address.substr(4);
        std::string host, port;
        if (rest.starts_with("[")) {
            auto close = rest.find("]:");
            if (close == std::string::npos)
                throw InputError("address '" + address + "'", "expected tcp:[IPv6]:PORT");
            host = rest.substr(1, close - 1);
            port = rest.substr(close + 2);
        } else {
            auto colon = rest.rfind(':');
            if (colon == std::string::npos || colon == 0)
                throw InputError("address '" + address + "'", "expected tcp:HOST:PORT");
            host = rest.substr(0, colon);
            port = rest.substr(colon + 1);
        }
        char* end = nullptr;
        long p = std::strtol(port.c_str(), &end, 10);
        if (port.empty() || *end != '\0' || p < 1 || p > 65535)
            throw InputError("address '" + address + "'", "port must be 1..65535");
        a.kind = AddressKind::Tcp;
        a.host = host;
        a.port = static_cast<int>(p);
        return a;
    }
    if (address.empty() || address[0] != '/')
        throw InputError("address '" + address + "'",
                         "expected a device path (/dev/ttyUSB0, a pty) or tcp:HOST:PORT");
    a.path = address;
    a.kind = is_pseudo_terminal(address) ? AddressKind::Pty : AddressKind::Serial;
    return a;
}

// ---------------------------------------------------------------------------------------------
// POSIX termios (pseudo-terminals)

namespace {

speed_t termios_speed(int baud) {
    switch (baud) {
        case 9600:
            return B9600;
        case 19200:
            return B19200;
        case 38400:
            return B38400;
        case 57600:
            return B57600;
        case 115200:
            return B115200;
        case 230400:
            return B230400;
        case 460800:
            return B460800;
        case 921600:
            return B921600;
        default:
            return B0;
    }
}

class TermiosTransport : public FdTransport {
  public:
    TermiosTransport(std::string address, int fd) : FdTransport(std::move(address), fd) {}
};

class SerialPortTransport : public FdTransport {
  public:
    SerialPortTransport(std::string address, sp_port* port, int fd)
        : FdTransport(std::move(address), fd), port_(port) {}
    ~SerialPortTransport() override { SerialPortTransport::release_fd(); }

  protected:
    void release_fd() override {
        if (port_) {
            sp_close(port_);
            sp_free_port(port_);
            port_ = nullptr;
        }
        fd_ = -1;
    }

  private:
    sp_port* port_ = nullptr;
};

class TcpTransport : public FdTransport {
  public:
    TcpTransport(std::string address, int fd) : FdTransport(std::move(address), fd) {}
};

}  // namespace

std::unique_ptr<Transport> open_termios(const std::string& path, int baud) {
    speed_t speed = termios_speed(baud);
    if (speed == B0)
        throw InputError(path, fmt::format("unsupported baud rate {} for a terminal device", baud));
    UniqueFd fd(::open(path.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC));
    if (!fd.valid()) throw Error(fmt::format("{}: cannot open: {}", path, errno_text()));
    termios t{};
    if (::tcgetattr(fd.get(), &t) != 0)
        throw Error(fmt::format("{}: not a terminal: {}", path, errno_text()));
    ::cfmakeraw(&t);
    t.c_cflag |= CLOCAL | CREAD;
    t.c_cflag &= ~(CSTOPB | PARENB | CRTSCTS);
    t.c_cflag = (t.c_cflag & ~CSIZE) | CS8;
    ::cfsetispeed(&t, speed);
    ::cfsetospeed(&t, speed);
    if (::tcsetattr(fd.get(), TCSANOW, &t) != 0)
        throw Error(fmt::format("{}: cannot configure the terminal: {}", path, errno_text()));
    return std::make_unique<TermiosTransport>(path, fd.release());
}

// ---------------------------------------------------------------------------------------------
// libserialport (real serial ports)

namespace {

[[noreturn]] void throw_sp(const std::string& path, const char* what, sp_port* port) {
    char* msg = sp_last_error_message();
    std::string text = msg ? msg : "unknown error";
    sp_free_error_message(msg);
    if (port) {
        sp_close(port);
        sp_free_port(port);
    }
    throw Error(fmt::format("{}: {}: {}", path, what, text));
}

}  // namespace

std::unique_ptr<Transport> open_serial_port(const std::string& path, int baud) {
    if (baud <= 0) throw InputError(path, fmt::format("baud rate must be > 0, got {}", baud));
    sp_port* port = nullptr;
    if (sp_get_port_by_name(path.c_str(), &port) != SP_OK)
        throw_sp(path, "no such serial port", nullptr);
    if (sp_open(port, SP_MODE_READ_WRITE) != SP_OK) {
        char* msg = sp_last_error_message();
        std::string text = msg ? msg : "unknown error";
        sp_free_error_message(msg);
        sp_free_port(port);
        throw Error(fmt::format("{}: cannot open serial port: {}", path, text));
    }
    if (sp_set_baudrate(port, baud) != SP_OK || sp_set_bits(port, 8) != SP_OK ||
        sp_set_parity(port, SP_PARITY_NONE) != SP_OK || sp_set_stopbits(port, 1) != SP_OK ||
        sp_set_flowcontrol(port, SP_FLOWCONTROL_NONE) != SP_OK)
        throw_sp(path, "cannot configure 8N1", port);
    int fd = -1;
    if (sp_get_port_handle(port, &fd) != SP_OK || fd < 0)
        throw_sp(path, "no file descriptor", port);
    // libserialport opens blocking; our reads poll() first and must never block.
    ::fcntl(fd, F_SETFL, ::fcntl(fd, F_GETFL) | O_NONBLOCK);
    return std::make_unique<SerialPortTransport>(path, port, fd);
}

std::vector<SerialPortInfo> list_serial_ports() {
    sp_port** ports = nullptr;
    std::vector<SerialPortInfo> out;
    if (sp_list_ports(&ports) != SP_OK) return out;
    for (int i = 0; ports[i]; ++i) {
        SerialPortInfo info;
        info.name = sp_get_port_name(ports[i]);
        const char* d = sp_get_port_description(ports[i]);
        info.description = d ? d : "";
        switch (sp_get_port_transport(ports[i])) {
            case SP_TRANSPORT_USB:
                info.transport = "usb";
                break;
            case SP_TRANSPORT_BLUETOOTH:
                info.transport = "bluetooth";
                break;
            default:
                info.transport = "native";
                break;
        }
        out.push_back(std::move(info));
    }
    sp_free_port_list(ports);
    return out;
}

// ---------------------------------------------------------------------------------------------
// TCP

std::unique_ptr<Transport> open_tcp(const std::string& host, int port,
                                    std::chrono::milliseconds connect_timeout) {
    std::string where = fmt::format("tcp:{}:{}", host, port);
    addrinfo hints{};
    hints.ai_family = AF_UNSPEC;
    hints.ai_socktype = SOCK_STREAM;
    addrinfo* res = nullptr;
    int gai = ::getaddrinfo(host.c_str(), std::to_string(port).c_str(), &hints, &res);
    if (gai != 0) throw Error(fmt::format("{}: cannot resolve host: {}", where, gai_strerror(gai)));
    std::string last_error = "no address";
    auto deadline = Clock::now() + connect_timeout;
    for (addrinfo* ai = res; ai; ai = ai->ai_next) {
        UniqueFd fd(::socket(ai->ai_family, ai->ai_socktype | SOCK_NONBLOCK | SOCK_CLOEXEC,
                             ai->ai_protocol));
        if (!fd.valid()) {
            last_error = errno_text();
            continue;
        }
        int rc = ::connect(fd.get(), ai->ai_addr, ai->ai_addrlen);
        if (rc != 0 && errno == EINPROGRESS) {
            pollfd p{fd.get(), POLLOUT, 0};
            rc = ::poll(&p, 1, remaining_ms(deadline));
            if (rc == 0) {
                last_error = fmt::format("no answer within {} ms", connect_timeout.count());
                continue;
            }
            int err = 0;
            socklen_t len = sizeof err;
            ::getsockopt(fd.get(), SOL_SOCKET, SO_ERROR, &err, &len);
            rc = err == 0 ? 0 : -1;
            errno = err;
        }
        if (rc != 0) {
            last_error = errno_text();
            continue;
        }
        int one = 1;
        ::setsockopt(fd.get(), IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
        ::freeaddrinfo(res);
        return std::make_unique<TcpTransport>(where, fd.release());
    }
    ::freeaddrinfo(res);
    throw Error(fmt::format("{}: cannot connect: {}", where, last_error));
}

std::unique_ptr<Transport> open_transport(const std::string& address, int baud,
                                          std::chrono::milliseconds connect_timeout) {
    ControllerAddress a = parse_controller_address(address);
    switch (a.kind) {
        case AddressKind::Tcp:
            return open_tcp(a.host, a.port, connect_timeout);
        case AddressKind::Pty:
            return open_termios(a.path, baud);
        case AddressKind::Serial:
            break;
    }
    return open_serial_port(a.path, baud);
}

}  // namespace btf
