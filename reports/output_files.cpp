#include "reports/output_files.h"

#include <cstdio>
#include <fstream>
#include <stdexcept>
#include <system_error>

#include <unistd.h>

namespace vnmpc::reports {

namespace fs = std::filesystem;

namespace {
bool same_file(const fs::path& a, const fs::path& b) {
  std::error_code ec;
  if (fs::exists(a, ec) && fs::exists(b, ec)) return fs::equivalent(a, b, ec);
  return fs::weakly_canonical(a, ec) == fs::weakly_canonical(b, ec);
}
}  // namespace

void OutputSet::add(const fs::path& path, std::string content) {
  for (const auto& input : inputs_) {
    if (input.empty()) continue;
    if (same_file(path, input)) {
      throw std::invalid_argument("refusing to overwrite the input file " + input.string() +
                                  " with an output; choose another --out");
    }
  }
  files_.emplace_back(path, std::move(content));
}

void OutputSet::commit() {
  for (const auto& [path, content] : files_) write_file_atomically(path, content);
  files_.clear();
}

void write_file_atomically(const fs::path& path, std::string_view content) {
  std::error_code ec;
  const fs::path parent = path.has_parent_path() ? path.parent_path() : fs::path(".");
  fs::create_directories(parent, ec);
  if (ec) throw std::runtime_error(parent.string() + ": cannot create folder: " + ec.message());
  const fs::path tmp =
      parent / ("." + path.filename().string() + ".tmp" + std::to_string(::getpid()));
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    out.write(content.data(), static_cast<std::streamsize>(content.size()));
    out.flush();
    if (!out) {
      fs::remove(tmp, ec);
      throw std::runtime_error(path.string() + ": cannot write");
    }
  }
  fs::rename(tmp, path, ec);
  if (ec) {
    fs::remove(tmp, ec);
    throw std::runtime_error(path.string() + ": cannot write: " + ec.message());
  }
}

}  // namespace vnmpc::reports
