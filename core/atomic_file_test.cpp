#include "core/atomic_file.h"

#include <sys/wait.h>
#include <unistd.h>
#include <catch2/catch.hpp>

#include <fstream>

using namespace btf;
namespace fs = std::filesystem;

namespace {
/// A process id that is certainly gone: a child that has exited and been reaped.
long dead_pid() {
    pid_t child = ::fork();
    if (child == 0) ::_exit(0);
    int status = 0;
    ::waitpid(child, &status, 0);
    return child;
}

void touch(const fs::path& p) {
    std::ofstream(p) << "x";
}
}  // namespace

TEST_CASE("atomic temporaries: names are recognised with their writer's pid") {
    CHECK(atomic_temporary_pid(".dataset.tmp-4711-0.yaml") == 4711);
    CHECK(atomic_temporary_pid(".v001_l002.tmp-12-345.exr") == 12);
    CHECK(atomic_temporary_pid("..write-test.tmp-9-1") == 9);
    CHECK(atomic_temporary_pid(".a.tmp-b.tmp-77-2.ttex") == 77);
    for (const char* not_ours :
         {"dataset.tmp-1-0.yaml", ".dataset.tmp-x-0.yaml", ".dataset.tmp-1-.yaml",
          ".dataset.tmp-1-0.yaml.bak", ".tmp-1-0", ".notes.yaml", ".dataset.tmp-0-0.yaml"})
        CHECK_FALSE(is_atomic_temporary_name(not_ours));
}

TEST_CASE("atomic temporaries: only those of gone writers are stale and removed") {
    const fs::path dir = fs::temp_directory_path() / ("btf-atomic-" + std::to_string(::getpid()));
    fs::remove_all(dir);
    fs::create_directories(dir);
    const long dead = dead_pid();
    const fs::path stale = dir / (".m.tmp-" + std::to_string(dead) + "-0.ttex");
    const fs::path mine = dir / (".m.tmp-" + std::to_string(::getpid()) + "-1.ttex");
    const fs::path parent = dir / (".m.tmp-" + std::to_string(::getppid()) + "-2.ttex");
    const fs::path other = dir / ".m.ttex";
    for (const fs::path& p : {stale, mine, parent, other}) touch(p);
    CHECK(stale_temporaries(dir) == std::vector<fs::path>{stale});
    CHECK(remove_stale_temporaries(dir) == std::vector<fs::path>{stale});
    CHECK_FALSE(fs::exists(stale));
    CHECK(fs::exists(mine));
    CHECK(fs::exists(parent));
    CHECK(fs::exists(other));
    fs::remove_all(dir);
}
