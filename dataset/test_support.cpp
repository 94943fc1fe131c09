#include "dataset/test_support.h"

#include <unistd.h>

#include <fstream>
#include <sstream>

namespace btf::test {

namespace fs = std::filesystem;

fs::path fresh_dir(const std::string& name) {
    fs::path p =
        fs::temp_directory_path() / ("btf_acq_test_" + std::to_string(::getpid()) + "_" + name);
    fs::remove_all(p);
    fs::create_directories(p);
    return p;
}

Sampling small_sampling(int views, int lights) {
    Sampling s;
    s.name = "small";
    auto ring = [](std::vector<SampleDirection>& out, int n, double theta) {
        out.push_back({0, Direction()});
        for (int i = 1; i < n; ++i)
            out.push_back(
                {i, Direction::from_spherical(Degrees(theta), Degrees(360.0 * (i - 1) / (n - 1)))});
    };
    ring(s.views, views, 30);
    ring(s.lights, lights, 45);
    return s;
}

std::string read_bytes(const fs::path& path) {
    std::ifstream in(path, std::ios::binary);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
}

std::map<std::string, std::string> dataset_bytes(const fs::path& dir) {
    std::map<std::string, std::string> out;
    out["dataset.yaml"] = read_bytes(dir / "dataset.yaml");
    out["journal.log"] = read_bytes(dir / "journal.log");
    for (const auto& f : fs::directory_iterator(dir / "images"))
        out[f.path().filename().string()] = read_bytes(f.path());
    return out;
}

size_t journal_lines(const fs::path& dir) {
    std::ifstream in(dir / "journal.log", std::ios::binary);
    size_t n = 0;
    for (char c; in.get(c);) n += c == '\n';
    return n;
}

}  // namespace btf::test
