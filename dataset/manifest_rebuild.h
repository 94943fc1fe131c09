// Bringing a dataset's manifest back in line with its journal. journal.log is the source of
// truth; dataset.yaml is derived from it and rewritten now and then, so a capture stopped by
// a full disk, a read-only folder or a crash between a journal line and the next manifest
// write leaves the manifest behind. Reading a dataset folds the journal in, so that no
// reader (verify, fit, export) ever sees a manifest that disagrees with the journal.
#pragma once

#include <cstddef>

#include "dataset/dataset.h"

namespace btf {

/// Applies DIR/journal.log (if there is one) to the entries of `dataset` (as read from
/// DIR/dataset.yaml) that it has not recorded yet: missing, with no reason. Returns the
/// number of entries that changed (0: the manifest was not behind the journal).
/// When any did and `rewrite` is set, dataset.yaml is rewritten atomically; that is best
/// effort (a read-only folder keeps its stale file; `dataset` is right all the same). A
/// journal that cannot be read leaves `dataset` as it is: resuming the capture reports it.
size_t rebuild_manifest_from_journal(Dataset& dataset, bool rewrite = true);

}  // namespace btf
