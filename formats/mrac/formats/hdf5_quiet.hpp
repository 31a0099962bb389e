// Internal to formats/ (includes <hdf5.h>): HDF5's automatic error printing switched off for the
// lifetime of one of our HDF5 operations, and the caller's handler put back afterwards.
//
// HDF5 prints its error stack to stderr on every failed call unless the program says otherwise; our
// writer and reader report failures themselves (the file, the field and the system's reason,
// hdf5Reason()), so the library's own print would only repeat them as noise. The setting is the
// process's (per thread in a thread-safe HDF5 build), not ours: a host program that prints HDF5
// errors, or installed its own handler, keeps it once our call returns, whether it returned or threw.
#pragma once

#include <hdf5.h>

namespace mrac::formats {

class Hdf5QuietErrors {
 public:
  Hdf5QuietErrors() {
    saved_ = H5Eget_auto2(H5E_DEFAULT, &func_, &data_) >= 0;
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  }
  ~Hdf5QuietErrors() {
    if (saved_) H5Eset_auto2(H5E_DEFAULT, func_, data_);
  }
  Hdf5QuietErrors(const Hdf5QuietErrors&) = delete;
  Hdf5QuietErrors& operator=(const Hdf5QuietErrors&) = delete;

 private:
  H5E_auto2_t func_ = nullptr;
  void* data_ = nullptr;
  bool saved_ = false;
};

}  // namespace mrac::formats
