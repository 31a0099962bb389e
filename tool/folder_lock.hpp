// The lock of an output folder (docs/cli.md "Batch"): OUT/.mrac-batch.lock, an flock held until the
// process ends (released by the kernel however it ends). A batch holds it exclusively (and writes its
// PID into the file for the messages); `mrac run` holds it shared, so runs into one folder go on side
// by side, while a batch refuses to start beside a run and a run beside a batch.
#pragma once

#include <string>

namespace mrac::tool {

enum class FolderLock {
  Exclusive,  // batch: the folder is this process's alone
  Shared,  // run: no batch may write here meanwhile
};

/// Takes the lock of the output folder `dir` (which exists) for the rest of the process. Empty when
/// taken; else the message (the folder, who holds it, what to do): the caller refuses with exit 4.
std::string lockOutputFolder(const std::string& dir, FolderLock mode);

/// The locks of shard `k` of `n` of a batch (docs/cluster.md): the folder's lock shared (shards of
/// one batch write side by side, a whole batch is refused beside them) and OUT/.mrac-batch.shard-K-of-N.lock
/// exclusively (the same shard twice is refused; its PID and host are in the file). Empty when taken,
/// else the message.
std::string lockShardOfFolder(const std::string& dir, int k, int n);

}  // namespace mrac::tool
