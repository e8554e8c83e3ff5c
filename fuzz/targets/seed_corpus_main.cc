// drc_fuzz_seeds EXAMPLES_DIR OUT_DIR: writes every fuzz target's seeds
// (fuzz/seed_corpus.h) as OUT_DIR/<target>/seed-<n> and its dictionary as
// OUT_DIR/<target>.dict, replacing what an earlier run wrote there.
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include "fuzz/seed_corpus.h"

namespace {

bool WriteFile(const std::filesystem::path& path, const std::string& bytes) {
  std::ofstream file(path, std::ios::binary | std::ios::trunc);
  file << bytes;
  return static_cast<bool>(file);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: %s EXAMPLES_DIR OUT_DIR\n", argv[0]);
    return 2;
  }
  const std::filesystem::path out = argv[2];
  for (std::string_view target : drc::fuzz::kFuzzTargets) {
    drc::StatusOr<drc::fuzz::SeedCorpus> corpus = drc::fuzz::BuildSeedCorpus(target, argv[1]);
    if (!corpus.ok()) {
      std::fprintf(stderr, "%s: %s\n", std::string(target).c_str(), corpus.status().ToString().c_str());
      return 1;
    }
    const std::filesystem::path directory = out / target;
    std::error_code error;
    std::filesystem::remove_all(directory, error);
    std::filesystem::create_directories(directory, error);
    if (error) {
      std::fprintf(stderr, "cannot create %s: %s\n", directory.c_str(), error.message().c_str());
      return 1;
    }
    for (size_t i = 0; i < corpus->inputs.size(); ++i) {
      if (!WriteFile(directory / ("seed-" + std::to_string(i)), corpus->inputs[i])) return 1;
    }
    if (!WriteFile(out / (std::string(target) + ".dict"), drc::fuzz::DictionaryText(corpus->dictionary))) return 1;
  }
  return 0;
}
