// tests/fuzz/replay_main.cpp — runs a fuzz target's entry point on files, without libFuzzer.
//
// Linked with one fuzz_<name>.cpp in the normal test build (any compiler):
//   fuzz_replay_<name> DIR_OR_FILE...
// feeds every regular file (directories: their files, sorted by name) to
// LLVMFuzzerTestOneInput once, as libFuzzer would replay a corpus. A finding
// aborts (the harnesses trap; an escaping exception terminates), so the CTest
// test fails and names the file being replayed on stderr. An empty corpus is an
// error: a replay that replays nothing guards nothing.
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size);

namespace {

namespace fs = std::filesystem;

bool replay(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) {
    std::fprintf(stderr, "fuzz replay: cannot read %s\n", file.c_str());
    return false;
  }
  const std::vector<char> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  std::fprintf(stderr, "fuzz replay: %s (%zu bytes)\n", file.c_str(), bytes.size());
  // libFuzzer never passes a null pointer; keep one valid byte behind an empty input.
  static const std::uint8_t kEmpty[1] = {0};
  const auto* data = bytes.empty() ? kEmpty : reinterpret_cast<const std::uint8_t*>(bytes.data());
  (void)LLVMFuzzerTestOneInput(data, bytes.size());
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: %s DIR_OR_FILE...\n", argv[0]);
    return 2;
  }
  std::size_t n = 0;
  for (int i = 1; i < argc; ++i) {
    const fs::path arg(argv[i]);
    std::vector<fs::path> files;
    std::error_code ec;
    if (fs::is_directory(arg, ec)) {
      for (const auto& e : fs::directory_iterator(arg, ec))
        if (e.is_regular_file()) files.push_back(e.path());
      if (ec) {
        std::fprintf(stderr, "fuzz replay: cannot list %s: %s\n", arg.c_str(), ec.message().c_str());
        return 1;
      }
      std::sort(files.begin(), files.end());
    } else {
      files.push_back(arg);
    }
    for (const auto& f : files) {
      if (!replay(f)) return 1;
      ++n;
    }
  }
  if (n == 0) {
    std::fprintf(stderr, "fuzz replay: no inputs found\n");
    return 1;
  }
  std::printf("fuzz replay: %zu inputs, no finding\n", n);
  return 0;
}
