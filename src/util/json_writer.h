// A JSON writer that writes, byte for byte, what nlohmann::json's
// dump(2, ' ', false, error_handler_t::replace) writes for the same
// document (PrintJson's format), without building the document first: for
// answers made on every request of kinesphere-serve, where building the
// nlohmann tree and dumping it cost more than the search's bookkeeping.
// The caller gives each object's keys in ascending byte order, as
// nlohmann's std::map keeps them (tests compare the two).
#ifndef KINESPHERE_UTIL_JSON_WRITER_H_
#define KINESPHERE_UTIL_JSON_WRITER_H_

#include <cmath>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace kinesphere::internal {

class JsonWriter {
 public:
  JsonWriter() { out_.reserve(4096); }
  JsonWriter& BeginObject() { return Open('{'); }
  JsonWriter& EndObject() { return Close('}'); }
  JsonWriter& BeginArray() { return Open('['); }
  JsonWriter& EndArray() { return Close(']'); }
  // The next member's name (plain ASCII, no escapes).
  JsonWriter& Key(const char* key) {
    Element();
    out_ += '"';
    out_ += key;
    out_ += "\": ";
    keyed_ = true;
    return *this;
  }
  // The next member's name, any text (escaped as String escapes it).
  JsonWriter& Key(const std::string& key) {
    String(key);
    out_ += ": ";
    keyed_ = true;
    return *this;
  }
  JsonWriter& Null() {
    Element();
    out_ += "null";
    return *this;
  }
  JsonWriter& Bool(bool v) {
    Element();
    out_ += v ? "true" : "false";
    return *this;
  }
  JsonWriter& Int(std::int64_t v) {
    Element();
    out_ += std::to_string(v);
    return *this;
  }
  JsonWriter& Double(double v) {
    Element();
    if (!std::isfinite(v)) {
      out_ += "null";
      return *this;
    }
    char buf[64];  // nlohmann's number buffer
    char* end = ::nlohmann::detail::to_chars(buf, buf + sizeof buf, v);
    out_.append(buf, static_cast<std::size_t>(end - buf));
    return *this;
  }
  JsonWriter& String(const std::string& s) {
    Element();
    bool plain = true;
    for (unsigned char c : s)
      if (c < 0x20 || c > 0x7e || c == '"' || c == '\\') {
        plain = false;
        break;
      }
    if (plain) {
      out_ += '"';
      out_ += s;
      out_ += '"';
    } else {  // escapes and UTF-8 (invalid bytes: U+FFFD) as nlohmann does
      out_ += nlohmann::json(s).dump(-1, ' ', false,
                                     nlohmann::json::error_handler_t::replace);
    }
    return *this;
  }
  JsonWriter& Strings(const std::vector<std::string>& v) {
    BeginArray();
    for (const std::string& s : v) String(s);
    return EndArray();
  }
  JsonWriter& Ints(const std::vector<std::int64_t>& v) {
    BeginArray();
    for (std::int64_t i : v) Int(i);
    return EndArray();
  }
  // The document with PrintJson's final newline.
  std::string Take() {
    out_ += '\n';
    return std::move(out_);
  }

 private:
  // Before a value or a key: the separator and indentation its container
  // asks for (a value after its key needs none).
  void Element() {
    if (keyed_) {
      keyed_ = false;
      return;
    }
    if (counts_.empty()) return;
    out_ += counts_.back()++ == 0 ? "\n" : ",\n";
    out_.append(2 * counts_.size(), ' ');
  }
  JsonWriter& Open(char c) {
    Element();
    out_ += c;
    counts_.push_back(0);
    return *this;
  }
  JsonWriter& Close(char c) {
    const int n = counts_.back();
    counts_.pop_back();
    if (n > 0) {
      out_ += '\n';
      out_.append(2 * counts_.size(), ' ');
    }
    out_ += c;
    return *this;
  }

  std::string out_;
  std::vector<int> counts_;  // elements so far, per open container
  bool keyed_ = false;       // a key was written: its value follows
};

}  // namespace kinesphere::internal

#endif  // KINESPHERE_UTIL_JSON_WRITER_H_
