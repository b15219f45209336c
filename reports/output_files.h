#pragma once
// Atomic output: every file is written to a temporary in its destination folder and renamed into
// place, so a reader never sees a partial file and a failure leaves nothing behind.

#include <filesystem>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace vnmpc::reports {

/// A set of output files committed together: nothing is written until commit().
class OutputSet {
 public:
  /// `inputs` are files the user gave; an output that resolves to one of them is refused.
  explicit OutputSet(std::vector<std::filesystem::path> inputs = {}) : inputs_(std::move(inputs)) {}

  /// Queues `content` for `path`. Throws std::invalid_argument if `path` names an input.
  void add(const std::filesystem::path& path, std::string content);

  /// Writes every queued file atomically (temporary + rename). Creates missing parent folders.
  /// Throws std::runtime_error naming the file on an I/O failure; files already renamed stay.
  void commit();

  const std::vector<std::pair<std::filesystem::path, std::string>>& files() const { return files_; }

 private:
  std::vector<std::filesystem::path> inputs_;
  std::vector<std::pair<std::filesystem::path, std::string>> files_;
};

/// Writes one file atomically (see OutputSet).
void write_file_atomically(const std::filesystem::path& path, std::string_view content);

}  // namespace vnmpc::reports
