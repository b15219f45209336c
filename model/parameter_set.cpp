#include "model/parameter_set.h"

#include <cmath>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include "model/furuta_pendulum.h"

namespace vnmpc {

std::pair<int, int> line_column(std::string_view text, std::size_t offset) {
  int line = 1, column = 1;
  for (std::size_t i = 0; i < offset && i < text.size(); ++i) {
    if (text[i] == '\n') {
      ++line;
      column = 1;
    } else {
      ++column;
    }
  }
  return {line, column};
}

std::size_t json_overflow_offset(std::string_view text, std::string_view message) {
  const std::string_view lead = "parsing '";
  const std::size_t open = message.find(lead);
  if (open == std::string_view::npos) return 0;
  const std::size_t from = open + lead.size();
  const std::size_t close = message.find('\'', from);
  if (close == std::string_view::npos || close == from) return 0;
  const std::size_t at = text.find(message.substr(from, close - from));
  return at == std::string_view::npos ? 0 : at;
}

namespace {

[[noreturn]] void fail(const std::string& source, int line, int column, const std::string& what) {
  throw ParameterFileError(source + ":" + std::to_string(line) + ":" + std::to_string(column) +
                           ": " + what);
}

// Where `key` first appears as a JSON key in the text (for messages about a parsed value).
std::pair<int, int> locate_key(std::string_view text, const std::string& key) {
  const std::string quoted = "\"" + key + "\"";
  const std::size_t at = text.find(quoted);
  return line_column(text, at == std::string_view::npos ? 0 : at);
}

// Where row `index` (1-based) of "constraints"."rows" starts in the text (the "constraints" key if
// it cannot be found: a row that is not an array).
std::pair<int, int> locate_row(std::string_view text, std::size_t index) {
  const std::size_t key = text.find("\"constraints\"");
  const std::size_t rows = key == std::string_view::npos ? key : text.find("\"rows\"", key);
  const std::size_t open = rows == std::string_view::npos ? rows : text.find('[', rows);
  if (open == std::string_view::npos) return locate_key(text, "constraints");
  int depth = 0;
  std::size_t seen = 0;
  for (std::size_t i = open; i < text.size(); ++i) {
    if (text[i] == '[' && ++depth == 2 && ++seen == index) return line_column(text, i);
    if (text[i] == ']' && --depth == 0) break;
  }
  return locate_key(text, "constraints");
}

}  // namespace

ParameterSet ParameterSet::midpoint() const {
  ParameterSet m = *this;
  for (auto& v : m.values) v = Interval(v.mid());
  return m;
}

const Interval& ParameterSet::operator[](const std::string& name) const {
  for (std::size_t i = 0; i < names.size(); ++i) {
    if (names[i] == name) return values[i];
  }
  throw std::invalid_argument("expected a parameter of the set, got '" + name + "'");
}

ParameterSet paper_parameters() {
  const char* table[][3] = {
      {"mu1", "9.63318e-4", "1.22604e-3"}, {"mu2", "2.19585e-3", "2.79471e-3"},
      {"mu3", "7.227e-4", "8.833e-4"},     {"mu4", "1.08271e-3", "1.37799e-3"},
      {"mug", "6.24299e-2", "8.44641e-2"}, {"fv1", "0.043012", "0.13002"},
      {"fv2", "0.000454", "0.001174"}};
  ParameterSet set;
  set.model = "furuta-pendulum";
  for (const auto& row : table) {
    set.names.emplace_back(row[0]);
    set.values.push_back(hull(Interval::decimal(row[1]), Interval::decimal(row[2])));
  }
  return set;
}

std::vector<Interval> default_identification_prior() {
  std::vector<Interval> prior;
  for (const Interval& b : paper_parameters().values) prior.push_back(Interval(0.0, 10.0 * b.hi()));
  return prior;
}

ParameterSet parse_parameter_set(std::string_view text, const std::string& source,
                                 const OdeModel& model) {
  nlohmann::json doc;
  try {
    doc = nlohmann::json::parse(text);
  } catch (const nlohmann::json::parse_error& e) {
    const auto [line, column] = line_column(text, e.byte == 0 ? 0 : e.byte - 1);
    std::string what = e.what();
    if (const auto pos = what.find("parse error"); pos != std::string::npos)
      what = what.substr(pos);
    fail(source, line, column, "not valid JSON: " + what);
  } catch (const nlohmann::json::out_of_range& e) {  // a number outside double's range
    const auto [line, column] = line_column(text, json_overflow_offset(text, e.what()));
    fail(source, line, column, "expected a number within double's range");
  }
  if (!doc.is_object())
    fail(source, 1, 1, "expected a JSON object with \"model\" and \"parameters\"");
  if (!doc.contains("model") || !doc["model"].is_string()) {
    fail(source, 1, 1, "expected a string member \"model\"");
  }
  const std::string name = doc["model"].get<std::string>();
  if (name != model.name()) {
    const auto [l, c] = locate_key(text, "model");
    fail(source, l, c, "expected model \"" + model.name() + "\", got \"" + name + "\"");
  }
  if (!doc.contains("parameters") || !doc["parameters"].is_object()) {
    fail(source, 1, 1, "expected an object member \"parameters\"");
  }
  const auto& params = doc["parameters"];
  ParameterSet set;
  set.model = name;
  for (const auto& variable : model.params()) {
    if (!params.contains(variable.name)) {
      const auto [l, c] = locate_key(text, "parameters");
      fail(source, l, c, "missing parameter \"" + variable.name + "\"");
    }
    const auto& v = params[variable.name];
    const auto [l, c] = locate_key(text, variable.name);
    if (!v.is_array() || v.size() != 2 || !v[0].is_number() || !v[1].is_number()) {
      fail(source, l, c, "expected \"" + variable.name + "\": [lo, hi] with two numbers");
    }
    const double lo = v[0].get<double>();
    const double hi = v[1].get<double>();
    if (!std::isfinite(lo) || !std::isfinite(hi) || lo > hi) {
      fail(source, l, c, "expected finite bounds with lo <= hi for \"" + variable.name + "\"");
    }
    set.names.push_back(variable.name);
    set.values.emplace_back(lo, hi);
  }
  for (const auto& [key, value] : params.items()) {
    if (model.param_index(key) < 0) {
      const auto [l, c] = locate_key(text, key);
      fail(source, l, c, "unknown parameter \"" + key + "\" for model " + model.name());
    }
  }
  if (doc.contains("constraints")) {
    const auto [l, c] = locate_key(text, "constraints");
    const auto& cj = doc["constraints"];
    if (!cj.is_object() || !cj.contains("rows") || !cj["rows"].is_array())
      fail(source, l, c, "expected \"constraints\": {\"rows\": [[...], ...]}");
    const std::size_t k = set.names.size();
    std::size_t index = 0;
    for (const auto& row : cj["rows"]) {
      ++index;
      // Located only on error: the scan is linear in the text, and there can be thousands of rows.
      const auto bad = [&](const std::string& what) {
        const auto [rl, rc] = locate_row(text, index);
        fail(source, rl, rc, "\"constraints\" row " + std::to_string(index) + ": " + what);
      };
      if (!row.is_array() || row.size() != 2 * k + 2)
        bad("expected " + std::to_string(2 * k + 2) + " numbers");
      std::vector<double> v;
      for (const auto& x : row) {
        if (!x.is_number()) bad("expected numbers");
        v.push_back(x.get<double>());
        if (!std::isfinite(v.back())) bad("expected finite numbers");
      }
      LinearConstraint lc;
      for (std::size_t i = 0; i <= k; ++i) {
        if (v[2 * i] > v[2 * i + 1]) bad("expected lo <= hi in pair " + std::to_string(i + 1));
        const Interval x(v[2 * i], v[2 * i + 1]);
        if (i < k) {
          lc.a.push_back(x);
        } else {
          lc.b = x;
        }
      }
      set.constraints.push_back(std::move(lc));
    }
  }
  return set;
}

ParameterSet load_parameter_set(const std::string& spec, const OdeModel& model) {
  if (spec == "paper") {
    if (model.name() != "furuta-pendulum") {
      throw ParameterFileError("the built-in set 'paper' is for furuta-pendulum, not " +
                               model.name());
    }
    return paper_parameters();
  }
  std::ifstream in(spec, std::ios::binary);
  if (!in)
    throw ParameterFileError(spec + ":1:1: cannot open the parameter file (or give 'paper')");
  std::ostringstream text;
  text << in.rdbuf();
  return parse_parameter_set(text.str(), spec, model);
}

ParameterSet load_pendulum_parameter_set(const std::string& spec) {
  const OdeModel* model = furuta_pendulum_model("furuta-pendulum");
  if (spec != "paper") {
    std::ifstream in(spec, std::ios::binary);
    if (!in)
      throw ParameterFileError(spec + ":1:1: cannot open the parameter file (or give 'paper')");
    std::ostringstream text;
    text << in.rdbuf();
    // The model the file names, if it is one of the pendulum's (otherwise the parse below says
    // which model it expected).
    try {
      const nlohmann::json doc = nlohmann::json::parse(text.str());
      if (doc.is_object() && doc.contains("model") && doc["model"].is_string())
        if (const OdeModel* named = furuta_pendulum_model(doc["model"].get<std::string>()))
          model = named;
    } catch (const nlohmann::json::exception&) {
    }
    return parse_parameter_set(text.str(), spec, *model);
  }
  return load_parameter_set(spec, *model);
}

std::string to_json(const ParameterSet& set) {
  std::ostringstream out;
  out << "{\n  \"model\": \"" << set.model << "\",\n  \"parameters\": {\n";
  for (std::size_t i = 0; i < set.names.size(); ++i) {
    out << "    \"" << set.names[i] << "\": [" << format_bound(set.values[i].lo(), false) << ", "
        << format_bound(set.values[i].hi(), true) << "]" << (i + 1 < set.names.size() ? "," : "")
        << "\n";
  }
  out << "  }";
  if (!set.constraints.empty())
    out << ",\n  \"constraints\": {\n    \"rows\": " << constraint_rows_json(set.constraints, 4)
        << "\n  }";
  out << "\n}\n";
  return out.str();
}

std::string constraint_rows_json(const std::vector<LinearConstraint>& rows, int indent) {
  const std::string pad(static_cast<std::size_t>(indent) + 2, ' ');
  std::ostringstream out;
  out << "[";
  for (std::size_t r = 0; r < rows.size(); ++r) {
    nlohmann::json row = nlohmann::json::array();
    for (const Interval& a : rows[r].a) {
      row.push_back(a.lo());
      row.push_back(a.hi());
    }
    row.push_back(rows[r].b.lo());
    row.push_back(rows[r].b.hi());
    out << (r == 0 ? "\n" : ",\n") << pad << row.dump();
  }
  out << "\n" << std::string(static_cast<std::size_t>(indent), ' ') << "]";
  return out.str();
}

}  // namespace vnmpc
