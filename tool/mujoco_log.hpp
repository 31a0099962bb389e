// MuJoCo's warnings and errors: by default it appends them to MUJOCO_LOG.TXT in the current folder
// (wherever mrac was started) and prints them on stdout; its default error handler then waits for
// Enter and exits. mrac keeps them in the output folder instead, and on stderr.
#pragma once

#include <string>

namespace mrac::tool {

/// From now on MuJoCo's warnings (and errors) are appended to `dir`/MUJOCO_LOG.TXT with the time and
/// printed on stderr. An error then removes this process's temporaries and exits with status 1
/// (MuJoCo cannot go on after one). Without MuJoCo: does nothing. Thread-safe; the last folder wins.
void keepMujocoLogIn(const std::string& dir);

/// The file keepMujocoLogIn writes to ("" before it was called).
std::string mujocoLogPath();

}  // namespace mrac::tool
