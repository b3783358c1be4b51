// The Python module pickplan._pickplan: errors as Python exceptions carrying the library's
// messages, then one registration function per area.
#include <pybind11/pybind11.h>

#include "bindings.hpp"
#include "pickplan/core/error.hpp"

namespace py = pybind11;

PYBIND11_MODULE(_pickplan, m) {
  m.doc() = "pickplan: plans robot picks from CAD models (C++ core; see docs/python.md)";
  // Bad input (the CLI's exit 2) is a ValueError; a budget that ended before there was a
  // result is a TimeoutError. Both carry the library's message: what, where, how to fix.
  static py::exception<pickplan::InputError> input_error(m, "InputError", PyExc_ValueError);
  static py::exception<pickplan::BudgetExceeded> budget(m, "BudgetExceeded", PyExc_TimeoutError);
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const pickplan::InputError& e) {
      input_error(e.what());
    } catch (const pickplan::BudgetExceeded& e) {
      budget(e.what());
    }
  });
  pickplan::python::add_settings(m);
  pickplan::python::add_mesh(m);
  pickplan::python::add_robot(m);
  pickplan::python::add_grasp(m);
  pickplan::python::add_database(m);
  pickplan::python::add_sim(m);
  pickplan::python::add_motion(m);
  pickplan::python::add_pick(m);
  pickplan::python::add_view(m);
}
