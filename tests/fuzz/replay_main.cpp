// Runs a libFuzzer target over its corpus without libFuzzer (gcc builds): every file, or every
// file in every directory, given on the command line goes through LLVMFuzzerTestOneInput once.
// Crashes and sanitizer reports fail the test as they would under the fuzzer.

#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <vector>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size);

namespace {

int run_file(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  const std::vector<char> bytes((std::istreambuf_iterator<char>(in)),
                                std::istreambuf_iterator<char>());
  LLVMFuzzerTestOneInput(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size());
  return 1;
}

}  // namespace

int main(int argc, char** argv) {
  int inputs = 0;
  // The empty input always runs: it is the first edge case of every decoder.
  LLVMFuzzerTestOneInput(nullptr, 0);
  for (int i = 1; i < argc; ++i) {
    const std::filesystem::path p(argv[i]);
    if (std::filesystem::is_directory(p)) {
      for (const auto& e : std::filesystem::recursive_directory_iterator(p)) {
        if (e.is_regular_file()) inputs += run_file(e.path());
      }
    } else if (std::filesystem::exists(p)) {
      inputs += run_file(p);
    } else {
      std::fprintf(stderr, "%s: no such corpus\n", argv[i]);
      return 1;
    }
  }
  std::printf("replayed %d corpus inputs\n", inputs);
  return 0;
}
