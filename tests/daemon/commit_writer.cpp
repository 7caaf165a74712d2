// Helper of test_commit_crash: commits revision after revision into DIR until killed.
//   commit_writer DIR atomic    through CommitStore (what the service does)
//   commit_writer DIR inplace   the negative control: rewrites extrinsics.json in place
// Writes one byte to stdout once it is about to start writing, so the test kills it mid-work.
#include <fcntl.h>
#include <unistd.h>

#include <cstdio>
#include <cstring>
#include <string>

#include "calib/io/extrinsics_file.hpp"
#include "daemon/common/commit_store.hpp"
#include "solution_fixture.hpp"

int main(int argc, char** argv) {
  if (argc != 3) return 2;
  const std::filesystem::path dir = argv[1];
  const bool inplace = std::strcmp(argv[2], "inplace") == 0;
  spancal::daemon::CommitStore store({dir, 0640, std::nullopt, 5});
  const char ready = 'r';
  if (::write(1, &ready, 1) != 1) return 3;
  for (int k = 0;; ++k) {
    if (!inplace) {
      store.commit(spancal::testing::testRecord(k, "crash-" + std::to_string(k)));
      continue;
    }
    spancal::ExtrinsicsMetadata meta{"crash-" + std::to_string(k), spancal::utcNowIso8601(), k};
    const std::string text =
        spancal::daemon::committedJson(spancal::testing::testSolution(k), meta);
    const int fd =
        ::open((dir / spancal::kExtrinsicsJson).c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0640);
    if (fd < 0) return 4;
    // Small writes: the window in which a reader sees a partial file is what this control shows.
    for (std::size_t at = 0; at < text.size(); at += 512)
      if (::write(fd, text.data() + at, std::min<std::size_t>(512, text.size() - at)) < 0) return 5;
    ::close(fd);
  }
}
