#pragma once
// Errors and statuses shared by every module.
//
// Expected failure is a Status in a Result; a broken contract or bad input is an exception
// whose message says what is wrong, where, and how to fix it.
#include <stdexcept>
#include <string>
#include <string_view>

namespace pickplan {

/// Base of every exception pickplan throws.
class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Bad input: an unreadable or malformed file, an out-of-range argument.
/// The message names the input ("bunny.stl: line 17: ..."). The CLI maps it to exit code 2.
class InputError : public Error {
 public:
  using Error::Error;
};

/// The caller's wall-clock budget ran out inside a step that has no partial result to return
/// (reading a file, building a model). Not bad input: the CLI maps it to status "timeout" and
/// exit code 1. The message names the step and the budget.
class BudgetExceeded : public Error {
 public:
  using Error::Error;
};

/// Outcome of a query that can fail in an expected way.
enum class Status {
  kOk,        ///< the query produced a result
  kTimeout,   ///< the wall-clock budget ran out first
  kNoResult,  ///< the query finished but found nothing (no grasp, no plan, no hit)
};

std::string_view to_string(Status s);

}  // namespace pickplan
