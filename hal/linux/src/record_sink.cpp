#include "hal_linux/record_sink.hpp"

#include "hal_linux/number_text.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <utility>

namespace hal_linux {

namespace {

bool write_all(int fd, const char* data, std::size_t len) {
  while (len > 0) {
    const ssize_t n = ::write(fd, data, len);
    if (n < 0) {
      if (errno == EINTR) continue;
      return false;
    }
    data += n;
    len -= static_cast<std::size_t>(n);
  }
  return true;
}

int create_file(const std::string& path) {
  return ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
}

}  // namespace

// ---- CsvRecordSink ---------------------------------------------------------------------------

CsvRecordSink::CsvRecordSink(std::string path, std::size_t buffer_bytes)
    : base_path_(std::move(path)), buffer_bytes_(buffer_bytes < 4096 ? 4096 : buffer_bytes) {
  tables_.reserve(kMaxTables);
}

CsvRecordSink::~CsvRecordSink() {
  flush();
  for (Table& t : tables_) {
    if (t.fd >= 0) ::close(t.fd);
    t.fd = -1;
  }
  if (first_fd_ >= 0) ::close(first_fd_);
}

bool CsvRecordSink::open(std::string* error) {
  if (first_fd_ >= 0 || !tables_.empty()) return true;
  first_fd_ = create_file(base_path_);
  if (first_fd_ < 0) {
    if (error != nullptr) *error = "cannot create '" + base_path_ + "': " + std::strerror(errno);
    return false;
  }
  return true;
}

std::string CsvRecordSink::path_for_table(const std::string& base, const char* name) {
  const std::size_t slash = base.find_last_of('/');
  const std::size_t dot = base.find_last_of('.');
  const bool has_ext = dot != std::string::npos && (slash == std::string::npos || dot > slash + 1);
  if (!has_ext) return base + "." + name;
  return base.substr(0, dot) + "." + name + base.substr(dot);
}

bool CsvRecordSink::open_file(Table& t, std::string* error) {
  t.fd = create_file(t.path);
  if (t.fd < 0) {
    if (error != nullptr) *error = std::strerror(errno);
    return false;
  }
  return true;
}

int CsvRecordSink::begin_table(const char* name, std::span<const char* const> columns) {
  if (tables_.size() >= kMaxTables || columns.empty()) return -1;
  Table t;
  if (tables_.empty()) {
    t.path = base_path_;
    if (first_fd_ >= 0) {
      t.fd = first_fd_;
      first_fd_ = -1;
    } else if (!open_file(t, nullptr)) {
      return -1;
    }
  } else {
    t.path = path_for_table(base_path_, name != nullptr ? name : "table");
    if (!open_file(t, nullptr)) return -1;
  }
  t.columns = columns.size();
  // Room for the header and for at least one full row (32 characters per value).
  std::size_t need = 1;
  for (const char* c : columns) need += std::strlen(c != nullptr ? c : "") + 1;
  const std::size_t row_max = t.columns * 33 + 1;
  t.buffer.resize(std::max(buffer_bytes_, std::max(need, row_max) * 2));
  tables_.push_back(std::move(t));
  Table& tt = tables_.back();
  for (std::size_t i = 0; i < columns.size(); ++i) {
    if (i > 0) append(tt, ",", 1);
    const char* c = columns[i] != nullptr ? columns[i] : "";
    append(tt, c, std::strlen(c));
  }
  append(tt, "\n", 1);
  return static_cast<int>(tables_.size() - 1);
}

void CsvRecordSink::write_out(Table& t) {
  if (t.used == 0) return;
  if (t.fd < 0 || !write_all(t.fd, t.buffer.data(), t.used)) ++write_errors_;
  t.used = 0;
}

void CsvRecordSink::append(Table& t, const char* text, std::size_t len) {
  if (t.used + len > t.buffer.size()) write_out(t);
  if (len > t.buffer.size()) {  // longer than the whole buffer (a very long header): direct
    if (t.fd < 0 || !write_all(t.fd, text, len)) ++write_errors_;
    return;
  }
  std::memcpy(t.buffer.data() + t.used, text, len);
  t.used += len;
}

std::size_t CsvRecordSink::format_value(double v, char* buf) {
  // "%lld" for whole numbers, else "%.9g" (the same text as printf, hal_linux/number_text.hpp)
  if (std::isfinite(v) && v == std::nearbyint(v) && std::fabs(v) < 1e15) {
    return format_i64(buf, 32, static_cast<std::int64_t>(v));
  }
  return format_g(buf, 32, v, 9);
}

void CsvRecordSink::row(int table, std::span<const double> values) {
  if (table < 0 || static_cast<std::size_t>(table) >= tables_.size()) return;
  Table& t = tables_[static_cast<std::size_t>(table)];
  // A full row fits in the rest of the buffer or the buffer is written out first: one write(2)
  // at most per row, and the row's text is never split across two writes.
  const std::size_t row_max = t.columns * 33 + 1;
  if (t.used + row_max > t.buffer.size()) write_out(t);
  char* p = t.buffer.data() + t.used;
  for (std::size_t i = 0; i < t.columns; ++i) {
    if (i > 0) *p++ = ',';
    if (i < values.size()) p += format_value(values[i], p);
  }
  *p++ = '\n';
  t.used = static_cast<std::size_t>(p - t.buffer.data());
  ++t.rows;
}

void CsvRecordSink::flush() {
  for (Table& t : tables_) write_out(t);
}

std::string CsvRecordSink::table_path(int table) const {
  if (table < 0 || static_cast<std::size_t>(table) >= tables_.size()) return {};
  return tables_[static_cast<std::size_t>(table)].path;
}

std::uint64_t CsvRecordSink::rows(int table) const {
  if (table < 0 || static_cast<std::size_t>(table) >= tables_.size()) return 0;
  return tables_[static_cast<std::size_t>(table)].rows;
}

// ---- JsonStatsSink ---------------------------------------------------------------------------

JsonStatsSink::Node& JsonStatsSink::current() {
  Node* n = &root_;
  for (const std::size_t i : path_) n = &n->children[i];
  return *n;
}

JsonStatsSink::Node& JsonStatsSink::slot(const char* key) {
  Node& g = current();
  const std::string k = key != nullptr ? key : "";
  for (Node& c : g.children) {
    if (c.key == k) {
      c.children.clear();
      c.text.clear();
      return c;
    }
  }
  g.children.push_back(Node{k, Kind::kNull, 0.0, 0, false, {}, {}});
  return g.children.back();
}

void JsonStatsSink::number(const char* key, double value) {
  Node& n = slot(key);
  if (!std::isfinite(value)) {
    n.kind = Kind::kNull;
    return;
  }
  n.kind = Kind::kNumber;
  n.number = value;
}

void JsonStatsSink::integer(const char* key, std::int64_t value) {
  Node& n = slot(key);
  n.kind = Kind::kInteger;
  n.integer = value;
}

void JsonStatsSink::boolean(const char* key, bool value) {
  Node& n = slot(key);
  n.kind = Kind::kBool;
  n.boolean = value;
}

void JsonStatsSink::text(const char* key, const char* value) {
  Node& n = slot(key);
  n.kind = Kind::kText;
  n.text = value != nullptr ? value : "";
}

void JsonStatsSink::null(const char* key) { slot(key).kind = Kind::kNull; }

void JsonStatsSink::begin_group(const char* key) {
  Node& n = slot(key);
  n.kind = Kind::kGroup;
  Node& g = current();
  path_.push_back(static_cast<std::size_t>(&n - g.children.data()));
}

void JsonStatsSink::end_group() {
  if (!path_.empty()) path_.pop_back();
}

namespace {

void append_json_string(const std::string& s, std::string& out) {
  out += '"';
  for (const char ch : s) {
    const auto c = static_cast<unsigned char>(ch);
    switch (c) {
      case '"': out += "\\\""; break;
      case '\\': out += "\\\\"; break;
      case '\n': out += "\\n"; break;
      case '\r': out += "\\r"; break;
      case '\t': out += "\\t"; break;
      default:
        if (c < 0x20U) {
          char b[8];
          std::snprintf(b, sizeof b, "\\u%04x", static_cast<unsigned>(c));
          out += b;
        } else {
          out += ch;
        }
    }
  }
  out += '"';
}

}  // namespace

void JsonStatsSink::emit(const Node& n, int indent, std::string& out) {
  switch (n.kind) {
    case Kind::kNull: out += "null"; return;
    case Kind::kBool: out += n.boolean ? "true" : "false"; return;
    case Kind::kInteger: out += std::to_string(n.integer); return;
    case Kind::kNumber: {
      char b[32];
      CsvRecordSink::format_value(n.number, b);
      out += b;
      return;
    }
    case Kind::kText: append_json_string(n.text, out); return;
    case Kind::kGroup: break;
  }
  if (n.children.empty()) {
    out += "{}";
    return;
  }
  out += "{\n";
  const std::string pad(static_cast<std::size_t>(indent + 2), ' ');
  for (std::size_t i = 0; i < n.children.size(); ++i) {
    out += pad;
    append_json_string(n.children[i].key, out);
    out += ": ";
    emit(n.children[i], indent + 2, out);
    if (i + 1 < n.children.size()) out += ',';
    out += '\n';
  }
  out += std::string(static_cast<std::size_t>(indent), ' ');
  out += '}';
}

std::string JsonStatsSink::to_json() const {
  std::string out;
  emit(root_, 0, out);
  out += '\n';
  return out;
}

bool JsonStatsSink::write_file(const std::string& path, std::string* error) const {
  const std::string doc = to_json();
  const int fd = create_file(path);
  if (fd < 0) {
    if (error != nullptr) *error = "cannot create '" + path + "': " + std::strerror(errno);
    return false;
  }
  const bool ok = write_all(fd, doc.data(), doc.size());
  const int saved = errno;
  ::close(fd);
  if (!ok && error != nullptr) *error = "cannot write '" + path + "': " + std::strerror(saved);
  return ok;
}

}  // namespace hal_linux
