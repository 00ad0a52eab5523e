// SPDX-License-Identifier: MIT
#pragma once
// Cooperative stop for long tuning runs: SIGINT/SIGTERM set a flag that the optimizer checks
// before every objective evaluation (then nlopt_force_stop), so the best-so-far is written and
// the process exits cleanly instead of dying mid-file.

#include <exception>

namespace pneutune::tune {

/// Installs handlers for SIGINT and SIGTERM that only set the stop flag. A second signal of
/// the same kind gets the default action (the handler is installed with SA_RESETHAND), so a
/// stuck run can still be killed with a second Ctrl-C.
void InstallStopSignalHandlers();
/// Restores the default actions.
void RemoveStopSignalHandlers();

/// True once a stop was requested (by a signal or by RequestStop).
bool StopRequested();
/// The signal number that requested the stop, or 0 (RequestStop gives -1).
int StopSignal();
/// Requests a stop from code (tests, a GUI...).
void RequestStop();
/// Requests a stop on behalf of `signal` received elsewhere (another MPI rank), so the exit code
/// names the signal that stopped the run. Keeps an earlier request; 0 does nothing.
void PropagateStop(int signal);
/// Clears the flag (before a new run).
void ClearStop();

/// Thrown by an objective that saw a stop request in the middle of an evaluation (between two
/// closed-loop runs): the evaluation is abandoned and does not count, so a stop takes one run,
/// not one evaluation (which can be thousands of runs).
struct EvaluationStopped : std::exception {
  const char* what() const noexcept override { return "evaluation stopped by a stop request"; }
};

}  // namespace pneutune::tune
