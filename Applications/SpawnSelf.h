// Shared by the benchmark programs: run this program again as a child process with its
// standard output on a pipe, so each measurement gets a fresh process (clean peak-memory
// numbers, and a crash or hang in one mapper cannot take the whole table down).
#pragma once

#include <spawn.h>
#include <unistd.h>

#include <cstring>
#include <string>
#include <vector>

extern char** environ;

struct SpawnedChild
{
  pid_t Pid = -1;
  int StdoutFd = -1; ///< read end of the child's stdout; the caller closes it
  std::string Error; ///< set when Pid < 0
};

/// Starts /proc/self/exe with `arguments` (argv[0] added).
inline SpawnedChild SpawnSelf(const std::vector<std::string>& arguments)
{
  SpawnedChild child;
  int fds[2];
  if (pipe(fds) != 0)
  {
    child.Error = "pipe failed";
    return child;
  }
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_adddup2(&actions, fds[1], STDOUT_FILENO);
  posix_spawn_file_actions_addclose(&actions, fds[0]);
  posix_spawn_file_actions_addclose(&actions, fds[1]);
  std::vector<std::string> all{ "/proc/self/exe" };
  all.insert(all.end(), arguments.begin(), arguments.end());
  std::vector<char*> argv;
  for (std::string& a : all)
  {
    argv.push_back(a.data());
  }
  argv.push_back(nullptr);
  pid_t pid = 0;
  const int spawned = posix_spawn(&pid, "/proc/self/exe", &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  close(fds[1]);
  if (spawned != 0)
  {
    close(fds[0]);
    child.Error = std::string("spawn failed: ") + std::strerror(spawned);
    return child;
  }
  child.Pid = pid;
  child.StdoutFd = fds[0];
  return child;
}
