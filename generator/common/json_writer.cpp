#include "pfgen/common/json_writer.hpp"

#include <fmt/format.h>

#include <cmath>

namespace pfgen {

std::string JsonWriter::format_number(double v) {
  if (!std::isfinite(v)) return "null";
  if (v == 0.0) return "0";  // also turns -0 into 0
  return fmt::format("{:.17g}", v);
}

std::string JsonWriter::quote(const std::string& s) {
  std::string q = "\"";
  for (unsigned char c : s) {
    switch (c) {
      case '"':
        q += "\\\"";
        break;
      case '\\':
        q += "\\\\";
        break;
      case '\n':
        q += "\\n";
        break;
      case '\t':
        q += "\\t";
        break;
      default:
        if (c < 0x20) {
          q += fmt::format("\\u{:04x}", c);
        } else {
          q += static_cast<char>(c);
        }
    }
  }
  return q + "\"";
}

void JsonWriter::before_value() {
  if (after_key_) {
    after_key_ = false;
    return;
  }
  if (!stack_.empty()) {
    Level& level = stack_.back();
    if (!level.empty) out_ += level.object ? "," : ", ";
    level.empty = false;
  }
}

JsonWriter& JsonWriter::begin_object() {
  before_value();
  out_ += "{";
  stack_.push_back({true, true});
  return *this;
}

JsonWriter& JsonWriter::end_object() {
  const bool empty = stack_.back().empty;
  stack_.pop_back();
  if (!empty) out_ += "\n" + std::string(2 * stack_.size(), ' ');
  out_ += "}";
  return *this;
}

JsonWriter& JsonWriter::begin_array() {
  before_value();
  out_ += "[";
  stack_.push_back({false, true});
  return *this;
}

JsonWriter& JsonWriter::end_array() {
  stack_.pop_back();
  out_ += "]";
  return *this;
}

JsonWriter& JsonWriter::key(const std::string& k) {
  Level& level = stack_.back();
  if (!level.empty) out_ += ",";
  level.empty = false;
  out_ += "\n" + std::string(2 * stack_.size(), ' ') + quote(k) + ": ";
  after_key_ = true;
  return *this;
}

JsonWriter& JsonWriter::number(double v) {
  before_value();
  out_ += format_number(v);
  return *this;
}

JsonWriter& JsonWriter::integer(long v) {
  before_value();
  out_ += std::to_string(v);
  return *this;
}

JsonWriter& JsonWriter::boolean(bool v) {
  before_value();
  out_ += v ? "true" : "false";
  return *this;
}

JsonWriter& JsonWriter::string(const std::string& v) {
  before_value();
  out_ += quote(v);
  return *this;
}

JsonWriter& JsonWriter::null() {
  before_value();
  out_ += "null";
  return *this;
}

JsonWriter& JsonWriter::vector(const Eigen::VectorXd& v) {
  begin_array();
  for (long i = 0; i < v.size(); ++i) number(v[i]);
  return end_array();
}

JsonWriter& JsonWriter::vector(const Eigen::RowVectorXd& v) {
  return vector(Eigen::VectorXd(v.transpose()));
}

JsonWriter& JsonWriter::matrix(const Eigen::MatrixXd& m) {
  begin_array();
  for (long i = 0; i < m.rows(); ++i) vector(Eigen::VectorXd(m.row(i).transpose()));
  return end_array();
}

}  // namespace pfgen
