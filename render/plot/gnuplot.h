// gnuplot as a subprocess: finding the program and running a script with it.
#pragma once

#include <optional>
#include <stdexcept>
#include <string>

namespace dqpose::render::plot {

/// gnuplot could not be found, could not be run, or failed.
class PlotError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// The gnuplot program: $DQPOSE_GNUPLOT when set (a path, or a name looked up on PATH), else
/// `gnuplot` on PATH; nullopt when there is none (an executable file).
std::optional<std::string> findGnuplot();

/// findGnuplot(), or PlotError "gnuplot not found: install Debian's gnuplot-nox (apt-get install
/// gnuplot-nox), or set DQPOSE_GNUPLOT to the program".
std::string requireGnuplot();

/// Runs `program` with `script` on its standard input (an in-memory file, so a large script
/// cannot block) and its standard output discarded. Throws PlotError with what gnuplot wrote to
/// its standard error when it cannot be started, exits non-zero or is killed by a signal.
void runGnuplot(const std::string& program, const std::string& script);

}  // namespace dqpose::render::plot
