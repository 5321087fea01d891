// python/src/enums.hpp - the library's enums as Python enums: every value under its C++ name
// (StepStatus.FeatureLost), with .text giving the library's toString() ("feature_lost", the word
// summary.json and trajectory.csv use) and from_text() the inverse.
#pragma once

#include <initializer_list>
#include <string>
#include <utility>

#include "common.hpp"

namespace vservo::python {

template <typename E>
py::enum_<E> bindEnum(py::handle scope, const char* name, const char* doc,
                      std::initializer_list<std::pair<const char*, E>> values) {
  py::enum_<E> e(scope, name, doc);
  for (const auto& [n, v] : values) e.value(n, v);
  e.def_property_readonly("text", [](E v) { return std::string(toString(v)); },
                          "The library's name of the value (as in summary.json and trajectory.csv).");
  std::vector<std::pair<std::string, E>> table;
  for (const auto& [n, v] : values) table.emplace_back(std::string(toString(v)), v);
  e.def_static(
      "from_text",
      [table, name = std::string(name)](const std::string& text) {
        std::string known;
        for (const auto& [t, v] : table) {
          if (t == text) return v;
          known += (known.empty() ? "" : ", ") + t;
        }
        throw py::value_error(name + ": unknown value '" + text + "' (one of " + known + ")");
      },
      py::arg("text"), "The value whose .text is `text` (ValueError otherwise).");
  return e;
}

void bindEnums(py::module_& m);

}  // namespace vservo::python
