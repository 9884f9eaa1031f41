// A small JSON writer for pfgen's machine-readable output: objects one key per line,
// arrays on one line, numbers with 17 significant digits, non-finite numbers as null.
#pragma once

#include <Eigen/Dense>
#include <string>
#include <vector>

namespace pfgen {

class JsonWriter {
 public:
  JsonWriter& begin_object();
  JsonWriter& end_object();
  JsonWriter& begin_array();
  JsonWriter& end_array();
  JsonWriter& key(const std::string& k);
  JsonWriter& number(double v);
  JsonWriter& integer(long v);
  JsonWriter& boolean(bool v);
  JsonWriter& string(const std::string& v);
  JsonWriter& null();
  JsonWriter& vector(const Eigen::VectorXd& v);
  JsonWriter& vector(const Eigen::RowVectorXd& v);
  JsonWriter& matrix(const Eigen::MatrixXd& m);  // array of rows
  std::string str() const { return out_ + "\n"; }

  static std::string format_number(double v);
  static std::string quote(const std::string& s);

 private:
  void before_value();
  struct Level {
    bool object;
    bool empty;
  };
  std::string out_;
  std::vector<Level> stack_;
  bool after_key_ = false;
};

}  // namespace pfgen
