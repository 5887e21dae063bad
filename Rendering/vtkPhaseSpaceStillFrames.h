/**
 * @class   vtkPhaseSpaceStillFrames
 * @brief   Process-wide control of DarkSheet's progressive still frames, for a GUI.
 *
 * With progressive still frames on, a still render of vtkPhaseSpaceVolumeMapper that has
 * no finished image for its data, camera, transfer function and size draws a coarse frame
 * at once and computes the full-quality frame in the background; a later render of the same
 * view shows it. A GUI turns them on, polls GetFinishedCount() to re-render its views when
 * a frame is done, shows GetProgress() while GetNumberOfRunningFrames() > 0 and may
 * CancelAll() (an abort button). Off by default, so that batch clients (pvpython, pvbatch)
 * and screenshots get one synchronous full-quality frame per render.
 *
 * The state lives in DarkSheet's rendering module (Engine/Control/StillFrameJob.h), one
 * per process: in a client/server session it is the render server's.
 */
#ifndef vtkPhaseSpaceStillFrames_h
#define vtkPhaseSpaceStillFrames_h

#include "DarkSheetRenderingModule.h" // for export macro
#include "vtkObject.h"

class DARKSHEETRENDERING_EXPORT vtkPhaseSpaceStillFrames : public vtkObject
{
public:
  static vtkPhaseSpaceStillFrames* New();
  vtkTypeMacro(vtkPhaseSpaceStillFrames, vtkObject);
  void PrintSelf(ostream& os, vtkIndent indent) override;

  ///@{
  /// Whether still renders are progressive (default off).
  static void SetProgressive(bool progressive);
  static bool GetProgressive();
  ///@}

  /// Full-quality frames being computed now.
  static int GetNumberOfRunningFrames();
  /// Their mean progress in [0, 1] (0 when none runs).
  static double GetProgress();
  /// Full-quality frames finished so far in this process: a change means a view has a new
  /// frame to show.
  static vtkTypeUInt64 GetFinishedCount();
  /// Cancels every running frame; the coarse frame stays until the view changes.
  static void CancelAll();

  /// Appends "<unix ms> <event> 0" to the file named by $DARKSHEET_STILL_FRAME_LOG, if set
  /// (the GUI's events, e.g. progress shown, views re-rendered, in the mappers' log).
  static void LogEvent(const char* event);

protected:
  vtkPhaseSpaceStillFrames() = default;
  ~vtkPhaseSpaceStillFrames() override = default;

private:
  vtkPhaseSpaceStillFrames(const vtkPhaseSpaceStillFrames&) = delete;
  void operator=(const vtkPhaseSpaceStillFrames&) = delete;
};

#endif
