// Tears ParaView's process module down before the shared libraries' destructors run when a
// Python script ends with sys.exit().
//
// Why: pvpython and pvbatch normally finalize ParaView (sessions, views, their render
// windows) before main returns. sys.exit() instead reaches Py_Exit, which calls exit()
// from inside the script. The process module singleton is then destroyed by
// libvtkRemotingCore's static destructor during _dl_fini, after the GL libraries' own
// destructors, so the render views' windows make a dead GLX context current and Xlib ends
// the process with "X Error of failed request: GLXBadContext" (X_GLXMakeCurrent) and exit
// code 1, whatever code the script passed. ParaView 5.11 does this with or without
// DarkSheet (any render view and sys.exit(0)); DarkSheet's mass map and mapper scripts hit
// it as soon as they report a result through their exit code.
//
// How: exit() runs the functions registered with std::atexit last-in first-out, and all of
// them before _dl_fini (registered when the program started). Registering one when the
// plugin library loads therefore runs it while GL is still alive. It finalizes the process
// module only if it still exists, so the normal path (already finalized) is untouched.
#include "vtkProcessModule.h"

#include <cstdlib>

namespace
{

void FinalizeProcessModuleBeforeLibraryDestructors()
{
  if (vtkProcessModule::GetProcessModule())
  {
    vtkProcessModule::Finalize();
  }
}

struct ExitGuardRegistration
{
  ExitGuardRegistration() { std::atexit(&FinalizeProcessModuleBeforeLibraryDestructors); }
};

const ExitGuardRegistration Registration;

} // namespace
