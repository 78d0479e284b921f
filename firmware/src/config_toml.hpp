#pragma once
// The TOML reading that `scan --config` (config.cpp) and `run --config` (appliance_config.cpp)
// share: the checked parse, one table read against a fixed schema, and the pipeline's sections.
#include <array>
#include <cstdint>
#include <set>
#include <span>
#include <sstream>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <toml++/toml.h>

#include "base/quote.hpp"
#include "pipeline/config.hpp"

namespace sf::fw {

// Reads a whole file; false with "cannot read config NAME: ..." in error.
bool read_config_file(const std::string& path, std::string& text, std::string& error);
// The pre-scan (control characters, non-ASCII outside comments) and toml++'s parse; errors are
// "NAME:LINE[:COL]: ...".
bool parse_toml(const std::string& toml_text, const std::string& file_name, toml::table& root, std::string& error);
// [pipeline], [compute], [preprocess], [icp], [volume], [raycast].
bool is_pipeline_section(std::string_view name);
// Every top-level key of root must be a pipeline section or one of more_sections, and a table.
bool check_sections(const toml::table& root, const std::string& source, std::span<const char* const> more_sections,
                    std::string& error);
// Reads those sections of root (others are the caller's) into config and checks the rules
// between keys. source is the escaped file name that starts every message.
bool read_pipeline_sections(const toml::table& root, const std::string& source, pipe::PipelineConfig& config,
                            std::string& error);

// Config text quoted in a one-line message, control characters escaped.
inline std::string printable(std::string_view text) { return escape_text(text); }

// Reads one table's keys against a fixed schema: unknown keys and bad values become errors.
class TableReader {
 public:
  TableReader(const toml::table* table, std::string section, const std::string& source, std::string& error)
      : table_(table), section_(std::move(section)), source_(source), error_(error) {}

  bool ok() const { return error_.empty(); }

  void real(std::string_view key, float& out, double lo, double hi) {
    const toml::node* node = take(key);
    if (!node || !ok()) return;
    const auto value = node->value<double>();  // integers are accepted as reals too
    if (!value) return fail_type(key, "a number");
    if (!(*value >= lo && *value <= hi)) return fail_range(key, format(*value), lo, hi);
    out = static_cast<float>(*value);
  }

  void boolean(std::string_view key, bool& out) {
    const toml::node* node = take(key);
    if (!node || !ok()) return;
    const auto value = node->value<bool>();
    if (!value || !node->is_boolean()) return fail_type(key, "true or false");
    out = *value;
  }

  template <typename Int>
  void integer(std::string_view key, Int& out, std::int64_t lo, std::int64_t hi) {
    const toml::node* node = take(key);
    if (!node || !ok()) return;
    const auto value = node->as_integer();
    if (!value) return fail_type(key, "an integer");
    if (value->get() < lo || value->get() > hi) return fail_range(key, std::to_string(value->get()), lo, hi);
    out = static_cast<Int>(value->get());
  }

  // A number for all three axes, or an array of three.
  template <typename Vec>
  void vector3(std::string_view key, Vec& out, double lo, double hi, bool integral) {
    const toml::node* node = take(key);
    if (!node || !ok()) return;
    if (const toml::array* array = node->as_array()) {
      if (array->size() != 3) return fail_type(key, "3 numbers");
      for (std::size_t i = 0; i < 3 && ok(); ++i) element(key, (*array)[i], out[static_cast<int>(i)], lo, hi, integral);
    } else {
      typename Vec::Scalar single{};
      element(key, *node, single, lo, hi, integral);
      if (ok()) out.setConstant(single);
    }
  }

  // One of a fixed set of words, e.g. kernels = "fixed" | "float-ref".
  template <typename Enum, std::size_t N>
  void choice(std::string_view key, Enum& out, const std::pair<const char*, Enum> (&choices)[N]) {
    const toml::node* node = take(key);
    if (!node || !ok()) return;
    std::string allowed;
    for (const auto& [word, value] : choices) allowed += std::string(allowed.empty() ? "\"" : " | \"") + word + "\"";
    const auto text = node->value<std::string_view>();
    if (!text) return fail_type(key, allowed);
    for (const auto& [word, value] : choices) {
      if (*text == word) {
        out = value;
        return;
      }
    }
    error_ = source_ + ": " + section_ + "." + std::string(key) + " = \"" + printable(*text) + "\" is not " + allowed;
  }

  template <std::size_t N>
  void int_array(std::string_view key, std::array<int, N>& out, int lo, int hi) {
    const toml::node* node = take(key);
    if (!node || !ok()) return;
    const toml::array* array = node->as_array();
    if (!array || array->size() != N) return fail_type(key, std::to_string(N) + " integers");
    for (std::size_t i = 0; i < N && ok(); ++i) {
      const auto value = (*array)[i].value<std::int64_t>();
      if (!value || !(*array)[i].is_integer()) return fail_type(key, std::to_string(N) + " integers");
      if (*value < lo || *value > hi) return fail_range(key, std::to_string(*value), lo, hi);
      out[i] = static_cast<int>(*value);
    }
  }

  // A string of at most max_length printable bytes; empty allowed only when allow_empty.
  void text(std::string_view key, std::string& out, bool allow_empty = false, std::size_t max_length = 4096) {
    const toml::node* node = take(key);
    if (!node || !ok()) return;
    const auto value = node->value<std::string_view>();
    if (!value || !node->is_string()) return fail_type(key, "a string");
    if (value->empty() && !allow_empty) return fail_type(key, "a non-empty string");
    if (value->size() > max_length) return fail_type(key, "at most " + std::to_string(max_length) + " bytes");
    out = std::string(*value);
  }

  // An array of words, each one of choices, none twice, at least one.
  template <typename Enum, std::size_t N>
  void choice_list(std::string_view key, std::vector<Enum>& out, const std::pair<const char*, Enum> (&choices)[N]) {
    const toml::node* node = take(key);
    if (!node || !ok()) return;
    std::string allowed;
    for (const auto& [word, value] : choices) allowed += std::string(allowed.empty() ? "\"" : " | \"") + word + "\"";
    const toml::array* array = node->as_array();
    if (!array || array->empty()) return fail_type(key, "a non-empty array of " + allowed);
    std::vector<Enum> parsed;
    for (const toml::node& element : *array) {
      const auto word = element.value<std::string_view>();
      if (!word || !element.is_string()) return fail_type(key, "an array of " + allowed);
      bool found = false;
      for (const auto& [name, value] : choices) {
        if (*word != name) continue;
        found = true;
        for (Enum seen : parsed)
          if (seen == value) {
            error_ = source_ + ": " + section_ + "." + std::string(key) + " names \"" + printable(*word) + "\" twice";
            return;
          }
        parsed.push_back(value);
      }
      if (!found) {
        error_ =
            source_ + ": " + section_ + "." + std::string(key) + " has \"" + printable(*word) + "\", not " + allowed;
        return;
      }
    }
    out = parsed;
  }

  // N numbers, each in [lo, hi].
  template <std::size_t N>
  void real_array(std::string_view key, std::array<float, N>& out, double lo, double hi) {
    const toml::node* node = take(key);
    if (!node || !ok()) return;
    const toml::array* array = node->as_array();
    if (!array || array->size() != N) return fail_type(key, std::to_string(N) + " numbers");
    std::array<float, N> parsed{};
    for (std::size_t i = 0; i < N && ok(); ++i) element(key, (*array)[i], parsed[i], lo, hi, false);
    if (ok()) out = parsed;
  }

  // Whether the table has the key (read or not).
  bool has(std::string_view key) const { return table_ && table_->contains(key); }
  const std::string& where() const { return source_; }
  // A rule between keys failed: "<source>: <section>.<key> <what>".
  void fail(std::string_view key, const std::string& what) {
    if (ok()) error_ = source_ + ": " + section_ + "." + std::string(key) + " " + what;
  }

  // Call last: every key in the table must have been read.
  void reject_unknown_keys() {
    if (!table_ || !ok()) return;
    for (const auto& [key, node] : *table_) {
      if (!known_.count(std::string(key.str())))
        error_ = source_ + ": unknown key '" + section_ + "." + printable(key.str()) + "'";
      if (!ok()) return;
    }
  }

 private:
  const toml::node* take(std::string_view key) {
    known_.insert(std::string(key));
    return table_ ? table_->get(key) : nullptr;
  }
  template <typename T>
  void element(std::string_view key, const toml::node& node, T& out, double lo, double hi, bool integral) {
    if (integral && !node.is_integer()) return fail_type(key, "integers");
    const auto value = node.value<double>();
    if (!value) return fail_type(key, "numbers");
    if (!(*value >= lo && *value <= hi)) return fail_range(key, format(*value), lo, hi);
    out = static_cast<T>(*value);
  }
  static std::string format(double value) {
    std::ostringstream text;
    text << value;
    return text.str();
  }
  void fail_type(std::string_view key, const std::string& expected) {
    error_ = source_ + ": " + section_ + "." + std::string(key) + " must be " + expected;
  }
  template <typename T>
  void fail_range(std::string_view key, const std::string& value, T lo, T hi) {
    error_ = source_ + ": " + section_ + "." + std::string(key) + " = " + value + " is out of range [" +
             format(static_cast<double>(lo)) + ", " + format(static_cast<double>(hi)) + "]";
  }

  const toml::table* table_;
  std::string section_;
  const std::string& source_;
  std::string& error_;
  std::set<std::string> known_;
};

}  // namespace sf::fw
