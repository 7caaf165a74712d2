#pragma once
// Where the offline tools (`spancal verify`, `spancal compare`) take a calibration's result
// from: a committed revision, through readCommittedResult (daemon/common/revision_files.hpp),
// or a session solved by `spancal solve`, its solution.json when recordMismatch says it is that
// session's. Never an extrinsics.json alone: the record is what every consumer reads.
#include <filesystem>
#include <string>

#include "calib/io/result_record.hpp"

namespace spancal::cli {

struct ResultSource {
  ResultRecord record;
  std::filesystem::path file;  // the solution.json read
  int revision = 0;            // the committed revision; 0 for a solved session
};

// `path`: a revision folder, a file in one, spancald's [output] dir, or a solved session folder
// (or its solution.json). Throws InputError naming the path and saying what to do; `what` names
// the command in the message of a revision committed before the record ("verify refused: …").
ResultSource readResultSource(const std::filesystem::path& path, const std::string& what);

}  // namespace spancal::cli
