// Status and Result<T>: the outcome of anything that touches files, SQLite or
// user input. A failed Status carries a human-readable message that already
// says what failed and where (path:line:column for text, byte offset for
// binary data, frame number for motion), so callers print it unchanged.
//
// Thread safety: values; distinct objects may be used from distinct threads.
#ifndef KINESPHERE_STATUS_H_
#define KINESPHERE_STATUS_H_

#include <optional>
#include <stdexcept>
#include <string>
#include <utility>

namespace kinesphere {

class [[nodiscard]] Status {
 public:
  enum class Code {
    kOk = 0,
    kNotFound,         // a file, performance or key-frame that does not exist
    kInvalidArgument,  // bad user input: options, JSON, frame out of range
    kCorrupt,          // a motion file that cannot be read as its format
    kIOError,          // the operating system refused a read or write
    kDatabase,         // SQLite reported an error
    kUnsupported,      // well-formed input this version cannot handle
  };

  Status() = default;
  static Status Ok() { return Status(); }
  static Status NotFound(std::string msg) {
    return Status(Code::kNotFound, std::move(msg));
  }
  static Status InvalidArgument(std::string msg) {
    return Status(Code::kInvalidArgument, std::move(msg));
  }
  static Status Corrupt(std::string msg) {
    return Status(Code::kCorrupt, std::move(msg));
  }
  static Status IOError(std::string msg) {
    return Status(Code::kIOError, std::move(msg));
  }
  static Status Database(std::string msg) {
    return Status(Code::kDatabase, std::move(msg));
  }
  static Status Unsupported(std::string msg) {
    return Status(Code::kUnsupported, std::move(msg));
  }

  bool ok() const { return code_ == Code::kOk; }
  Code code() const { return code_; }
  // The full message, e.g. "take.bvh:12:7: expected a number, found 'x'".
  const std::string& message() const { return message_; }
  std::string ToString() const { return ok() ? "OK" : message_; }

  // Returns a copy with the same code and `message` (an OK Status stays OK).
  Status WithMessage(std::string message) const {
    if (ok()) return *this;
    return Status(code_, std::move(message));
  }

  // Returns a copy whose message is `prefix + ": " + message()`.
  Status WithContext(const std::string& prefix) const {
    if (ok()) return *this;
    return Status(code_, prefix + ": " + message_);
  }

 private:
  Status(Code code, std::string msg) : code_(code), message_(std::move(msg)) {}
  Code code_ = Code::kOk;
  std::string message_;
};

// Either a value or a failed Status. Accessing value() of a failed Result is
// programmer misuse and throws std::logic_error.
template <typename T>
class [[nodiscard]] Result {
 public:
  Result(T value) : value_(std::move(value)) {}  // NOLINT: implicit by design
  Result(Status status) : status_(std::move(status)) {  // NOLINT
    if (status_.ok()) throw std::logic_error("Result built from an OK Status");
  }

  bool ok() const { return status_.ok(); }
  const Status& status() const { return status_; }
  T& value() & {
    Check();
    return *value_;
  }
  const T& value() const& {
    Check();
    return *value_;
  }
  T&& value() && {
    Check();
    return std::move(*value_);
  }
  T* operator->() { return &value(); }
  const T* operator->() const { return &value(); }
  T& operator*() & { return value(); }
  const T& operator*() const& { return value(); }

 private:
  void Check() const {
    if (!status_.ok())
      throw std::logic_error("value() of a failed Result: " +
                             status_.message());
  }
  Status status_;
  std::optional<T> value_;
};

}  // namespace kinesphere

#define KINESPHERE_RETURN_IF_ERROR(expr)      \
  do {                                        \
    ::kinesphere::Status _ks_status = (expr); \
    if (!_ks_status.ok()) return _ks_status;  \
  } while (0)

#endif  // KINESPHERE_STATUS_H_
