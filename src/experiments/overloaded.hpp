// Private: the overload set for std::visit over the library's variants (ExperimentTask, sweep
// kinds): std::visit(Overloaded{[](const A&) {...}, [](const B&) {...}}, v).
#pragma once

namespace vservo::detail {

template <class... Ts>
struct Overloaded : Ts... {
  using Ts::operator()...;
};
template <class... Ts>
Overloaded(Ts...) -> Overloaded<Ts...>;

}  // namespace vservo::detail
