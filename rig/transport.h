// Byte links to motion controllers: the Transport interface the GRBL streamer talks through,
// and its backends (real serial ports via libserialport, pseudo-terminals via POSIX termios,
// TCP for network controllers such as grblHAL and FluidNC), chosen from an address string.
#pragma once

#include <chrono>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

namespace btf {

/// What a read produced: a complete line, nothing (or no line end) before the deadline, the
/// peer is gone, or more than the longest line a controller sends arrived without a line end
/// (noise on a serial line, a wrong baud rate, something that is not a controller): the
/// bytes are dropped and the link is out of step.
enum class ReadStatus { Line, Timeout, HangUp, Overlong };

/// The longest line read_line() assembles: an order of magnitude above anything GRBL 1.1,
/// grblHAL or FluidNC sends (their longest, $I's option lines, stay under 256 bytes).
inline constexpr size_t kMaxLineBytes = 4096;

struct ReadResult {
    ReadStatus status = ReadStatus::Timeout;
    std::string line;  ///< without the line terminator (CR, LF or CRLF)
};

/// A bidirectional byte link read line by line. Not thread-safe; one owner at a time.
class Transport {
  public:
    virtual ~Transport() = default;
    /// Writes all bytes; throws btf::Error if the link is gone or the write stalls.
    virtual void write(std::string_view bytes) = 0;
    /// Reads the next line, waiting at most `timeout` (the deadline holds while bytes keep
    /// arriving without a line end). Lines end at LF or CR; an empty line between CR and LF is
    /// skipped, other empty lines are returned. A line longer than kMaxLineBytes gives
    /// Overlong, once; its bytes up to the next line end are dropped.
    virtual ReadResult read_line(std::chrono::milliseconds timeout) = 0;
    /// Drops everything received but not yet read (stale output from before we connected).
    virtual void discard_input() = 0;
    virtual void close() = 0;
    virtual bool is_open() const = 0;
    /// The address it was opened with, for messages.
    virtual const std::string& address() const = 0;
};

/// A transport over a POSIX file descriptor (serial device, pty, socket): poll/read/write and
/// the line assembly shared by the backends.
class FdTransport : public Transport {
  public:
    ~FdTransport() override;
    void write(std::string_view bytes) override;
    ReadResult read_line(std::chrono::milliseconds timeout) override;
    void discard_input() override;
    void close() override;
    bool is_open() const override { return fd_ >= 0; }
    const std::string& address() const override { return address_; }

  protected:
    FdTransport(std::string address, int fd) : address_(std::move(address)), fd_(fd) {}
    /// Backends that own the descriptor elsewhere (libserialport) release it here.
    virtual void release_fd();
    /// Flushes the kernel's input queue (tcflush for terminals); socket backends read it out.
    virtual void flush_kernel_input();
    std::string address_;
    int fd_ = -1;

  private:
    /// Line: a complete line taken off the buffer; Overlong: one too long (dropped);
    /// Timeout: no complete line buffered yet.
    ReadStatus take_line(std::string& line);
    std::string buffer_;
    bool last_was_cr_ = false;
    bool hung_up_ = false;
    bool dropping_ = false;  ///< in an overlong line: dropping bytes up to its line end
};

/// How an address is reached.
enum class AddressKind { Serial, Pty, Tcp };

struct ControllerAddress {
    AddressKind kind = AddressKind::Serial;
    std::string path;  ///< device path for Serial and Pty
    std::string host;  ///< for Tcp
    int port = 0;      ///< for Tcp
};

/// Parses "tcp:HOST:PORT" or a device path; a path that resolves to a pseudo-terminal
/// (/dev/pts/N, possibly through a symlink) is Pty. Throws InputError naming the address.
ControllerAddress parse_controller_address(const std::string& address);

/// True when `path` (after following symlinks) is a pseudo-terminal slave.
bool is_pseudo_terminal(const std::string& path);

/// Opens the link: libserialport for serial ports (8N1, no flow control, at `baud`), termios
/// for pseudo-terminals, a TCP client (with `connect_timeout`) for tcp: addresses.
std::unique_ptr<Transport> open_transport(
    const std::string& address, int baud,
    std::chrono::milliseconds connect_timeout = std::chrono::milliseconds(3000));

/// Opens a serial port through libserialport (not usable for ptys: libserialport 0.1.1 looks
/// the port up in sysfs and fails TIOCMGET on them).
std::unique_ptr<Transport> open_serial_port(const std::string& path, int baud);
/// Opens a terminal device (a pty) with POSIX termios: raw, 8N1, `baud`.
std::unique_ptr<Transport> open_termios(const std::string& path, int baud);
/// Connects to HOST:PORT over TCP (TCP_NODELAY).
std::unique_ptr<Transport> open_tcp(const std::string& host, int port,
                                    std::chrono::milliseconds connect_timeout);

/// A serial port found by libserialport.
struct SerialPortInfo {
    std::string name;         ///< e.g. /dev/ttyUSB0
    std::string description;  ///< e.g. "FT232R USB UART"
    std::string transport;    ///< "usb", "native", "bluetooth"
};
std::vector<SerialPortInfo> list_serial_ports();

}  // namespace btf
