// Runs the built osimskin executable (OSIMSKIN_CLI) with arguments and captures its exit code,
// stdout and stderr, for end-to-end tests.
#pragma once

#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace osimskin::test {

struct CliResult {
  int exit_code = -1;
  std::string out;
  std::string err;
};

inline std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// `arguments` is appended to the command line as is (quote paths yourself).
inline CliResult run_cli(const std::string& arguments) {
  static int counter = 0;
  const auto dir = std::filesystem::temp_directory_path() / "osimskin-cli-run";
  std::filesystem::create_directories(dir);
  const std::string tag = std::to_string(::getpid()) + "-" + std::to_string(counter++);
  const auto out = dir / (tag + ".out"), err = dir / (tag + ".err");
  const std::string command = std::string("'") + OSIMSKIN_CLI + "' " + arguments + " >'" + out.string() + "' 2>'" +
                              err.string() + "' </dev/null";
  const int status = std::system(command.c_str());
  CliResult r;
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + (WIFSIGNALED(status) ? WTERMSIG(status) : 0);
  r.out = slurp(out);
  r.err = slurp(err);
  std::filesystem::remove(out);
  std::filesystem::remove(err);
  return r;
}

// The number of lines of a text file that start with `prefix` (OBJ "v " and "f " records).
inline std::size_t count_lines_starting(const std::filesystem::path& file, const std::string& prefix) {
  std::ifstream in(file);
  std::size_t n = 0;
  for (std::string line; std::getline(in, line);) n += line.rfind(prefix, 0) == 0 ? 1 : 0;
  return n;
}

// Runs a shell command and returns its standard output (ffprobe and the like, in tests).
inline std::string capture(const std::string& command) {
  std::string out;
  if (FILE* p = popen(command.c_str(), "r")) {
    char buffer[4096];
    while (std::size_t n = fread(buffer, 1, sizeof buffer, p)) out.append(buffer, n);
    pclose(p);
  }
  return out;
}

}  // namespace osimskin::test
